//! Measurement types of both vehicles' sensors and their configuration (rates and noise).
//!
//! Every measurement carries the timestamp at which it was taken (not at which it arrived), in
//! seconds on the clock shared by both vehicles (GNSS time). Configuration structs have
//! `Default` impls with the values of `shared/notes/landing-problem.md` and a `validate` that
//! returns a [`ConfigError`] rather than panicking.

use nalgebra::{Vector2, Vector3};

use super::error::{ConfigError, check_non_negative, check_positive};

/// A timestamped measurement that the delay buffer can sort, de-duplicate and check.
pub trait TimedMeasurement: Copy + core::fmt::Debug {
    /// Time at which the measurement was taken, in seconds.
    fn timestamp(&self) -> f64;
    /// Small integer identifying the sensor; orders measurements with equal timestamps and
    /// detects duplicates (same sensor, same timestamp).
    fn sensor_id(&self) -> u8;
    /// Whether the timestamp and every value are finite.
    fn is_finite(&self) -> bool;
}

pub(crate) fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

// ---------------------------------------------------------------------------------------------
// Drone
// ---------------------------------------------------------------------------------------------

/// Drone IMU/AHRS sample: attitude (roll, pitch, yaw) and Euler-angle rates, at 100 Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneImu {
    /// Timestamp (s).
    pub t: f64,
    /// Roll φ, pitch θ, yaw ψ (rad).
    pub attitude: Vector3<f64>,
    /// φ̇, θ̇, ψ̇ (rad/s).
    pub rates: Vector3<f64>,
}

/// Drone GNSS fix: ENU position and velocity, at 10 Hz (RTK-grade relative position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneGnss {
    /// Timestamp (s).
    pub t: f64,
    /// Position x, y, z (m).
    pub position: Vector3<f64>,
    /// Velocity vx, vy, w (m/s).
    pub velocity: Vector3<f64>,
}

/// Drone barometric altitude, at 20 Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneBaro {
    /// Timestamp (s).
    pub t: f64,
    /// Altitude z (m).
    pub altitude: f64,
}

/// Any drone measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DroneMeasurement {
    /// IMU/AHRS sample.
    Imu(DroneImu),
    /// GNSS fix.
    Gnss(DroneGnss),
    /// Barometer sample.
    Baro(DroneBaro),
}

impl TimedMeasurement for DroneMeasurement {
    fn timestamp(&self) -> f64 {
        match self {
            Self::Imu(m) => m.t,
            Self::Gnss(m) => m.t,
            Self::Baro(m) => m.t,
        }
    }
    fn sensor_id(&self) -> u8 {
        match self {
            Self::Imu(_) => 0,
            Self::Gnss(_) => 1,
            Self::Baro(_) => 2,
        }
    }
    fn is_finite(&self) -> bool {
        match self {
            Self::Imu(m) => {
                m.t.is_finite()
                    && all_finite(m.attitude.as_slice())
                    && all_finite(m.rates.as_slice())
            }
            Self::Gnss(m) => {
                m.t.is_finite()
                    && all_finite(m.position.as_slice())
                    && all_finite(m.velocity.as_slice())
            }
            Self::Baro(m) => m.t.is_finite() && m.altitude.is_finite(),
        }
    }
}

/// Rates and noise of the drone's sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneSensorConfig {
    /// IMU rate (Hz).
    pub imu_rate_hz: f64,
    /// Standard deviation of roll, pitch and yaw (rad).
    pub imu_sigma_attitude: f64,
    /// Standard deviation of the angle rates (rad/s).
    pub imu_sigma_rate: f64,
    /// GNSS rate (Hz).
    pub gnss_rate_hz: f64,
    /// Standard deviation of horizontal GNSS position (m).
    pub gnss_sigma_position_xy: f64,
    /// Standard deviation of vertical GNSS position (m).
    pub gnss_sigma_position_z: f64,
    /// Standard deviation of GNSS velocity, each axis (m/s).
    pub gnss_sigma_velocity: f64,
    /// Barometer rate (Hz).
    pub baro_rate_hz: f64,
    /// Standard deviation of barometric altitude (m).
    pub baro_sigma: f64,
}

impl Default for DroneSensorConfig {
    fn default() -> Self {
        Self {
            imu_rate_hz: 100.0,
            imu_sigma_attitude: 0.01,
            imu_sigma_rate: 0.01,
            gnss_rate_hz: 10.0,
            gnss_sigma_position_xy: 0.05,
            gnss_sigma_position_z: 0.1,
            gnss_sigma_velocity: 0.05,
            baro_rate_hz: 20.0,
            baro_sigma: 0.2,
        }
    }
}

impl DroneSensorConfig {
    /// Checks that every rate and standard deviation is finite and positive.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("imu_rate_hz", self.imu_rate_hz)?;
        check_positive("imu_sigma_attitude", self.imu_sigma_attitude)?;
        check_positive("imu_sigma_rate", self.imu_sigma_rate)?;
        check_positive("gnss_rate_hz", self.gnss_rate_hz)?;
        check_positive("gnss_sigma_position_xy", self.gnss_sigma_position_xy)?;
        check_positive("gnss_sigma_position_z", self.gnss_sigma_position_z)?;
        check_positive("gnss_sigma_velocity", self.gnss_sigma_velocity)?;
        check_positive("baro_rate_hz", self.baro_rate_hz)?;
        check_positive("baro_sigma", self.baro_sigma)?;
        Ok(())
    }

    /// The fastest sensor rate (Hz); the filter's prediction rate must exceed it.
    pub fn fastest_rate_hz(&self) -> f64 {
        self.imu_rate_hz
            .max(self.gnss_rate_hz)
            .max(self.baro_rate_hz)
    }

    /// Total measurements per second over all sensors (sizes the delay buffer).
    pub fn total_rate_hz(&self) -> f64 {
        self.imu_rate_hz + self.gnss_rate_hz + self.baro_rate_hz
    }
}

// ---------------------------------------------------------------------------------------------
// Boat
// ---------------------------------------------------------------------------------------------

/// Boat GNSS fix: horizontal ENU position and velocity (speed/course over ground), 1 Hz on the
/// real boat or 10 Hz with RTK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatGnss {
    /// Timestamp (s).
    pub t: f64,
    /// Position x, y (m).
    pub position: Vector2<f64>,
    /// Velocity vx, vy (m/s).
    pub velocity: Vector2<f64>,
}

/// Boat IMU sample at 20 Hz: heading (AHRS/compass), yaw rate (gyro) and the horizontal
/// acceleration in the ENU frame (accelerometer rotated by the attitude, gravity removed).
///
/// The vertical acceleration goes to the [`HeaveEstimator`](super::HeaveEstimator) instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatImu {
    /// Timestamp (s).
    pub t: f64,
    /// Heading ψ_b (rad, from east, counter-clockwise).
    pub heading: f64,
    /// Yaw rate ψ̇_b (rad/s).
    pub yaw_rate: f64,
    /// Horizontal acceleration ax, ay (m/s²).
    pub accel: Vector2<f64>,
}

/// A fix of the boat's horizontal position (the platform centre) made on the drone from a
/// relative sensor that sees the platform (a camera on a deck marker): the drone's own estimated
/// position plus the measured offset, with the standard deviation of both together. See
/// [`CooperativeEstimator::push_marker`](crate::estimation::CooperativeEstimator::push_marker).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatPositionFix {
    /// Time the relative measurement was taken (s).
    pub t: f64,
    /// East, north position of the platform centre (m).
    pub position: Vector2<f64>,
    /// Standard deviation of each axis (m): the relative sensor's and the drone position's.
    pub sigma: f64,
}

/// The deck marker (the landing platform's centre) as the drone's downward camera sees it:
/// its position relative to the drone in the drone's body frame (forward, left, up; m), with
/// the standard deviation of each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerObservation {
    /// Time the image was taken (s).
    pub t: f64,
    /// The marker relative to the drone, body frame FLU (m).
    pub offset_body: Vector3<f64>,
    /// Standard deviation of each axis (m).
    pub sigma: f64,
}

/// A UWB range between the tag on the drone and an anchor on the boat, with what the drone
/// knew when it took it: its own estimated position, and the anchor's height above the drone
/// (from the deck estimate). See
/// [`CooperativeEstimator::push_uwb`](crate::estimation::CooperativeEstimator::push_uwb).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatRange {
    /// Time of the range (s).
    pub t: f64,
    /// The anchor in the boat frame: forward and left of the platform centre (m).
    pub anchor: Vector2<f64>,
    /// The drone's estimated horizontal position at `t` (m, ENU).
    pub drone_position: Vector2<f64>,
    /// The anchor's height minus the drone's (m).
    pub vertical_offset: f64,
    /// The measured range (m).
    pub range: f64,
    /// Standard deviation of the range and of the drone position together (m).
    pub sigma: f64,
}

/// One UWB range as the drone's tag measures it (before the estimator adds what it knows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UwbRange {
    /// Time of the range (s).
    pub t: f64,
    /// The anchor on the boat: forward, left of the platform centre, and up from the deck (m).
    pub anchor: Vector3<f64>,
    /// The measured range (m).
    pub range: f64,
    /// Its standard deviation (m).
    pub sigma: f64,
}

/// Any boat measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoatMeasurement {
    /// GNSS fix.
    Gnss(BoatGnss),
    /// IMU sample.
    Imu(BoatImu),
    /// Position fix from the drone's relative sensor.
    Relative(BoatPositionFix),
    /// UWB range from the drone's tag to an anchor on the boat.
    Range(BoatRange),
}

impl TimedMeasurement for BoatMeasurement {
    fn timestamp(&self) -> f64 {
        match self {
            Self::Gnss(m) => m.t,
            Self::Imu(m) => m.t,
            Self::Relative(m) => m.t,
            Self::Range(m) => m.t,
        }
    }
    fn sensor_id(&self) -> u8 {
        match self {
            Self::Gnss(_) => 0,
            Self::Imu(_) => 1,
            Self::Relative(_) => 2,
            Self::Range(_) => 3,
        }
    }
    fn is_finite(&self) -> bool {
        match self {
            Self::Gnss(m) => {
                m.t.is_finite()
                    && all_finite(m.position.as_slice())
                    && all_finite(m.velocity.as_slice())
            }
            Self::Imu(m) => {
                m.t.is_finite()
                    && m.heading.is_finite()
                    && m.yaw_rate.is_finite()
                    && all_finite(m.accel.as_slice())
            }
            Self::Relative(m) => {
                m.t.is_finite()
                    && all_finite(m.position.as_slice())
                    && m.sigma.is_finite()
                    && m.sigma > 0.0
            }
            Self::Range(m) => {
                all_finite(&[m.t, m.vertical_offset, m.range, m.sigma])
                    && all_finite(m.anchor.as_slice())
                    && all_finite(m.drone_position.as_slice())
                    && m.sigma > 0.0
            }
        }
    }
}

/// Rates and noise of the boat's sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatSensorConfig {
    /// GNSS rate (Hz).
    pub gnss_rate_hz: f64,
    /// Standard deviation of GNSS position, each axis (m).
    pub gnss_sigma_position: f64,
    /// Standard deviation of GNSS velocity, each axis (m/s).
    pub gnss_sigma_velocity: f64,
    /// IMU rate (Hz).
    pub imu_rate_hz: f64,
    /// Standard deviation of the heading (rad).
    pub imu_sigma_heading: f64,
    /// Standard deviation of the yaw rate (rad/s).
    pub imu_sigma_yaw_rate: f64,
    /// Standard deviation of the horizontal acceleration, each axis (m/s²).
    pub imu_sigma_accel: f64,
    /// Rate of the position fixes and ranges the drone's relative sensors add (Hz; 0 without
    /// any): sizes the filter's delay buffer ([`BoatPositionFix`] and [`BoatRange`] carry their
    /// own σ).
    pub relative_rate_hz: f64,
}

impl Default for BoatSensorConfig {
    /// The real boat: NMEA GNSS at 1 Hz with σ ≈ 0.5 m, IMU at 20 Hz, no relative sensor.
    fn default() -> Self {
        Self {
            gnss_rate_hz: 1.0,
            gnss_sigma_position: 0.5,
            gnss_sigma_velocity: 0.1,
            imu_rate_hz: 20.0,
            imu_sigma_heading: 0.02,
            imu_sigma_yaw_rate: 0.005,
            imu_sigma_accel: 0.1,
            relative_rate_hz: 0.0,
        }
    }
}

impl BoatSensorConfig {
    /// The RTK option: GNSS at 10 Hz with σ = 0.05 m and 0.05 m/s.
    pub fn rtk() -> Self {
        Self {
            gnss_rate_hz: 10.0,
            gnss_sigma_position: 0.05,
            gnss_sigma_velocity: 0.05,
            ..Self::default()
        }
    }

    /// Checks that every rate and standard deviation is finite and positive.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("gnss_rate_hz", self.gnss_rate_hz)?;
        check_positive("gnss_sigma_position", self.gnss_sigma_position)?;
        check_positive("gnss_sigma_velocity", self.gnss_sigma_velocity)?;
        check_positive("imu_rate_hz", self.imu_rate_hz)?;
        check_positive("imu_sigma_heading", self.imu_sigma_heading)?;
        check_positive("imu_sigma_yaw_rate", self.imu_sigma_yaw_rate)?;
        check_positive("imu_sigma_accel", self.imu_sigma_accel)?;
        check_non_negative("relative_rate_hz", self.relative_rate_hz)?;
        Ok(())
    }

    /// The fastest sensor rate (Hz).
    pub fn fastest_rate_hz(&self) -> f64 {
        self.gnss_rate_hz
            .max(self.imu_rate_hz)
            .max(self.relative_rate_hz)
    }

    /// Total measurements per second over all sensors.
    pub fn total_rate_hz(&self) -> f64 {
        self.gnss_rate_hz + self.imu_rate_hz + self.relative_rate_hz
    }
}
