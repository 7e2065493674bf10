//! Accuracy and consistency of the drone and boat filters against synthetic truth.
//!
//! Bounds: the filter must beat its sensors — RMS position, velocity and attitude errors below
//! the σ of the sensor that measures them — and be consistent: the Monte Carlo average NEES
//! lies in its two-sided 95 % chi-square interval at ≥ 90 % of the sampled times, and its time
//! average lies in that interval too.

mod common;

use common::*;
use mpcgen_runtime::estimation::*;
use nalgebra::{SMatrix, SVector};

fn drone_filter(model: DroneModel) -> DroneFilter {
    let cfg = FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    };
    VehicleFilter::new(model, cfg, 0.0, drone_x0(), drone_p0()).unwrap()
}

fn boat_filter(model: BoatModel) -> BoatFilter {
    let cfg = FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    };
    VehicleFilter::new(model, cfg, 0.0, boat_x0(), boat_p0()).unwrap()
}

fn assert_spd<const N: usize>(p: &SMatrix<f64, N, N>) {
    let asym = (p - p.transpose()).abs().max();
    assert!(asym == 0.0, "covariance not symmetric: {asym}");
    assert!(p.cholesky().is_some(), "covariance not positive definite");
}

#[test]
fn drone_errors_are_below_sensor_sigma() {
    let model = DroneModel::default();
    let mut init_noise = Noise::new(11);
    let x0 = sample_around(&drone_x0(), &drone_p0(), &mut init_noise);
    let sc = simulate_drone(&DroneScenario {
        model,
        duration: 120.0,
        seed: 1,
        process_noise: true,
        disturbance: None,
        x0,
    });
    let mut f = drone_filter(model);
    let (mut ex, mut ey, mut ez, mut ev, mut ea) = (vec![], vec![], vec![], vec![], vec![]);
    let mut k = 0;
    run_on_time(&mut f, &sc, |st, f| {
        k += 1;
        if st.t < 5.0 {
            return;
        }
        let e = st.truth - f.state();
        ex.push(e[drone_idx::X]);
        ey.push(e[drone_idx::Y]);
        ez.push(e[drone_idx::Z]);
        ev.extend([e[drone_idx::VX], e[drone_idx::VY], e[drone_idx::W]]);
        ea.extend([e[drone_idx::PHI], e[drone_idx::THETA], e[drone_idx::PSI]]);
        if k % 200 == 0 {
            assert_spd(f.covariance());
        }
    });
    let s = model.sensors;
    let (rx, ry, rz, rv, ra) = (rms(&ex), rms(&ey), rms(&ez), rms(&ev), rms(&ea));
    println!(
        "drone RMS: x {rx:.4} y {ry:.4} (σ {}), z {rz:.4} (σ {}), v {rv:.4} (σ {}), att {ra:.5} (σ {})",
        s.gnss_sigma_position_xy,
        s.gnss_sigma_position_z,
        s.gnss_sigma_velocity,
        s.imu_sigma_attitude
    );
    println!("drone counters: {:?}", f.counters());
    assert!(rx < s.gnss_sigma_position_xy && ry < s.gnss_sigma_position_xy);
    assert!(rz < s.gnss_sigma_position_z);
    assert!(rv < s.gnss_sigma_velocity);
    assert!(ra < s.imu_sigma_attitude);
    assert_eq!(f.counters().numerical_failures, 0);
}

/// Monte Carlo NEES test: `runs` runs of `duration` s, NEES sampled every 0.5 s after 5 s.
fn nees_check(label: &str, samples: &[Vec<f64>], dof: usize) {
    let runs = samples.len() as f64;
    let n_times = samples[0].len();
    let lo = chi2_quantile(runs * dof as f64, -1.96) / runs;
    let hi = chi2_quantile(runs * dof as f64, 1.96) / runs;
    let mut inside = 0;
    let mut total = 0.0;
    for j in 0..n_times {
        let avg = samples.iter().map(|s| s[j]).sum::<f64>() / runs;
        total += avg;
        if avg >= lo && avg <= hi {
            inside += 1;
        }
    }
    let frac = inside as f64 / n_times as f64;
    let mean = total / n_times as f64;
    println!(
        "{label} NEES: mean {mean:.2} (dof {dof}), 95% interval [{lo:.2}, {hi:.2}], inside {:.1}% of {n_times} times",
        100.0 * frac
    );
    assert!(frac >= 0.90, "{label}: only {frac} of the times inside");
    assert!(mean >= lo && mean <= hi, "{label}: mean NEES {mean}");
}

#[test]
fn drone_nees_is_consistent() {
    let model = DroneModel::default();
    let runs = 20;
    let mut all = Vec::new();
    for r in 0..runs {
        let mut init_noise = Noise::new(1000 + r);
        let x0 = sample_around(&drone_x0(), &drone_p0(), &mut init_noise);
        let sc = simulate_drone(&DroneScenario {
            model,
            duration: 45.0,
            seed: 100 + r,
            process_noise: true,
            disturbance: None,
            x0,
        });
        let mut f = drone_filter(model);
        let mut v = Vec::new();
        let mut k = 0u64;
        run_on_time(&mut f, &sc, |st, f| {
            k += 1;
            if st.t >= 5.0 && k.is_multiple_of(100) {
                v.push(nees(
                    &st.truth,
                    f.state(),
                    f.covariance(),
                    &[drone_idx::PSI],
                ));
            }
        });
        all.push(v);
    }
    nees_check("drone", &all, DRONE_NX);
}

#[test]
fn boat_errors_are_below_sensor_sigma() {
    for (label, sensors) in [
        ("boat 1 Hz GNSS", BoatSensorConfig::default()),
        ("boat RTK 10 Hz", BoatSensorConfig::rtk()),
    ] {
        let model =
            BoatModel::new(BoatParams::default(), BoatProcessNoise::default(), sensors).unwrap();
        let mut init_noise = Noise::new(21);
        let x0 = sample_around(&boat_x0(), &boat_p0(), &mut init_noise);
        let sc = simulate_boat(&BoatScenario {
            model,
            duration: 120.0,
            seed: 2,
            process_noise: true,
            drift: None,
            x0,
        });
        let mut f = boat_filter(model);
        let (mut ep, mut ev, mut eh) = (vec![], vec![], vec![]);
        run_on_time(&mut f, &sc, |st, f| {
            if st.t < 10.0 {
                return;
            }
            let e = st.truth - f.state();
            ep.extend([e[boat_idx::X], e[boat_idx::Y]]);
            ev.extend([e[boat_idx::VX], e[boat_idx::VY]]);
            eh.push(e[boat_idx::PSI]);
        });
        assert_spd(f.covariance());
        let (rp, rv, rh) = (rms(&ep), rms(&ev), rms(&eh));
        println!(
            "{label} RMS: pos {rp:.4} (σ {}), vel {rv:.4} (σ {}), heading {rh:.5} (σ {})",
            sensors.gnss_sigma_position, sensors.gnss_sigma_velocity, sensors.imu_sigma_heading
        );
        assert!(rp < sensors.gnss_sigma_position, "{label}");
        assert!(rv < sensors.gnss_sigma_velocity, "{label}");
        assert!(rh < sensors.imu_sigma_heading, "{label}");
    }
}

#[test]
fn boat_nees_is_consistent() {
    let model = BoatModel::default();
    let runs = 16;
    let mut all = Vec::new();
    for r in 0..runs {
        let mut init_noise = Noise::new(2000 + r);
        let x0 = sample_around(&boat_x0(), &boat_p0(), &mut init_noise);
        let sc = simulate_boat(&BoatScenario {
            model,
            duration: 60.0,
            seed: 200 + r,
            process_noise: true,
            drift: None,
            x0,
        });
        let mut f = boat_filter(model);
        let mut v = Vec::new();
        let mut k = 0u64;
        run_on_time(&mut f, &sc, |st, f| {
            k += 1;
            if st.t >= 5.0 && k.is_multiple_of(100) {
                v.push(nees(&st.truth, f.state(), f.covariance(), &[boat_idx::PSI]));
            }
        });
        all.push(v);
    }
    nees_check("boat", &all, BOAT_NX);
}

/// The automatic Jacobian of the RK4 transition against central finite differences.
fn check_jacobian<P: ProcessModel<N, U>, const N: usize, const U: usize>(
    model: &P,
    x: &SVector<f64, N>,
    u: &SVector<f64, U>,
) {
    let dt = 0.01;
    let (x1, f, _) = discretize(model, x, u, dt);
    assert!((x1 - propagate(model, x, u, dt)).abs().max() < 1e-12);
    for j in 0..N {
        let h = 1e-6 * (1.0 + x[j].abs());
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        let col = (propagate(model, &xp, u, dt) - propagate(model, &xm, u, dt)) / (2.0 * h);
        for i in 0..N {
            let err = (col[i] - f[(i, j)]).abs();
            assert!(
                err < 1e-7 * (1.0 + f[(i, j)].abs()),
                "F[{i},{j}]: {} vs fd {}",
                f[(i, j)],
                col[i]
            );
        }
    }
}

#[test]
fn jacobians_match_finite_differences() {
    let mut x = drone_x0();
    x[drone_idx::PHI] = 0.2;
    x[drone_idx::THETA] = -0.3;
    x[drone_idx::PSI] = 1.1;
    x[drone_idx::W] = 0.7;
    x[drone_idx::PHI_RATE] = 0.4;
    x[drone_idx::AX] = 0.3;
    check_jacobian(
        &DroneModel::default(),
        &x,
        &SVector::<f64, 4>::new(0.1, -0.2, 0.3, 1.0),
    );
    let mut xb = boat_x0();
    xb[boat_idx::PSI] = 2.0;
    xb[boat_idx::PSI_RATE] = 0.1;
    check_jacobian(
        &BoatModel::default(),
        &xb,
        &SVector::<f64, 2>::new(1.5, 0.2),
    );
}

/// The boat IMU's analytic measurement Jacobian against central finite differences.
#[test]
fn boat_imu_jacobian_matches_finite_differences() {
    let model = BoatModel::default();
    let mut x = boat_x0();
    x[boat_idx::PSI] = 0.7;
    x[boat_idx::DX] = 0.05;
    x[boat_idx::VY] = -1.3;
    let u = SVector::<f64, 2>::new(1.2, 0.1);
    let hj = model.imu_jacobian(&x, &u);
    for j in 0..BOAT_NX {
        let h = 1e-6;
        let mut xp = x;
        let mut xm = x;
        xp[j] += h;
        xm[j] -= h;
        let d = (model.imu_prediction(&xp, &u) - model.imu_prediction(&xm, &u)) / (2.0 * h);
        for i in 0..4 {
            assert!(
                (d[i] - hj[(i, j)]).abs() < 1e-8,
                "H[{i},{j}]: {} vs fd {}",
                hj[(i, j)],
                d[i]
            );
        }
    }
}
