//! The simulator's measurements feed the estimator directly: the drone's own sensors locally,
//! the boat's GNSS, IMU and heave samples over the simulated link (75 ms mean latency, jitter,
//! drops). The cooperative estimator on the drone tracks both vehicles, the wind (as the
//! external acceleration D·v_wind) and the deck heave.

use mpcgen_runtime::estimation::sensors::{BoatSensorConfig, DroneSensorConfig};
use mpcgen_runtime::estimation::{
    BOAT_NU, BOAT_NX, CooperativeEstimator, DRONE_NU, DRONE_NX, EstimatorConfig, HeaveSample, Role,
    boat_idx, drone_idx,
};
use mpcgen_runtime::sim::boat::{cruising_state, idx as bidx};
use mpcgen_runtime::sim::drone::{hover_state, idx as didx};
use mpcgen_runtime::sim::*;
use nalgebra::{SMatrix, SVector, Vector2};

/// What the boat sends to the drone.
#[derive(Debug, Clone, Copy)]
enum ToDrone {
    Boat(mpcgen_runtime::estimation::BoatMeasurement),
    Heave(HeaveSample),
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// The simulated world of the test: a 4 m/s northward wind with gusts, the paper's heave, the
/// boat cruising at 5 m/s and the drone 15 m behind it at 12 m.
fn world_in_the_wind(seed: u64) -> World {
    let cfg = WorldConfig {
        seed,
        wind: WindConfig {
            mean: Vector2::new(0.0, 4.0),
            ..WindConfig::default()
        }
        .with_gusts(0.5, 3.0),
        deck: DeckMotion::heave_only(Waves::paper_landing()),
        boat_initial: cruising_state(0.0, 0.0, 0.0, 5.0),
        drone_initial: {
            let mut s = hover_state(-15.0, 2.0, 12.0, 0.0);
            s[didx::VX] = 5.0;
            s
        },
        ..WorldConfig::default()
    };
    World::new(cfg).unwrap()
}

/// The estimator on the drone, started from the truth `t0` with errors of a few decimetres.
fn estimator_near(t0: &Truth) -> CooperativeEstimator {
    let mut dx0 = SVector::<f64, DRONE_NX>::zeros();
    dx0.fixed_rows_mut::<12>(0).copy_from(&t0.drone);
    dx0[drone_idx::X] += 0.5;
    dx0[drone_idx::VY] -= 0.3;
    let mut dp0 = SVector::<f64, DRONE_NX>::from_element(0.05f64.powi(2));
    for i in 0..6 {
        dp0[i] = 0.5f64.powi(2);
    }
    for i in [drone_idx::AX, drone_idx::AY, drone_idx::AZ] {
        dp0[i] = 0.5f64.powi(2);
    }
    let mut bx0 = SVector::<f64, BOAT_NX>::zeros();
    bx0.fixed_rows_mut::<6>(0).copy_from(&t0.boat);
    bx0[boat_idx::Y] += 1.0;
    let mut bp0 = SVector::<f64, BOAT_NX>::from_element(0.1f64.powi(2));
    for i in 0..4 {
        bp0[i] = 1.0;
    }
    CooperativeEstimator::new(
        Role::OnDrone,
        EstimatorConfig::default(),
        0.0,
        dx0,
        SMatrix::from_diagonal(&dp0),
        bx0,
        SMatrix::from_diagonal(&bp0),
    )
    .unwrap()
}

/// The commands at time `t_s`: slow manoeuvres of both vehicles, the drone leaning against
/// the northward wind.
fn manoeuvre(t_s: f64) -> (DroneCommand, BoatCommand) {
    (
        DroneCommand {
            phi: -0.04 + 0.05 * (0.4 * t_s).sin(),
            theta: 0.05 + 0.04 * (0.3 * t_s).cos(),
            psi_rate: 0.1 * (0.2 * t_s).sin(),
            w: 0.3 * (0.25 * t_s).sin(),
        },
        BoatCommand {
            thrust: 0.5 + 0.1 * (0.05 * t_s).sin(),
            yaw_rate: 0.03 * (0.07 * t_s).sin(),
        },
    )
}

/// The world, both vehicles' sensors and the boat → drone link.
struct Rig {
    world: World,
    drone_sensors: DroneSensors,
    boat_sensors: BoatSensors,
    link: Link<ToDrone>,
    /// Heave samples the estimator refused.
    heave_discarded: usize,
}

impl Rig {
    fn new(seed: u64) -> Self {
        Self {
            world: world_in_the_wind(seed),
            drone_sensors: DroneSensors::new(
                DroneSensorConfig::default(),
                derive_seed(seed, streams::DRONE_SENSORS),
            )
            .unwrap(),
            boat_sensors: BoatSensors::new(
                BoatSensorConfig::default(),
                DeckSensorConfig::default(),
                derive_seed(seed, streams::BOAT_SENSORS),
            )
            .unwrap(),
            link: Link::new(
                LinkConfig::default(),
                derive_seed(seed, streams::LINK_BOAT_TO_DRONE),
            )
            .unwrap(),
            heave_discarded: 0,
        }
    }

    /// One 5 ms step at time `t_s`: the world moves, the drone's measurements go to the
    /// estimator, the boat's over the link, and the estimator predicts to the new time.
    fn step(&mut self, t_s: f64, est: &mut CooperativeEstimator) -> Truth {
        let (drone_cmd, boat_cmd) = manoeuvre(t_s);
        let truth = *self.world.step(&drone_cmd, &boat_cmd);
        let t = truth.t;
        for m in self.drone_sensors.sample_truth(&truth).iter() {
            est.push_drone(m).expect("drone measurement accepted");
        }
        let b = self.boat_sensors.sample_truth(&truth);
        for m in b.iter() {
            self.link.send(t, ToDrone::Boat(m));
        }
        if let Some(h) = b.heave {
            self.link.send(t, ToDrone::Heave(h));
        }
        while let Some(d) = self.link.poll(t) {
            match d.payload {
                ToDrone::Boat(m) => est.push_boat(m).expect("relayed boat measurement accepted"),
                // a sample overtaken on the link is inserted where its time belongs
                ToDrone::Heave(h) => {
                    if est.push_heave(h).is_err() {
                        self.heave_discarded += 1;
                    }
                }
            }
        }
        let c = &truth.drone_command;
        let u_drone = SVector::<f64, DRONE_NU>::new(c.phi, c.theta, c.psi_rate, c.w);
        let u_boat =
            SVector::<f64, BOAT_NU>::new(truth.boat_command.thrust, truth.boat_command.yaw_rate);
        est.predict_to(t, &u_drone, &u_boat).expect("prediction");
        truth
    }
}

/// The estimate's errors against the truth, step by step, and the wind averaged over the
/// window.
#[derive(Default)]
struct Errors {
    drone: Vec<f64>,
    boat: Vec<f64>,
    relative: Vec<f64>,
    height_above_deck: Vec<f64>,
    wind_estimated: Vector2<f64>,
    wind_true: Vector2<f64>,
    steps: f64,
    unreliable_steps: usize,
}

impl Errors {
    /// Records the estimate of `est` against `truth` (an unreliable estimate is counted).
    fn record(&mut self, est: &CooperativeEstimator, truth: &Truth) {
        let Ok(c) = est.combined() else {
            self.unreliable_steps += 1;
            return;
        };
        let dp = c.drone_position - truth.drone_position();
        self.drone.push(dp.xy().norm());
        let bp = c.boat_position - Vector2::new(truth.boat[bidx::X], truth.boat[bidx::Y]);
        self.boat.push(bp.norm());
        self.relative
            .push((c.relative_position - truth.relative_position()).norm());
        if let Some(dh) = c.height_above_deck {
            self.height_above_deck.push(dh - truth.height_above_deck());
        }
        self.wind_estimated += c.drone_wind.xy();
        self.wind_true += truth.wind * 0.1; // D v_wind, D = 0.1 1/s
        self.steps += 1.0;
    }
}

#[test]
fn estimator_on_the_drone_tracks_the_simulated_world() {
    let seed = 2024;
    let mut rig = Rig::new(seed);
    let mut est = estimator_near(rig.world.truth());
    let mut errors = Errors::default();
    let duration = 90.0;
    let steps = (duration * 200.0) as u64;
    for k in 1..=steps {
        let truth = rig.step(k as f64 * 0.005, &mut est);
        if k % 200 == 0 && truth.t >= 10.0 {
            let _ = est.update_heave();
        }
        // after the convergence of the disturbance and heave estimates
        if truth.t >= 30.0 {
            errors.record(&est, &truth);
        }
    }
    let stats = rig.link.stats();
    let e = &errors;
    let (rd, rb, rr, rh) = (
        rms(&e.drone),
        rms(&e.boat),
        rms(&e.relative),
        rms(&e.height_above_deck),
    );
    let (wind_est, wind_true) = (e.wind_estimated / e.steps, e.wind_true / e.steps);
    let heave = *est.heave().estimate().expect("heave estimate");
    let comp = heave.components()[0];
    println!(
        "RMS errors 30–90 s: drone {rd:.3} m, boat {rb:.3} m, relative {rr:.3} m, height above \
         deck {rh:.3} m ({} samples); D·v_wind est {wind_est:?} true {wind_true:?}; heave \
         f {:.4} Hz A {:.3} m; link {stats:?}; heave samples refused {}; unreliable steps {}",
        e.height_above_deck.len(),
        comp.frequency_hz,
        comp.amplitude,
        rig.heave_discarded,
        e.unreliable_steps
    );
    assert_eq!(e.unreliable_steps, 0);
    assert_eq!(
        rig.heave_discarded, 0,
        "reordered heave samples are inserted, not dropped"
    );
    assert!(stats.dropped > 0 && stats.reordered > 0, "a realistic link");
    assert!(rd < 0.06, "drone horizontal RMS {rd}");
    assert!(rb < 0.5, "boat RMS {rb}");
    assert!(rr < 0.5, "relative RMS {rr}");
    assert!(e.height_above_deck.len() as f64 > 0.9 * e.drone.len() as f64);
    assert!(rh < 0.08, "height above deck RMS {rh}");
    assert!((wind_est - wind_true).norm() < 0.03, "wind");
    assert!((comp.frequency_hz - 0.1).abs() < 0.005);
    assert!((comp.amplitude - 0.8).abs() < 0.08);
}
