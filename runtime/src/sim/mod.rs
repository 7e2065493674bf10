//! Closed-loop simulator of the cooperative landing: the full nonlinear plants of both vehicles,
//! the environment (wind, waves), the sensors and the radio link between the vehicles.
//!
//! * [`drone`]: the 12-state quadcopter of Eq. 2–8 (Table 1's responses, drag on the
//!   air-relative velocity);
//! * [`boat`]: the boat of Eq. 9 and the motion of its deck;
//! * [`waves`]: deck heave (and roll/pitch) as a sum of sinusoids;
//! * [`wind`]: mean wind plus seeded first-order Gauss–Markov gusts;
//! * [`sensors`]: noisy, timestamped measurements at their rates, in the estimator's types
//!   ([`crate::estimation::sensors`]);
//! * [`link`]: latency, jitter, drops and outages between the vehicles;
//! * [`world`]: both plants integrated with RK4 on a fixed grid (≥ 200 Hz), with contact
//!   (touchdown) detection.
//!
//! # Frames and signs
//! Inertial frame East-North-Up, body frame Forward-Left-Up (Section III.A of the paper).
//! Yaw ψ is measured from east, counter-clockwise. With ψ = φ = 0 a positive pitch θ accelerates
//! the drone towards +x; with ψ = θ = 0 a positive roll φ accelerates it towards −y (third column
//! of R_ib, Eq. 1). Vertical velocity w is positive upwards. Heights are above the mean sea
//! level (z = 0).
//!
//! # Determinism
//! Every random source (wind, each sensor suite, each link) owns its own seeded generator, so
//! one run is a pure function of its configuration and seeds, and changing, e.g., a sensor rate
//! does not change the wind. [`derive_seed`] gives independent seeds from one scenario seed.
//! Nothing in a step allocates: states are `nalgebra` static vectors and buffers are sized at
//! construction.
//!
//! # A closed loop
//! The plants run at 200 Hz, the controller at 10 Hz (every 20th step); the drone's sensors go
//! to its estimator directly, the boat's over the link:
//!
//! ```
//! use mpcgen_runtime::estimation::sensors::{
//!     BoatMeasurement, BoatSensorConfig, DroneSensorConfig,
//! };
//! use mpcgen_runtime::sim::*;
//!
//! let seed = 7;
//! let mut world = World::new(WorldConfig {
//!     seed,
//!     wind: WindConfig::steady(5.0, 0.0).with_gusts(1.0, 2.0),
//!     deck: DeckMotion::heave_only(Waves::paper_landing()),
//!     ..WorldConfig::default()
//! })?;
//! let mut drone_sensors =
//!     DroneSensors::new(DroneSensorConfig::default(), derive_seed(seed, streams::DRONE_SENSORS))?;
//! let mut boat_sensors = BoatSensors::new(
//!     BoatSensorConfig::default(),
//!     DeckSensorConfig::default(),
//!     derive_seed(seed, streams::BOAT_SENSORS),
//! )?;
//! let mut to_drone: Link<BoatMeasurement> =
//!     Link::new(LinkConfig::default(), derive_seed(seed, streams::LINK_BOAT_TO_DRONE))?;
//! let (mut drone_cmd, mut boat_cmd) = (DroneCommand::HOVER, BoatCommand::default());
//! for k in 1..=200 * 5 {
//!     let truth = *world.step(&drone_cmd, &boat_cmd);
//!     for m in drone_sensors.sample_truth(&truth).iter() {
//!         let _ = m; // estimator.push_drone(m)
//!     }
//!     for m in boat_sensors.sample_truth(&truth).iter() {
//!         to_drone.send(truth.t, m);
//!     }
//!     while let Some(d) = to_drone.poll(truth.t) {
//!         let _ = d.payload; // estimator.push_boat(d.payload)
//!     }
//!     if k % 20 == 0 {
//!         // the controller's 10 Hz step: estimate, solve, command
//!         drone_cmd = DroneCommand { theta: 0.05, ..DroneCommand::HOVER };
//!         boat_cmd = BoatCommand { thrust: 0.5, yaw_rate: 0.0 };
//!     }
//! }
//! assert!((world.time() - 5.0).abs() < 1e-9);
//! # Ok::<(), mpcgen_runtime::estimation::ConfigError>(())
//! ```

use nalgebra::SVector;

pub mod boat;
pub mod drone;
pub mod link;
pub mod sensors;
pub mod waves;
pub mod wind;
pub mod world;

pub use boat::{Boat, BoatCommand, BoatLimits, BoatParams, BoatState, DeckMotion, DeckState};
pub use drone::{Drone, DroneCommand, DroneLimits, DroneParams, DroneState};
pub use link::{Delivery, Link, LinkConfig, LinkStats, Outage, SendOutcome};
pub use sensors::{
    BoatSamples, BoatSensors, DeckSensorConfig, DroneSamples, DroneSensors, MarkerCamera,
    MarkerCameraConfig, UwbConfig, UwbTag,
};
pub use waves::{MAX_WAVE_COMPONENTS, WaveComponent, WaveSample, Waves};
pub use wind::{Wind, WindConfig};
pub use world::{DroneMode, TouchdownEvent, Truth, World, WorldConfig};

/// One classical fourth-order Runge–Kutta step of `ẋ = f(x)` over `h`, with the inputs held
/// (zero-order hold) during the step.
#[inline]
pub fn rk4<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (0.5 * h)));
    let k3 = f(&(x + k2 * (0.5 * h)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// A seed for the random stream `stream` derived from the scenario seed `seed` (SplitMix64
/// finaliser), so that the components of one run draw independent, reproducible numbers.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Stream numbers used with [`derive_seed`] by [`World`] and recommended for the other
/// components of a run.
pub mod streams {
    /// Wind gusts.
    pub const WIND: u64 = 1;
    /// Drone sensors.
    pub const DRONE_SENSORS: u64 = 2;
    /// Boat sensors.
    pub const BOAT_SENSORS: u64 = 3;
    /// Link from the drone to the boat.
    pub const LINK_DRONE_TO_BOAT: u64 = 4;
    /// Link from the boat to the drone.
    pub const LINK_BOAT_TO_DRONE: u64 = 5;
    /// The drone's marker camera.
    pub const MARKER_CAMERA: u64 = 6;
    /// The drone's UWB tag.
    pub const UWB: u64 = 7;
}

/// A standard normal sample from `rng`.
#[inline]
pub(crate) fn gauss(rng: &mut rand::rngs::StdRng) -> f64 {
    use rand::Rng;
    rng.sample(rand_distr::StandardNormal)
}

/// `x` clamped to `[lo, hi]`; a NaN becomes `fallback` (clamped too).
#[inline]
pub(crate) fn clamp_finite(x: f64, lo: f64, hi: f64, fallback: f64) -> f64 {
    if x.is_nan() {
        fallback.clamp(lo, hi)
    } else {
        x.clamp(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_integrates_exponential_decay() {
        let mut x = SVector::<f64, 1>::new(1.0);
        for _ in 0..100 {
            x = rk4(&x, 0.01, |x| -x);
        }
        assert!((x[0] - (-1.0f64).exp()).abs() < 1e-10);
    }

    #[test]
    fn derived_seeds_differ() {
        let a = derive_seed(7, streams::WIND);
        let b = derive_seed(7, streams::DRONE_SENSORS);
        let c = derive_seed(8, streams::WIND);
        assert_ne!(a, b);
        assert_ne!(a, c);
        assert_eq!(a, derive_seed(7, streams::WIND));
    }

    #[test]
    fn clamp_maps_nan_to_fallback() {
        assert_eq!(clamp_finite(f64::NAN, -1.0, 1.0, 0.0), 0.0);
        assert_eq!(clamp_finite(5.0, -1.0, 1.0, 0.0), 1.0);
        assert_eq!(clamp_finite(f64::NEG_INFINITY, -1.0, 1.0, 0.0), -1.0);
    }
}
