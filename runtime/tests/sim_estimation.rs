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

#[test]
fn estimator_on_the_drone_tracks_the_simulated_world() {
    let seed = 2024;
    let wind_mean = Vector2::new(0.0, 4.0);
    let cfg = WorldConfig {
        seed,
        wind: WindConfig {
            mean: wind_mean,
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
    let mut world = World::new(cfg).unwrap();
    let mut drone_sensors = DroneSensors::new(
        DroneSensorConfig::default(),
        derive_seed(seed, streams::DRONE_SENSORS),
    )
    .unwrap();
    let mut boat_sensors = BoatSensors::new(
        BoatSensorConfig::default(),
        DeckSensorConfig::default(),
        derive_seed(seed, streams::BOAT_SENSORS),
    )
    .unwrap();
    let mut link: Link<ToDrone> = Link::new(
        LinkConfig::default(),
        derive_seed(seed, streams::LINK_BOAT_TO_DRONE),
    )
    .unwrap();

    // initial estimates: the truth with errors of a few decimetres
    let t0 = *world.truth();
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
    let mut est = CooperativeEstimator::new(
        Role::OnDrone,
        EstimatorConfig::default(),
        0.0,
        dx0,
        SMatrix::from_diagonal(&dp0),
        bx0,
        SMatrix::from_diagonal(&bp0),
    )
    .unwrap();

    let (mut e_drone, mut e_boat, mut e_rel, mut e_dh) = (vec![], vec![], vec![], vec![]);
    let (mut wind_est, mut wind_true, mut n_window) = (Vector2::zeros(), Vector2::zeros(), 0.0);
    let mut unreliable_steps = 0;
    let mut heave_discarded = 0;
    let duration = 90.0;
    let steps = (duration * 200.0) as u64;
    for k in 1..=steps {
        let t_s = k as f64 * 0.005;
        let drone_cmd = DroneCommand {
            phi: -0.04 + 0.05 * (0.4 * t_s).sin(), // leans against the northward wind
            theta: 0.05 + 0.04 * (0.3 * t_s).cos(),
            psi_rate: 0.1 * (0.2 * t_s).sin(),
            w: 0.3 * (0.25 * t_s).sin(),
        };
        let boat_cmd = BoatCommand {
            thrust: 0.5 + 0.1 * (0.05 * t_s).sin(),
            yaw_rate: 0.03 * (0.07 * t_s).sin(),
        };
        let truth = *world.step(&drone_cmd, &boat_cmd);
        let t = truth.t;
        for m in drone_sensors.sample_truth(&truth).iter() {
            est.push_drone(m).expect("drone measurement accepted");
        }
        let b = boat_sensors.sample_truth(&truth);
        for m in b.iter() {
            link.send(t, ToDrone::Boat(m));
        }
        if let Some(h) = b.heave {
            link.send(t, ToDrone::Heave(h));
        }
        while let Some(d) = link.poll(t) {
            match d.payload {
                ToDrone::Boat(m) => est.push_boat(m).expect("relayed boat measurement accepted"),
                // a sample overtaken on the link is inserted where its time belongs
                ToDrone::Heave(h) => {
                    if est.push_heave(h).is_err() {
                        heave_discarded += 1;
                    }
                }
            }
        }
        let u_drone = SVector::<f64, DRONE_NU>::new(
            truth.drone_command.phi,
            truth.drone_command.theta,
            truth.drone_command.psi_rate,
            truth.drone_command.w,
        );
        let u_boat =
            SVector::<f64, BOAT_NU>::new(truth.boat_command.thrust, truth.boat_command.yaw_rate);
        est.predict_to(t, &u_drone, &u_boat).expect("prediction");
        if k % 200 == 0 && t >= 10.0 {
            let _ = est.update_heave();
        }
        if t < 30.0 {
            continue; // convergence of the disturbance and heave estimates
        }
        let Ok(c) = est.combined() else {
            unreliable_steps += 1;
            continue;
        };
        let dp = c.drone_position - truth.drone_position();
        e_drone.push(dp.xy().norm());
        let bp = c.boat_position - Vector2::new(truth.boat[bidx::X], truth.boat[bidx::Y]);
        e_boat.push(bp.norm());
        e_rel.push((c.relative_position - truth.relative_position()).norm());
        if let Some(dh) = c.height_above_deck {
            e_dh.push(dh - truth.height_above_deck());
        }
        wind_est += c.drone_wind.xy();
        wind_true += truth.wind * 0.1; // D v_wind, D = 0.1 1/s
        n_window += 1.0;
    }
    let stats = link.stats();
    let (rd, rb, rr, rh) = (rms(&e_drone), rms(&e_boat), rms(&e_rel), rms(&e_dh));
    let (wind_est, wind_true) = (wind_est / n_window, wind_true / n_window);
    let heave = *est.heave().estimate().expect("heave estimate");
    let comp = heave.components()[0];
    println!(
        "RMS errors 30–90 s: drone {rd:.3} m, boat {rb:.3} m, relative {rr:.3} m, height above \
         deck {rh:.3} m ({} samples); D·v_wind est {wind_est:?} true {wind_true:?}; heave \
         f {:.4} Hz A {:.3} m; link {stats:?}; heave samples refused {heave_discarded}; unreliable steps \
         {unreliable_steps}",
        e_dh.len(),
        comp.frequency_hz,
        comp.amplitude
    );
    assert_eq!(unreliable_steps, 0);
    assert_eq!(
        heave_discarded, 0,
        "reordered heave samples are inserted, not dropped"
    );
    assert!(stats.dropped > 0 && stats.reordered > 0, "a realistic link");
    assert!(rd < 0.06, "drone horizontal RMS {rd}");
    assert!(rb < 0.5, "boat RMS {rb}");
    assert!(rr < 0.5, "relative RMS {rr}");
    assert!(e_dh.len() as f64 > 0.9 * e_drone.len() as f64);
    assert!(rh < 0.08, "height above deck RMS {rh}");
    assert!((wind_est - wind_true).norm() < 0.03, "wind");
    assert!((comp.frequency_hz - 0.1).abs() < 0.005);
    assert!((comp.amplitude - 0.8).abs() < 0.08);
}
