//! The adapter of the generated horizontal nonlinear MPC (`ship_landing::horizontal`) to the
//! runtime's [`HorizontalPlanner`]: both vehicles' states and the disturbance estimates in,
//! the first inputs of both vehicles and the planned relative positions out.
//!
//! Positions are given to the solver relative to a fixed origin (the boat's position when the
//! solver last started cold), so the numbers stay small and the shifted warm start of a
//! real-time iteration stays consistent. The first solve after a reset runs the SQP to
//! convergence only if asked (`converge_cold_start`); by default every solve, the first one
//! included, is a single real-time iteration (preparation + feedback), so each fits the step.
//! Online parameters are clamped to the bounds the spec declares.

use mpcgen_runtime::landing::{
    HorizontalCommand, HorizontalPlanner, HorizontalRequest, PlannerFailure, SolveReport,
    StatusText, wrap_angle,
};
use ship_landing::horizontal::{
    self, N, ONLINE_LOWER, ONLINE_NAMES, ONLINE_UPPER, STATE_NAMES, input, online,
    solver::{Failure, Input, Solution, Solver, Status},
    state,
};

use crate::record::{InputRecorder, Recording, RecordingHeader};

/// The generated horizontal solver behind [`HorizontalPlanner`].
pub struct ShipLandingHorizontal {
    solver: Solver,
    input: Box<Input>,
    origin: Option<[f64; 2]>,
    /// The inputs of the last plan, stage by stage (for the controller's fallback).
    plan: Box<[HorizontalCommand; N]>,
    /// Run the SQP to convergence on every solve instead of one real-time iteration.
    pub converge_every_step: bool,
    /// Run the SQP to convergence on a cold start (the first solve, or after a failure)
    /// instead of starting the real-time iterations from the state at rest. Off by default:
    /// the full SQP takes far longer than the 100 ms step.
    pub converge_cold_start: bool,
    /// Where the solver's inputs are recorded, if anywhere.
    recorder: Option<Recording>,
}

impl Default for ShipLandingHorizontal {
    fn default() -> Self {
        Self::new()
    }
}

impl ShipLandingHorizontal {
    /// Allocates the solver.
    pub fn new() -> Self {
        Self {
            solver: Solver::new(),
            input: Box::new(Input::new([0.0; horizontal::NX])),
            origin: None,
            plan: Box::new([HorizontalCommand::default(); N]),
            converge_every_step: false,
            converge_cold_start: false,
            recorder: None,
        }
    }

    /// Records every solve's inputs to `path` (the `mpcgen-inputs-1` format of
    /// [`crate::record`]); the returned handle finishes the file after the run.
    pub fn record_to(&mut self, path: &std::path::Path) -> std::io::Result<Recording> {
        let header = RecordingHeader {
            crate_name: "ship_landing",
            problem: "horizontal",
            n: N,
            dt: horizontal::DT,
            states: &STATE_NAMES,
            online: &ONLINE_NAMES,
        };
        let rec = Recording::new(InputRecorder::create(path, &header)?);
        self.recorder = Some(rec.clone());
        Ok(rec)
    }
}

/// The planner's command for the generated solver's inputs `u` of one stage.
fn command(u: &[f64; horizontal::NU]) -> HorizontalCommand {
    HorizontalCommand {
        roll: u[input::PHI_CMD],
        pitch: u[input::THETA_CMD],
        yaw_rate: u[input::PSI_DOT_CMD],
        boat_thrust: u[input::T_B],
        boat_yaw_rate: u[input::PSI_DOT_CMD_B],
    }
}

fn clamp_online(i: usize, v: f64) -> f64 {
    v.clamp(ONLINE_LOWER[i], ONLINE_UPPER[i])
}

/// The solver's initial state: both vehicles' states, their positions from the origin `o`.
fn set_initial_state(x: &mut [f64; horizontal::NX], r: &HorizontalRequest, o: [f64; 2]) {
    x[state::X] = r.drone.position[0] - o[0];
    x[state::Y] = r.drone.position[1] - o[1];
    x[state::VX] = r.drone.velocity[0];
    x[state::VY] = r.drone.velocity[1];
    x[state::PHI] = r.drone.roll[0];
    x[state::PHI_DOT] = r.drone.roll[1];
    x[state::THETA] = r.drone.pitch[0];
    x[state::THETA_DOT] = r.drone.pitch[1];
    x[state::PSI] = r.drone.yaw[0];
    x[state::PSI_DOT] = r.drone.yaw[1];
    x[state::X_B] = r.boat.position[0] - o[0];
    x[state::Y_B] = r.boat.position[1] - o[1];
    x[state::VX_B] = r.boat.velocity[0];
    x[state::VY_B] = r.boat.velocity[1];
    x[state::PSI_B] = r.boat.heading[0];
    x[state::PSI_DOT_B] = r.boat.heading[1];
}

/// The online parameters of every stage: the disturbance estimates and the boat's mission,
/// clamped to the spec's bounds.
fn set_online(params: &mut [[f64; horizontal::NP]; N + 1], r: &HorizontalRequest) {
    for p in params.iter_mut() {
        p[online::A_X] = clamp_online(online::A_X, r.drone_disturbance[0]);
        p[online::A_Y] = clamp_online(online::A_Y, r.drone_disturbance[1]);
        p[online::A_BX] = clamp_online(online::A_BX, r.boat_drift[0]);
        p[online::A_BY] = clamp_online(online::A_BY, r.boat_drift[1]);
        p[online::V_REF_B] = clamp_online(online::V_REF_B, r.mission.speed);
        p[online::PSI_REF_B] = clamp_online(online::PSI_REF_B, wrap_angle(r.mission.heading));
    }
}

/// One solve, recorded first if recording: the SQP to convergence, or one real-time iteration.
fn solve<'s>(
    solver: &'s mut Solver,
    recorder: Option<&Recording>,
    inp: &Input,
    converge: bool,
) -> Result<&'s Solution, Failure> {
    if let Some(r) = recorder {
        r.solve(converge, &inp.x0, &inp.online);
    }
    if converge {
        solver.solve_to_convergence(inp)
    } else {
        solver.solve(inp)
    }
}

/// A solution taken: the planned relative positions into `relative`, each stage's command
/// kept in `plan` for the fallback; the command to apply now and the solve's report.
fn adopt(
    sol: &Solution,
    relative: &mut [[f64; 2]],
    plan: &mut [HorizontalCommand; N],
) -> (HorizontalCommand, SolveReport) {
    for (k, rel) in relative.iter_mut().enumerate() {
        let s = &sol.x[k.min(N)];
        *rel = [s[state::X] - s[state::X_B], s[state::Y] - s[state::Y_B]];
    }
    for (c, u) in plan.iter_mut().zip(&sol.u) {
        *c = command(u);
    }
    (
        command(&sol.u0),
        SolveReport {
            iterations: sol.iterations,
            converged: sol.status == Status::Solved,
            relaxed: sol.relaxed,
        },
    )
}

impl HorizontalPlanner for ShipLandingHorizontal {
    fn horizon(&self) -> usize {
        N
    }

    fn dt(&self) -> f64 {
        horizontal::DT
    }

    fn plan(
        &mut self,
        r: &HorizontalRequest,
        relative: &mut [[f64; 2]],
    ) -> Result<(HorizontalCommand, SolveReport), PlannerFailure> {
        let cold = self.origin.is_none();
        let o = *self.origin.get_or_insert(r.boat.position);
        set_initial_state(&mut self.input.x0, r, o);
        set_online(&mut self.input.online, r);
        let converge = (cold && self.converge_cold_start) || self.converge_every_step;
        let result = solve(
            &mut self.solver,
            self.recorder.as_ref(),
            &self.input,
            converge,
        );
        match result {
            Ok(sol) => Ok(adopt(sol, relative, &mut self.plan)),
            Err(f) => {
                self.origin = None;
                Err(PlannerFailure {
                    status: StatusText::debug(&f.status),
                    iterations: f.iterations,
                })
            }
        }
    }

    fn reset(&mut self) {
        self.solver.reset();
        self.origin = None;
        if let Some(r) = &self.recorder {
            r.reset();
        }
    }

    fn planned_commands(&self, commands: &mut [HorizontalCommand]) -> usize {
        let n = commands.len().min(N);
        commands[..n].copy_from_slice(&self.plan[..n]);
        n
    }
}
