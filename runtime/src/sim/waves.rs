//! Deck motion as a sum of sinusoids, `h(t) = Σ_j A_j sin(2π f_j t + ξ_j)` (Section IV.B of the
//! paper models the heave as one sinusoid; the landing case of Fig. 10 has a period of 10 s and
//! an amplitude of 0.8 m).
//!
//! The same type describes the deck's roll and pitch angles (in radians) when those are
//! simulated. Evaluation is closed-form and allocation-free.

use std::f64::consts::TAU;

use crate::estimation::error::{ConfigError, check_non_negative, check_positive};

/// Most sinusoids a [`Waves`] holds.
pub const MAX_WAVE_COMPONENTS: usize = 8;

/// One sinusoid `A sin(2π f t + ξ)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WaveComponent {
    /// Amplitude A (m for heave, rad for roll/pitch).
    pub amplitude: f64,
    /// Frequency f (Hz).
    pub frequency_hz: f64,
    /// Phase ξ at t = 0 (rad).
    pub phase: f64,
}

impl WaveComponent {
    /// A component of the given period (s), amplitude and phase.
    pub fn from_period(period_s: f64, amplitude: f64, phase: f64) -> Self {
        Self {
            amplitude,
            frequency_hz: 1.0 / period_s,
            phase,
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check_non_negative("amplitude", self.amplitude)?;
        check_positive("frequency_hz", self.frequency_hz)?;
        if !self.phase.is_finite() {
            return Err(ConfigError::NonFinite { field: "phase" });
        }
        Ok(())
    }
}

/// Value and first two time derivatives of a [`Waves`] signal at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WaveSample {
    /// Time (s).
    pub t: f64,
    /// Value h(t) (m or rad).
    pub value: f64,
    /// Rate ḣ(t).
    pub rate: f64,
    /// Acceleration ḧ(t).
    pub accel: f64,
}

/// A sum of up to [`MAX_WAVE_COMPONENTS`] sinusoids.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waves {
    components: [WaveComponent; MAX_WAVE_COMPONENTS],
    len: usize,
}

impl Default for Waves {
    /// Calm water: no component.
    fn default() -> Self {
        Self::calm()
    }
}

impl Waves {
    /// No motion.
    pub fn calm() -> Self {
        Self {
            components: [WaveComponent::default(); MAX_WAVE_COMPONENTS],
            len: 0,
        }
    }

    /// One sinusoid of the given period (s), amplitude and phase (rad).
    pub fn single(period_s: f64, amplitude: f64, phase: f64) -> Result<Self, ConfigError> {
        Self::new(&[WaveComponent::from_period(period_s, amplitude, phase)])
    }

    /// The paper's landing case (Fig. 10): period 10 s, amplitude 0.8 m, zero phase.
    pub fn paper_landing() -> Self {
        Self::single(10.0, 0.8, 0.0).expect("valid constants")
    }

    /// The paper's heave-estimation case (Fig. 6): period 7 s; the paper gives no amplitude,
    /// 0.5 m is used.
    pub fn paper_heave_estimation() -> Self {
        Self::single(7.0, 0.5, 0.0).expect("valid constants")
    }

    /// An irregular sea: `n` sinusoids (at most [`MAX_WAVE_COMPONENTS`]) sampling the
    /// Pierson–Moskowitz spectrum of significant wave height `hs` (m) and peak period `tp` (s),
    ///
    /// ```text
    /// S(ω) = 5/16 · hs² ω_p⁴ ω⁻⁵ exp(−5/4 (ω_p/ω)⁴),   ω_p = 2π/tp,
    /// ```
    ///
    /// on `n` equal bins of `[0.6 ω_p, 2.5 ω_p]` (97 % of the spectrum's energy), each
    /// with amplitude `sqrt(2 S(ω_i) Δω)` and a phase drawn uniformly from `seed`. The deck is
    /// taken to follow the sea surface (a boat short against the waves).
    pub fn pierson_moskowitz(hs: f64, tp: f64, n: usize, seed: u64) -> Result<Self, ConfigError> {
        use rand::{Rng, SeedableRng};
        check_positive("hs", hs)?;
        check_positive("tp", tp)?;
        if n == 0 || n > MAX_WAVE_COMPONENTS {
            return Err(ConfigError::Inconsistent {
                field: "n",
                reason: "between 1 and MAX_WAVE_COMPONENTS sinusoids",
            });
        }
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let wp = TAU / tp;
        let (lo, hi) = (0.6 * wp, 2.5 * wp);
        let dw = (hi - lo) / n as f64;
        let mut w = Self::calm();
        for (i, c) in w.components.iter_mut().take(n).enumerate() {
            let om = lo + (i as f64 + 0.5) * dw;
            let spectrum =
                5.0 / 16.0 * hs * hs * wp.powi(4) / om.powi(5) * (-1.25 * (wp / om).powi(4)).exp();
            *c = WaveComponent {
                amplitude: (2.0 * spectrum * dw).sqrt(),
                frequency_hz: om / TAU,
                phase: rng.random::<f64>() * TAU,
            };
        }
        w.len = n;
        Ok(w)
    }

    /// Variance of the signal over a long time, `Σ A_j² / 2` (distinct frequencies).
    pub fn variance(&self) -> f64 {
        self.components()
            .iter()
            .map(|c| 0.5 * c.amplitude * c.amplitude)
            .sum()
    }

    /// A sum of the given sinusoids (at most [`MAX_WAVE_COMPONENTS`]).
    pub fn new(components: &[WaveComponent]) -> Result<Self, ConfigError> {
        if components.len() > MAX_WAVE_COMPONENTS {
            return Err(ConfigError::Inconsistent {
                field: "components",
                reason: "more than MAX_WAVE_COMPONENTS sinusoids",
            });
        }
        let mut w = Self::calm();
        for (slot, c) in w.components.iter_mut().zip(components) {
            c.validate()?;
            *slot = *c;
        }
        w.len = components.len();
        Ok(w)
    }

    /// The sinusoids.
    pub fn components(&self) -> &[WaveComponent] {
        &self.components[..self.len]
    }

    /// Whether there is no motion at all.
    pub fn is_calm(&self) -> bool {
        self.components().iter().all(|c| c.amplitude == 0.0)
    }

    /// Value h(t).
    pub fn height(&self, t: f64) -> f64 {
        self.components()
            .iter()
            .map(|c| c.amplitude * (TAU * c.frequency_hz * t + c.phase).sin())
            .sum()
    }

    /// Rate ḣ(t).
    pub fn rate(&self, t: f64) -> f64 {
        self.components()
            .iter()
            .map(|c| {
                let w = TAU * c.frequency_hz;
                c.amplitude * w * (w * t + c.phase).cos()
            })
            .sum()
    }

    /// Acceleration ḧ(t).
    pub fn accel(&self, t: f64) -> f64 {
        self.components()
            .iter()
            .map(|c| {
                let w = TAU * c.frequency_hz;
                -c.amplitude * w * w * (w * t + c.phase).sin()
            })
            .sum()
    }

    /// Value, rate and acceleration at `t`, each sinusoid evaluated once.
    pub fn sample(&self, t: f64) -> WaveSample {
        let mut s = WaveSample {
            t,
            ..WaveSample::default()
        };
        for c in self.components() {
            let w = TAU * c.frequency_hz;
            let (sin, cos) = (w * t + c.phase).sin_cos();
            s.value += c.amplitude * sin;
            s.rate += c.amplitude * w * cos;
            s.accel -= c.amplitude * w * w * sin;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_case_has_its_period_and_amplitude() {
        let w = Waves::paper_landing();
        let dt = 0.001;
        let n = 60_000; // 60 s
        let mut max: f64 = f64::MIN;
        let mut min: f64 = f64::MAX;
        let mut up_crossings = Vec::new();
        let mut prev = w.height(0.0);
        for k in 1..=n {
            let t = k as f64 * dt;
            let h = w.height(t);
            max = max.max(h);
            min = min.min(h);
            if prev < 0.0 && h >= 0.0 {
                // linear interpolation of the crossing
                up_crossings.push(t - dt * h / (h - prev));
            }
            prev = h;
        }
        assert!((max - 0.8).abs() < 1e-6, "max {max}");
        assert!((min + 0.8).abs() < 1e-6, "min {min}");
        assert!(up_crossings.len() >= 5);
        for pair in up_crossings.windows(2) {
            assert!((pair[1] - pair[0] - 10.0).abs() < 1e-6, "{pair:?}");
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let w = Waves::new(&[
            WaveComponent::from_period(10.0, 0.8, 0.3),
            WaveComponent::from_period(3.7, 0.2, -1.0),
        ])
        .unwrap();
        let h = 1e-4;
        for k in 0..50 {
            let t = 0.37 * k as f64;
            let s = w.sample(t);
            assert!((s.value - w.height(t)).abs() < 1e-12);
            assert!((s.rate - w.rate(t)).abs() < 1e-12);
            assert!((s.accel - w.accel(t)).abs() < 1e-12);
            let fd_rate = (w.height(t + h) - w.height(t - h)) / (2.0 * h);
            let fd_accel = (w.rate(t + h) - w.rate(t - h)) / (2.0 * h);
            assert!((fd_rate - s.rate).abs() < 1e-6);
            assert!((fd_accel - s.accel).abs() < 1e-6);
        }
    }

    #[test]
    fn single_component_acceleration_is_minus_omega_squared_height() {
        let w = Waves::paper_landing();
        let om = TAU / 10.0;
        for k in 0..100 {
            let s = w.sample(0.13 * k as f64);
            assert!((s.accel + om * om * s.value).abs() < 1e-12);
        }
    }

    #[test]
    fn irregular_sea_has_its_significant_height_and_peak() {
        let (hs, tp) = (1.2, 8.0);
        let sea = Waves::pierson_moskowitz(hs, tp, MAX_WAVE_COMPONENTS, 3).unwrap();
        assert_eq!(sea.components().len(), MAX_WAVE_COMPONENTS);
        // energy in [0.6, 2.5] ω_p of the PM spectrum by fine quadrature, against its closed-form
        // cumulative distribution exp(−5/4 (ω_p/ω)⁴): 0.968
        let wp = TAU / tp;
        let s = |w: f64| {
            5.0 / 16.0 * hs * hs * wp.powi(4) / w.powi(5) * (-1.25 * (wp / w).powi(4)).exp()
        };
        let m = 100_000;
        let (lo, hi) = (0.6 * wp, 2.5 * wp);
        let band: f64 = (0..m)
            .map(|i| s(lo + (i as f64 + 0.5) * (hi - lo) / m as f64) * (hi - lo) / m as f64)
            .sum();
        let total = hs * hs / 16.0;
        let cdf = |r: f64| (-1.25 / r.powi(4)).exp();
        assert!(
            (band / total - (cdf(2.5) - cdf(0.6))).abs() < 1e-6,
            "{}",
            band / total
        );
        // the 8-bin midpoint rule reproduces the band's energy within 3 %
        assert!(
            (sea.variance() / band - 1.0).abs() < 0.03,
            "{}",
            sea.variance() / band
        );
        // time-averaged variance of the signal matches Σ A²/2
        let n = 400_000;
        let var = (0..n)
            .map(|k| sea.height(k as f64 * 0.01).powi(2))
            .sum::<f64>()
            / n as f64;
        assert!(
            (var / sea.variance() - 1.0).abs() < 0.05,
            "{}",
            var / sea.variance()
        );
        // the largest component sits near the peak frequency
        let peak = sea
            .components()
            .iter()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .unwrap();
        assert!((peak.frequency_hz * tp - 1.0).abs() < 0.2);
        // seeded phases
        assert_eq!(
            sea,
            Waves::pierson_moskowitz(hs, tp, MAX_WAVE_COMPONENTS, 3).unwrap()
        );
        assert_ne!(
            sea,
            Waves::pierson_moskowitz(hs, tp, MAX_WAVE_COMPONENTS, 4).unwrap()
        );
        assert!(Waves::pierson_moskowitz(hs, tp, 0, 3).is_err());
    }

    #[test]
    fn rejects_bad_components() {
        assert!(Waves::single(0.0, 1.0, 0.0).is_err());
        assert!(Waves::single(5.0, -1.0, 0.0).is_err());
        assert!(Waves::single(5.0, 1.0, f64::NAN).is_err());
        let many = [WaveComponent::from_period(5.0, 0.1, 0.0); MAX_WAVE_COMPONENTS + 1];
        assert!(Waves::new(&many).is_err());
        assert!(Waves::calm().is_calm());
        assert_eq!(Waves::calm().sample(3.0).value, 0.0);
    }
}
