//! Closed-loop simulation of the cooperative ship landing (Persson & Wahlberg) on the solvers
//! generated from `specs/ship_landing.yaml`: scenarios, logs, summaries and plots.
//!
//! * [`scenario`]: scenario files with located diagnostics;
//! * [`horizontal`], [`vertical`]: the adapters of the generated solvers to the runtime's
//!   planner traits;
//! * [`sim`]: one run (world, sensors, link, both estimators, Algorithm 1, boat agent);
//! * [`output`], [`plot`]: `log.csv`, `summary.json` and PNG plots.
#![warn(missing_docs)]

pub mod horizontal;
pub mod output;
pub mod plot;
pub mod scenario;
pub mod sim;
pub mod vertical;

pub use scenario::{Scenario, ScenarioError};
pub use sim::{LogRow, Run, Summary, run, run_with};
