//! Closed-loop simulation of the cooperative ship landing (Persson & Wahlberg) on the solvers
//! generated from `specs/ship_landing.yaml`: scenarios, logs, summaries and plots.
//!
//! * [`scenario`]: scenario files with located diagnostics; [`plant`]: the simulated
//!   vehicles' own parameters (model errors);
//! * [`horizontal`], [`vertical`]: the adapters of the generated solvers to the runtime's
//!   planner traits;
//! * [`sim`]: one run (world, sensors, link, both estimators, Algorithm 1, boat agent);
//! * [`campaign`]: Monte Carlo campaigns (distributions over scenario fields), in parallel,
//!   sharded, with statistics, reports and replayable failures;
//! * [`envelope`]: randomised landings over an operating envelope, judged by [`envelope::Outcome`];
//! * [`output`], [`plot`]: `log.csv`, `summary.json` and PNG plots; [`mcap_log`]: the run as
//!   MCAP for Foxglove.
#![warn(missing_docs)]

pub mod campaign;
pub mod envelope;
pub mod horizontal;
pub mod mcap_log;
pub mod output;
pub mod plant;
pub mod plot;
pub mod record;
pub mod relative;
pub mod scenario;
pub mod sim;
pub mod vertical;
pub mod yaml;

pub use scenario::{Scenario, ScenarioError};
pub use sim::{LogRow, Run, Summary, run, run_recording, run_with};
