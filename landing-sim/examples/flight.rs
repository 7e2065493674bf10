//! A minimal flight binary: the drone's side of the cooperative landing linked the way flight
//! software links it — the generated solvers (`ship-landing`), the runtime's estimator and
//! Algorithm 1 — in a fixed-rate loop: measurements in, commands out, timing statistics.
//!
//! The "hardware" here is the runtime's simulator standing in for the autopilot and the radio:
//! each 5 ms tick reads the IMU/GNSS/barometer and the boat's relayed messages; each 100 ms
//! cycle runs the controller and writes the set-points. With `--realtime` the loop sleeps to
//! hold the rate on the wall clock; by default it runs as fast as it can and reports how long
//! each cycle took against its 100 ms budget.
//!
//! `cargo run --release -p landing-sim --example flight -- [--cycles N] [--realtime]`

use std::time::{Duration, Instant};

use landing_sim::horizontal::ShipLandingHorizontal;
use landing_sim::vertical::ShipLandingVertical;
use mpcgen_runtime::estimation::sensors::{BoatMeasurement, BoatSensorConfig, DroneSensorConfig};
use mpcgen_runtime::estimation::{
    BOAT_NU, BOAT_NX, BoatModel, CooperativeEstimator, DRONE_NU, DRONE_NX, DeckPoint,
    EstimatorConfig, HeaveSample, Role,
};
use mpcgen_runtime::landing::{BoatMission, LandingConfig, LandingController, Observation};
use mpcgen_runtime::sim::boat::cruising_state;
use mpcgen_runtime::sim::drone::hover_state;
use mpcgen_runtime::sim::*;
use nalgebra::{SMatrix, SVector};

#[derive(Clone, Copy)]
enum Radio {
    Boat(BoatMeasurement),
    Heave(HeaveSample),
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let realtime = args.iter().any(|a| a == "--realtime");
    let cycles: usize = args
        .iter()
        .position(|a| a == "--cycles")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(150);

    // the vehicle and its environment (stand-ins for the drivers)
    let seed = 1;
    let mut world = World::new(WorldConfig {
        seed,
        boat_initial: cruising_state(0.0, 0.0, 0.0, 3.0),
        drone_initial: hover_state(-15.0, 3.0, 7.0, 0.0),
        ..WorldConfig::default()
    })?;
    let mut imu_gnss_baro = DroneSensors::new(
        DroneSensorConfig::default(),
        derive_seed(seed, streams::DRONE_SENSORS),
    )?;
    let mut boat_side = BoatSensors::new(
        BoatSensorConfig::rtk(),
        DeckSensorConfig::default(),
        derive_seed(seed, streams::BOAT_SENSORS),
    )?;
    let mut radio: Link<Radio> = Link::new(
        LinkConfig::default(),
        derive_seed(seed, streams::LINK_BOAT_TO_DRONE),
    )?;

    // the flight software: estimator, solvers, landing logic — all allocated here, once
    let cfg = EstimatorConfig {
        boat_model: BoatModel::new(
            Default::default(),
            Default::default(),
            BoatSensorConfig::rtk(),
        )?,
        ..EstimatorConfig::default()
    };
    let t0 = *world.truth();
    let mut dx0 = SVector::<f64, DRONE_NX>::zeros();
    dx0.fixed_rows_mut::<12>(0).copy_from(&t0.drone);
    let mut bx0 = SVector::<f64, BOAT_NX>::zeros();
    bx0.fixed_rows_mut::<6>(0).copy_from(&t0.boat);
    let mut est = CooperativeEstimator::new(
        Role::OnDrone,
        cfg,
        0.0,
        dx0,
        SMatrix::identity() * 0.25,
        bx0,
        SMatrix::identity() * 0.25,
    )?;
    let mut controller = LandingController::new(
        LandingConfig::default(),
        ShipLandingHorizontal::new(),
        ShipLandingVertical::new(),
    )?;
    let mission = BoatMission {
        speed: 3.0,
        heading: 0.0,
    };
    let (n, dt) = controller.grid();
    let mut deck = vec![
        DeckPoint {
            t: 0.0,
            height: 0.0,
            vertical_velocity: 0.0
        };
        n + 1
    ];
    let ticks_per_cycle = (dt * world.config().rate_hz).round() as usize;
    let mut cmd = DroneCommand::HOVER;
    let mut boat_cmd = BoatCommand::default();

    let mut times = Vec::with_capacity(cycles);
    let start = Instant::now();
    for cycle in 0..cycles {
        // 1. measurements in (the 5 ms driver ticks since the last cycle)
        for _ in 0..ticks_per_cycle {
            let truth = *world.step(&cmd, &boat_cmd);
            for m in imu_gnss_baro.sample_truth(&truth).iter() {
                let _ = est.push_drone(m);
            }
            let b = boat_side.sample_truth(&truth);
            for m in b.iter() {
                radio.send(truth.t, Radio::Boat(m));
            }
            if let Some(h) = b.heave {
                radio.send(truth.t, Radio::Heave(h));
            }
            while let Some(d) = radio.poll(truth.t) {
                match d.payload {
                    Radio::Boat(m) => {
                        let _ = est.push_boat(m);
                    }
                    Radio::Heave(h) => {
                        let _ = est.push_heave(h);
                    }
                }
            }
            let u = SVector::<f64, DRONE_NU>::new(cmd.phi, cmd.theta, cmd.psi_rate, cmd.w);
            let ub = SVector::<f64, BOAT_NU>::new(boat_cmd.thrust, boat_cmd.yaw_rate);
            let _ = est.predict_to(truth.t, &u, &ub);
        }
        // 2. the control cycle, timed
        let c0 = Instant::now();
        let t = world.time();
        if cycle % 10 == 0 {
            let _ = est.update_heave();
        }
        let have_deck = est.predict_deck(t, dt, &mut deck).is_ok();
        let obs = Observation::from_estimator(&est, have_deck.then_some(&deck[..]), mission);
        let out = controller.step(&obs);
        // 3. commands out
        if out.cut_motors {
            world.cut_motors();
        }
        cmd = DroneCommand {
            phi: out.drone.roll,
            theta: out.drone.pitch,
            psi_rate: out.drone.yaw_rate,
            w: out.drone.w,
        };
        if let Some(b) = out.boat {
            // would go to the boat over the radio; applied directly here
            boat_cmd = BoatCommand {
                thrust: b.thrust,
                yaw_rate: b.yaw_rate,
            };
        }
        let took = c0.elapsed();
        times.push(took);
        if let Some(e) = out.event {
            println!("t = {t:5.1} s: {e:?} ({:?})", out.phase);
        }
        if realtime {
            let next = start + Duration::from_secs_f64((cycle + 1) as f64 * dt);
            if let Some(wait) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        if world.touchdown().is_some() {
            break;
        }
    }

    // timing statistics
    let budget = Duration::from_secs_f64(dt);
    let mut us: Vec<f64> = times.iter().map(|d| d.as_secs_f64() * 1e6).collect();
    us.sort_by(f64::total_cmp);
    let mean = us.iter().sum::<f64>() / us.len().max(1) as f64;
    let pct = |p: f64| us[((us.len() as f64 - 1.0) * p).round() as usize];
    let overruns = times.iter().filter(|d| **d > budget).count();
    println!(
        "{} cycles at {:.0} Hz: compute mean {mean:.0} µs, median {:.0} µs, p99 {:.0} µs, max {:.0} \
         µs; budget {:.0} µs, overruns {overruns}",
        us.len(),
        1.0 / dt,
        pct(0.5),
        pct(0.99),
        us.last().copied().unwrap_or(0.0),
        budget.as_secs_f64() * 1e6,
    );
    match world.touchdown() {
        Some(td) => println!(
            "touchdown at {:.2} s, {:.3} m from the platform centre, {:.2} m/s relative",
            td.t, td.horizontal_error, td.relative_vertical_velocity
        ),
        None => println!("no touchdown within {cycles} cycles"),
    }
    Ok(())
}
