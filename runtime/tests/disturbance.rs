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

/// A vertical disturbance step az = −0.3 m/s² (a downdraft, or a thrust model error) from
/// t = 10 s: the vertical component is within 10 % (0.03 m/s²) after at most 15 s, and from
/// then on (40 s run). The horizontal components have their own, noisier (σ 0.033 m/s²) test.
///
/// Why slower than the horizontal step: the vertical-velocity loop absorbs a constant `az`
/// (in steady state it only shifts `w` by `τ_w·az` = 0.12 m/s), so the disturbance is seen
/// through a small velocity offset and a slow height drift. Even a batch estimate of a constant
/// `az` from 6 s of GNSS (σ_w = 0.05 m/s, σ_z = 0.1 m at 10 Hz) has σ ≈ 0.012 m/s², i.e. 40 %
/// of the 10 % band; the filter's random-walk density for `az` (3e-5 m²/s⁵) is tuned for that.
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
        es.push((DroneModel::disturbance(f.state()) - wind(st.t)).z.abs());
    });
    let t_settle = settling_time(&ts, &es, step.norm(), 0.1, 10.0);
    println!("vertical disturbance step 0.3 m/s²: within 10% after {t_settle:.2} s");
    assert!(t_settle <= 15.0, "settling time {t_settle}");
}

/// A slowly changing wind: ax ramps 0 → 1 m/s² over 40 s, ay oscillates with amplitude
/// 0.5 m/s² and period 60 s. Bounds, after the first 5 s: RMS error of the horizontal
/// disturbance below 0.05 m/s² (5 % of the peak) and largest error below 0.15 m/s².
///
/// The bound sits close to what the sensors allow. The filter's steady-state σ of each
/// horizontal component is 0.033 m/s² (random-walk density 1e-3 m²/s⁵, chosen for the 6 s wind
/// step above), i.e. an RMS of ≈ 0.047 m/s² for the 2-D error from noise alone; a smaller
/// density lags instead (measured RMS 0.064, 0.050 and 0.047 m/s² at 3e-4, 1e-3 and
/// 3e-3 m²/s⁵). A filter without a disturbance state (estimate frozen at zero) would have an
/// RMS error of ≈ 0.85 m/s², the RMS of the wind itself.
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
    let mut errs = Vec::new();
    run_on_time(&mut f, &sc, |st, f| {
        if st.t >= 5.0 {
            let e = (DroneModel::disturbance(f.state()) - wind(st.t))
                .xy()
                .norm();
            worst = worst.max(e);
            errs.push(e);
        }
    });
    let r = rms(&errs);
    println!("slow wind change: RMS tracking error {r:.4} m/s², max {worst:.4} m/s²");
    assert!(r < 0.05, "RMS tracking error {r}");
    assert!(worst < 0.15, "tracking error {worst}");
}

/// Boat drift (current) step of (0.05, −0.03) m/s² at t = 20 s, real boat sensors (GNSS 1 Hz,
/// accelerometer σ = 0.1 m/s² at 20 Hz), 100 s run. Bounds: from 20 s after the step on, the
/// error stays below 30 % of the step; averaged over the last 40 s it is within 10 %.
///
/// A 10 % band on the instantaneous estimate (0.006 m/s²) is below what the sensors allow:
/// the accelerometer alone needs 14 s for σ = 0.006 m/s² on a constant, and the truth's own
/// unmodelled acceleration (process noise 1e-3 m²/s³) averaged over 30 s is of that size.
#[test]
fn boat_drift_step_is_estimated() {
    let model = BoatModel::default();
    let step = Vector2::new(0.05, -0.03);
    let drift = move |t: f64| if t >= 20.0 { step } else { Vector2::zeros() };
    let sc = simulate_boat(&BoatScenario {
        model,
        duration: 100.0,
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
    let mut worst = 0.0f64;
    let (mut sum, mut n) = (Vector2::zeros(), 0.0);
    run_on_time(&mut f, &sc, |st, f| {
        let d = BoatModel::drift(f.state());
        if st.t >= 40.0 {
            worst = worst.max((d - drift(st.t)).norm());
        }
        if st.t >= 60.0 {
            sum += d;
            n += 1.0;
        }
    });
    let mean_err = (sum / n - step).norm();
    println!(
        "boat drift step {:.4} m/s²: max error after 20 s {worst:.4} ({:.1}%), error of the 40 s mean {mean_err:.4} ({:.1}%), σ {:.4}",
        step.norm(),
        100.0 * worst / step.norm(),
        100.0 * mean_err / step.norm(),
        f.covariance()[(boat_idx::DX, boat_idx::DX)].sqrt()
    );
    assert!(worst < 0.3 * step.norm(), "max error {worst}");
    assert!(mean_err < 0.1 * step.norm(), "mean error {mean_err}");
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
