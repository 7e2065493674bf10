//! Horizontal wind: a mean vector plus gusts.
//!
//! The wind is the velocity of the air mass in the inertial (ENU) frame, i.e. the direction it
//! blows *towards*: `mean = (5, 0)` is a 5 m/s wind from the west. It acts on the drone through
//! its linear drag on the air-relative velocity, `−D (v − v_wind)` (see [`super::drone`]), so a
//! drone holding zero tilt drifts with the air at `v_wind`, and holding position against a
//! steady wind needs the tilt that cancels `D v_wind`.
//!
//! The gust on each horizontal axis is an independent first-order Gauss–Markov process (the
//! first-order approximation of a Dryden spectrum, `Φ(ω) ∝ 1/(1 + (ωτ)²)`),
//!
//! ```text
//! dg = −g/τ dt + σ sqrt(2/τ) dW,
//! ```
//!
//! with stationary standard deviation σ and correlation time τ (≈ L/V for a turbulence length
//! scale L at airspeed V). It is sampled exactly on the simulation grid,
//! `g_{k+1} = a g_k + σ sqrt(1 − a²) n_k`, `a = exp(−Δt/τ)`, and starts from its stationary
//! distribution. The sequence is a function of the seed only.
//!
//! A vertical gust (off unless `vertical_gust_sigma > 0`) is a third, independent process with
//! the same correlation time, drawn from its own stream so that the horizontal gusts of a seed
//! are the same with and without it. It acts on the drone through its vertical drag (see
//! [`super::drone`]).

use nalgebra::Vector2;
use rand::SeedableRng;
use rand::rngs::StdRng;

use super::gauss;
use crate::estimation::error::{ConfigError, check_non_negative, check_positive};

/// The stream (see [`super::derive_seed`]) of the vertical gust, from the wind's own seed.
const VERTICAL_STREAM: u64 = 0x5645_5254;

/// Wind configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindConfig {
    /// Mean air velocity (m/s, ENU, the direction the air moves to).
    pub mean: Vector2<f64>,
    /// Stationary standard deviation of the gust on each axis (m/s); 0 for a steady wind.
    pub gust_sigma: f64,
    /// Correlation time τ of the gusts (s).
    pub gust_time_constant_s: f64,
    /// Stationary standard deviation of the vertical gust (m/s); 0 for none.
    pub vertical_gust_sigma: f64,
}

impl Default for WindConfig {
    /// Calm air.
    fn default() -> Self {
        Self {
            mean: Vector2::zeros(),
            gust_sigma: 0.0,
            gust_time_constant_s: 2.0,
            vertical_gust_sigma: 0.0,
        }
    }
}

impl WindConfig {
    /// A steady wind of `speed` (m/s) blowing towards the ENU direction `towards` (rad from
    /// east, counter-clockwise), without gusts.
    pub fn steady(speed: f64, towards: f64) -> Self {
        Self {
            mean: Vector2::new(speed * towards.cos(), speed * towards.sin()),
            ..Self::default()
        }
    }

    /// The same mean with gusts of standard deviation `sigma` (m/s) and correlation time
    /// `tau` (s).
    pub fn with_gusts(self, sigma: f64, tau: f64) -> Self {
        Self {
            gust_sigma: sigma,
            gust_time_constant_s: tau,
            ..self
        }
    }

    /// Checks that every field is finite, σ ≥ 0 and τ > 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !self.mean.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite { field: "mean" });
        }
        check_non_negative("gust_sigma", self.gust_sigma)?;
        check_non_negative("vertical_gust_sigma", self.vertical_gust_sigma)?;
        check_positive("gust_time_constant_s", self.gust_time_constant_s)?;
        Ok(())
    }
}

/// The wind process, advanced on the simulation grid.
#[derive(Debug, Clone)]
pub struct Wind {
    config: WindConfig,
    gust: Vector2<f64>,
    rng: StdRng,
    vertical_gust: f64,
    vertical_rng: StdRng,
}

impl Wind {
    /// A wind process with the given configuration and seed; the gust starts from its
    /// stationary distribution.
    pub fn new(config: WindConfig, seed: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        let mut rng = StdRng::seed_from_u64(seed);
        let gust = Vector2::new(
            config.gust_sigma * gauss(&mut rng),
            config.gust_sigma * gauss(&mut rng),
        );
        let mut vertical_rng = StdRng::seed_from_u64(super::derive_seed(seed, VERTICAL_STREAM));
        let vertical_gust = config.vertical_gust_sigma * gauss(&mut vertical_rng);
        Ok(Self {
            config,
            gust,
            rng,
            vertical_gust,
            vertical_rng,
        })
    }

    /// The current vertical air velocity (m/s, up).
    pub fn vertical(&self) -> f64 {
        self.vertical_gust
    }

    /// The configuration.
    pub fn config(&self) -> &WindConfig {
        &self.config
    }

    /// Changes the mean wind (scripted wind changes); the gust state is kept.
    pub fn set_mean(&mut self, mean: Vector2<f64>) {
        if mean.iter().all(|v| v.is_finite()) {
            self.config.mean = mean;
        }
    }

    /// The current air velocity, mean plus gust (m/s, ENU).
    pub fn velocity(&self) -> Vector2<f64> {
        self.config.mean + self.gust
    }

    /// The current gust alone (m/s).
    pub fn gust(&self) -> Vector2<f64> {
        self.gust
    }

    /// Advances the gust by `dt` seconds (exact discretisation of the Gauss–Markov process).
    pub fn advance(&mut self, dt: f64) {
        let a = (-dt / self.config.gust_time_constant_s).exp();
        if self.config.vertical_gust_sigma > 0.0 {
            let b = self.config.vertical_gust_sigma * (1.0 - a * a).sqrt();
            self.vertical_gust = self.vertical_gust * a + b * gauss(&mut self.vertical_rng);
        }
        if self.config.gust_sigma == 0.0 {
            return;
        }
        let b = self.config.gust_sigma * (1.0 - a * a).sqrt();
        let n = Vector2::new(gauss(&mut self.rng), gauss(&mut self.rng));
        self.gust = self.gust * a + n * b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_wind_points_where_it_blows() {
        let w = Wind::new(WindConfig::steady(5.0, std::f64::consts::FRAC_PI_2), 1).unwrap();
        let v = w.velocity();
        assert!(v.x.abs() < 1e-12 && (v.y - 5.0).abs() < 1e-12);
    }

    #[test]
    fn gusts_have_their_variance_and_correlation_time() {
        let (sigma, tau, dt) = (1.5, 2.0, 0.005);
        let mut w = Wind::new(WindConfig::steady(8.0, 0.0).with_gusts(sigma, tau), 42).unwrap();
        let n = 2_000_000; // 10 000 s = 5000 τ
        let lag = (tau / dt) as usize;
        let mut hist = vec![0.0; lag + 1];
        let (mut sum, mut sum2, mut cross, mut count) = (0.0, 0.0, 0.0, 0usize);
        for k in 0..n {
            w.advance(dt);
            let g = w.gust().x;
            sum += g;
            sum2 += g * g;
            if k >= lag {
                cross += g * hist[k % (lag + 1)];
                count += 1;
            }
            hist[k % (lag + 1)] = g;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        let rho = cross / count as f64 / var;
        // 5000 correlation times: the standard error of the variance is about σ²·sqrt(2/2500)
        assert!(mean.abs() < 0.1, "mean {mean}");
        assert!(
            (var.sqrt() - sigma).abs() / sigma < 0.05,
            "sd {}",
            var.sqrt()
        );
        assert!((rho - (-1.0f64).exp()).abs() < 0.05, "rho {rho}");
    }

    #[test]
    fn same_seed_same_gusts_other_seed_other_gusts() {
        let cfg = WindConfig::steady(5.0, 0.3).with_gusts(1.0, 1.0);
        let mut a = Wind::new(cfg, 9).unwrap();
        let mut b = Wind::new(cfg, 9).unwrap();
        let mut c = Wind::new(cfg, 10).unwrap();
        let mut differ = false;
        for _ in 0..1000 {
            a.advance(0.005);
            b.advance(0.005);
            c.advance(0.005);
            assert_eq!(a.velocity(), b.velocity());
            differ |= a.velocity() != c.velocity();
        }
        assert!(differ);
    }

    #[test]
    fn rejects_bad_config() {
        assert!(Wind::new(WindConfig::default().with_gusts(-1.0, 1.0), 0).is_err());
        assert!(Wind::new(WindConfig::default().with_gusts(1.0, 0.0), 0).is_err());
        let mut c = WindConfig::default();
        c.mean.x = f64::NAN;
        assert!(Wind::new(c, 0).is_err());
    }
}
