//! Cost of one EKF step and one heave update.
//!
//! * `drone_predict_step`: one 5 ms grid step of the 15-state drone filter (RK4 transition,
//!   automatic Jacobian, `F P Fᵀ + Q`), no measurement;
//! * `drone_step_imu_gnss`: one grid step with an IMU (6-D) and a GNSS (6-D) partial update,
//!   the GNSS fix 1 ms before the grid time (so the step is two sub-step predictions);
//! * `boat_step_imu`: one grid step of the 8-state boat filter with an IMU update;
//! * `boat_late_replay_75ms`: a boat GNSS fix 75 ms late: the re-propagation of 15 intervals;
//! * `heave_update_m1000`: one heave re-estimation from a full buffer (M = 1000: FFT, 20
//!   golden-section refinements of the frequency, final least-squares fit);
//! * `heave_predict_80`: the deck prediction over an 80-step horizon.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mpcgen_runtime::estimation::*;
use nalgebra::{SMatrix, SVector, Vector2, Vector3};

const DT: f64 = 0.005;

fn config() -> FilterConfig {
    FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    }
}

fn drone_filter() -> DroneFilter {
    let mut x0 = SVector::<f64, DRONE_NX>::zeros();
    x0[drone_idx::Z] = 10.0;
    let p0 = SMatrix::<f64, DRONE_NX, DRONE_NX>::identity() * 0.01;
    VehicleFilter::new(DroneModel::default(), config(), 0.0, x0, p0).unwrap()
}

fn boat_filter(buffer_margin: f64) -> BoatFilter {
    let mut x0 = SVector::<f64, BOAT_NX>::zeros();
    x0[boat_idx::VX] = 6.0;
    let p0 = SMatrix::<f64, BOAT_NX, BOAT_NX>::identity() * 0.01;
    let model = BoatModel::new(
        BoatParams::default(),
        BoatProcessNoise::default(),
        BoatSensorConfig::rtk(),
    )
    .unwrap();
    let cfg = FilterConfig {
        buffer_margin,
        ..config()
    };
    VehicleFilter::new(model, cfg, 0.0, x0, p0).unwrap()
}

fn bench_ekf(c: &mut Criterion) {
    let u = SVector::<f64, DRONE_NU>::new(0.01, -0.02, 0.0, 0.1);
    let mut f = drone_filter();
    let mut t = 0.0;
    c.bench_function("drone_predict_step", |b| {
        b.iter(|| {
            t += DT;
            f.predict_to(black_box(t), &u).unwrap()
        })
    });

    // Both sensors at every 5 ms step is 400 Hz of data, above the 130 Hz the buffer is sized
    // for: give it room.
    let mut f = drone_filter();
    let cfg = FilterConfig {
        buffer_margin: 4.0,
        ..config()
    };
    f = VehicleFilter::new(*f.model(), cfg, 0.0, *f.state(), *f.covariance()).unwrap();
    let mut t = 0.0;
    c.bench_function("drone_step_imu_gnss", |b| {
        b.iter(|| {
            t += DT;
            f.push(DroneMeasurement::Imu(DroneImu {
                t,
                attitude: Vector3::zeros(),
                rates: Vector3::zeros(),
            }))
            .unwrap();
            f.push(DroneMeasurement::Gnss(DroneGnss {
                t: t - 0.001,
                position: Vector3::new(0.0, 0.0, 10.0),
                velocity: Vector3::zeros(),
            }))
            .unwrap();
            f.predict_to(black_box(t), &u).unwrap()
        })
    });

    let ub = SVector::<f64, BOAT_NU>::new(0.6, 0.0);
    // An IMU sample at every step is 200 Hz, above the 30 Hz the buffer is sized for.
    let mut f = boat_filter(8.0);
    let mut t = 0.0;
    c.bench_function("boat_step_imu", |b| {
        b.iter(|| {
            t += DT;
            f.push(BoatMeasurement::Imu(BoatImu {
                t,
                heading: 0.0,
                yaw_rate: 0.0,
                accel: Vector2::zeros(),
            }))
            .unwrap();
            f.predict_to(black_box(t), &ub).unwrap()
        })
    });

    // One late fix per 5 ms step: 200 Hz, so the buffer needs room as above.
    let mut f = boat_filter(8.0);
    let mut t = 0.0;
    for _ in 0..20 {
        t += DT;
        f.predict_to(t, &ub).unwrap();
    }
    c.bench_function("boat_late_replay_75ms", |b| {
        b.iter(|| {
            t += DT;
            f.predict_to(t, &ub).unwrap();
            f.push(BoatMeasurement::Gnss(BoatGnss {
                t: t - 0.075,
                position: Vector2::new(6.0 * t, 0.0),
                velocity: Vector2::new(6.0, 0.0),
            }))
            .unwrap();
            f.flush();
            black_box(f.state()[0])
        })
    });
}

fn bench_heave(c: &mut Criterion) {
    let mut est = HeaveEstimator::new(HeaveConfig::default()).unwrap();
    let w = std::f64::consts::TAU / 7.0;
    for i in 0..1200 {
        let t = i as f64 * 0.05;
        // Deterministic pseudo-noise keeps the bench free of a random-number dependency.
        let n = 0.05 * ((i as f64 * 12.9898).sin() * 43758.5453).fract();
        est.push(HeaveSample {
            t,
            height: 0.5 * (w * t + 0.7).sin() + n,
            vertical_accel: -0.5 * w * w * (w * t + 0.7).sin() + n,
        })
        .unwrap();
    }
    c.bench_function("heave_update_m1000", |b| {
        b.iter(|| black_box(est.update().unwrap().components[0].frequency_hz))
    });
    let mut out = [DeckPoint::default(); 80];
    c.bench_function("heave_predict_80", |b| {
        b.iter(|| {
            est.predict(black_box(60.0), 0.05, &mut out).unwrap();
            black_box(out[79].height)
        })
    });
}

criterion_group!(benches, bench_ekf, bench_heave);
criterion_main!(benches);
