//! Relative sensing for the final approach (issue 16): the drone's downward camera sees the deck
//! marker, and the estimator on the drone turns each observation into a fix of the boat's
//! position that it fuses with the boat's own GNSS — here the real boat's 1 Hz, σ 0.5 m NMEA,
//! relayed over the 75 ms link — in time order.
//!
//! The drone hovers over the platform of a boat cruising at 3 m/s, held there by a simple
//! controller on the true state (estimation is what is tested). Against the same run without
//! the camera: the boat's position and the relative position become centimetre-accurate, the
//! filter stays consistent (NEES), outliers are gated, and after the marker is lost the
//! accuracy decays towards GNSS-only and comes back within seconds of reacquisition.

use std::collections::VecDeque;

use mpcgen_runtime::estimation::sensors::{BoatSensorConfig, DroneSensorConfig};
use mpcgen_runtime::estimation::{
    BOAT_NU, BOAT_NX, BoatMeasurement, CooperativeEstimator, DRONE_NU, DRONE_NX, EstimatorConfig,
    MarkerObservation, Role, boat_idx, drone_idx,
};
use mpcgen_runtime::sim::boat::{cruising_state, idx as bidx};
use mpcgen_runtime::sim::drone::{hover_state, idx as didx};
use mpcgen_runtime::sim::*;
use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

/// What one run measured, from 20 s on (after convergence).
struct Errors {
    /// Boat position error (m) per controller step.
    boat: Vec<f64>,
    /// Relative position error (m) per step.
    relative: Vec<f64>,
    /// NEES of the boat position per step (2 degrees of freedom).
    nees: Vec<f64>,
    /// Time of each step (s).
    t: Vec<f64>,
    /// Camera observations fused, and gated by the boat filter.
    fused: u64,
    gated: u64,
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Flies `duration` s; `camera` is `None` for the GNSS-only run; between `blind.0` and
/// `blind.1` seconds the drone holds 8 m to the side of the platform, the marker out of view.
fn fly(
    camera: Option<MarkerCameraConfig>,
    uwb: Option<UwbConfig>,
    blind: (f64, f64),
    seed: u64,
) -> Errors {
    let boat_sensor_cfg = BoatSensorConfig {
        relative_rate_hz: camera.map_or(0.0, |c| c.rate_hz) + uwb.map_or(0.0, |u| 4.0 * u.rate_hz),
        ..BoatSensorConfig::default()
    };
    let speed = 3.0;
    let cfg = WorldConfig {
        seed,
        boat_initial: cruising_state(0.0, 0.0, 0.0, speed),
        drone_initial: {
            let mut s = hover_state(0.0, 0.0, 5.0, 0.0);
            s[didx::VX] = speed;
            s
        },
        ..WorldConfig::default()
    };
    let mut world = World::new(cfg).unwrap();
    let mut drone_sensors = DroneSensors::new(DroneSensorConfig::default(), seed ^ 1).unwrap();
    let mut boat_sensors =
        BoatSensors::new(boat_sensor_cfg, DeckSensorConfig::default(), seed ^ 2).unwrap();
    let mut cam = camera.map(|c| MarkerCamera::new(c, seed ^ 3).unwrap());
    let mut tag = uwb.map(|u| UwbTag::new(u, seed ^ 5).unwrap());
    let mut link: Link<BoatMeasurement> = Link::new(LinkConfig::default(), seed ^ 4).unwrap();
    let t0 = *world.truth();
    let mut dx0 = SVector::<f64, DRONE_NX>::zeros();
    dx0.fixed_rows_mut::<12>(0).copy_from(&t0.drone);
    let dp0 = SVector::<f64, DRONE_NX>::from_element(0.1f64.powi(2));
    let mut bx0 = SVector::<f64, BOAT_NX>::zeros();
    bx0.fixed_rows_mut::<6>(0).copy_from(&t0.boat);
    bx0[boat_idx::X] += 0.8;
    let mut bp0 = SVector::<f64, BOAT_NX>::from_element(0.1f64.powi(2));
    for i in 0..4 {
        bp0[i] = 1.0;
    }
    let est_cfg = EstimatorConfig {
        boat_model: mpcgen_runtime::estimation::BoatModel::new(
            Default::default(),
            Default::default(),
            boat_sensor_cfg,
        )
        .unwrap(),
        ..EstimatorConfig::default()
    };
    let mut est = CooperativeEstimator::new(
        Role::OnDrone,
        est_cfg,
        0.0,
        dx0,
        SMatrix::from_diagonal(&dp0),
        bx0,
        SMatrix::from_diagonal(&bp0),
    )
    .unwrap();
    let mut pending: VecDeque<MarkerObservation> = VecDeque::new();
    let latency = camera.map_or(0.0, |c| c.latency_s);
    let mut out = Errors {
        boat: vec![],
        relative: vec![],
        nees: vec![],
        t: vec![],
        fused: 0,
        gated: 0,
    };
    let mut drone_cmd = DroneCommand::HOVER;
    let boat_cmd = BoatCommand {
        thrust: 0.1 * speed,
        yaw_rate: 0.0,
    };
    let gated_before = |e: &CooperativeEstimator| e.boat().counters().gated;
    for k in 1..=(60.0 * 200.0) as u64 {
        let truth = *world.step(&drone_cmd, &boat_cmd);
        let t = truth.t;
        for m in drone_sensors.sample_truth(&truth).iter() {
            est.push_drone(m).unwrap();
        }
        for m in boat_sensors.sample_truth(&truth).iter() {
            link.send(t, m);
        }
        while let Some(d) = link.poll(t) {
            est.push_boat(d.payload).unwrap();
        }
        if let Some(c) = cam.as_mut()
            && let Some(o) = c.sample_truth(&truth)
        {
            pending.push_back(o);
        }
        if let Some(r) = tag.as_mut().and_then(|tag| tag.sample_truth(&truth))
            && est.push_uwb(&r, 1.0).is_ok()
        {
            out.fused += 1;
        }
        while pending.front().is_some_and(|o| o.t + latency <= t) {
            let o = pending.pop_front().unwrap();
            if est.push_marker(&o).is_ok() {
                out.fused += 1;
            }
        }
        let u_d = SVector::<f64, DRONE_NU>::new(
            truth.drone_command.phi,
            truth.drone_command.theta,
            truth.drone_command.psi_rate,
            truth.drone_command.w,
        );
        let u_b = SVector::<f64, BOAT_NU>::new(boat_cmd.thrust, boat_cmd.yaw_rate);
        est.predict_to(t, &u_d, &u_b).unwrap();
        if k % 20 != 0 {
            continue;
        }
        // hold over the platform (or beside it while blind) on the true state
        let side = if t >= blind.0 && t < blind.1 {
            8.0
        } else {
            0.0
        };
        let e = truth.relative_position() - Vector2::new(0.0, side);
        let ev = truth.relative_velocity();
        drone_cmd = DroneCommand {
            theta: (-0.15 * e.x - 0.3 * ev.x + 0.0306).clamp(-0.3, 0.3),
            phi: (0.15 * e.y + 0.3 * ev.y).clamp(-0.3, 0.3),
            psi_rate: 0.0,
            w: 0.8 * (5.0 - truth.height_above_deck()),
        };
        if t < 20.0 {
            continue;
        }
        let c = est.snapshot();
        let boat_true = Vector2::new(truth.boat[bidx::X], truth.boat[bidx::Y]);
        let eb = c.boat_position - boat_true;
        let p: Matrix2<f64> = est
            .boat()
            .covariance()
            .fixed_view::<2, 2>(boat_idx::X, boat_idx::X)
            .into_owned();
        out.boat.push(eb.norm());
        out.relative
            .push((c.relative_position - truth.relative_position()).norm());
        out.nees.push(eb.dot(&(p.try_inverse().unwrap() * eb)));
        out.t.push(t);
    }
    out.gated = gated_before(&est);
    let _ = drone_idx::X;
    out
}

#[test]
fn the_marker_camera_makes_the_boat_estimate_centimetre_accurate_and_consistent() {
    let no_blind = (f64::INFINITY, f64::INFINITY);
    let gnss_only = fly(None, None, no_blind, 7);
    let with_camera = fly(Some(MarkerCameraConfig::default()), None, no_blind, 7);
    let (b0, r0) = (rms(&gnss_only.boat), rms(&gnss_only.relative));
    let (b1, r1) = (rms(&with_camera.boat), rms(&with_camera.relative));
    let inside = with_camera.nees.iter().filter(|n| **n <= 5.99).count() as f64
        / with_camera.nees.len() as f64;
    let mean_nees = with_camera.nees.iter().sum::<f64>() / with_camera.nees.len() as f64;
    println!(
        "boat RMS: GNSS only {b0:.3} m, with the camera {b1:.3} m; relative RMS {r0:.3} / \
         {r1:.3} m; NEES mean {mean_nees:.2}, {:.1} % within the 95 % bound; {} fused, {} gated",
        100.0 * inside,
        with_camera.fused,
        with_camera.gated
    );
    assert!(b0 > 0.15, "the GNSS-only run is the 0.5 m NMEA fix: {b0}");
    assert!(b1 < 0.05, "boat RMS with the camera {b1}");
    assert!(r1 < 0.05, "relative RMS with the camera {r1}");
    assert!(b1 < b0 / 4.0);
    // consistent: the 2-D NEES mostly inside its 95 % bound, its mean near 2
    assert!(inside > 0.85, "NEES inside the bound {inside}");
    assert!((1.0..3.5).contains(&mean_nees), "mean NEES {mean_nees}");
    // 1 % false detections 1.5 m off: gated, not fused into the estimate
    assert!(with_camera.gated > 0, "outliers gated");
    assert!(
        with_camera.fused > 1_000,
        "20 Hz for 60 s, a few frames lost"
    );
}

#[test]
fn losing_the_marker_decays_to_gnss_and_reacquiring_recovers_within_seconds() {
    let (lost, back) = (30.0, 42.0);
    let r = fly(Some(MarkerCameraConfig::default()), None, (lost, back), 8);
    let window = |a: f64, b: f64| -> Vec<f64> {
        r.t.iter()
            .zip(&r.boat)
            .filter(|(t, _)| **t >= a && **t < b)
            .map(|(_, e)| *e)
            .collect()
    };
    let before = rms(&window(20.0, lost));
    let blind = rms(&window(lost + 6.0, back));
    let after = rms(&window(back + 3.0, 60.0));
    println!("boat RMS: seen {before:.3} m, blind {blind:.3} m, reacquired {after:.3} m");
    assert!(before < 0.05, "{before}");
    assert!(blind > 2.0 * before, "blind {blind} against {before}");
    assert!(after < 0.05, "after reacquisition {after}");
}

/// UWB alone (four anchors on the stern deck, 10 Hz, σ 0.1 m, 2 % non-line-of-sight ranges 1 m
/// too long) also brings the boat estimate well below the NMEA fix, and keeps it consistent.
#[test]
fn uwb_ranges_to_the_deck_anchors_sharpen_the_boat_estimate() {
    let no_blind = (f64::INFINITY, f64::INFINITY);
    let gnss_only = fly(None, None, no_blind, 9);
    let with_uwb = fly(None, Some(UwbConfig::default()), no_blind, 9);
    let (b0, b1) = (rms(&gnss_only.boat), rms(&with_uwb.boat));
    let mean_nees = with_uwb.nees.iter().sum::<f64>() / with_uwb.nees.len() as f64;
    println!(
        "boat RMS: GNSS only {b0:.3} m, with UWB {b1:.3} m; NEES mean {mean_nees:.2}; {} ranges \
         fused, {} gated",
        with_uwb.fused, with_uwb.gated
    );
    assert!(b1 < b0 / 2.0, "UWB {b1} against GNSS only {b0}");
    assert!((0.5..4.0).contains(&mean_nees), "mean NEES {mean_nees}");
    assert!(with_uwb.gated > 0, "non-line-of-sight ranges gated");
}

#[test]
fn the_camera_sees_the_marker_only_in_view_with_noise_growing_with_range() {
    let cfg = WorldConfig {
        boat_initial: cruising_state(0.0, 0.0, 0.0, 0.0),
        drone_initial: hover_state(0.0, 0.0, 6.0, 0.0),
        ..WorldConfig::default()
    };
    let quiet = MarkerCameraConfig {
        dropout_probability: 0.0,
        outlier_probability: 0.0,
        ..MarkerCameraConfig::default()
    };
    let mut world = World::new(cfg).unwrap();
    let mut cam = MarkerCamera::new(quiet, 1).unwrap();
    let truth = *world.step(&DroneCommand::HOVER, &BoatCommand::default());
    let o = cam.sample_truth(&truth).expect("marker straight below");
    let exact = MarkerCamera::true_offset(&truth);
    assert!((exact.z - (truth.deck.height - truth.drone[didx::Z])).abs() < 1e-12);
    assert!((o.offset_body - exact).norm() < 5.0 * o.sigma);
    assert!((o.sigma - (0.01 + 0.01 * exact.norm())).abs() < 1e-12);
    // out of the field of view: 10 m to the side at 5 m above
    let mut s = hover_state(0.0, 10.0, 6.0, 0.0);
    world.reset_drone(s).unwrap();
    let mut cam = MarkerCamera::new(quiet, 1).unwrap();
    let truth = *world.step(&DroneCommand::HOVER, &BoatCommand::default());
    assert!(
        cam.sample_truth(&truth).is_none(),
        "outside the field of view"
    );
    // too tilted to see it
    s = hover_state(0.0, 0.0, 6.0, 0.0);
    s[didx::PHI] = 0.7;
    world.reset_drone(s).unwrap();
    let mut cam = MarkerCamera::new(quiet, 1).unwrap();
    let truth = *world.step(&DroneCommand::HOVER, &BoatCommand::default());
    assert!(
        cam.sample_truth(&truth).is_none(),
        "tilted past max_tilt_deg"
    );
}
