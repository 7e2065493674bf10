//! The adapter of the generated vertical MPC (`ship_landing::vertical`) to the runtime's
//! [`VerticalPlanner`]: stage data in, the first vertical-velocity command out. Online
//! parameters are clamped to the bounds the spec declares for them.

use mpcgen_runtime::landing::{
    PlannerFailure, SolveReport, StatusText, VerticalPlanner, VerticalStage,
};
use ship_landing::vertical::{
    self, N, ONLINE_LOWER, ONLINE_NAMES, ONLINE_UPPER, STATE_NAMES, input, online,
    solver::{Input, Solver, Status},
    state,
};

use crate::record::{InputRecorder, Recording, RecordingHeader};

/// The generated vertical solver behind [`VerticalPlanner`].
pub struct ShipLandingVertical {
    solver: Solver,
    input: Box<Input>,
    /// The vertical-velocity commands of the last plan (for the controller's fallback).
    plan: [f64; N],
    /// Where the solver's inputs are recorded, if anywhere.
    recorder: Option<Recording>,
}

impl Default for ShipLandingVertical {
    fn default() -> Self {
        Self::new()
    }
}

impl ShipLandingVertical {
    /// Allocates the solver.
    pub fn new() -> Self {
        Self {
            solver: Solver::new(),
            input: Box::new(Input::new([0.0; vertical::NX])),
            plan: [0.0; N],
            recorder: None,
        }
    }

    /// Records every solve's inputs to `path` (the `mpcgen-inputs-1` format of
    /// [`crate::record`]); the returned handle finishes the file after the run.
    pub fn record_to(&mut self, path: &std::path::Path) -> std::io::Result<Recording> {
        let header = RecordingHeader {
            crate_name: "ship_landing",
            problem: "vertical",
            n: N,
            dt: vertical::DT,
            states: &STATE_NAMES,
            online: &ONLINE_NAMES,
        };
        let rec = Recording::new(InputRecorder::create(path, &header)?);
        self.recorder = Some(rec.clone());
        Ok(rec)
    }

    /// The last input given to the solver.
    pub fn last_input(&self) -> &Input {
        &self.input
    }
}

fn clamp_online(i: usize, v: f64) -> f64 {
    v.clamp(ONLINE_LOWER[i], ONLINE_UPPER[i])
}

impl VerticalPlanner for ShipLandingVertical {
    fn horizon(&self) -> usize {
        N
    }

    fn dt(&self) -> f64 {
        vertical::DT
    }

    fn plan(
        &mut self,
        height: f64,
        velocity: f64,
        stages: &[VerticalStage],
    ) -> Result<(f64, SolveReport), PlannerFailure> {
        let inp = &mut *self.input;
        inp.x0[state::Z] = height;
        inp.x0[state::W] = velocity;
        for (k, p) in inp.online.iter_mut().enumerate() {
            let s = stages[k.min(stages.len().saturating_sub(1))];
            p[online::H_DECK] = clamp_online(online::H_DECK, s.deck_height);
            p[online::W_DECK] = clamp_online(online::W_DECK, s.deck_velocity);
            p[online::D] = clamp_online(online::D, s.distance);
            p[online::B1] = if s.inside { 1.0 } else { 0.0 };
            p[online::B2] = if s.inside { 0.0 } else { 1.0 };
            p[online::A_Z] = clamp_online(online::A_Z, s.disturbance);
            p[online::H_MARGIN] = clamp_online(online::H_MARGIN, s.height_margin);
            p[online::W_MARGIN] = clamp_online(online::W_MARGIN, s.velocity_margin);
        }
        if let Some(r) = &self.recorder {
            r.solve(false, &inp.x0, &inp.online);
        }
        match self.solver.solve(inp) {
            Ok(sol) => Ok((
                {
                    for (c, u) in self.plan.iter_mut().zip(&sol.u) {
                        *c = u[input::W_CMD];
                    }
                    sol.u0[input::W_CMD]
                },
                SolveReport {
                    iterations: sol.iterations,
                    converged: sol.status == Status::Solved,
                    relaxed: sol.relaxed,
                },
            )),
            Err(f) => Err(PlannerFailure {
                status: StatusText::debug(&f.status),
                iterations: f.iterations,
            }),
        }
    }

    fn reset(&mut self) {
        self.solver.reset();
        if let Some(r) = &self.recorder {
            r.reset();
        }
    }

    fn planned_commands(&self, commands: &mut [f64]) -> usize {
        let n = commands.len().min(N);
        commands[..n].copy_from_slice(&self.plan[..n]);
        n
    }
}
