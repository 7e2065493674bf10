//! Algorithm 1 as a state machine over the two planners.
//!
//! ```text
//!            in the feasible set                     Δh ≤ cut_height
//! Approach ───────────────────────▶ Landing ─────────────────────────▶ MotorsCut
//!    ▲                               │ left the feasible set,
//!    │ at the safe height for         │ other vehicle unreliable,
//!    │ retry_delay_s, reliable        │ a solver failed
//!    └──────────── GoAround ◀─────────┘
//! ```
//!
//! Every step (at the planners' rate) runs the horizontal plan; in `Landing` the binaries
//! `b(i)` come from the planned distance `d(i)` (`b₁(i) = 1` where `d(i) < d_bin`), elsewhere
//! the floor applies at every stage (`b₂ = 1`), so the vertical MPC keeps the drone above
//! `h_safe`. The vertical MPC gets the predicted deck heave as its reference. `GoAround` does
//! not depend on a solver: it climbs by a bounded proportional law to `go_around_height`,
//! holds it for `retry_delay_s` while the estimate is reliable and the horizontal plan
//! succeeds, and then retries (back to `Approach`, which re-checks the feasible set).
//!
//! When a solve fails or stops at its iteration cap, the controller flies the last converged
//! plan on, a step further each time, for at most `fallback_steps` steps (if the planner hands
//! its plan over, [`HorizontalPlanner::planned_commands`]); such steps are counted in
//! [`ControllerCounters`] and marked in [`ControlOutput`] (`horizontal_fallback`,
//! `vertical_fallback`). Past them a landing aborts to the go-around's climb.
//!
//! With a relative sensor (the drone's marker camera or UWB, whose deck height fixes feed the
//! heave fit), the controller tracks its lock from [`Observation::relative_fix_age`]: locked
//! while the newest fix is at most `relative_lock_timeout_s` old. With
//! `require_relative_lock`, the landing starts only once the lock has been held for
//! `relative_lock_hold_s`. While a lock once had is lost ([`RelativeLock::Lost`]) the estimate
//! is the boat's GNSS alone again, and the back-offs grow by `lost_lock_margin_m` and
//! `lost_lock_margin_mps`; the landing goes on (the margin, not an abort, is the fallback).
//!
//! Every command leaves the controller finite and clamped to [`CommandLimits`]; a planner
//! output that is not finite counts as a failure of that planner. A step does not allocate.

use std::time::Instant;

use super::config::{CommandLimits, LandingConfig};
use super::planner::{
    BoatHorizontalState, BoatMission, DroneHorizontalState, HorizontalCommand, HorizontalPlanner,
    HorizontalRequest, PlannerFailure, SolveReport, VerticalPlanner, VerticalStage,
};
use crate::estimation::error::ConfigError;
use crate::estimation::heave::DeckPoint;
use crate::estimation::vehicle_estimator::CooperativeEstimator;
use crate::estimation::{boat_idx, drone_idx};

/// The controller's phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Flying towards the boat above the safe height; landing not yet initiated.
    Approach,
    /// Descending inside the feasible landing set (Algorithm 1's loop).
    Landing,
    /// Climbing to the safe height after an abort, then waiting to retry.
    GoAround,
    /// Motors cut at `Δh ≤ cut_height`: terminal.
    MotorsCut,
}

impl Phase {
    /// A small number for logs: 0 approach, 1 landing, 2 go-around, 3 motors cut.
    pub fn code(self) -> u8 {
        match self {
            Self::Approach => 0,
            Self::Landing => 1,
            Self::GoAround => 2,
            Self::MotorsCut => 3,
        }
    }
}

/// The state of the relative sensor's lock on the deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RelativeLock {
    /// No relative fix yet (no relative sensor, or it has not seen the deck).
    Never,
    /// The newest fix is at most `relative_lock_timeout_s` old.
    Locked,
    /// There were fixes, but none within `relative_lock_timeout_s`.
    Lost,
}

impl RelativeLock {
    /// A small number for logs: 0 never, 1 locked, 2 lost.
    pub fn code(self) -> u8 {
        match self {
            Self::Never => 0,
            Self::Locked => 1,
            Self::Lost => 2,
        }
    }
}

/// Why a landing was aborted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AbortReason {
    /// The estimate of a vehicle is flagged unreliable (no fresh data, e.g. the link is down).
    Unreliable,
    /// The state left the feasible landing set (too far, too fast, or below the safety
    /// region).
    LeftFeasibleSet,
    /// The horizontal planner failed or returned a non-finite plan.
    HorizontalSolver,
    /// The vertical planner failed or returned a non-finite command.
    VerticalSolver,
}

/// Something that happened in a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// The feasible set was reached: landing initiated.
    LandingStarted,
    /// The landing was aborted: go-around.
    Aborted(AbortReason),
    /// The go-around is complete: back to the approach, landing will be retried.
    Retry,
    /// `Δh ≤ cut_height`: motors cut.
    MotorsCut,
}

/// What the controller sees at a step: the estimated combined state (the drone's own
/// estimator's), the flags of its reliability and the predicted deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation<'a> {
    /// Time (s).
    pub t: f64,
    /// The drone, horizontally.
    pub drone: DroneHorizontalState,
    /// Drone altitude (m above the mean sea level).
    pub altitude: f64,
    /// Drone vertical velocity (m/s, up).
    pub vertical_velocity: f64,
    /// The boat.
    pub boat: BoatHorizontalState,
    /// Estimated external acceleration on the drone (m/s²).
    pub drone_disturbance: [f64; 2],
    /// Estimated external vertical acceleration on the drone, `a_z` (m/s², up).
    pub vertical_disturbance: f64,
    /// Standard deviations of the drone's altitude and vertical velocity estimates (m, m/s).
    pub vertical_sigma: [f64; 2],
    /// Largest standard deviations of the predicted deck height and vertical velocity over
    /// the horizon (m, m/s), from the heave fit.
    pub deck_sigma: [f64; 2],
    /// Estimated drift acceleration of the boat (m/s²).
    pub boat_drift: [f64; 2],
    /// Whether this vehicle's own estimate is reliable.
    pub own_reliable: bool,
    /// Whether the other vehicle's estimate is reliable.
    pub other_reliable: bool,
    /// Predicted deck at `t + i·dt`, `i = 0 ..= N` (the vertical planner's grid), from the
    /// heave estimator; `None` before an estimate exists.
    pub deck: Option<&'a [DeckPoint]>,
    /// The boat's mission.
    pub mission: BoatMission,
    /// Time since the relative sensor's newest deck height fix (s; ∞ without one).
    pub relative_fix_age: f64,
}

impl<'a> Observation<'a> {
    /// The observation of a vehicle's [`CooperativeEstimator`] at its current time.
    pub fn from_estimator(
        est: &CooperativeEstimator,
        deck: Option<&'a [DeckPoint]>,
        mission: BoatMission,
    ) -> Self {
        let xd = est.drone().state();
        let xb = est.boat().state();
        let s = est.snapshot();
        Self {
            t: s.t,
            drone: DroneHorizontalState {
                position: [xd[drone_idx::X], xd[drone_idx::Y]],
                velocity: [xd[drone_idx::VX], xd[drone_idx::VY]],
                roll: [xd[drone_idx::PHI], xd[drone_idx::PHI_RATE]],
                pitch: [xd[drone_idx::THETA], xd[drone_idx::THETA_RATE]],
                yaw: [xd[drone_idx::PSI], xd[drone_idx::PSI_RATE]],
            },
            altitude: xd[drone_idx::Z],
            vertical_velocity: xd[drone_idx::W],
            boat: BoatHorizontalState {
                position: [xb[boat_idx::X], xb[boat_idx::Y]],
                velocity: [xb[boat_idx::VX], xb[boat_idx::VY]],
                heading: [xb[boat_idx::PSI], xb[boat_idx::PSI_RATE]],
            },
            drone_disturbance: [s.drone_wind.x, s.drone_wind.y],
            vertical_disturbance: s.drone_wind.z,
            vertical_sigma: {
                let p = est.drone().covariance();
                [
                    p[(drone_idx::Z, drone_idx::Z)].max(0.0).sqrt(),
                    p[(drone_idx::W, drone_idx::W)].max(0.0).sqrt(),
                ]
            },
            boat_drift: [s.boat_drift.x, s.boat_drift.y],
            deck_sigma: deck.and_then(|d| est.deck_sigma(d)).unwrap_or([0.0; 2]),
            own_reliable: est.own_reliable(),
            other_reliable: est.other_reliable(),
            deck,
            mission,
            relative_fix_age: est.relative_fix_age(),
        }
    }
}

/// The drone's set-points for its autopilot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DroneSetpoint {
    /// Roll command (rad).
    pub roll: f64,
    /// Pitch command (rad).
    pub pitch: f64,
    /// Yaw-rate command (rad/s).
    pub yaw_rate: f64,
    /// Vertical velocity command (m/s).
    pub w: f64,
}

/// The boat's commands from the cooperative plan.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoatSetpoint {
    /// Thrust acceleration (m/s²).
    pub thrust: f64,
    /// Yaw-rate command (rad/s).
    pub yaw_rate: f64,
}

/// The outcome of a solve in a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolveOutcome {
    /// Not run in this step.
    Skipped,
    /// Succeeded.
    Ok(SolveReport),
    /// Failed (or its output was not finite).
    Failed(PlannerFailure),
}

impl SolveOutcome {
    /// 0 skipped, 1 converged, 2 stopped at the iteration cap, 3 failed.
    pub fn code(&self) -> u8 {
        match self {
            Self::Skipped => 0,
            Self::Ok(r) if r.converged => 1,
            Self::Ok(_) => 2,
            Self::Failed(_) => 3,
        }
    }

    /// Iterations used (0 if skipped).
    pub fn iterations(&self) -> usize {
        match self {
            Self::Skipped => 0,
            Self::Ok(r) => r.iterations,
            Self::Failed(f) => f.iterations,
        }
    }
}

/// What a step decided, with what led to it (for logs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Time (s).
    pub t: f64,
    /// Phase after the step.
    pub phase: Phase,
    /// What happened in the step.
    pub event: Option<Event>,
    /// The drone's set-points (finite, clamped).
    pub drone: DroneSetpoint,
    /// The boat's commands from the plan; `None` when there is no valid plan (the boat then
    /// follows its mission).
    pub boat: Option<BoatSetpoint>,
    /// Whether the motors are to be cut.
    pub cut_motors: bool,
    /// Estimated horizontal distance to the platform centre (m).
    pub distance: f64,
    /// Estimated relative horizontal speed (m/s).
    pub relative_speed: f64,
    /// Estimated height above the deck (m).
    pub height_above_deck: f64,
    /// Estimated vertical velocity relative to the deck (m/s).
    pub relative_vertical_velocity: f64,
    /// Horizontal solve.
    pub horizontal: SolveOutcome,
    /// Wall time of the horizontal solve (µs).
    pub horizontal_us: f64,
    /// 0 when the horizontal command is this step's solve (or there is none); `i` when the
    /// solve failed or stopped at its cap and the command is the one the last converged plan
    /// made for `i` steps after it (the fallback).
    pub horizontal_fallback: usize,
    /// Vertical solve.
    pub vertical: SolveOutcome,
    /// Wall time of the vertical solve (µs).
    pub vertical_us: f64,
    /// As `horizontal_fallback`, for the vertical command.
    pub vertical_fallback: usize,
    /// Stages with `b₁ = 1` (inside the landing set).
    pub inside_stages: usize,
    /// Planned distance at the last stage (m).
    pub planned_final_distance: f64,
    /// The vertical plan's back-off from the safety region (m) and the touchdown limit (m/s).
    pub back_off: [f64; 2],
    /// The relative sensor's lock.
    pub relative_lock: RelativeLock,
}

/// Why a controller could not be built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetupError {
    /// A configuration field is invalid.
    Config(ConfigError),
    /// The planners do not share a grid: the vertical horizon must not exceed the horizontal
    /// one and the sample times must be equal (Algorithm 1 takes `b(i)` and `d(i)` of the
    /// horizontal plan at every vertical stage).
    Grid {
        /// Horizontal horizon and dt.
        horizontal: (usize, f64),
        /// Vertical horizon and dt.
        vertical: (usize, f64),
    },
}

impl core::fmt::Display for SetupError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Config(e) => e.fmt(f),
            Self::Grid {
                horizontal,
                vertical,
            } => write!(
                f,
                "planner grids differ: horizontal N = {}, dt = {} s; vertical N = {}, dt = {} s",
                horizontal.0, horizontal.1, vertical.0, vertical.1
            ),
        }
    }
}

impl std::error::Error for SetupError {}

impl From<ConfigError> for SetupError {
    fn from(e: ConfigError) -> Self {
        Self::Config(e)
    }
}

/// Counts over a flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControllerCounters {
    /// Steps taken.
    pub steps: u64,
    /// Landings initiated.
    pub landings_started: u64,
    /// Aborts (go-arounds).
    pub aborts: u64,
    /// Horizontal solver failures.
    pub horizontal_failures: u64,
    /// Vertical solver failures.
    pub vertical_failures: u64,
    /// Steps that flew the last converged horizontal plan on (a solve failed or was capped).
    pub horizontal_fallback_steps: u64,
    /// Steps that flew the last converged vertical plan on.
    pub vertical_fallback_steps: u64,
    /// Horizontal solves that relaxed their hard rows on states ([`SolveReport::relaxed`]).
    pub horizontal_relaxed_solves: u64,
    /// Vertical solves that relaxed their hard rows on states.
    pub vertical_relaxed_solves: u64,
}

/// The estimate in the landing's terms, at one step.
struct Measured {
    /// Predicted deck height and vertical velocity now (the nominal deck without a forecast).
    deck_h: f64,
    deck_w: f64,
    /// Whether there is a deck forecast.
    deck_known: bool,
    /// Horizontal distance and relative speed to the platform.
    distance: f64,
    relative_speed: f64,
    /// Height and vertical velocity relative to the deck.
    dh: f64,
    w_rel: f64,
    /// Whether all of the above are finite.
    state_finite: bool,
    /// Whether both estimates are flagged reliable and the state is finite.
    reliable: bool,
}

/// The landing controller of Algorithm 1 on a horizontal and a vertical planner.
pub struct LandingController<H, V> {
    config: LandingConfig,
    horizontal: H,
    vertical: V,
    phase: Phase,
    go_around_reached: Option<f64>,
    relative: Vec<[f64; 2]>,
    stages: Vec<VerticalStage>,
    counters: ControllerCounters,
    last_abort: Option<(f64, AbortReason)>,
    /// The last converged horizontal plan: its commands (the first `kept_horizontal` valid),
    /// its relative positions, and how many steps ago it was made (`None`: no plan to fly on).
    kept_commands: Vec<HorizontalCommand>,
    kept_horizontal: usize,
    kept_relative: Vec<[f64; 2]>,
    horizontal_age: Option<usize>,
    /// The last converged vertical plan's commands, likewise.
    kept_vertical: Vec<f64>,
    kept_vertical_len: usize,
    vertical_age: Option<usize>,
    /// Since when the relative sensor has been locked without a break (`None`: not locked).
    locked_since: Option<f64>,
}

impl<H: HorizontalPlanner, V: VerticalPlanner> LandingController<H, V> {
    /// A controller in `Approach`; checks the configuration and the planners' grids.
    pub fn new(config: LandingConfig, horizontal: H, vertical: V) -> Result<Self, SetupError> {
        config.validate()?;
        let (nh, dh) = (horizontal.horizon(), horizontal.dt());
        let (nv, dv) = (vertical.horizon(), vertical.dt());
        if nv > nh || nv == 0 || (dh - dv).abs() > 1e-9 * dh.abs().max(1.0) {
            return Err(SetupError::Grid {
                horizontal: (nh, dh),
                vertical: (nv, dv),
            });
        }
        Ok(Self {
            config,
            horizontal,
            vertical,
            phase: Phase::Approach,
            go_around_reached: None,
            relative: vec![[0.0; 2]; nh + 1],
            stages: vec![VerticalStage::default(); nv + 1],
            counters: ControllerCounters::default(),
            last_abort: None,
            kept_commands: vec![HorizontalCommand::default(); nh],
            kept_horizontal: 0,
            kept_relative: vec![[0.0; 2]; nh + 1],
            horizontal_age: None,
            kept_vertical: vec![0.0; nv],
            kept_vertical_len: 0,
            vertical_age: None,
            locked_since: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LandingConfig {
        &self.config
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The counters.
    pub fn counters(&self) -> &ControllerCounters {
        &self.counters
    }

    /// The last abort: its time and reason.
    pub fn last_abort(&self) -> Option<(f64, AbortReason)> {
        self.last_abort
    }

    /// The planners' grid: the vertical horizon N and dt (the deck forecast needs `N + 1`
    /// points at `t + i·dt`).
    pub fn grid(&self) -> (usize, f64) {
        (self.vertical.horizon(), self.vertical.dt())
    }

    /// The planned relative positions of the last successful horizontal solve.
    pub fn planned_relative(&self) -> &[[f64; 2]] {
        &self.relative
    }

    /// The vertical stages of the last step (binaries, distances, deck).
    pub fn stages(&self) -> &[VerticalStage] {
        &self.stages
    }

    /// The horizontal planner.
    pub fn horizontal(&self) -> &H {
        &self.horizontal
    }

    /// The vertical planner.
    pub fn vertical(&self) -> &V {
        &self.vertical
    }

    /// The horizontal planner, mutably (e.g. to change its settings).
    pub fn horizontal_mut(&mut self) -> &mut H {
        &mut self.horizontal
    }

    /// The vertical planner, mutably.
    pub fn vertical_mut(&mut self) -> &mut V {
        &mut self.vertical
    }

    /// One control step (Algorithm 1's loop body) at the planners' rate: what the estimate
    /// says, the horizontal plan (or the last one flown on), the transitions it allows, the
    /// vertical stages and command (or the last plan flown on), the motor cut, and the
    /// set-points, finite and clamped.
    pub fn step(&mut self, obs: &Observation) -> ControlOutput {
        self.counters.steps += 1;
        let m = self.measure(obs);
        let mut out = ControlOutput {
            t: obs.t,
            phase: self.phase,
            event: None,
            drone: DroneSetpoint::default(),
            boat: None,
            cut_motors: false,
            distance: m.distance,
            relative_speed: m.relative_speed,
            height_above_deck: m.dh,
            relative_vertical_velocity: m.w_rel,
            horizontal: SolveOutcome::Skipped,
            horizontal_us: 0.0,
            horizontal_fallback: 0,
            vertical: SolveOutcome::Skipped,
            vertical_us: 0.0,
            vertical_fallback: 0,
            inside_stages: 0,
            planned_final_distance: f64::NAN,
            back_off: [0.0; 2],
            relative_lock: self.track_lock(obs),
        };
        if self.phase == Phase::MotorsCut {
            out.cut_motors = true;
            return out;
        }
        let command = self.horizontal_command(obs, &m, &mut out);
        self.transitions(obs, &m, command.is_some(), &mut out);
        let reference = self.vertical_stages(obs, &m, command.is_some(), &mut out);
        let w_cmd = self.vertical_command(obs, reference, &mut out);
        if self.phase == Phase::Landing && self.cut_due(obs, m.dh, m.w_rel) {
            self.phase = Phase::MotorsCut;
            out.event = Some(Event::MotorsCut);
            out.cut_motors = true;
        }
        let w = self.vertical_setpoint(obs, &m, w_cmd, command.is_some(), &mut out);
        let h = command.unwrap_or_default();
        let limits = &self.config.limits;
        out.drone = clamp_drone(
            DroneSetpoint {
                roll: h.roll,
                pitch: h.pitch,
                yaw_rate: h.yaw_rate,
                w,
            },
            limits,
        );
        out.boat = command.map(|c| clamp_boat(&c, limits));
        out.phase = self.phase;
        out
    }

    /// The relative sensor's lock at this step, and since when it has been held.
    fn track_lock(&mut self, obs: &Observation) -> RelativeLock {
        let age = obs.relative_fix_age;
        let lock = if age <= self.config.relative_lock_timeout_s {
            RelativeLock::Locked
        } else if age.is_finite() {
            RelativeLock::Lost
        } else {
            RelativeLock::Never
        };
        self.locked_since = match lock {
            RelativeLock::Locked => Some(self.locked_since.unwrap_or(obs.t - age.max(0.0))),
            _ => None,
        };
        lock
    }

    /// Whether the lock allows the landing to start: not required, or held for
    /// `relative_lock_hold_s`.
    fn lock_allows_landing(&self, t: f64) -> bool {
        let c = &self.config;
        !c.require_relative_lock
            || self
                .locked_since
                .is_some_and(|since| t - since >= c.relative_lock_hold_s)
    }

    /// Step 1: the estimate in the landing's terms (relative position and velocity, height
    /// and vertical velocity over the predicted deck), and whether it can be trusted.
    fn measure(&self, obs: &Observation) -> Measured {
        let cfg = &self.config;
        let deck0 = obs.deck.and_then(|d| d.first().copied());
        let (deck_h, deck_w) = match deck0 {
            Some(p) if p.height.is_finite() && p.vertical_velocity.is_finite() => {
                (p.height, p.vertical_velocity)
            }
            _ => (cfg.nominal_deck_height, 0.0),
        };
        let rel = [
            obs.drone.position[0] - obs.boat.position[0],
            obs.drone.position[1] - obs.boat.position[1],
        ];
        let rel_v = [
            obs.drone.velocity[0] - obs.boat.velocity[0],
            obs.drone.velocity[1] - obs.boat.velocity[1],
        ];
        let distance = rel[0].hypot(rel[1]);
        let relative_speed = rel_v[0].hypot(rel_v[1]);
        let dh = obs.altitude - deck_h;
        let w_rel = obs.vertical_velocity - deck_w;
        let state_finite = [distance, relative_speed, dh, w_rel]
            .iter()
            .all(|v| v.is_finite());
        Measured {
            deck_h,
            deck_w,
            deck_known: deck0.is_some(),
            distance,
            relative_speed,
            dh,
            w_rel,
            state_finite,
            reliable: obs.own_reliable && obs.other_reliable && state_finite,
        }
    }

    /// Step 2: the horizontal plan of both vehicles. A converged plan is kept; a failed or
    /// capped solve flies the kept plan on ([`Self::horizontal_fallback`]) while it lasts.
    /// Past it, a failure leaves no command (a landing aborts); a capped solve's command
    /// (inside the bounds) is flown outside a landing or when the planner keeps no plans.
    fn horizontal_command(
        &mut self,
        obs: &Observation,
        m: &Measured,
        out: &mut ControlOutput,
    ) -> Option<HorizontalCommand> {
        if !m.state_finite {
            out.horizontal = SolveOutcome::Failed(PlannerFailure {
                status: "NonFiniteState".into(),
                iterations: 0,
            });
            return self.horizontal_failed(out);
        }
        let cfg = &self.config;
        let (dist_x, dist_b) = if cfg.compensate_disturbances {
            (obs.drone_disturbance, obs.boat_drift)
        } else {
            ([0.0; 2], [0.0; 2])
        };
        let request = HorizontalRequest {
            drone: obs.drone,
            boat: obs.boat,
            drone_disturbance: finite_or_zero(dist_x),
            boat_drift: finite_or_zero(dist_b),
            mission: obs.mission,
        };
        let t0 = Instant::now();
        let r = self.horizontal.plan(&request, &mut self.relative);
        out.horizontal_us = t0.elapsed().as_secs_f64() * 1e6;
        let plan_finite = self.relative.iter().flatten().all(|v| v.is_finite());
        let command = match r {
            Ok((c, rep)) if c.is_finite() && plan_finite => {
                out.horizontal = SolveOutcome::Ok(rep);
                self.counters.horizontal_relaxed_solves += u64::from(rep.relaxed);
                if rep.converged {
                    self.keep_horizontal_plan();
                    self.set_final_distance(out);
                    return Some(c);
                }
                c
            }
            Ok((_, rep)) => {
                out.horizontal = SolveOutcome::Failed(PlannerFailure {
                    status: "NonFiniteOutput".into(),
                    iterations: rep.iterations,
                });
                return self.horizontal_failed(out);
            }
            Err(f) => {
                out.horizontal = SolveOutcome::Failed(f);
                return self.horizontal_failed(out);
            }
        };
        // capped: the kept plan while it lasts, then (in a landing) the abort; this command
        // outside a landing, or from a planner that keeps no plans
        let fallback = self.horizontal_fallback(out);
        self.set_final_distance(out);
        let flown = self.phase != Phase::Landing || self.kept_horizontal <= 1;
        fallback.or(flown.then_some(command))
    }

    /// A horizontal solve that gave nothing: counted, the planner reset, the kept plan flown
    /// on while it lasts.
    fn horizontal_failed(&mut self, out: &mut ControlOutput) -> Option<HorizontalCommand> {
        self.counters.horizontal_failures += 1;
        self.horizontal.reset();
        let fallback = self.horizontal_fallback(out);
        self.set_final_distance(out);
        fallback
    }

    /// Keeps the converged horizontal plan: its commands and its relative positions.
    fn keep_horizontal_plan(&mut self) {
        let n = self.horizontal.planned_commands(&mut self.kept_commands);
        self.kept_horizontal = n;
        self.horizontal_age = Some(0).filter(|_| n > 1);
        self.kept_relative.copy_from_slice(&self.relative);
    }

    /// The fallback: the kept plan's command one step further on (its relative positions
    /// shifted likewise), for at most `fallback_steps` steps after the plan was made; counted
    /// and marked in the output. `None` when there is no kept plan or it is used up.
    fn horizontal_fallback(&mut self, out: &mut ControlOutput) -> Option<HorizontalCommand> {
        let age = self.horizontal_age? + 1;
        let c = self.kept_commands[age.min(self.kept_commands.len() - 1)];
        if age > self.config.fallback_steps || age >= self.kept_horizontal || !c.is_finite() {
            self.horizontal_age = None;
            return None;
        }
        self.horizontal_age = Some(age);
        let last = self.kept_relative.len() - 1;
        for (i, r) in self.relative.iter_mut().enumerate() {
            *r = self.kept_relative[(i + age).min(last)];
        }
        self.counters.horizontal_fallback_steps += 1;
        out.horizontal_fallback = age;
        Some(c)
    }

    /// The planned distance at the last stage, for the log.
    fn set_final_distance(&self, out: &mut ControlOutput) {
        if let Some(last) = self.relative.last() {
            out.planned_final_distance = last[0].hypot(last[1]);
        }
    }

    /// Step 3: the transitions that do not depend on the vertical solve: the landing starts
    /// in the feasible set, and aborts when it is left, an estimate is unreliable or there is
    /// no horizontal command.
    fn transitions(
        &mut self,
        obs: &Observation,
        m: &Measured,
        has_command: bool,
        out: &mut ControlOutput,
    ) {
        let cfg = &self.config;
        let lock_ok = self.lock_allows_landing(obs.t);
        match self.phase {
            Phase::Approach => {
                let in_set = m.distance <= cfg.start_distance
                    && m.relative_speed <= cfg.start_relative_speed
                    && cfg.region.contains(m.distance, m.dh, 0.0);
                if m.reliable && m.deck_known && has_command && in_set && lock_ok {
                    self.phase = Phase::Landing;
                    self.counters.landings_started += 1;
                    out.event = Some(Event::LandingStarted);
                }
            }
            Phase::Landing => {
                let reason = if !m.reliable {
                    Some(AbortReason::Unreliable)
                } else if !has_command {
                    Some(AbortReason::HorizontalSolver)
                } else if m.distance > cfg.abort_distance
                    || m.relative_speed > cfg.abort_relative_speed
                    || !cfg
                        .region
                        .contains(m.distance, m.dh, cfg.abort_height_margin)
                {
                    Some(AbortReason::LeftFeasibleSet)
                } else {
                    None
                };
                if let Some(r) = reason {
                    self.abort(obs.t, r, out);
                }
            }
            Phase::GoAround | Phase::MotorsCut => {}
        }
    }

    /// Step 4: the vertical stages: the predicted deck about its mid-range (returned, the
    /// vertical plan's height reference), the planned distance, the binaries (`b₁` where a
    /// landing's planned distance is below `d_bin`), the disturbance and the back-offs.
    fn vertical_stages(
        &mut self,
        obs: &Observation,
        m: &Measured,
        has_command: bool,
        out: &mut ControlOutput,
    ) -> f64 {
        let cfg = &self.config;
        let landing = self.phase == Phase::Landing;
        let d_bin = cfg.d_bin();
        let fallback = (m.deck_h, m.deck_w);
        let deck = obs.deck.filter(|d| !d.is_empty());
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..self.stages.len() {
            let (h, _) = deck_at(deck, i, fallback);
            lo = lo.min(h);
            hi = hi.max(h);
        }
        let reference = if lo.is_finite() && hi.is_finite() {
            0.5 * (lo + hi)
        } else {
            m.deck_h
        };
        let back_off = self.back_off(obs, out.relative_lock);
        out.back_off = back_off;
        let disturbance = if cfg.compensate_disturbances {
            finite_or_zero([obs.vertical_disturbance, 0.0])[0]
        } else {
            0.0
        };
        let mut inside_stages = 0;
        for (i, s) in self.stages.iter_mut().enumerate() {
            let (h, w) = deck_at(deck, i, fallback);
            let d = if has_command {
                let r = self.relative[i];
                r[0].hypot(r[1])
            } else {
                m.distance
            };
            let inside = landing && d < d_bin;
            inside_stages += inside as usize;
            *s = VerticalStage {
                deck_height: h - reference,
                deck_velocity: w,
                distance: d,
                inside,
                disturbance,
                height_margin: back_off[0],
                velocity_margin: back_off[1],
            };
        }
        out.inside_stages = inside_stages;
        reference
    }

    /// Step 5: the vertical command, in `Approach` and `Landing`. A converged plan is kept; a
    /// failed or capped solve flies the kept plan on while it lasts. Past it, a capped solve's
    /// command (inside the bounds) is flown outside a landing or when the planner keeps no
    /// plans; otherwise a landing aborts.
    fn vertical_command(
        &mut self,
        obs: &Observation,
        reference: f64,
        out: &mut ControlOutput,
    ) -> Option<f64> {
        if !matches!(self.phase, Phase::Approach | Phase::Landing) {
            return None;
        }
        let t0 = Instant::now();
        let r = self.vertical.plan(
            obs.altitude - reference,
            obs.vertical_velocity,
            &self.stages,
        );
        out.vertical_us = t0.elapsed().as_secs_f64() * 1e6;
        let capped = match r {
            Ok((w, rep)) if w.is_finite() => {
                out.vertical = SolveOutcome::Ok(rep);
                self.counters.vertical_relaxed_solves += u64::from(rep.relaxed);
                if rep.converged {
                    let n = self.vertical.planned_commands(&mut self.kept_vertical);
                    self.kept_vertical_len = n;
                    self.vertical_age = Some(0).filter(|_| n > 1);
                    return Some(w);
                }
                Some(w)
            }
            Ok((_, rep)) => {
                out.vertical = SolveOutcome::Failed(PlannerFailure {
                    status: "NonFiniteOutput".into(),
                    iterations: rep.iterations,
                });
                None
            }
            Err(f) => {
                out.vertical = SolveOutcome::Failed(f);
                None
            }
        };
        if capped.is_none() {
            self.counters.vertical_failures += 1;
            self.vertical.reset();
        }
        if let Some(w) = self.vertical_fallback(out) {
            return Some(w);
        }
        match capped {
            Some(w) if self.phase != Phase::Landing || self.kept_vertical_len <= 1 => Some(w),
            _ => {
                if self.phase == Phase::Landing {
                    self.abort(obs.t, AbortReason::VerticalSolver, out);
                }
                None
            }
        }
    }

    /// The vertical fallback: the kept plan's command one step further on, for at most
    /// `fallback_steps` steps; counted and marked in the output.
    fn vertical_fallback(&mut self, out: &mut ControlOutput) -> Option<f64> {
        let age = self.vertical_age? + 1;
        let w = self.kept_vertical[age.min(self.kept_vertical.len() - 1)];
        if age > self.config.fallback_steps || age >= self.kept_vertical_len || !w.is_finite() {
            self.vertical_age = None;
            return None;
        }
        self.vertical_age = Some(age);
        self.counters.vertical_fallback_steps += 1;
        out.vertical_fallback = age;
        Some(w)
    }

    /// Step 6: the vertical set-point: the go-around's climb (and its retry once the safe
    /// height has been held), nothing after the cut, else the vertical command, or without
    /// one a climb that holds at least the safe height.
    fn vertical_setpoint(
        &mut self,
        obs: &Observation,
        m: &Measured,
        w_cmd: Option<f64>,
        has_command: bool,
        out: &mut ControlOutput,
    ) -> f64 {
        let cfg = self.config;
        match self.phase {
            Phase::GoAround => {
                if m.dh >= cfg.go_around_height - 0.25 && self.go_around_reached.is_none() {
                    self.go_around_reached = Some(obs.t);
                }
                if let Some(t_reached) = self.go_around_reached
                    && obs.t - t_reached >= cfg.retry_delay_s
                    && m.reliable
                    && has_command
                {
                    self.phase = Phase::Approach;
                    self.go_around_reached = None;
                    out.event = Some(Event::Retry);
                }
                self.climb(m.dh, cfg.go_around_height)
            }
            Phase::MotorsCut => 0.0,
            _ => w_cmd.unwrap_or_else(|| self.climb(m.dh, m.dh.max(cfg.region.h_safe + 0.5))),
        }
    }

    fn abort(&mut self, t: f64, reason: AbortReason, out: &mut ControlOutput) {
        self.phase = Phase::GoAround;
        self.go_around_reached = None;
        self.counters.aborts += 1;
        self.last_abort = Some((t, reason));
        self.vertical.reset();
        self.vertical_age = None;
        out.event = Some(Event::Aborted(reason));
    }

    /// The vertical plan's back-off from the safety region (m) and from the touchdown limit
    /// (m/s): the configured margins plus `uncertainty_factor` standard deviations of the
    /// height and the vertical velocity relative to the deck (the drone's estimate and the
    /// deck's prediction, independent), plus the lost-lock margins while the relative
    /// sensor's lock is lost. Finite and non-negative; an uncertainty that is not finite
    /// counts as large (the solver clamps the back-off to its declared bound).
    fn back_off(&self, obs: &Observation, lock: RelativeLock) -> [f64; 2] {
        let c = &self.config;
        let sigma = |own: f64, deck: f64| {
            let v = own * own + deck * deck;
            if v.is_finite() { v.sqrt() } else { 1e3 }
        };
        let lost = lock == RelativeLock::Lost;
        let (extra_h, extra_w) = if lost {
            (c.lost_lock_margin_m, c.lost_lock_margin_mps)
        } else {
            (0.0, 0.0)
        };
        [
            c.region_margin_m
                + extra_h
                + c.uncertainty_factor * sigma(obs.vertical_sigma[0], obs.deck_sigma[0]),
            c.touchdown_margin_mps
                + extra_w
                + c.uncertainty_factor * sigma(obs.vertical_sigma[1], obs.deck_sigma[1]),
        ]
    }

    /// Whether the motors are to be cut now (Algorithm 1's `Δh ≤ cut_height`, made robust to
    /// the estimate): when the height above the deck is at or below `cut_height` at the
    /// `uncertainty_factor`-σ lower bound of its estimate, or when at that bound the drone,
    /// sinking at its estimated relative rate, would reach the deck before the next step. So
    /// the cut comes before the touchdown even when the estimate reads a few centimetres high.
    fn cut_due(&self, obs: &Observation, dh: f64, w_rel: f64) -> bool {
        let c = &self.config;
        let sigma = (obs.vertical_sigma[0].powi(2) + obs.deck_sigma[0].powi(2)).sqrt();
        let low = dh - c.uncertainty_factor * if sigma.is_finite() { sigma } else { 0.0 };
        let dt = self.vertical.dt();
        low <= c.cut_height || low + w_rel.min(0.0) * dt <= 0.0
    }

    /// The go-around's bounded climb towards `target` above the deck.
    fn climb(&self, dh: f64, target: f64) -> f64 {
        let c = &self.config;
        let w = c.go_around_gain * (target - dh);
        if w.is_finite() {
            w.clamp(-0.5 * c.go_around_climb_rate, c.go_around_climb_rate)
        } else {
            c.go_around_climb_rate
        }
    }
}

fn finite_or_zero(v: [f64; 2]) -> [f64; 2] {
    v.map(|x| if x.is_finite() { x } else { 0.0 })
}

fn deck_at(deck: Option<&[DeckPoint]>, i: usize, fallback: (f64, f64)) -> (f64, f64) {
    match deck {
        Some(d) => {
            let p = d[i.min(d.len() - 1)];
            if p.height.is_finite() && p.vertical_velocity.is_finite() {
                (p.height, p.vertical_velocity)
            } else {
                fallback
            }
        }
        None => fallback,
    }
}

fn clamp_sym(v: f64, max: f64) -> f64 {
    if v.is_finite() {
        v.clamp(-max, max)
    } else {
        0.0
    }
}

fn clamp_drone(s: DroneSetpoint, l: &CommandLimits) -> DroneSetpoint {
    DroneSetpoint {
        roll: clamp_sym(s.roll, l.tilt_max),
        pitch: clamp_sym(s.pitch, l.tilt_max),
        yaw_rate: clamp_sym(s.yaw_rate, l.yaw_rate_max),
        w: if s.w.is_finite() {
            s.w.clamp(l.w_cmd_min, l.w_cmd_max)
        } else {
            0.0
        },
    }
}

fn clamp_boat(c: &HorizontalCommand, l: &CommandLimits) -> BoatSetpoint {
    BoatSetpoint {
        thrust: if c.boat_thrust.is_finite() {
            c.boat_thrust.clamp(l.boat_thrust_min, l.boat_thrust_max)
        } else {
            0.0
        },
        yaw_rate: clamp_sym(c.boat_yaw_rate, l.boat_yaw_rate_max),
    }
}
