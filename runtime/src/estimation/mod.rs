//! State estimation for the cooperative landing (Section IV of Persson & Wahlberg).
//!
//! * [`ekf`]: generic EKF core, Joseph-form partial updates, innovation gate, RK4 with
//!   automatic Jacobians;
//! * [`drone_model`], [`boat_model`]: the vehicles' models augmented with disturbance states;
//! * [`sensors`]: measurement types and sensor configuration;
//! * [`delay_buffer`]: buffers for re-propagating late measurements;
//! * [`vehicle_filter`]: one vehicle's filter on a fixed prediction grid, with staleness;
//! * [`vehicle_estimator`]: both vehicles' filters and the heave, combined;
//! * [`heave`]: FFT heave estimation and deck prediction;
//! * [`error`]: error types.

pub mod boat_model;
pub mod delay_buffer;
pub mod drone_model;
pub mod ekf;
pub mod error;
pub mod heave;
pub mod sensors;
pub mod vehicle_estimator;
pub mod vehicle_filter;

pub use boat_model::{BOAT_NU, BOAT_NX, BoatModel, BoatParams, BoatProcessNoise, boat_idx};
pub use drone_model::{DRONE_NU, DRONE_NX, DroneModel, DroneParams, DroneProcessNoise, drone_idx};
pub use ekf::{
    Ekf, InnovationGate, MAX_GATE_DIM, ProcessModel, UpdateOutcome, chi_square_gate, discretize,
    propagate,
};
pub use error::{ConfigError, HeaveError, MeasurementError, NumericalError, StepError};
pub use heave::{
    AmplitudeMethod, DeckHeightFix, DeckPoint, HeaveComponent, HeaveConfig, HeaveEstimate,
    HeaveEstimator, HeaveSample, MAX_HEAVE_COMPONENTS,
};
pub use sensors::{
    BoatGnss, BoatImu, BoatMeasurement, BoatPositionFix, BoatRange, BoatSensorConfig, DroneBaro,
    DroneGnss, DroneImu, DroneMeasurement, DroneSensorConfig, MarkerObservation, TimedMeasurement,
    UwbRange,
};
pub use vehicle_estimator::{
    BoatFilter, CombinedState, CooperativeEstimator, DisturbanceParameters, DroneFilter,
    EstimatorConfig, Role, Unreliable,
};
pub use vehicle_filter::{FilterConfig, FilterCounters, VehicleFilter, VehicleModel};
