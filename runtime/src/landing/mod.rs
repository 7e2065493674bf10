//! The landing logic of Algorithm 1 (Section V of Persson & Wahlberg).
//!
//! * [`config`]: the safety region (Eq. 10–11), the touchdown constraint (Section III.D), the
//!   feasible landing set, the go-around and the command limits, all configurable;
//! * [`planner`]: the two traits through which the controller calls the solvers
//!   ([`HorizontalPlanner`], [`VerticalPlanner`]), in the terms of the landing problem, so that
//!   an adapter of any generated crate plugs in;
//! * [`controller`]: the state machine approach → landing → motors cut, with abort and
//!   go-around ([`LandingController`]);
//! * [`boat`]: the boat's side: the plan's commands while fresh, else its mission.
//!
//! One control step, given the estimator of the drone and the predicted deck:
//!
//! ```
//! use mpcgen_runtime::landing::*;
//!
//! /// A planner that keeps the relative position and commands nothing (for the example).
//! struct Still(usize);
//! impl HorizontalPlanner for Still {
//!     fn horizon(&self) -> usize { self.0 }
//!     fn dt(&self) -> f64 { 0.1 }
//!     fn plan(&mut self, r: &HorizontalRequest, rel: &mut [[f64; 2]])
//!         -> Result<(HorizontalCommand, SolveReport), PlannerFailure> {
//!         let p = [r.drone.position[0] - r.boat.position[0], r.drone.position[1] - r.boat.position[1]];
//!         rel.fill(p);
//!         Ok((HorizontalCommand::default(), SolveReport { iterations: 1, converged: true, relaxed: false }))
//!     }
//!     fn reset(&mut self) {}
//! }
//! /// A vertical planner that sinks at 0.3 m/s.
//! struct Sink(usize);
//! impl VerticalPlanner for Sink {
//!     fn horizon(&self) -> usize { self.0 }
//!     fn dt(&self) -> f64 { 0.1 }
//!     fn plan(&mut self, _h: f64, _w: f64, _s: &[VerticalStage])
//!         -> Result<(f64, SolveReport), PlannerFailure> {
//!         Ok((-0.3, SolveReport { iterations: 1, converged: true, relaxed: false }))
//!     }
//!     fn reset(&mut self) {}
//! }
//! let mut c = LandingController::new(LandingConfig::default(), Still(40), Sink(40)).unwrap();
//! let deck = [mpcgen_runtime::estimation::DeckPoint { t: 0.0, height: 1.0, vertical_velocity: 0.0 }; 41];
//! let obs = Observation {
//!     t: 0.0,
//!     drone: DroneHorizontalState { position: [0.3, 0.0], ..Default::default() },
//!     altitude: 4.0,
//!     vertical_velocity: 0.0,
//!     boat: BoatHorizontalState::default(),
//!     drone_disturbance: [0.0; 2],
//!     boat_drift: [0.0; 2],
//!     vertical_disturbance: 0.0,
//!     vertical_sigma: [0.0; 2],
//!     deck_sigma: [0.0; 2],
//!     own_reliable: true,
//!     other_reliable: true,
//!     deck: Some(&deck),
//!     mission: BoatMission::default(),
//!     relative_fix_age: f64::INFINITY,
//! };
//! let out = c.step(&obs);
//! assert_eq!(out.event, Some(Event::LandingStarted));
//! assert_eq!(out.inside_stages, 41);
//! assert_eq!(out.drone.w, -0.3);
//! ```

pub mod boat;
pub mod config;
pub mod controller;
pub mod planner;

pub use boat::{BoatAgent, BoatAgentConfig, BoatCommandSource, wrap_angle};
pub use config::{CommandLimits, LandingConfig, SafetyRegion, TouchdownLimit};
pub use controller::{
    AbortReason, BoatSetpoint, ControlOutput, ControllerCounters, DroneSetpoint, Event,
    LandingController, Observation, Phase, RelativeLock, SetupError, SolveOutcome,
};
pub use planner::{
    BoatHorizontalState, BoatMission, DroneHorizontalState, HorizontalCommand, HorizontalPlanner,
    HorizontalRequest, PlannerFailure, SolveReport, StatusText, VerticalPlanner, VerticalStage,
};
