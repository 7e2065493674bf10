//! One closed-loop run of a scenario: the simulated world (200 Hz), the sensors of both
//! vehicles, the link in both directions, one [`CooperativeEstimator`] on each vehicle, the
//! landing controller on the drone (10 Hz) and the boat's agent.
//!
//! Per 5 ms simulation step ([`run_with`] reads as this list):
//! 1. *act*: the commands whose computation has finished take effect (the compute model);
//! 2. *step the world* with the commands in effect;
//! 3. *sense*: the drone's sensors go to the drone's estimator and, over the link, to the
//!    boat's; the boat's sensors (GNSS, IMU, deck heave) go to the boat's estimator and, over the
//!    link, to the drone's;
//! 4. the link *delivers* what has arrived (measurements, and the plan's boat commands from the
//!    drone to the boat);
//! 5. *estimate*: both estimators predict to the current time with the commands each vehicle
//!    knows;
//! 6. the boat applies the plan's inputs while fresh, else follows its mission;
//! 7. every 20th step the drone's controller *plans* (Algorithm 1 on its own estimate and the
//!    predicted deck), *acts* (cuts the motors, or queues the drone's commands and the boat's
//!    plan for when the computation is over), the true state is *judged* against the
//!    constraints, and the step is *logged*.
//!
//! A step's commands take effect once its computation has finished, by the scenario's compute
//! model (`compute:`): at once by default, after a fixed delay, or after the measured solve time.
//!
//! Everything random is seeded from the scenario's seed, so a run is deterministic unless its
//! compute model is the measured solve time (the solve times, measured on the wall clock, are
//! otherwise only logged).

use mpcgen_runtime::estimation::sensors::{BoatSensorConfig, DroneSensorConfig};
use mpcgen_runtime::estimation::{
    BOAT_NU, BOAT_NX, BoatMeasurement, BoatModel, BoatParams as EstimatedBoatParams,
    CooperativeEstimator, DRONE_NU, DRONE_NX, DeckPoint, DroneMeasurement, DroneModel,
    DroneParams as EstimatedDroneParams, DroneProcessNoise, EstimatorConfig, HeaveConfig,
    HeaveSample, Role, boat_idx, drone_idx,
};
use mpcgen_runtime::landing::{
    BoatAgent, BoatAgentConfig, BoatCommandSource, BoatMission, BoatSetpoint, ControlOutput,
    DroneSetpoint, Event, HorizontalPlanner, LandingConfig, LandingController, Observation, Phase,
    VerticalPlanner,
};
use mpcgen_runtime::sim::boat::{BoatParams, cruising_state};
use mpcgen_runtime::sim::drone::{hover_state, idx as didx};
use mpcgen_runtime::sim::*;
use nalgebra::{SMatrix, SVector, Vector2};

use crate::horizontal::ShipLandingHorizontal;
use crate::relative::RelativeSensors;
use crate::scenario::{Gnss, Scenario};
use crate::vertical::ShipLandingVertical;

/// What the boat sends to the drone.
#[derive(Debug, Clone, Copy)]
enum ToDrone {
    Boat(BoatMeasurement),
    Heave(HeaveSample),
}

/// What the drone sends to the boat.
#[derive(Debug, Clone, Copy)]
enum ToBoat {
    Drone(DroneMeasurement),
    Plan {
        sent_at: f64,
        boat: BoatSetpoint,
        drone: DroneSetpoint,
    },
}

/// A controller step's commands, waiting for its computation to finish.
#[derive(Debug, Clone, Copy)]
struct Pending {
    /// When they take effect (s).
    apply_at: f64,
    /// The time of the state they were computed from (s).
    computed_at: f64,
    drone_cmd: DroneCommand,
    drone: DroneSetpoint,
    boat: Option<BoatSetpoint>,
}

/// One row of the log, at the controller's rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// Time (s).
    pub t: f64,
    /// Controller phase code (0 approach, 1 landing, 2 go-around, 3 motors cut, 4 landed).
    pub phase: u8,
    /// Event code (0 none, 1 landing started, 2 abort, 3 retry, 4 motors cut).
    pub event: u8,
    /// True drone position (m).
    pub drone: [f64; 3],
    /// True drone velocity (m/s).
    pub drone_velocity: [f64; 3],
    /// True drone attitude φ, θ, ψ (rad).
    pub attitude: [f64; 3],
    /// True boat position (m).
    pub boat: [f64; 2],
    /// True boat velocity (m/s).
    pub boat_velocity: [f64; 2],
    /// True boat heading (rad).
    pub boat_heading: f64,
    /// True deck height and vertical velocity (m, m/s).
    pub deck: [f64; 2],
    /// True relative position in the boat frame (forward, left) (m).
    pub rel_boat_frame: [f64; 2],
    /// True horizontal distance (m).
    pub distance: f64,
    /// True height above the deck (m).
    pub height_above_deck: f64,
    /// True vertical velocity relative to the deck (m/s).
    pub relative_vertical_velocity: f64,
    /// Estimated horizontal distance (m).
    pub est_distance: f64,
    /// Estimated height above the deck (m).
    pub est_height_above_deck: f64,
    /// Estimated relative vertical velocity (m/s).
    pub est_relative_vertical_velocity: f64,
    /// Estimated wind acceleration on the drone (m/s²).
    pub est_wind: [f64; 2],
    /// True wind acceleration D·v_wind (m/s²).
    pub true_wind: [f64; 2],
    /// Boat's estimate of the drone's distance to it (m).
    pub boat_est_distance: f64,
    /// Drone commands φ, θ, ψ̇, w.
    pub drone_cmd: [f64; 4],
    /// Boat commands T_b, ψ̇_b as applied.
    pub boat_cmd: [f64; 2],
    /// Whether the boat applied the plan (1) or its mission (0).
    pub boat_from_plan: bool,
    /// Stages with b₁ = 1.
    pub inside_stages: usize,
    /// The vertical plan's back-off from the safety region (m) and the touchdown limit (m/s).
    pub back_off: [f64; 2],
    /// Steps since the horizontal and the vertical plan flown were made (0: this step's solve;
    /// more: the controller's fallback on a kept plan).
    pub fallback: [usize; 2],
    /// The relative sensor's lock: 0 never had, 1 locked, 2 lost.
    pub relative_lock: u8,
    /// Horizontal solve status code (0 skipped, 1 converged, 2 iteration cap, 3 failed).
    pub h_status: u8,
    /// Horizontal solve iterations.
    pub h_iterations: usize,
    /// Horizontal solve time (µs).
    pub h_us: f64,
    /// Vertical solve status code.
    pub v_status: u8,
    /// Vertical solve iterations.
    pub v_iterations: usize,
    /// Vertical solve time (µs).
    pub v_us: f64,
    /// Whether the drone's estimate of both vehicles is reliable.
    pub reliable: bool,
    /// Lowest height of the safety region at the true distance (m).
    pub safety_min_height: f64,
    /// Lowest relative vertical velocity of the touchdown constraint at the true height (m/s).
    pub touchdown_min_velocity: f64,
    /// Whether the true state broke the safety region or the touchdown constraint (flying,
    /// motors on).
    pub violation: bool,
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Touched down on the landing platform.
    pub landed: bool,
    /// Went into the water.
    pub crashed: bool,
    /// Touchdown time (s).
    pub touchdown_time_s: Option<f64>,
    /// Horizontal distance from the platform centre at touchdown (m).
    pub touchdown_horizontal_error_m: Option<f64>,
    /// Vertical velocity relative to the deck at touchdown (m/s, negative sinking), after the
    /// free fall from the motor cut.
    pub touchdown_relative_vertical_velocity_mps: Option<f64>,
    /// Whether the touchdown was on the platform (else elsewhere on the deck).
    pub touchdown_on_platform: Option<bool>,
    /// Where the drone touched the deck: forward and left of the platform centre (m).
    pub touchdown_deck_position_m: Option<[f64; 2]>,
    /// Whether the motors had been cut before the touchdown (Algorithm 1 cuts them at
    /// `Δh ≤ cut_height`; a touchdown with the motors on is a failure).
    pub touchdown_motors_cut: Option<bool>,
    /// Time of the motor cut (s).
    pub motor_cut_time_s: Option<f64>,
    /// True height above the deck at the motor cut (m).
    pub motor_cut_height_m: Option<f64>,
    /// True relative vertical velocity at the motor cut (m/s): the end of the powered descent
    /// the touchdown constraint governs.
    pub motor_cut_relative_vertical_velocity_mps: Option<f64>,
    /// The touchdown constraint's lowest velocity at the cut height (m/s).
    pub motor_cut_velocity_limit_mps: Option<f64>,
    /// Largest true horizontal error once the true height above the deck was below 0.2 m,
    /// until the touchdown (m).
    pub max_horizontal_error_below_0_2m_m: Option<f64>,
    /// Controller steps where the true state broke the safety region or the touchdown
    /// constraint (motors on).
    pub safety_violations: u64,
    /// Aborts (go-arounds).
    pub aborts: u64,
    /// Abort times (s).
    pub abort_times_s: Vec<f64>,
    /// Abort reasons.
    pub abort_reasons: Vec<String>,
    /// Landings initiated.
    pub landings_started: u64,
    /// Horizontal solver failures.
    pub horizontal_failures: u64,
    /// Vertical solver failures.
    pub vertical_failures: u64,
    /// Controller steps that flew the kept horizontal plan on after a failed or capped solve.
    pub horizontal_fallback_steps: u64,
    /// Controller steps that flew the kept vertical plan on after a failed or capped solve.
    pub vertical_fallback_steps: u64,
    /// Horizontal solves whose QP was infeasible with its hard rows on states and was solved
    /// with them relaxed (`relax_state_rows`).
    pub horizontal_relaxed_solves: u64,
    /// Vertical solves solved with the hard rows on states relaxed.
    pub vertical_relaxed_solves: u64,
    /// Longest horizontal solve (µs, wall clock of this machine).
    pub max_horizontal_solve_us: f64,
    /// Mean horizontal solve (µs).
    pub mean_horizontal_solve_us: f64,
    /// Median horizontal solve (µs).
    pub median_horizontal_solve_us: f64,
    /// 99th percentile of the horizontal solves (µs).
    pub p99_horizontal_solve_us: f64,
    /// Longest vertical solve (µs).
    pub max_vertical_solve_us: f64,
    /// Mean vertical solve (µs).
    pub mean_vertical_solve_us: f64,
    /// Median vertical solve (µs).
    pub median_vertical_solve_us: f64,
    /// 99th percentile of the vertical solves (µs).
    pub p99_vertical_solve_us: f64,
    /// Controller period, the solve budget (µs).
    pub step_budget_us: f64,
    /// Longest delay between a controller step and its commands taking effect (ms): the
    /// scenario's compute model (`compute:`).
    pub max_command_delay_ms: f64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Steps where the drone's estimate was unreliable.
    pub unreliable_steps: u64,
    /// Messages sent boat → drone / drone → boat.
    pub link_sent: [u64; 2],
    /// Messages lost boat → drone / drone → boat (drops and outages).
    pub link_lost: [u64; 2],
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Run {
    /// The log at the controller's rate.
    pub log: Vec<LogRow>,
    /// For each row of the log, the horizontal plan flown: the planned drone position relative
    /// to the boat (world axes, m) at stages 0 … N, as the controller holds it (zeros before
    /// the first successful solve; empty if not finite).
    pub plans: Vec<Vec<[f64; 2]>>,
    /// The summary.
    pub summary: Summary,
    /// The landing configuration used.
    pub config: LandingConfig,
}

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A component's configuration is invalid.
    #[error("invalid configuration: {0}")]
    Config(#[from] mpcgen_runtime::estimation::ConfigError),
    /// The controller refused its planners or configuration.
    #[error("controller: {0}")]
    Setup(#[from] mpcgen_runtime::landing::SetupError),
}

/// Runs `scenario` on the generated solvers.
pub fn run(scenario: &Scenario) -> Result<Run, RunError> {
    run_with(
        scenario,
        ShipLandingHorizontal::new(),
        ShipLandingVertical::new(),
    )
}

/// Runs `scenario` on the generated solvers and records every solve's inputs in `dir`
/// (`vertical.jsonl`, `horizontal.jsonl`; see [`crate::record`]). `dir` is created if
/// absent; existing recordings in it are never overwritten.
pub fn run_recording(scenario: &Scenario, dir: &std::path::Path) -> Result<Run, RecordError> {
    std::fs::create_dir_all(dir).map_err(|e| RecordError::Io(format!("{}: {e}", dir.display())))?;
    let mut horizontal = ShipLandingHorizontal::new();
    let mut vertical = ShipLandingVertical::new();
    let io = |e: std::io::Error| RecordError::Io(e.to_string());
    let h = horizontal
        .record_to(&dir.join("horizontal.jsonl"))
        .map_err(io)?;
    let v = vertical
        .record_to(&dir.join("vertical.jsonl"))
        .map_err(io)?;
    let run = run_with(scenario, horizontal, vertical)?;
    h.finish().map_err(io)?;
    v.finish().map_err(io)?;
    Ok(run)
}

/// Why a recorded run failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The run could not start.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A recording could not be written.
    #[error("recording: {0}")]
    Io(String),
}

/// The drone estimator's model: the numbers the solvers were compiled with.
fn compiled_drone_model() -> EstimatedDroneParams {
    use ship_landing::params as m;
    EstimatedDroneParams {
        g: m::G,
        k_phi: m::K_PHI,
        omega_phi: m::OMEGA_PHI,
        xi_phi: m::XI_PHI,
        k_theta: m::K_THETA,
        omega_theta: m::OMEGA_THETA,
        xi_theta: m::XI_THETA,
        k_psi: m::K_PSI,
        tau_psi: m::TAU_PSI,
        k_w: m::K_W,
        tau_w: m::TAU_W,
        drag: [m::D[0][0], m::D[1][1]],
    }
}

/// The boat estimator's model: the numbers the solvers were compiled with.
fn compiled_boat_model() -> EstimatedBoatParams {
    use ship_landing::params as m;
    EstimatedBoatParams {
        k_psi: m::K_B,
        tau_psi: m::TAU_B,
        drag: [m::D_B[0][0], m::D_B[1][1]],
    }
}

fn rel_in_boat_frame(t: &Truth) -> [f64; 2] {
    let r = t.relative_position();
    let psi = t.boat[mpcgen_runtime::sim::boat::idx::PSI];
    let (s, c) = psi.sin_cos();
    [c * r.x + s * r.y, -s * r.x + c * r.y]
}

/// The drone's true position, velocity and attitude, as the log holds them.
fn drone_columns(t: &Truth) -> [[f64; 3]; 3] {
    let x = &t.drone;
    [
        [x[didx::X], x[didx::Y], x[didx::Z]],
        [x[didx::VX], x[didx::VY], x[didx::W]],
        [x[didx::PHI], x[didx::THETA], x[didx::PSI]],
    ]
}

/// The log's code of the controller's event (0 for none).
fn event_code(event: Option<Event>) -> u8 {
    match event {
        None => 0,
        Some(Event::LandingStarted) => 1,
        Some(Event::Aborted(_)) => 2,
        Some(Event::Retry) => 3,
        Some(Event::MotorsCut) => 4,
    }
}

/// Runs `scenario` with the given planners: the closed loop of the module's documentation, one
/// named step after the other.
pub fn run_with<H: HorizontalPlanner, V: VerticalPlanner>(
    scenario: &Scenario,
    horizontal: H,
    vertical: V,
) -> Result<Run, RunError> {
    let mut cl = ClosedLoop::new(scenario, horizontal, vertical)?;
    for k in 1..=cl.total_steps {
        cl.act_on_finished_computations();
        let truth = cl.step_world();
        cl.sense(&truth);
        cl.deliver_messages(truth.t);
        cl.estimate(truth.t);
        cl.boat_follows_plan_or_mission(truth.t);
        if k % cl.steps_per_control != 0 {
            continue;
        }
        let out = cl.plan(&truth);
        let new_cmd = cl.act(&truth, &out);
        let violation = cl.judge(&truth);
        cl.log(&truth, &out, new_cmd, violation);
        if cl.finished(&truth) {
            break;
        }
    }
    Ok(cl.finish())
}

/// Everything one run holds: the world, both vehicles' sensors, estimators and links, the
/// drone's controller and the boat's agent, what is in flight between them, and the tallies.
struct ClosedLoop<'s, H: HorizontalPlanner, V: VerticalPlanner> {
    scenario: &'s Scenario,
    wall: std::time::Instant,
    config: LandingConfig,
    controller: LandingController<H, V>,
    dt_c: f64,
    steps_per_control: u64,
    total_steps: u64,
    world: World,
    drag: Vector2<f64>,
    drone_sensors: DroneSensors,
    boat_sensors: BoatSensors,
    /// The drone's marker camera and UWB tag.
    relative: RelativeSensors,
    to_drone: Link<ToDrone>,
    to_boat: Link<ToBoat>,
    est_drone: CooperativeEstimator,
    est_boat: CooperativeEstimator,
    refit_every: f64,
    refit_every_locked: f64,
    /// The relative lock's timeout: while the newest deck fix is younger, the drone refits
    /// the heave at `refit_every_locked`.
    lock_timeout: f64,
    next_refit: f64,
    last_refit: f64,
    mission: BoatMission,
    boat_agent: BoatAgent,
    deck_buf: Vec<DeckPoint>,
    /// The drone's command in effect.
    drone_cmd: DroneCommand,
    /// The boat's command in effect.
    boat_cmd: BoatCommand,
    boat_source: BoatCommandSource,
    /// What the drone believes the boat applies (the plan's inputs).
    planned_boat: BoatSetpoint,
    /// What the boat believes the drone applies (the set-points it was sent).
    boat_known_drone: DroneSetpoint,
    /// Commands computed but not yet in effect (the compute model), in computation order.
    pending: std::collections::VecDeque<Pending>,
    last_apply: f64,
    log: Vec<LogRow>,
    plans: Vec<Vec<[f64; 2]>>,
    summary: Summary,
    /// Every solve's time (µs): horizontal, vertical.
    solve_times: [Vec<f64>; 2],
    below_02: bool,
    touchdown_seen_at: Option<f64>,
    /// Whether the drone was on the deck / in the water before this step.
    landed: bool,
    crashed: bool,
}

/// The run's sensors, each seeded from the scenario's seed, and the boat's and the deck's
/// sensor settings the estimators are built for.
struct Sensors {
    relative: RelativeSensors,
    drone: DroneSensors,
    boat: BoatSensors,
    boat_config: BoatSensorConfig,
    deck_config: DeckSensorConfig,
}

impl Sensors {
    /// The scenario's relative sensing, the drone's sensors, and the boat's GNSS (RTK or
    /// standard) with the deck as the boat senses it.
    fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let seed = scenario.seed;
        let relative = RelativeSensors::new(&scenario.sensing, seed)?;
        let boat_config = BoatSensorConfig {
            relative_rate_hz: relative.rate_hz(),
            ..match scenario.boat.gnss {
                Gnss::Rtk => BoatSensorConfig::rtk(),
                Gnss::Standard => BoatSensorConfig::default(),
            }
        };
        let drone = DroneSensors::new(
            DroneSensorConfig::default(),
            derive_seed(seed, streams::DRONE_SENSORS),
        )?;
        // the deck as the boat senses it: heights from its GNSS, the deck accelerometer at 20 Hz
        let deck_config = DeckSensorConfig::from_boat_gnss(&boat_config);
        let boat = BoatSensors::new(
            boat_config,
            deck_config,
            derive_seed(seed, streams::BOAT_SENSORS),
        )?;
        Ok(Self {
            relative,
            drone,
            boat,
            boat_config,
            deck_config,
        })
    }
}

/// The radio link both ways (boat to drone, drone to boat), each seeded from the scenario's
/// seed.
fn links(scenario: &Scenario) -> Result<(Link<ToDrone>, Link<ToBoat>), RunError> {
    let seed = scenario.seed;
    let link_cfg = link_config(scenario);
    let to_drone = Link::new(
        link_cfg.clone(),
        derive_seed(seed, streams::LINK_BOAT_TO_DRONE),
    )?;
    let to_boat = Link::new(link_cfg, derive_seed(seed, streams::LINK_DRONE_TO_BOAT))?;
    Ok((to_drone, to_boat))
}

/// The estimators' settings: the compiled drone and boat models with their noise, and the
/// heave filter tuned to the deck sensors.
fn estimator_config(
    boat_sensor_cfg: &BoatSensorConfig,
    deck_sensor_cfg: &DeckSensorConfig,
) -> Result<EstimatorConfig, RunError> {
    Ok(EstimatorConfig {
        drone_model: DroneModel::new(
            compiled_drone_model(),
            DroneProcessNoise::for_uncertain_vertical_loop(),
            DroneSensorConfig::default(),
        )?,
        boat_model: BoatModel::new(compiled_boat_model(), Default::default(), *boat_sensor_cfg)?,
        heave: HeaveConfig {
            sigma_height: deck_sensor_cfg.sigma_height,
            sigma_accel: deck_sensor_cfg.sigma_accel,
            ..HeaveConfig::default()
        },
        ..EstimatorConfig::default()
    })
}

impl<'s, H: HorizontalPlanner, V: VerticalPlanner> ClosedLoop<'s, H, V> {
    /// Sets up the run: the world, the sensors, the link, the estimators, the controller and
    /// the boat's agent, all seeded from the scenario's seed.
    fn new(scenario: &'s Scenario, horizontal: H, vertical: V) -> Result<Self, RunError> {
        let wall = std::time::Instant::now();
        let config = scenario.landing_config();
        let controller = LandingController::new(config, horizontal, vertical)?;
        let (n_v, dt_c) = controller.grid();
        let world = build_world(scenario)?;
        let drag = world.config().drone.drag;
        let sensors = Sensors::new(scenario)?;
        let (to_drone, to_boat) = links(scenario)?;
        let est_cfg = estimator_config(&sensors.boat_config, &sensors.deck_config)?;
        let refit_every = est_cfg.heave.refit_interval_s;
        let (est_drone, est_boat) = build_estimators(est_cfg, world.truth())?;
        let mission = BoatMission {
            speed: scenario.mission_speed(),
            heading: scenario.mission_heading(),
        };
        let boat_agent = BoatAgent::new(BoatAgentConfig {
            mission,
            drag: world.config().boat.drag.x,
            limits: config.limits,
            ..BoatAgentConfig::default()
        });
        let steps_per_control = (dt_c * world.config().rate_hz).round() as u64;
        let total_steps = (scenario.duration_s * world.config().rate_hz).round() as u64;
        let deck_point = DeckPoint {
            t: 0.0,
            height: 0.0,
            vertical_velocity: 0.0,
        };
        Ok(Self {
            scenario,
            wall,
            config,
            controller,
            dt_c,
            steps_per_control,
            total_steps,
            world,
            drag,
            drone_sensors: sensors.drone,
            boat_sensors: sensors.boat,
            relative: sensors.relative,
            to_drone,
            to_boat,
            est_drone,
            est_boat,
            refit_every,
            refit_every_locked: est_cfg.heave.fix_refit_interval_s,
            lock_timeout: config.relative_lock_timeout_s,
            next_refit: refit_every,
            last_refit: f64::NEG_INFINITY,
            mission,
            boat_agent,
            deck_buf: vec![deck_point; n_v + 1],
            drone_cmd: DroneCommand::HOVER,
            boat_cmd: BoatCommand::default(),
            boat_source: BoatCommandSource::Mission,
            planned_boat: BoatSetpoint::default(),
            boat_known_drone: DroneSetpoint::default(),
            pending: std::collections::VecDeque::new(),
            last_apply: f64::NEG_INFINITY,
            log: Vec::with_capacity((total_steps / steps_per_control + 2) as usize),
            plans: Vec::with_capacity((total_steps / steps_per_control + 2) as usize),
            summary: empty_summary(scenario, dt_c),
            solve_times: [Vec::new(), Vec::new()],
            below_02: false,
            touchdown_seen_at: None,
            landed: false,
            crashed: false,
        })
    }

    /// Act: the commands whose computation has finished take effect (the drone's at once, the
    /// boat's plan is sent over the link).
    fn act_on_finished_computations(&mut self) {
        let now = self.world.time();
        while let Some(p) = self.pending.front().copied() {
            if p.apply_at > now + 1e-9 {
                break;
            }
            self.pending.pop_front();
            self.drone_cmd = p.drone_cmd;
            if let Some(b) = p.boat {
                self.planned_boat = b;
                self.to_boat.send(
                    now,
                    ToBoat::Plan {
                        sent_at: p.computed_at,
                        boat: b,
                        drone: p.drone,
                    },
                );
            }
        }
    }

    /// Step the world: 5 ms with the commands in effect.
    fn step_world(&mut self) -> Truth {
        let truth = *self.world.step(&self.drone_cmd, &self.boat_cmd);
        self.landed = matches!(truth.drone_mode, DroneMode::Landed { .. });
        self.crashed = matches!(truth.drone_mode, DroneMode::Crashed { .. });
        truth
    }

    /// Sense: each vehicle's sensors go to its own estimator and over the link to the other's.
    fn sense(&mut self, truth: &Truth) {
        let t = truth.t;
        if !self.landed && !self.crashed {
            for m in self.drone_sensors.sample_truth(truth).iter() {
                let _ = self.est_drone.push_drone(m);
                self.to_boat.send(t, ToBoat::Drone(m));
            }
            self.relative
                .sense(truth, &mut self.est_drone, self.config.nominal_deck_height);
        }
        let b = self.boat_sensors.sample_truth(truth);
        for m in b.iter() {
            let _ = self.est_boat.push_boat(m);
            self.to_drone.send(t, ToDrone::Boat(m));
        }
        if let Some(h) = b.heave {
            let _ = self.est_boat.push_heave(h);
            self.to_drone.send(t, ToDrone::Heave(h));
        }
    }

    /// The link delivers what has arrived: measurements, and the plan to the boat.
    fn deliver_messages(&mut self, t: f64) {
        while let Some(d) = self.to_drone.poll(t) {
            match d.payload {
                ToDrone::Boat(m) => {
                    let _ = self.est_drone.push_boat(m);
                }
                ToDrone::Heave(h) => {
                    let _ = self.est_drone.push_heave(h);
                }
            }
        }
        while let Some(d) = self.to_boat.poll(t) {
            match d.payload {
                ToBoat::Drone(m) => {
                    let _ = self.est_boat.push_drone(m);
                }
                ToBoat::Plan {
                    sent_at,
                    boat,
                    drone,
                } => {
                    self.boat_agent.receive(sent_at, boat);
                    self.boat_known_drone = drone;
                }
            }
        }
    }

    /// Estimate: both estimators predict to `t` with the commands each vehicle knows; the
    /// drone refits the heave at its configured interval, or at the shorter one for deck fixes
    /// while the relative sensor is locked.
    fn estimate(&mut self, t: f64) {
        let c = &self.drone_cmd;
        let u_drone = SVector::<f64, DRONE_NU>::new(c.phi, c.theta, c.psi_rate, c.w);
        let p = &self.planned_boat;
        let u_planned = SVector::<f64, BOAT_NU>::new(p.thrust, p.yaw_rate);
        let _ = self.est_drone.predict_to(t, &u_drone, &u_planned);
        let k = &self.boat_known_drone;
        let u_boat_known = SVector::<f64, DRONE_NU>::new(k.roll, k.pitch, k.yaw_rate, k.w);
        let u_boat = SVector::<f64, BOAT_NU>::new(self.boat_cmd.thrust, self.boat_cmd.yaw_rate);
        let _ = self.est_boat.predict_to(t, &u_boat_known, &u_boat);
        let locked = self.est_drone.relative_fix_age() <= self.lock_timeout;
        let on_grid = t >= self.next_refit;
        let for_fixes = locked && t >= self.last_refit + self.refit_every_locked - 1e-9;
        if on_grid || for_fixes {
            let _ = self.est_drone.update_heave();
            self.last_refit = t;
            while self.next_refit <= t {
                self.next_refit += self.refit_every;
            }
        }
    }

    /// The boat's agent: the plan's inputs while fresh, else the mission.
    fn boat_follows_plan_or_mission(&mut self, t: f64) {
        let own = self.est_boat.boat().state();
        let (cmd, src) = self.boat_agent.command(
            t,
            [own[boat_idx::VX], own[boat_idx::VY]],
            own[boat_idx::PSI],
        );
        self.boat_cmd = BoatCommand {
            thrust: cmd.thrust,
            yaw_rate: cmd.yaw_rate,
        };
        self.boat_source = src;
    }

    /// Plan: the drone's controller runs Algorithm 1 on its own estimate and the predicted
    /// deck (after the touchdown it only reports the motors cut).
    fn plan(&mut self, truth: &Truth) -> ControlOutput {
        let t = truth.t;
        let deck_ok = self
            .est_drone
            .predict_deck(t, self.dt_c, &mut self.deck_buf)
            .is_ok();
        let obs = Observation::from_estimator(
            &self.est_drone,
            if deck_ok { Some(&self.deck_buf) } else { None },
            self.mission,
        );
        let out = self.controller.step(&obs);
        if self.landed || self.crashed {
            ControlOutput {
                phase: Phase::MotorsCut,
                cut_motors: true,
                ..out
            }
        } else {
            out
        }
    }

    /// Act on the plan: cut the motors at once, queue the commands for when their computation
    /// is over (the compute model), tally the solves and aborts. Returns the new drone command.
    fn act(&mut self, truth: &Truth, out: &ControlOutput) -> DroneCommand {
        let t = truth.t;
        let s = &mut self.summary;
        if out.cut_motors && self.world.drone_mode() == DroneMode::Flying {
            self.world.cut_motors();
            s.motor_cut_time_s = Some(t);
            s.motor_cut_height_m = Some(truth.height_above_deck());
            s.motor_cut_relative_vertical_velocity_mps = Some(truth.relative_vertical_velocity());
            s.motor_cut_velocity_limit_mps = Some(
                self.config
                    .touchdown
                    .min_velocity(truth.height_above_deck()),
            );
        }
        let new_cmd = DroneCommand {
            phi: out.drone.roll,
            theta: out.drone.pitch,
            psi_rate: out.drone.yaw_rate,
            w: out.drone.w,
        };
        // one processor: a step's commands take effect after its computation, never before
        // those of the step before
        let delay = self
            .scenario
            .compute
            .delay_s(out.horizontal_us + out.vertical_us);
        s.max_command_delay_ms = s.max_command_delay_ms.max(delay * 1e3);
        let apply_at = (t + delay).max(self.last_apply);
        self.last_apply = apply_at;
        self.pending.push_back(Pending {
            apply_at,
            computed_at: t,
            drone_cmd: new_cmd,
            drone: out.drone,
            boat: out.boat,
        });
        if let Some(Event::Aborted(r)) = out.event {
            s.abort_times_s.push(t);
            s.abort_reasons.push(format!("{r:?}"));
        }
        use mpcgen_runtime::landing::SolveOutcome;
        if !matches!(out.horizontal, SolveOutcome::Skipped) {
            self.solve_times[0].push(out.horizontal_us);
            s.max_horizontal_solve_us = s.max_horizontal_solve_us.max(out.horizontal_us);
        }
        if !matches!(out.vertical, SolveOutcome::Skipped) {
            self.solve_times[1].push(out.vertical_us);
            s.max_vertical_solve_us = s.max_vertical_solve_us.max(out.vertical_us);
        }
        new_cmd
    }

    /// The true state against the constraints (flying with the motors on): whether this step
    /// is a safety violation; also the horizontal error once below 0.2 m.
    fn judge(&mut self, truth: &Truth) -> bool {
        let d = truth.horizontal_distance();
        let dh = truth.height_above_deck();
        let w_rel = truth.relative_vertical_velocity();
        let flying =
            truth.drone_mode == DroneMode::Flying && self.world.drone_mode() == DroneMode::Flying;
        let tol = &self.scenario.tolerance;
        let violation = flying
            && (!self.config.region.contains(d, dh, tol.height_m)
                || !self.config.touchdown.satisfied(dh, w_rel, tol.velocity_mps));
        self.summary.safety_violations += violation as u64;
        let (landed, crashed) = (self.landed, self.crashed);
        if dh < 0.2 && !landed && !crashed {
            self.below_02 = true;
        }
        if self.below_02 && !landed && !crashed {
            let m = self
                .summary
                .max_horizontal_error_below_0_2m_m
                .get_or_insert(0.0);
            *m = m.max(d);
        }
        violation
    }

    /// Log: one row at the controller's rate, and the plan the controller flies.
    fn log(&mut self, truth: &Truth, out: &ControlOutput, cmd: DroneCommand, violation: bool) {
        let row = self.row(truth, out, cmd, violation);
        if !row.reliable {
            self.summary.unreliable_steps += 1;
        }
        self.keep_plan();
        self.log.push(row);
    }

    /// Keeps the controller's planned relative positions (an empty plan if any is not finite).
    fn keep_plan(&mut self) {
        let plan = self.controller.planned_relative();
        let flown = plan.iter().all(|p| p.iter().all(|v| v.is_finite()));
        self.plans
            .push(if flown { plan.to_vec() } else { Vec::new() });
    }

    /// The log's row of this step: the truth, the estimates, the commands, the solves and the
    /// safety margins.
    fn row(&self, t: &Truth, out: &ControlOutput, cmd: DroneCommand, violation: bool) -> LogRow {
        let snap = self.est_drone.snapshot();
        let d = t.horizontal_distance();
        let dh = t.height_above_deck();
        let [drone, drone_velocity, attitude] = drone_columns(t);
        LogRow {
            t: t.t,
            phase: if self.landed { 4 } else { out.phase.code() },
            event: event_code(out.event),
            drone,
            drone_velocity,
            attitude,
            boat: [t.boat[0], t.boat[1]],
            boat_velocity: [t.boat[2], t.boat[3]],
            boat_heading: t.boat[4],
            deck: [t.deck.height, t.deck.vertical_velocity],
            rel_boat_frame: rel_in_boat_frame(t),
            distance: d,
            height_above_deck: dh,
            relative_vertical_velocity: t.relative_vertical_velocity(),
            est_distance: out.distance,
            est_height_above_deck: out.height_above_deck,
            est_relative_vertical_velocity: out.relative_vertical_velocity,
            est_wind: [snap.drone_wind.x, snap.drone_wind.y],
            true_wind: [t.wind.x * self.drag.x, t.wind.y * self.drag.y],
            boat_est_distance: self.est_boat.snapshot().relative_position.norm(),
            drone_cmd: [cmd.phi, cmd.theta, cmd.psi_rate, cmd.w],
            boat_cmd: [self.boat_cmd.thrust, self.boat_cmd.yaw_rate],
            boat_from_plan: self.boat_source == BoatCommandSource::Plan,
            inside_stages: out.inside_stages,
            back_off: out.back_off,
            fallback: [out.horizontal_fallback, out.vertical_fallback],
            relative_lock: out.relative_lock.code(),
            h_status: out.horizontal.code(),
            h_iterations: out.horizontal.iterations(),
            h_us: out.horizontal_us,
            v_status: out.vertical.code(),
            v_iterations: out.vertical.iterations(),
            v_us: out.vertical_us,
            reliable: snap.reliable,
            safety_min_height: self.config.region.min_height(d),
            touchdown_min_velocity: self.config.touchdown.min_velocity(dh),
            violation,
        }
    }

    /// Records the touchdown; whether the run is over (in the water, or the time after the
    /// touchdown has passed).
    fn finished(&mut self, truth: &Truth) -> bool {
        let t = truth.t;
        if let Some(td) = self.world.touchdown()
            && self.touchdown_seen_at.is_none()
        {
            self.touchdown_seen_at = Some(t);
            let s = &mut self.summary;
            s.touchdown_time_s = Some(td.t);
            s.touchdown_horizontal_error_m = Some(td.horizontal_error);
            s.touchdown_relative_vertical_velocity_mps = Some(td.relative_vertical_velocity);
            s.touchdown_on_platform = Some(td.on_platform);
            s.touchdown_deck_position_m = Some([td.deck_position.x, td.deck_position.y]);
            s.touchdown_motors_cut = Some(td.motors_cut);
            s.landed = td.on_platform;
        }
        if self.crashed {
            self.summary.crashed = true;
            return true;
        }
        self.touchdown_seen_at
            .is_some_and(|ts| t - ts >= self.scenario.after_touchdown_s)
    }

    /// The run: the log, the summary with the controller's and the link's counters.
    fn finish(mut self) -> Run {
        let c = self.controller.counters();
        let s = &mut self.summary;
        s.aborts = c.aborts;
        s.landings_started = c.landings_started;
        s.horizontal_failures = c.horizontal_failures;
        s.vertical_failures = c.vertical_failures;
        s.horizontal_fallback_steps = c.horizontal_fallback_steps;
        s.vertical_fallback_steps = c.vertical_fallback_steps;
        s.horizontal_relaxed_solves = c.horizontal_relaxed_solves;
        s.vertical_relaxed_solves = c.vertical_relaxed_solves;
        let [h, v] = &self.solve_times;
        (
            s.mean_horizontal_solve_us,
            s.median_horizontal_solve_us,
            s.p99_horizontal_solve_us,
        ) = solve_time_figures(h);
        (
            s.mean_vertical_solve_us,
            s.median_vertical_solve_us,
            s.p99_vertical_solve_us,
        ) = solve_time_figures(v);
        s.simulated_s = self.world.time();
        s.wall_s = self.wall.elapsed().as_secs_f64();
        let (a, b) = (self.to_drone.stats(), self.to_boat.stats());
        s.link_sent = [a.sent, b.sent];
        s.link_lost = [a.dropped + a.lost_to_outage, b.dropped + b.lost_to_outage];
        Run {
            log: self.log,
            plans: self.plans,
            summary: self.summary,
            config: self.config,
        }
    }
}

/// The simulated world of `scenario`: the vehicles' initial states and plants, wind, deck.
fn build_world(scenario: &Scenario) -> Result<World, RunError> {
    let sb = &scenario.boat;
    let sd = &scenario.drone;
    let mut drone0 = hover_state(sd.x, sd.y, sd.z, sd.heading_deg.to_radians());
    drone0[didx::VX] = sd.vx;
    drone0[didx::VY] = sd.vy;
    let deck = match &scenario.waves {
        Some(w) => w.deck_motion()?,
        None => DeckMotion::default(),
    };
    let sw = &scenario.wind;
    let wind = WindConfig {
        vertical_gust_sigma: sw.vertical_gust_sigma,
        ..WindConfig::steady(sw.speed, sw.towards_deg.to_radians())
            .with_gusts(sw.gust_sigma, sw.gust_time_constant_s)
    };
    Ok(World::new(WorldConfig {
        seed: scenario.seed,
        wind,
        deck,
        drone: scenario.plant.drone.params(),
        boat: scenario.plant.boat.params(BoatParams::default()),
        boat_initial: cruising_state(sb.x, sb.y, sb.heading_deg.to_radians(), sb.speed),
        drone_initial: drone0,
        ..WorldConfig::default()
    })?)
}

/// The link of `scenario` (both directions).
fn link_config(scenario: &Scenario) -> LinkConfig {
    let l = &scenario.link;
    LinkConfig {
        mean_latency_s: l.mean_latency_ms * 1e-3,
        latency_std_s: l.jitter_ms * 1e-3,
        drop_probability: l.drop_probability,
        outages: l
            .outages
            .iter()
            .map(|o| Outage {
                start: o.start_s,
                end: o.end_s,
            })
            .collect(),
        capacity: 1024,
        ..LinkConfig::default()
    }
}

/// The drone's and the boat's estimators, started from the truth `t0` with a few decimetres of
/// error.
fn build_estimators(
    est_cfg: EstimatorConfig,
    t0: &Truth,
) -> Result<(CooperativeEstimator, CooperativeEstimator), RunError> {
    let mut dx0 = SVector::<f64, DRONE_NX>::zeros();
    dx0.fixed_rows_mut::<12>(0).copy_from(&t0.drone);
    dx0[drone_idx::X] += 0.3;
    dx0[drone_idx::Y] -= 0.2;
    let mut dp0 = SVector::<f64, DRONE_NX>::from_element(0.05f64.powi(2));
    for i in 0..6 {
        dp0[i] = 0.5f64.powi(2);
    }
    for i in [drone_idx::AX, drone_idx::AY, drone_idx::AZ] {
        dp0[i] = 0.5f64.powi(2);
    }
    let mut bx0 = SVector::<f64, BOAT_NX>::zeros();
    bx0.fixed_rows_mut::<6>(0).copy_from(&t0.boat);
    bx0[boat_idx::X] += 0.5;
    let mut bp0 = SVector::<f64, BOAT_NX>::from_element(0.1f64.powi(2));
    for i in 0..4 {
        bp0[i] = 1.0;
    }
    let new_est = |role| {
        CooperativeEstimator::new(
            role,
            est_cfg,
            0.0,
            dx0,
            SMatrix::from_diagonal(&dp0),
            bx0,
            SMatrix::from_diagonal(&bp0),
        )
    };
    Ok((new_est(Role::OnDrone)?, new_est(Role::OnBoat)?))
}

/// The summary before the run.
fn empty_summary(scenario: &Scenario, dt_c: f64) -> Summary {
    Summary {
        scenario: scenario.name.clone(),
        seed: scenario.seed,
        landed: false,
        crashed: false,
        touchdown_time_s: None,
        touchdown_horizontal_error_m: None,
        touchdown_relative_vertical_velocity_mps: None,
        touchdown_on_platform: None,
        touchdown_deck_position_m: None,
        touchdown_motors_cut: None,
        motor_cut_time_s: None,
        motor_cut_height_m: None,
        motor_cut_relative_vertical_velocity_mps: None,
        motor_cut_velocity_limit_mps: None,
        max_horizontal_error_below_0_2m_m: None,
        safety_violations: 0,
        aborts: 0,
        abort_times_s: vec![],
        abort_reasons: vec![],
        landings_started: 0,
        horizontal_failures: 0,
        vertical_failures: 0,
        horizontal_fallback_steps: 0,
        vertical_fallback_steps: 0,
        max_horizontal_solve_us: 0.0,
        horizontal_relaxed_solves: 0,
        vertical_relaxed_solves: 0,
        mean_horizontal_solve_us: 0.0,
        median_horizontal_solve_us: 0.0,
        p99_horizontal_solve_us: 0.0,
        max_vertical_solve_us: 0.0,
        mean_vertical_solve_us: 0.0,
        median_vertical_solve_us: 0.0,
        p99_vertical_solve_us: 0.0,
        step_budget_us: dt_c * 1e6,
        max_command_delay_ms: 0.0,
        simulated_s: 0.0,
        wall_s: 0.0,
        unreliable_steps: 0,
        link_sent: [0; 2],
        link_lost: [0; 2],
    }
}

/// Mean, median and 99th percentile of solve times (µs; the campaigns' percentiles); zeros
/// without any.
fn solve_time_figures(times: &[f64]) -> (f64, f64, f64) {
    if times.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    let p = crate::campaign::stats::Percentiles::of(times.to_vec());
    (
        times.iter().sum::<f64>() / times.len() as f64,
        p.p50.unwrap_or(0.0),
        p.p99.unwrap_or(0.0),
    )
}
