//! Error types of the estimator.
//!
//! None of them owns heap memory, so returning one from a predict or update path allocates nothing.

use std::fmt;

/// A configuration value that fails validation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigError {
    /// The field is NaN or infinite where a finite number is required.
    NonFinite {
        /// Name of the offending field, as written in the config struct.
        field: &'static str,
    },
    /// The field must be strictly positive (a rate, a period, a standard deviation).
    NotPositive {
        /// Name of the offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The field must be zero or positive (a variance or noise density).
    Negative {
        /// Name of the offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The field violates a relation with other fields.
    Inconsistent {
        /// Name of the offending field.
        field: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { field } => write!(f, "configuration field `{field}` must be finite"),
            Self::NotPositive { field, value } => {
                write!(f, "configuration field `{field}` must be > 0, got {value}")
            }
            Self::Negative { field, value } => {
                write!(f, "configuration field `{field}` must be >= 0, got {value}")
            }
            Self::Inconsistent { field, reason } => {
                write!(f, "configuration field `{field}` is inconsistent: {reason}")
            }
        }
    }
}

impl std::error::Error for ConfigError {}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        Err(ConfigError::NonFinite { field })
    } else if value <= 0.0 {
        Err(ConfigError::NotPositive { field, value })
    } else {
        Ok(())
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn check_non_negative(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        Err(ConfigError::NonFinite { field })
    } else if value < 0.0 {
        Err(ConfigError::Negative { field, value })
    } else {
        Ok(())
    }
}

/// Why a measurement was not taken into the filter.
///
/// Every rejection is also counted in the filter's [`FilterCounters`](super::FilterCounters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeasurementError {
    /// A field of the measurement (or its timestamp) is NaN or infinite.
    NonFinite,
    /// The timestamp lies further ahead of the filter's clock than the configured tolerance.
    FromFuture {
        /// Timestamp of the measurement.
        timestamp: f64,
        /// The filter's current time.
        now: f64,
    },
    /// The timestamp is older than the re-propagation history reaches back.
    TooOld {
        /// Timestamp of the measurement.
        timestamp: f64,
        /// The oldest time the history can re-propagate from.
        oldest: f64,
    },
    /// A measurement of the same sensor with the same timestamp is already buffered.
    Duplicate {
        /// Timestamp of the measurement.
        timestamp: f64,
    },
    /// The measurement buffer is full (its capacity is too small for the rates and latency).
    BufferFull,
    /// The measurement belongs to a sensor the estimator's vehicle does not carry (a marker
    /// observation on the boat).
    WrongRole,
}

impl fmt::Display for MeasurementError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => write!(f, "measurement contains a non-finite value"),
            Self::FromFuture { timestamp, now } => write!(
                f,
                "measurement timestamp {timestamp} s lies in the future (filter time {now} s)"
            ),
            Self::TooOld { timestamp, oldest } => write!(
                f,
                "measurement timestamp {timestamp} s is older than the history ({oldest} s)"
            ),
            Self::Duplicate { timestamp } => {
                write!(f, "duplicate measurement at {timestamp} s")
            }
            Self::BufferFull => write!(f, "measurement buffer is full"),
            Self::WrongRole => write!(f, "this vehicle does not carry that sensor"),
        }
    }
}

impl std::error::Error for MeasurementError {}

/// A failure inside the Kalman filter arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NumericalError {
    /// The innovation covariance is not positive definite.
    InnovationNotPositiveDefinite,
    /// The update would have produced a non-finite state or covariance; it was not applied.
    NonFiniteResult,
    /// An initial or given covariance is not symmetric positive definite.
    CovarianceNotPositiveDefinite,
}

impl fmt::Display for NumericalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InnovationNotPositiveDefinite => {
                write!(f, "innovation covariance is not positive definite")
            }
            Self::NonFiniteResult => write!(f, "update produced non-finite values; discarded"),
            Self::CovarianceNotPositiveDefinite => {
                write!(f, "covariance is not symmetric positive definite")
            }
        }
    }
}

impl std::error::Error for NumericalError {}

/// Why the heave estimator refused an input or an estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeaveError {
    /// A sample holds a NaN or infinite value.
    NonFinite,
    /// A sample's timestamp is already in the buffer (a duplicate), or older than every
    /// sample of a full buffer (it would be dropped at once).
    NotNew {
        /// Timestamp of the rejected sample.
        timestamp: f64,
        /// Timestamp of the oldest sample in the buffer.
        oldest: f64,
    },
    /// Not enough samples are buffered for an estimate.
    NotEnoughData {
        /// Samples buffered.
        have: usize,
        /// Samples needed.
        need: usize,
    },
    /// No spectral peak lies in the configured frequency band.
    NoPeak,
    /// The least-squares fit was singular.
    SingularFit,
    /// A deck height fix lies outside the innovation gate of the current estimate (an
    /// outlier, e.g. a false marker detection).
    Gated {
        /// Height minus the predicted deck height (m).
        innovation: f64,
        /// Standard deviation of the innovation (m).
        sigma: f64,
    },
}

impl fmt::Display for HeaveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => write!(f, "heave sample contains a non-finite value"),
            Self::NotNew { timestamp, oldest } => write!(
                f,
                "heave sample at {timestamp} s is a duplicate, or older than the whole buffer \
                 (oldest {oldest} s)"
            ),
            Self::NotEnoughData { have, need } => {
                write!(f, "heave estimator has {have} samples, needs {need}")
            }
            Self::NoPeak => write!(f, "no spectral peak in the configured frequency band"),
            Self::SingularFit => write!(f, "heave least-squares fit is singular"),
            Self::Gated { innovation, sigma } => write!(
                f,
                "deck height fix {innovation:+.3} m off the predicted deck (σ {sigma:.3} m): gated"
            ),
        }
    }
}

impl std::error::Error for HeaveError {}

/// Why [`VehicleFilter::predict_to`](super::VehicleFilter::predict_to) refused to advance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepError {
    /// The target time is NaN or infinite.
    NonFiniteTime,
    /// An input (command) is NaN or infinite.
    NonFiniteInput,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFiniteTime => write!(f, "target time is not finite"),
            Self::NonFiniteInput => write!(f, "input contains a non-finite value"),
        }
    }
}

impl std::error::Error for StepError {}
