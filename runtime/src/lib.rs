//! The runtime a flight binary links with the solvers that `mpcgen` generates.
//!
//! It holds what is not generated from a spec: the estimator (EKF with partial multi-rate updates,
//! disturbance estimation, FFT heave estimation), the landing logic of Algorithm 1 of Persson &
//! Wahlberg, and the closed-loop simulator of both vehicles with wind, waves and link latency.
#![warn(missing_docs)]

pub mod estimation;
pub mod landing;
pub mod sim;
