//! Noisy sensors sampling the true states at their own rates, producing the estimator's
//! measurement types ([`crate::estimation::sensors`], [`crate::estimation::HeaveSample`]) so
//! that the simulated measurements feed the filters directly.
//!
//! * Drone ([`DroneSensors`], rates and σ from [`DroneSensorConfig`]): IMU/AHRS at 100 Hz
//!   (attitude and Euler-angle rates), GNSS at 10 Hz (position σ 0.05 m horizontal, velocity),
//!   barometer at 20 Hz.
//! * Boat ([`BoatSensors`], from [`BoatSensorConfig`] and [`DeckSensorConfig`]): GNSS at 1 Hz
//!   (σ 0.5 m) or RTK at 10 Hz ([`BoatSensorConfig::rtk`]), IMU at 20 Hz (heading, yaw rate,
//!   horizontal ENU acceleration), and deck heave samples at 20 Hz (vertical acceleration,
//!   gravity removed, with the deck height at its own rate, e.g. the boat GNSS's:
//!   [`DeckSensorConfig::from_boat_gnss`]) for the
//!   [`HeaveEstimator`](crate::estimation::HeaveEstimator).
//!
//! Noise is white Gaussian with the configured σ on every component; headings are wrapped to
//! (−π, π]. Each measurement carries the time at which it was taken. A sensor of period `P` is
//! sampled at the first simulation instant at or after each `k·P` (so with a 200 Hz simulation
//! every default rate is hit exactly); the caller polls once per simulation step.

use nalgebra::{Vector2, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;

use super::boat::{BoatState, DeckState, idx as bidx};
use super::drone::{DroneState, idx as didx};
use super::gauss;
use super::world::Truth;
use crate::estimation::HeaveSample;
use crate::estimation::ekf::wrap_angle;
use crate::estimation::error::{ConfigError, check_positive};
use crate::estimation::sensors::{
    BoatGnss, BoatImu, BoatMeasurement, BoatSensorConfig, DroneBaro, DroneGnss, DroneImu,
    DroneMeasurement, DroneSensorConfig,
};

/// Sampling schedule of one sensor: instants `k·period`, `k = 0, 1, …`.
#[derive(Debug, Clone, Copy)]
struct Schedule {
    period: f64,
    next: u64,
}

impl Schedule {
    fn new(rate_hz: f64) -> Self {
        Self {
            period: 1.0 / rate_hz,
            next: 0,
        }
    }

    /// Whether a sample is due at `t`; skips instants that passed without a poll.
    fn due(&mut self, t: f64) -> bool {
        // tolerance: far below any simulation step, far above the rounding of k·period
        let eps = 1e-9 * self.period.max(1.0) + 1e-9;
        if t + eps >= self.next as f64 * self.period {
            self.next = ((t + eps) / self.period).floor() as u64 + 1;
            true
        } else {
            false
        }
    }
}

/// Rates and noise of the deck heave samples: the deck accelerometer at `rate_hz`, and the
/// deck height from a position fix at `height_rate_hz` (attached to the accelerometer sample at
/// or after each fix; the other samples carry no height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckSensorConfig {
    /// Accelerometer rate (Hz); 20 Hz as the boat IMU (the paper's h = 0.05 s).
    pub rate_hz: f64,
    /// Rate of the deck height fixes (Hz), at most `rate_hz`.
    pub height_rate_hz: f64,
    /// Standard deviation of the deck height (m).
    pub sigma_height: f64,
    /// Standard deviation of the vertical acceleration (m/s²).
    pub sigma_accel: f64,
}

impl Default for DeckSensorConfig {
    /// A dedicated deck sensor: a height (σ 0.05 m) with every accelerometer sample, 20 Hz.
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            height_rate_hz: 20.0,
            sigma_height: 0.05,
            sigma_accel: 0.05,
        }
    }
}

impl DeckSensorConfig {
    /// How much larger a GNSS receiver's vertical error is than its horizontal one (typically
    /// 1.5–2 for both RTK and stand-alone fixes; 2 is taken).
    pub const GNSS_VERTICAL_FACTOR: f64 = 2.0;

    /// The deck as the boat senses it: heights from the boat's GNSS, at its rate and with its
    /// vertical error ([`Self::GNSS_VERTICAL_FACTOR`] × the horizontal σ), and the deck
    /// accelerometer at the boat IMU's rate (20 Hz, σ 0.05 m/s²).
    pub fn from_boat_gnss(boat: &BoatSensorConfig) -> Self {
        Self {
            rate_hz: boat.imu_rate_hz,
            height_rate_hz: boat.gnss_rate_hz.min(boat.imu_rate_hz),
            sigma_height: Self::GNSS_VERTICAL_FACTOR * boat.gnss_sigma_position,
            sigma_accel: 0.05,
        }
    }

    /// Checks that every field is finite and positive, and heights come no faster than the
    /// accelerometer.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("rate_hz", self.rate_hz)?;
        check_positive("height_rate_hz", self.height_rate_hz)?;
        check_positive("sigma_height", self.sigma_height)?;
        check_positive("sigma_accel", self.sigma_accel)?;
        if self.height_rate_hz > self.rate_hz {
            return Err(ConfigError::Inconsistent {
                field: "height_rate_hz",
                reason: "heights are attached to accelerometer samples: at most rate_hz",
            });
        }
        Ok(())
    }
}

/// The drone measurements taken at one simulation instant (each sensor at most once).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DroneSamples {
    /// IMU/AHRS sample, if due.
    pub imu: Option<DroneImu>,
    /// GNSS fix, if due.
    pub gnss: Option<DroneGnss>,
    /// Barometer sample, if due.
    pub baro: Option<DroneBaro>,
}

impl DroneSamples {
    /// The samples as the estimator's [`DroneMeasurement`]s (IMU, GNSS, barometer order).
    pub fn iter(&self) -> impl Iterator<Item = DroneMeasurement> + '_ {
        self.imu
            .map(DroneMeasurement::Imu)
            .into_iter()
            .chain(self.gnss.map(DroneMeasurement::Gnss))
            .chain(self.baro.map(DroneMeasurement::Baro))
    }

    /// Whether no sensor was due.
    pub fn is_empty(&self) -> bool {
        self.imu.is_none() && self.gnss.is_none() && self.baro.is_none()
    }
}

/// The drone's sensor suite.
#[derive(Debug, Clone)]
pub struct DroneSensors {
    config: DroneSensorConfig,
    imu: Schedule,
    gnss: Schedule,
    baro: Schedule,
    rng: StdRng,
}

impl DroneSensors {
    /// Sensors with the given configuration, drawing noise from a generator seeded by `seed`.
    pub fn new(config: DroneSensorConfig, seed: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            imu: Schedule::new(config.imu_rate_hz),
            gnss: Schedule::new(config.gnss_rate_hz),
            baro: Schedule::new(config.baro_rate_hz),
            config,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DroneSensorConfig {
        &self.config
    }

    /// Samples the sensors that are due at `t` from the true state `s`.
    pub fn sample(&mut self, t: f64, s: &DroneState) -> DroneSamples {
        let c = self.config;
        let mut out = DroneSamples::default();
        if self.imu.due(t) {
            let r = &mut self.rng;
            let a = c.imu_sigma_attitude;
            let w = c.imu_sigma_rate;
            out.imu = Some(DroneImu {
                t,
                attitude: Vector3::new(
                    s[didx::PHI] + a * gauss(r),
                    s[didx::THETA] + a * gauss(r),
                    wrap_angle(s[didx::PSI] + a * gauss(r)),
                ),
                rates: Vector3::new(
                    s[didx::PHI_RATE] + w * gauss(r),
                    s[didx::THETA_RATE] + w * gauss(r),
                    s[didx::PSI_RATE] + w * gauss(r),
                ),
            });
        }
        if self.gnss.due(t) {
            let r = &mut self.rng;
            let (pxy, pz, v) = (
                c.gnss_sigma_position_xy,
                c.gnss_sigma_position_z,
                c.gnss_sigma_velocity,
            );
            out.gnss = Some(DroneGnss {
                t,
                position: Vector3::new(
                    s[didx::X] + pxy * gauss(r),
                    s[didx::Y] + pxy * gauss(r),
                    s[didx::Z] + pz * gauss(r),
                ),
                velocity: Vector3::new(
                    s[didx::VX] + v * gauss(r),
                    s[didx::VY] + v * gauss(r),
                    s[didx::W] + v * gauss(r),
                ),
            });
        }
        if self.baro.due(t) {
            out.baro = Some(DroneBaro {
                t,
                altitude: s[didx::Z] + c.baro_sigma * gauss(&mut self.rng),
            });
        }
        out
    }

    /// Samples the sensors that are due at the world's current instant.
    pub fn sample_truth(&mut self, truth: &Truth) -> DroneSamples {
        self.sample(truth.t, &truth.drone)
    }
}

/// The boat measurements taken at one simulation instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoatSamples {
    /// GNSS fix, if due.
    pub gnss: Option<BoatGnss>,
    /// IMU sample, if due.
    pub imu: Option<BoatImu>,
    /// Deck heave sample for the heave estimator, if due.
    pub heave: Option<HeaveSample>,
}

impl BoatSamples {
    /// The GNSS and IMU samples as the estimator's [`BoatMeasurement`]s (the heave sample goes
    /// to the heave estimator and is not included).
    pub fn iter(&self) -> impl Iterator<Item = BoatMeasurement> + '_ {
        self.gnss
            .map(BoatMeasurement::Gnss)
            .into_iter()
            .chain(self.imu.map(BoatMeasurement::Imu))
    }

    /// Whether no sensor was due.
    pub fn is_empty(&self) -> bool {
        self.gnss.is_none() && self.imu.is_none() && self.heave.is_none()
    }
}

/// The boat's sensor suite.
#[derive(Debug, Clone)]
pub struct BoatSensors {
    config: BoatSensorConfig,
    deck: DeckSensorConfig,
    gnss: Schedule,
    imu: Schedule,
    heave: Schedule,
    deck_height: Schedule,
    rng: StdRng,
}

impl BoatSensors {
    /// Sensors with the given configurations, drawing noise from a generator seeded by `seed`.
    pub fn new(
        config: BoatSensorConfig,
        deck: DeckSensorConfig,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        deck.validate()?;
        Ok(Self {
            gnss: Schedule::new(config.gnss_rate_hz),
            imu: Schedule::new(config.imu_rate_hz),
            heave: Schedule::new(deck.rate_hz),
            deck_height: Schedule::new(deck.height_rate_hz),
            config,
            deck,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The boat sensor configuration.
    pub fn config(&self) -> &BoatSensorConfig {
        &self.config
    }

    /// The deck sensor configuration.
    pub fn deck_config(&self) -> &DeckSensorConfig {
        &self.deck
    }

    /// Samples the sensors that are due at `t` from the true state `s`, the true horizontal
    /// acceleration `accel` (m/s², ENU) and the deck's state.
    pub fn sample(
        &mut self,
        t: f64,
        s: &BoatState,
        accel: &Vector2<f64>,
        deck: &DeckState,
    ) -> BoatSamples {
        let c = self.config;
        let mut out = BoatSamples::default();
        if self.gnss.due(t) {
            let r = &mut self.rng;
            let (p, v) = (c.gnss_sigma_position, c.gnss_sigma_velocity);
            out.gnss = Some(BoatGnss {
                t,
                position: Vector2::new(s[bidx::X] + p * gauss(r), s[bidx::Y] + p * gauss(r)),
                velocity: Vector2::new(s[bidx::VX] + v * gauss(r), s[bidx::VY] + v * gauss(r)),
            });
        }
        if self.imu.due(t) {
            let r = &mut self.rng;
            out.imu = Some(BoatImu {
                t,
                heading: wrap_angle(s[bidx::PSI] + c.imu_sigma_heading * gauss(r)),
                yaw_rate: s[bidx::PSI_RATE] + c.imu_sigma_yaw_rate * gauss(r),
                accel: Vector2::new(
                    accel.x + c.imu_sigma_accel * gauss(r),
                    accel.y + c.imu_sigma_accel * gauss(r),
                ),
            });
        }
        if self.heave.due(t) {
            let with_height = self.deck_height.due(t);
            let r = &mut self.rng;
            let height = deck.height + self.deck.sigma_height * gauss(r);
            out.heave = Some(HeaveSample {
                t,
                height: if with_height { height } else { f64::NAN },
                vertical_accel: deck.vertical_accel + self.deck.sigma_accel * gauss(r),
            });
        }
        out
    }

    /// Samples the sensors that are due at the world's current instant.
    pub fn sample_truth(&mut self, truth: &Truth) -> BoatSamples {
        self.sample(truth.t, &truth.boat, &truth.boat_accel, &truth.deck)
    }
}

/// The drone's downward camera and the marker on the landing platform.
///
/// Each frame at `rate_hz` (taken at the first simulation instant at or after `k/rate_hz`), the
/// marker at the platform centre is seen when it is below the drone within `half_fov_deg` of
/// the camera's axis (the body's down axis), within `max_range_m`, with the drone tilted at most
/// `max_tilt_deg` (motion blur beyond), and the frame is not lost (`dropout_probability`). The
/// observation is the marker's position in the body frame with independent Gaussian noise of
/// standard deviation `sigma_m + sigma_per_m · range` on each axis, and one frame in
/// `1/outlier_probability` is a gross outlier (`outlier_m` off on each axis: a false
/// detection). It becomes available `latency_s` after it was taken (image processing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerCameraConfig {
    /// Frame rate (Hz).
    pub rate_hz: f64,
    /// Time from exposure to the observation being available (s).
    pub latency_s: f64,
    /// Half the field of view, about the camera axis (deg).
    pub half_fov_deg: f64,
    /// Largest range at which the marker is detected (m).
    pub max_range_m: f64,
    /// Largest roll or pitch at which the marker is detected (deg).
    pub max_tilt_deg: f64,
    /// Noise standard deviation at zero range (m).
    pub sigma_m: f64,
    /// Growth of the noise standard deviation with range (m per m).
    pub sigma_per_m: f64,
    /// Probability that a frame with the marker in view is lost.
    pub dropout_probability: f64,
    /// Probability that a detection is a gross outlier.
    pub outlier_probability: f64,
    /// Offset of an outlier on each axis (m).
    pub outlier_m: f64,
}

impl Default for MarkerCameraConfig {
    /// A 20 Hz camera with a 90° field of view seeing a 0.5 m marker up to 15 m: 1 cm noise
    /// plus 1 % of the range, 40 ms latency, 2 % lost frames, 1 % false detections 1.5 m off.
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            latency_s: 0.04,
            half_fov_deg: 45.0,
            max_range_m: 15.0,
            max_tilt_deg: 30.0,
            sigma_m: 0.01,
            sigma_per_m: 0.01,
            dropout_probability: 0.02,
            outlier_probability: 0.01,
            outlier_m: 1.5,
        }
    }
}

impl MarkerCameraConfig {
    /// Checks that every field is finite, rates and ranges positive, probabilities in [0, 1].
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("rate_hz", self.rate_hz)?;
        check_positive("half_fov_deg", self.half_fov_deg)?;
        check_positive("max_range_m", self.max_range_m)?;
        check_positive("max_tilt_deg", self.max_tilt_deg)?;
        check_positive("sigma_m", self.sigma_m)?;
        for (field, v) in [
            ("latency_s", self.latency_s),
            ("sigma_per_m", self.sigma_per_m),
            ("outlier_m", self.outlier_m),
        ] {
            crate::estimation::error::check_non_negative(field, v)?;
        }
        for (field, v) in [
            ("dropout_probability", self.dropout_probability),
            ("outlier_probability", self.outlier_probability),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::Inconsistent {
                    field,
                    reason: "must be a probability in [0, 1]",
                });
            }
        }
        if self.half_fov_deg >= 90.0 {
            return Err(ConfigError::Inconsistent {
                field: "half_fov_deg",
                reason: "must be below 90° (the camera looks down)",
            });
        }
        Ok(())
    }
}

/// The drone's marker camera: [`MarkerCameraConfig`] applied to the true states.
#[derive(Debug, Clone)]
pub struct MarkerCamera {
    config: MarkerCameraConfig,
    frames: Schedule,
    rng: StdRng,
}

impl MarkerCamera {
    /// A camera with the given configuration, drawing noise from a generator seeded by `seed`.
    pub fn new(config: MarkerCameraConfig, seed: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            frames: Schedule::new(config.rate_hz),
            config,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MarkerCameraConfig {
        &self.config
    }

    /// The marker relative to the drone in the body frame (FLU), exactly, at the truth's
    /// instant.
    pub fn true_offset(truth: &Truth) -> Vector3<f64> {
        let d = &truth.drone;
        let enu = Vector3::new(
            truth.boat[bidx::X] - d[didx::X],
            truth.boat[bidx::Y] - d[didx::Y],
            truth.deck.height - d[didx::Z],
        );
        let attitude =
            nalgebra::Rotation3::from_euler_angles(d[didx::PHI], d[didx::THETA], d[didx::PSI]);
        attitude.inverse() * enu
    }

    /// Whether the marker at body-frame `offset` can be seen with the drone's attitude.
    fn in_view(&self, offset: &Vector3<f64>, roll: f64, pitch: f64) -> bool {
        let c = &self.config;
        let range = offset.norm();
        let below = offset.z < 0.0;
        let off_axis = (offset.xy().norm() / -offset.z).atan().to_degrees();
        let steady = roll.abs().max(pitch.abs()).to_degrees() <= c.max_tilt_deg;
        below && off_axis <= c.half_fov_deg && range <= c.max_range_m && steady
    }

    /// The frame due at the truth's instant, if one is and the marker is seen in it.
    pub fn sample_truth(&mut self, truth: &Truth) -> Option<crate::estimation::MarkerObservation> {
        use rand::Rng;
        if !self.frames.due(truth.t) {
            return None;
        }
        let offset = Self::true_offset(truth);
        let d = &truth.drone;
        let c = self.config;
        let lost = self.rng.random::<f64>() < c.dropout_probability;
        if lost || !self.in_view(&offset, d[didx::PHI], d[didx::THETA]) {
            return None;
        }
        let sigma = c.sigma_m + c.sigma_per_m * offset.norm();
        let r = &mut self.rng;
        let noise = Vector3::new(gauss(r), gauss(r), gauss(r)) * sigma;
        let outlier = if r.random::<f64>() < c.outlier_probability {
            Vector3::from_element(c.outlier_m)
        } else {
            Vector3::zeros()
        };
        Some(crate::estimation::MarkerObservation {
            t: truth.t,
            offset_body: offset + noise + outlier,
            sigma,
        })
    }
}

/// UWB ranging between a tag on the drone and four anchors at the corners of the boat's stern
/// deck: two-way ranging to one anchor after the other (time-division), so each anchor is
/// ranged at `rate_hz`, within `max_range_m`, with Gaussian noise `sigma_m` and, with
/// `outlier_probability`, a non-line-of-sight outlier `outlier_m` too long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UwbConfig {
    /// Ranging rate per anchor (Hz).
    pub rate_hz: f64,
    /// Range noise (m).
    pub sigma_m: f64,
    /// Largest range measured (m).
    pub max_range_m: f64,
    /// Probability that a range is a non-line-of-sight outlier.
    pub outlier_probability: f64,
    /// How much too long an outlier is (m).
    pub outlier_m: f64,
    /// The anchors: forward, left of the platform centre, up from the deck (m).
    pub anchors: [Vector3<f64>; 4],
}

impl Default for UwbConfig {
    /// 10 Hz, σ 0.1 m, up to 60 m, 2 % outliers 1 m long, anchors 0.3 m up at the corners of
    /// the 4 × 4 m stern deck.
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            sigma_m: 0.1,
            max_range_m: 60.0,
            outlier_probability: 0.02,
            outlier_m: 1.0,
            anchors: [
                Vector3::new(2.0, 2.0, 0.3),
                Vector3::new(2.0, -2.0, 0.3),
                Vector3::new(-2.0, 2.0, 0.3),
                Vector3::new(-2.0, -2.0, 0.3),
            ],
        }
    }
}

impl UwbConfig {
    /// Checks rates, noise and range positive, the anchors finite, probabilities in [0, 1].
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("rate_hz", self.rate_hz)?;
        check_positive("sigma_m", self.sigma_m)?;
        check_positive("max_range_m", self.max_range_m)?;
        crate::estimation::error::check_non_negative("outlier_m", self.outlier_m)?;
        if !(0.0..=1.0).contains(&self.outlier_probability) {
            return Err(ConfigError::Inconsistent {
                field: "outlier_probability",
                reason: "must be a probability in [0, 1]",
            });
        }
        if !self.anchors.iter().all(|a| a.iter().all(|v| v.is_finite())) {
            return Err(ConfigError::NonFinite { field: "anchors" });
        }
        Ok(())
    }
}

/// The UWB tag on the drone: [`UwbConfig`] applied to the true states.
#[derive(Debug, Clone)]
pub struct UwbTag {
    config: UwbConfig,
    schedule: Schedule,
    next_anchor: usize,
    rng: StdRng,
}

impl UwbTag {
    /// A tag with the given configuration, drawing noise from a generator seeded by `seed`.
    pub fn new(config: UwbConfig, seed: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            schedule: Schedule::new(config.rate_hz * config.anchors.len() as f64),
            next_anchor: 0,
            config,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &UwbConfig {
        &self.config
    }

    /// The true range to `anchor` at the truth's instant.
    pub fn true_range(truth: &Truth, anchor: &Vector3<f64>) -> f64 {
        let b = &truth.boat;
        let (s, c) = b[bidx::PSI].sin_cos();
        let d = &truth.drone;
        Vector3::new(
            b[bidx::X] + c * anchor.x - s * anchor.y - d[didx::X],
            b[bidx::Y] + s * anchor.x + c * anchor.y - d[didx::Y],
            truth.deck.height + anchor.z - d[didx::Z],
        )
        .norm()
    }

    /// The range due at the truth's instant, if one is and its anchor is in range (the
    /// anchors take turns).
    pub fn sample_truth(&mut self, truth: &Truth) -> Option<crate::estimation::UwbRange> {
        use rand::Rng;
        if !self.schedule.due(truth.t) {
            return None;
        }
        let c = self.config;
        let a = c.anchors[self.next_anchor];
        self.next_anchor = (self.next_anchor + 1) % c.anchors.len();
        let r = Self::true_range(truth, &a);
        let noise = c.sigma_m * gauss(&mut self.rng);
        let nlos = self.rng.random::<f64>() < c.outlier_probability;
        (r <= c.max_range_m).then_some(crate::estimation::UwbRange {
            t: truth.t,
            anchor: a,
            range: r + noise + if nlos { c.outlier_m } else { 0.0 },
            sigma: c.sigma_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimation::TimedMeasurement;
    use crate::sim::boat::cruising_state;
    use crate::sim::drone::hover_state;

    const H: f64 = 0.005;

    #[test]
    fn schedule_hits_every_period_on_a_finer_grid() {
        let mut s = Schedule::new(10.0);
        let hits: Vec<u64> = (0..2000).filter(|&k| s.due(k as f64 * H)).collect();
        assert_eq!(hits.len(), 100);
        assert!(hits.iter().enumerate().all(|(i, &k)| k == 20 * i as u64));
        // a rate that does not divide the grid: 30 Hz on 200 Hz, first instant at or after k/30
        let mut s = Schedule::new(30.0);
        let hits: Vec<f64> = (0..200)
            .map(|k| k as f64 * H)
            .filter(|&t| s.due(t))
            .collect();
        assert_eq!(hits.len(), 30);
        for (i, t) in hits.iter().enumerate() {
            let nominal = i as f64 / 30.0;
            assert!(*t >= nominal - 1e-9 && *t < nominal + H, "{i} {t}");
        }
    }

    #[test]
    fn drone_sensors_have_their_rates_and_noise() {
        let cfg = DroneSensorConfig::default();
        let mut sensors = DroneSensors::new(cfg, 3).unwrap();
        let truth = hover_state(1.0, 2.0, 30.0, 0.5);
        let (mut imu, mut gnss, mut baro) = (Vec::new(), Vec::new(), Vec::new());
        let n = 200 * 100; // 100 s
        for k in 0..n {
            let t = k as f64 * H;
            let m = sensors.sample(t, &truth);
            for x in m.iter() {
                assert_eq!(x.timestamp(), t, "timestamped when taken");
                assert!(x.is_finite());
            }
            imu.extend(m.imu);
            gnss.extend(m.gnss);
            baro.extend(m.baro);
        }
        assert_eq!(imu.len(), 10_000);
        assert_eq!(gnss.len(), 1_000);
        assert_eq!(baro.len(), 2_000);
        let sd = |v: &[f64], truth: f64| {
            (v.iter().map(|x| (x - truth).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let gx: Vec<f64> = gnss.iter().map(|g| g.position.x).collect();
        let gz: Vec<f64> = gnss.iter().map(|g| g.position.z).collect();
        let bz: Vec<f64> = baro.iter().map(|b| b.altitude).collect();
        let roll: Vec<f64> = imu.iter().map(|i| i.attitude.x).collect();
        let yaw: Vec<f64> = imu.iter().map(|i| i.attitude.z).collect();
        // 1000 samples: the sample σ is within ~2.2 % (1σ) of the true one; allow 10 %
        assert!((sd(&gx, 1.0) / cfg.gnss_sigma_position_xy - 1.0).abs() < 0.1);
        assert!((sd(&gz, 30.0) / cfg.gnss_sigma_position_z - 1.0).abs() < 0.1);
        assert!((sd(&bz, 30.0) / cfg.baro_sigma - 1.0).abs() < 0.1);
        assert!((sd(&roll, 0.0) / cfg.imu_sigma_attitude - 1.0).abs() < 0.05);
        assert!((sd(&yaw, 0.5) / cfg.imu_sigma_attitude - 1.0).abs() < 0.05);
    }

    #[test]
    fn boat_sensors_have_their_rates_noise_and_truth() {
        let mut sensors =
            BoatSensors::new(BoatSensorConfig::default(), DeckSensorConfig::default(), 5).unwrap();
        let s = cruising_state(100.0, -50.0, 4.0, 6.0); // heading beyond π: wrapped
        let accel = Vector2::new(0.2, -0.1);
        let deck = DeckState {
            height: 1.3,
            vertical_accel: -0.2,
            ..DeckState::default()
        };
        let (mut gnss, mut imu, mut heave) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..200 * 400 {
            let m = sensors.sample(k as f64 * H, &s, &accel, &deck);
            gnss.extend(m.gnss);
            imu.extend(m.imu);
            heave.extend(m.heave);
        }
        assert_eq!(gnss.len(), 400); // 1 Hz
        assert_eq!(imu.len(), 8_000); // 20 Hz
        assert_eq!(heave.len(), 8_000); // 20 Hz
        let n = gnss.len() as f64;
        let sd_x = (gnss
            .iter()
            .map(|g| (g.position.x - 100.0).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!((sd_x / 0.5 - 1.0).abs() < 0.15, "GNSS σ {sd_x}");
        let mean_heading = imu.iter().map(|i| i.heading).sum::<f64>() / imu.len() as f64;
        assert!((mean_heading - wrap_angle(4.0)).abs() < 1e-3);
        assert!(imu.iter().all(|i| i.heading > -std::f64::consts::PI));
        let mean_h = heave.iter().map(|h| h.height).sum::<f64>() / heave.len() as f64;
        let mean_a = heave.iter().map(|h| h.vertical_accel).sum::<f64>() / heave.len() as f64;
        assert!((mean_h - 1.3).abs() < 3e-3 && (mean_a + 0.2).abs() < 3e-3);

        let mut rtk =
            BoatSensors::new(BoatSensorConfig::rtk(), DeckSensorConfig::default(), 5).unwrap();
        let count = (0..2000)
            .filter(|&k| rtk.sample(k as f64 * H, &s, &accel, &deck).gnss.is_some())
            .count();
        assert_eq!(count, 100); // 10 Hz over 10 s
    }

    #[test]
    fn same_seed_same_noise() {
        let truth = hover_state(0.0, 0.0, 10.0, 0.0);
        let mut a = DroneSensors::new(DroneSensorConfig::default(), 11).unwrap();
        let mut b = DroneSensors::new(DroneSensorConfig::default(), 11).unwrap();
        let mut c = DroneSensors::new(DroneSensorConfig::default(), 12).unwrap();
        let mut differ = false;
        for k in 0..1000 {
            let t = k as f64 * H;
            let (x, y, z) = (
                a.sample(t, &truth),
                b.sample(t, &truth),
                c.sample(t, &truth),
            );
            assert_eq!(x, y);
            differ |= x != z;
        }
        assert!(differ);
    }

    #[test]
    fn rejects_bad_config() {
        let cfg = DroneSensorConfig {
            gnss_rate_hz: 0.0,
            ..DroneSensorConfig::default()
        };
        assert!(DroneSensors::new(cfg, 0).is_err());
        let deck = DeckSensorConfig {
            sigma_height: -1.0,
            ..DeckSensorConfig::default()
        };
        assert!(BoatSensors::new(BoatSensorConfig::default(), deck, 0).is_err());
    }
}
