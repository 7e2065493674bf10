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
