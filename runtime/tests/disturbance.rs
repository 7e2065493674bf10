//! Offset-free MPC: the disturbance states (external acceleration on the drone, drift on the
//! boat) must follow steps and slow changes of the truth's disturbance.

mod common;

use common::*;
use mpcgen_runtime::estimation::*;
use nalgebra::{Vector2, Vector3};

fn drone_filter(model: DroneModel) -> DroneFilter {
    let cfg = FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    };
    VehicleFilter::new(model, cfg, 0.0, drone_x0(), drone_p0()).unwrap()
}

/// Time after `t_step` from which the error stays within `frac` of the step size until the end.
fn settling_time(times: &[f64], errors: &[f64], size: f64, frac: f64, t_step: f64) -> f64 {
    let mut last_bad = t_step;
    for (t, e) in times.iter().zip(errors) {
        if *t >= t_step && *e > frac * size {
            last_bad = *t;
        }
    }
    last_bad - t_step
}

/// Wind of 8 m/s from the north-west through the drag D = 0.1 1/s and an updraft-free step:
/// a_ext = (0.8, −0.5, 0) m/s² from t = 10 s. Bound: within 10 % of |a_ext| at most 6 s after
/// the step and from then on (60 s run).
#[test]
fn drone_wind_step_is_estimated_within_ten_percent() {
    let model = DroneModel::default();
    let step = Vector3::new(0.8, -0.5, 0.0);
    let wind = move |t: f64| if t >= 10.0 { step } else { Vector3::zeros() };
    let sc = simulate_drone(&DroneScenario {
        model,
        duration: 60.0,
        seed: 5,
        process_noise: true,
        disturbance: Some(&wind),
        x0: drone_x0(),
    });
    let mut f = drone_filter(model);
    let (mut ts, mut es) = (vec![], vec![]);
    run_on_time(&mut f, &sc, |st, f| {
        ts.push(st.t);
        es.push((DroneModel::disturbance(f.state()) - wind(st.t)).norm());
    });
    println!("counters {:?}", f.counters());
    let t_settle = settling_time(&ts, &es, step.norm(), 0.1, 10.0);
    let final_err = es.iter().rev().take(4000).fold(0.0f64, |a, b| a.max(*b));
    println!(
        "wind step {:.3} m/s²: within 10% after {t_settle:.2} s; max error over the last 20 s {final_err:.4} m/s² ({:.1}%)",
        step.norm(),
        100.0 * final_err / step.norm()
    );
    assert!(t_settle <= 6.0, "settling time {t_settle}");
}

/// A vertical disturbance step az = −0.3 m/s² (e.g. a downdraft) from t = 10 s: within 10 %
/// after at most 6 s.
#[test]
fn drone_vertical_disturbance_step_is_estimated() {
    let model = DroneModel::default();
    let step = Vector3::new(0.0, 0.0, -0.3);
    let wind = move |t: f64| if t >= 10.0 { step } else { Vector3::zeros() };
    let sc = simulate_drone(&DroneScenario {
        model,
        duration: 40.0,
        seed: 6,
        process_noise: true,
        disturbance: Some(&wind),
        x0: drone_x0(),
    });
    let mut f = drone_filter(model);
    let (mut ts, mut es) = (vec![], vec![]);
    run_on_time(&mut f, &sc, |st, f| {
        ts.push(st.t);
        es.push((DroneModel::disturbance(f.state()) - wind(st.t)).norm());
    });
    let t_settle = settling_time(&ts, &es, step.norm(), 0.1, 10.0);
    println!("vertical disturbance step 0.3 m/s²: within 10% after {t_settle:.2} s");
    assert!(t_settle <= 6.0, "settling time {t_settle}");
}

/// A slowly changing wind: ax ramps 0 → 1 m/s² over 40 s, ay oscillates with amplitude
/// 0.5 m/s² and period 60 s. Bound: after the first 5 s the error stays below 0.1 m/s²
/// (10 % of the peak).
#[test]
fn drone_wind_estimate_tracks_a_slow_change() {
    let model = DroneModel::default();
    let wind = |t: f64| {
        Vector3::new(
            (t / 40.0).min(1.0),
            0.5 * (std::f64::consts::TAU * t / 60.0).sin(),
            0.0,
        )
    };
    let sc = simulate_drone(&DroneScenario {
        model,
        duration: 60.0,
        seed: 7,
        process_noise: true,
        disturbance: Some(&wind),
        x0: drone_x0(),
    });
    let mut f = drone_filter(model);
    let mut worst = 0.0f64;
    run_on_time(&mut f, &sc, |st, f| {
        if st.t >= 5.0 {
            worst = worst.max((DroneModel::disturbance(f.state()) - wind(st.t)).norm());
        }
    });
    println!("slow wind change: max tracking error {worst:.4} m/s²");
    assert!(worst < 0.1, "tracking error {worst}");
}

/// Boat drift (current) step of (0.05, −0.03) m/s² at t = 20 s, real boat sensors (GNSS 1 Hz):
/// within 10 % of the step after at most 10 s.
#[test]
fn boat_drift_step_is_estimated_within_ten_percent() {
    let model = BoatModel::default();
    let step = Vector2::new(0.05, -0.03);
    let drift = move |t: f64| if t >= 20.0 { step } else { Vector2::zeros() };
    let sc = simulate_boat(&BoatScenario {
        model,
        duration: 80.0,
        seed: 8,
        process_noise: true,
        drift: Some(&drift),
        x0: boat_x0(),
    });
    let cfg = FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    };
    let mut f: BoatFilter = VehicleFilter::new(model, cfg, 0.0, boat_x0(), boat_p0()).unwrap();
    let (mut ts, mut es) = (vec![], vec![]);
    run_on_time(&mut f, &sc, |st, f| {
        ts.push(st.t);
        es.push((BoatModel::drift(f.state()) - drift(st.t)).norm());
    });
    let t_settle = settling_time(&ts, &es, step.norm(), 0.1, 20.0);
    println!(
        "boat drift step {:.4} m/s²: within 10% after {t_settle:.2} s",
        step.norm()
    );
    assert!(t_settle <= 10.0, "settling time {t_settle}");
}

/// The MPC parameters are the filters' disturbance states.
#[test]
fn disturbance_parameters_come_from_the_filters() {
    let cfg = EstimatorConfig {
        drone_filter: FilterConfig {
            dt: DT,
            ..FilterConfig::default()
        },
        boat_filter: FilterConfig {
            dt: DT,
            ..FilterConfig::default()
        },
        ..EstimatorConfig::default()
    };
    let mut x0 = drone_x0();
    x0[drone_idx::AX] = 0.2;
    x0[drone_idx::AZ] = -0.1;
    let mut xb = boat_x0();
    xb[boat_idx::DY] = 0.03;
    let est =
        CooperativeEstimator::new(Role::OnDrone, cfg, 0.0, x0, drone_p0(), xb, boat_p0()).unwrap();
    let p = est.disturbance_parameters();
    assert_eq!(p.drone_external_accel, Vector3::new(0.2, 0.0, -0.1));
    assert_eq!(p.boat_drift, Vector2::new(0.0, 0.03));
}
