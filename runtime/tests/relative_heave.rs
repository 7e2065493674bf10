//! The marker camera's relative height in the deck-height estimate (issue 16): the boat has the
//! real 1 Hz, σ 0.5 m NMEA GNSS, so its deck heights are 1 Hz with σ 1 m, relayed with the deck
//! accelerometer over the 75 ms link. The drone hovers over the platform of a boat cruising at
//! 3 m/s on a 0.5 m, 8 s heave, held there by a simple controller on the true state (estimation
//! is what is tested). Each marker observation is also a deck height fix (the drone's altitude
//! plus the marker's height below it) with its own σ, fused into the heave fit with weight
//! `1/σ²`, gated against the fit's prediction.
//!
//! Against the same run without the camera: the height above the deck becomes
//! centimetre-accurate, stays consistent with the σ the landing controller backs off by (the
//! drone's altitude σ and the deck prediction's, combined), the false detections are gated, and
//! after the marker is lost the lock is lost and comes back at reacquisition.

use std::collections::VecDeque;

use mpcgen_runtime::estimation::sensors::{BoatSensorConfig, DroneSensorConfig};
use mpcgen_runtime::estimation::{
    BOAT_NU, BOAT_NX, BoatMeasurement, CooperativeEstimator, DRONE_NU, DRONE_NX, EstimatorConfig,
    HeaveConfig, HeaveSample, MarkerObservation, Role, boat_idx, drone_idx,
};
use mpcgen_runtime::sim::boat::cruising_state;
use mpcgen_runtime::sim::drone::{hover_state, idx as didx};
use mpcgen_runtime::sim::*;
use nalgebra::{SMatrix, SVector, Vector2};

/// χ²(1) 95 % quantile.
const CHI2_1_95: f64 = 3.841;

/// What one run measured, at each controller step from 30 s on (the heave fit has a few
/// periods by then).
#[derive(Default)]
struct Heights {
    /// Estimated minus true height above the deck (m).
    error: Vec<f64>,
    /// Its σ: the drone altitude's and the deck prediction's, combined (m).
    sigma: Vec<f64>,
    /// Time of each step (s).
    t: Vec<f64>,
    /// Age of the newest relative deck fix at each step (s).
    fix_age: Vec<f64>,
    /// Camera frames that were false detections (more than 0.5 m off the truth).
    outliers: u64,
    /// Deck height fixes the heave estimator gated.
    gated: u64,
    /// Deck height fixes in the fit at the end.
    fixes_used: usize,
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Flies 70 s with or without `camera`; between `blind.0` and `blind.1` seconds the drone
/// holds 8 m to the side of the platform, the marker out of view.
fn fly(camera: Option<MarkerCameraConfig>, blind: (f64, f64), seed: u64) -> Heights {
    let boat_sensor_cfg = BoatSensorConfig {
        relative_rate_hz: camera.map_or(0.0, |c| c.rate_hz),
        ..BoatSensorConfig::default()
    };
    let deck_cfg = DeckSensorConfig::from_boat_gnss(&boat_sensor_cfg);
    let speed = 3.0;
    let cfg = WorldConfig {
        seed,
        boat_initial: cruising_state(0.0, 0.0, 0.0, speed),
        drone_initial: {
            let mut s = hover_state(0.0, 0.0, 5.0, 0.0);
            s[didx::VX] = speed;
            s
        },
        deck: DeckMotion::heave_only(Waves::single(8.0, 0.5, 0.3).unwrap()),
        ..WorldConfig::default()
    };
    let mut world = World::new(cfg).unwrap();
    let mut drone_sensors = DroneSensors::new(DroneSensorConfig::default(), seed ^ 1).unwrap();
    let mut boat_sensors = BoatSensors::new(boat_sensor_cfg, deck_cfg, seed ^ 2).unwrap();
    let mut cam = camera.map(|c| MarkerCamera::new(c, seed ^ 3).unwrap());
    let mut link: Link<(Option<BoatMeasurement>, Option<HeaveSample>)> =
        Link::new(LinkConfig::default(), seed ^ 4).unwrap();
    let t0 = *world.truth();
    let mut dx0 = SVector::<f64, DRONE_NX>::zeros();
    dx0.fixed_rows_mut::<12>(0).copy_from(&t0.drone);
    let dp0 = SVector::<f64, DRONE_NX>::from_element(0.1f64.powi(2));
    let mut bx0 = SVector::<f64, BOAT_NX>::zeros();
    bx0.fixed_rows_mut::<6>(0).copy_from(&t0.boat);
    let bp0 = SVector::<f64, BOAT_NX>::from_element(0.5f64.powi(2));
    let est_cfg = EstimatorConfig {
        boat_model: mpcgen_runtime::estimation::BoatModel::new(
            Default::default(),
            Default::default(),
            boat_sensor_cfg,
        )
        .unwrap(),
        heave: HeaveConfig {
            sigma_height: deck_cfg.sigma_height,
            sigma_accel: deck_cfg.sigma_accel,
            ..HeaveConfig::default()
        },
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
    let mut out = Heights::default();
    let mut drone_cmd = DroneCommand::HOVER;
    let boat_cmd = BoatCommand {
        thrust: 0.1 * speed,
        yaw_rate: 0.0,
    };
    let mut deck = [mpcgen_runtime::estimation::DeckPoint::default(); 1];
    for k in 1..=(70.0 * 200.0) as u64 {
        let truth = *world.step(&drone_cmd, &boat_cmd);
        let t = truth.t;
        for m in drone_sensors.sample_truth(&truth).iter() {
            est.push_drone(m).unwrap();
        }
        let b = boat_sensors.sample_truth(&truth);
        for m in b.iter() {
            link.send(t, (Some(m), None));
        }
        if let Some(h) = b.heave {
            link.send(t, (None, Some(h)));
        }
        while let Some(d) = link.poll(t) {
            match d.payload {
                (Some(m), _) => est.push_boat(m).unwrap(),
                (None, Some(h)) => {
                    let _ = est.push_heave(h);
                }
                (None, None) => unreachable!(),
            }
        }
        if let Some(o) = cam.as_mut().and_then(|c| c.sample_truth(&truth)) {
            let off = (o.offset_body - MarkerCamera::true_offset(&truth)).norm();
            out.outliers += (off > 0.5) as u64;
            pending.push_back(o);
        }
        while pending.front().is_some_and(|o| o.t + latency <= t) {
            let o = pending.pop_front().unwrap();
            let _ = est.push_marker(&o);
        }
        let u_d = SVector::<f64, DRONE_NU>::new(
            truth.drone_command.phi,
            truth.drone_command.theta,
            truth.drone_command.psi_rate,
            truth.drone_command.w,
        );
        let u_b = SVector::<f64, BOAT_NU>::new(boat_cmd.thrust, boat_cmd.yaw_rate);
        est.predict_to(t, &u_d, &u_b).unwrap();
        if k % 200 == 0 {
            let _ = est.update_heave();
        }
        if k % 20 != 0 {
            continue;
        }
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
            w: 0.8 * (3.0 - truth.height_above_deck()),
        };
        if t < 30.0 || est.predict_deck(t, 0.1, &mut deck).is_err() {
            continue;
        }
        let dh = est.drone().state()[drone_idx::Z] - deck[0].height;
        let sz = est.drone().covariance()[(drone_idx::Z, drone_idx::Z)].sqrt();
        let sd = est.deck_sigma(&deck).unwrap()[0];
        out.error.push(dh - truth.height_above_deck());
        out.sigma.push(sz.hypot(sd));
        out.t.push(t);
        out.fix_age.push(est.relative_fix_age());
    }
    out.gated = est.heave().fixes_gated();
    out.fixes_used = est.heave().estimate().unwrap().fixes_used;
    let _ = boat_idx::X;
    out
}

/// Fraction of steps whose normalised squared error lies within the 95 % χ²(1) bound.
fn within_bound(h: &Heights) -> f64 {
    let inside = h
        .error
        .iter()
        .zip(&h.sigma)
        .filter(|(e, s)| (*e / *s).powi(2) <= CHI2_1_95)
        .count();
    inside as f64 / h.error.len() as f64
}

#[test]
fn camera_heights_make_the_height_above_the_deck_centimetre_accurate_and_consistent() {
    let never = (f64::INFINITY, f64::INFINITY);
    let gnss = fly(None, never, 11);
    let cam = fly(Some(MarkerCameraConfig::default()), never, 11);
    let (r0, r1) = (rms(&gnss.error), rms(&cam.error));
    let nees = |h: &Heights| {
        h.error
            .iter()
            .zip(&h.sigma)
            .map(|(e, s)| (e / s).powi(2))
            .sum::<f64>()
            / h.error.len() as f64
    };
    println!(
        "height above the deck RMS: GNSS only {r0:.3} m, with the camera {r1:.3} m; \
         NEES mean {:.2} ({:.0} % within the 95 % bound); {} fixes in the fit",
        nees(&cam),
        100.0 * within_bound(&cam),
        cam.fixes_used
    );
    assert!(
        r0 > 0.05,
        "GNSS only: {r0} m (the comparison must be able to fail)"
    );
    assert!(r1 < 0.03, "with the camera: {r1} m");
    assert!(r1 < 0.25 * r0, "{r1} against {r0}");
    // consistent with the σ the controller backs off by
    let mean = nees(&cam);
    assert!(mean > 0.2 && mean < 2.0, "NEES mean {mean}");
    assert!(within_bound(&cam) >= 0.9, "{}", within_bound(&cam));
    assert!(cam.fixes_used > 100, "{}", cam.fixes_used);
    assert!(cam.fix_age.iter().all(|&a| a < 0.5), "locked throughout");
    assert!(gnss.fix_age.iter().all(|a| a.is_infinite()), "never locked");
}

#[test]
fn false_detections_are_gated_out_of_the_deck_height() {
    let never = (f64::INFINITY, f64::INFINITY);
    let noisy = MarkerCameraConfig {
        outlier_probability: 0.05,
        ..MarkerCameraConfig::default()
    };
    let cam = fly(Some(noisy), never, 12);
    let r = rms(&cam.error);
    println!(
        "{} false detections, {} deck fixes gated; height RMS {r:.3} m",
        cam.outliers, cam.gated
    );
    assert!(cam.outliers > 50, "{}", cam.outliers);
    // every false detection is 1.5 m off: all gated once an estimate exists, and little else
    assert!(
        cam.gated as f64 >= 0.9 * cam.outliers as f64,
        "{} of {}",
        cam.gated,
        cam.outliers
    );
    assert!(
        (cam.gated as f64) < 1.2 * cam.outliers as f64 + 10.0,
        "{} gated, {} outliers",
        cam.gated,
        cam.outliers
    );
    assert!(r < 0.03, "height RMS {r} m");
}

#[test]
fn the_lock_is_lost_with_the_marker_and_the_height_recovers_after_reacquisition() {
    let cam = fly(Some(MarkerCameraConfig::default()), (40.0, 52.0), 13);
    let at = |t0: f64, t1: f64| -> Vec<usize> {
        (0..cam.t.len())
            .filter(|&i| cam.t[i] >= t0 && cam.t[i] < t1)
            .collect()
    };
    // blind: the lock is lost once the marker has left the view, and stays lost
    let lost = at(40.0, 52.0)
        .into_iter()
        .find(|&i| cam.fix_age[i] > 0.5)
        .map(|i| cam.t[i]);
    println!("lost at {lost:?} s");
    let lost = lost.expect("lock lost");
    assert!(lost < 43.0, "lost at {lost} s");
    assert!(at(lost, 52.0).iter().all(|&i| cam.fix_age[i] > 0.5));
    // back over the platform: locked again, and centimetres
    let relock = at(52.0, 70.0)
        .into_iter()
        .find(|&i| cam.fix_age[i] < 0.5)
        .map(|i| cam.t[i]);
    println!("locked again at {relock:?} s");
    let relock = relock.expect("locked again");
    assert!(relock < 56.0, "locked again at {relock} s");
    assert!(at(relock, 70.0).iter().all(|&i| cam.fix_age[i] < 0.5));
    let before: Vec<f64> = at(30.0, 40.0).iter().map(|&i| cam.error[i]).collect();
    let after: Vec<f64> = at(55.0, 70.0).iter().map(|&i| cam.error[i]).collect();
    println!(
        "height RMS before the loss {:.3} m, after reacquisition {:.3} m",
        rms(&before),
        rms(&after)
    );
    assert!(rms(&after) < 0.03, "{}", rms(&after));
}

/// Late deck fixes (arriving out of order, as over a link or after image processing) are
/// inserted where their timestamps belong: the fit is bit-identical to in-order delivery, and
/// different from the fit without them (so the comparison can fail).
#[test]
fn late_deck_fixes_give_the_fit_of_in_order_fixes() {
    use mpcgen_runtime::estimation::{DeckHeightFix, HeaveEstimator};
    let cfg = HeaveConfig {
        sigma_height: 1.0,
        ..HeaveConfig::default()
    };
    let deck = |t: f64| 1.0 + 0.5 * (std::f64::consts::TAU * t / 8.0 + 0.3).sin();
    let accel = |t: f64| {
        let w = std::f64::consts::TAU / 8.0;
        -w * w * 0.5 * (w * t + 0.3).sin()
    };
    // deterministic noise in [-1, 1]
    let noise = |k: u64| ((k.wrapping_mul(2_654_435_761) % 1000) as f64 / 500.0) - 1.0;
    let boat_samples = |e: &mut HeaveEstimator| {
        for k in 0..800u64 {
            let t = k as f64 * 0.05;
            let height = if k % 20 == 0 {
                deck(t) + 0.8 * noise(k)
            } else {
                f64::NAN
            };
            e.push(HeaveSample {
                t,
                height,
                vertical_accel: accel(t) + 0.05 * noise(k + 7),
            })
            .unwrap();
        }
        e.update().unwrap();
    };
    let fixes: Vec<DeckHeightFix> = (0..200u64)
        .map(|k| {
            let t = 30.0 + k as f64 * 0.05 + 0.013;
            DeckHeightFix {
                t,
                height: deck(t) + 0.02 * noise(k + 99),
                sigma: 0.02,
            }
        })
        .collect();
    let mut in_order = HeaveEstimator::new(cfg).unwrap();
    let mut late = HeaveEstimator::new(cfg).unwrap();
    let mut without = HeaveEstimator::new(cfg).unwrap();
    for e in [&mut in_order, &mut late, &mut without] {
        boat_samples(e);
    }
    for f in &fixes {
        in_order.push_fix(*f).unwrap();
    }
    // in blocks of four, newest first: up to 150 ms late
    for block in fixes.chunks(4) {
        for f in block.iter().rev() {
            late.push_fix(*f).unwrap();
        }
    }
    let (a, b, c) = (
        *in_order.update().unwrap(),
        *late.update().unwrap(),
        *without.update().unwrap(),
    );
    assert_eq!(a, b);
    assert_eq!(a.fixes_used, 200);
    let truth = deck(40.0);
    let (ea, ec) = (
        (a.deck_at(40.0).height - truth).abs(),
        (c.deck_at(40.0).height - truth).abs(),
    );
    println!("deck height error now: with the fixes {ea:.4} m, without {ec:.4} m");
    assert!(ea < 0.02 && ea < 0.5 * ec, "{ea} against {ec}");
}
