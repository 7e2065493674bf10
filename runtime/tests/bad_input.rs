//! Bad input never panics and never corrupts a filter: invalid configuration is an error,
//! invalid measurements are rejected and counted, and a filter that saw them is identical to a
//! twin that did not.

mod common;

use common::*;
use mpcgen_runtime::estimation::*;
use nalgebra::Vector3;

fn filter_config() -> FilterConfig {
    FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    }
}

fn drone_filter() -> DroneFilter {
    VehicleFilter::new(
        DroneModel::default(),
        filter_config(),
        0.0,
        drone_x0(),
        drone_p0(),
    )
    .unwrap()
}

fn gnss(t: f64, x: f64) -> DroneMeasurement {
    DroneMeasurement::Gnss(DroneGnss {
        t,
        position: Vector3::new(x, 0.0, 10.0),
        velocity: Vector3::new(1.0, 0.0, 0.0),
    })
}

fn assert_same(a: &DroneFilter, b: &DroneFilter) {
    assert_eq!(a.state(), b.state());
    assert_eq!(a.covariance(), b.covariance());
    assert_eq!(a.time(), b.time());
}

#[test]
fn negative_variances_and_non_finite_configuration_are_errors() {
    let s = DroneSensorConfig {
        gnss_sigma_velocity: -0.05,
        ..DroneSensorConfig::default()
    };
    assert!(matches!(
        DroneModel::new(DroneParams::default(), DroneProcessNoise::default(), s),
        Err(ConfigError::NotPositive {
            field: "gnss_sigma_velocity",
            ..
        })
    ));
    let q = DroneProcessNoise {
        disturbance_xy: -1e-3,
        ..DroneProcessNoise::default()
    };
    assert!(matches!(
        DroneModel::new(DroneParams::default(), q, DroneSensorConfig::default()),
        Err(ConfigError::Negative {
            field: "disturbance_xy",
            ..
        })
    ));
    let qb = BoatProcessNoise {
        velocity: f64::NAN,
        ..BoatProcessNoise::default()
    };
    assert!(matches!(
        BoatModel::new(BoatParams::default(), qb, BoatSensorConfig::default()),
        Err(ConfigError::NonFinite { field: "velocity" })
    ));
    let sb = BoatSensorConfig {
        imu_rate_hz: 0.0,
        ..BoatSensorConfig::default()
    };
    assert!(BoatModel::new(BoatParams::default(), BoatProcessNoise::default(), sb).is_err());
    let pb = BoatParams {
        drag: [0.1, -0.2],
        ..BoatParams::default()
    };
    assert!(BoatModel::new(pb, BoatProcessNoise::default(), BoatSensorConfig::default()).is_err());

    let model = DroneModel::default();
    let bad_timing = [
        FilterConfig {
            dt: -0.005,
            ..filter_config()
        },
        FilterConfig {
            dt: f64::NAN,
            ..filter_config()
        },
        // Predicting at 50 Hz is slower than the 100 Hz IMU.
        FilterConfig {
            dt: 0.02,
            ..filter_config()
        },
        FilterConfig {
            gate_sigma: f64::NAN,
            ..filter_config()
        },
        FilterConfig {
            stale_after_s: -1.0,
            ..filter_config()
        },
        FilterConfig {
            max_future_s: -0.01,
            ..filter_config()
        },
        FilterConfig {
            history_s: 0.001,
            ..filter_config()
        },
    ];
    for c in bad_timing {
        let r = VehicleFilter::new(model, c, 0.0, drone_x0(), drone_p0());
        assert!(r.is_err(), "{c:?} accepted");
        println!("{}", r.unwrap_err());
    }
    // A negative variance in the initial covariance, a non-symmetric one, NaN state or time.
    let mut p0 = drone_p0();
    p0[(3, 3)] = -0.1;
    assert!(VehicleFilter::new(model, filter_config(), 0.0, drone_x0(), p0).is_err());
    let mut p0 = drone_p0();
    p0[(0, 1)] = 0.1;
    assert!(VehicleFilter::new(model, filter_config(), 0.0, drone_x0(), p0).is_err());
    let mut x0 = drone_x0();
    x0[4] = f64::NAN;
    assert!(VehicleFilter::new(model, filter_config(), 0.0, x0, drone_p0()).is_err());
    assert!(VehicleFilter::new(model, filter_config(), f64::NAN, drone_x0(), drone_p0()).is_err());
    // Heave configuration.
    for h in [
        HeaveConfig {
            sigma_height: -0.05,
            ..HeaveConfig::default()
        },
        HeaveConfig {
            sample_period: f64::INFINITY,
            ..HeaveConfig::default()
        },
        HeaveConfig {
            max_frequency_hz: 20.0,
            ..HeaveConfig::default()
        },
        HeaveConfig {
            components: 0,
            ..HeaveConfig::default()
        },
    ] {
        assert!(HeaveEstimator::new(h).is_err(), "{h:?} accepted");
    }
    // The two filters of an estimator must share their grid.
    let cfg = EstimatorConfig {
        boat_filter: FilterConfig {
            dt: 0.004,
            ..FilterConfig::default()
        },
        ..EstimatorConfig::default()
    };
    assert!(
        CooperativeEstimator::new(
            Role::OnDrone,
            cfg,
            0.0,
            drone_x0(),
            drone_p0(),
            boat_x0(),
            boat_p0()
        )
        .is_err()
    );
}

#[test]
fn bad_measurements_are_rejected_counted_and_leave_the_filter_untouched() {
    let mut f = drone_filter();
    let mut twin = drone_filter();
    let u = drone_input(0.0);
    for k in 1..=40 {
        let t = k as f64 * DT;
        for g in [&mut f, &mut twin] {
            g.push(gnss(t, t)).unwrap();
            g.predict_to(t, &u).unwrap();
        }
    }
    let now = f.time();
    // NaN and infinite values, NaN timestamp.
    assert_eq!(
        f.push(gnss(now, f64::NAN)),
        Err(MeasurementError::NonFinite)
    );
    assert_eq!(
        f.push(DroneMeasurement::Baro(DroneBaro {
            t: now,
            altitude: f64::INFINITY
        })),
        Err(MeasurementError::NonFinite)
    );
    assert_eq!(
        f.push(gnss(f64::NAN, 0.0)),
        Err(MeasurementError::NonFinite)
    );
    let imu_nan = DroneMeasurement::Imu(DroneImu {
        t: now,
        attitude: Vector3::new(0.0, f64::NAN, 0.0),
        rates: Vector3::zeros(),
    });
    assert_eq!(f.push(imu_nan), Err(MeasurementError::NonFinite));
    // Timestamps from the future and from before the history.
    assert!(matches!(
        f.push(gnss(now + 10.0, 0.0)),
        Err(MeasurementError::FromFuture { .. })
    ));
    assert!(matches!(
        f.push(gnss(now + 1e9, 0.0)),
        Err(MeasurementError::FromFuture { .. })
    ));
    assert!(matches!(
        f.push(gnss(now - 5.0, 0.0)),
        Err(MeasurementError::TooOld { .. })
    ));
    // A second message of the same sensor and timestamp (with other values).
    assert!(matches!(
        f.push(gnss(now - 0.1, 55.0)),
        Err(MeasurementError::Duplicate { .. })
    ));
    // Bad steps.
    assert_eq!(f.predict_to(f64::NAN, &u), Err(StepError::NonFiniteTime));
    let mut u_bad = u;
    u_bad[2] = f64::NEG_INFINITY;
    assert_eq!(
        f.predict_to(now + 1.0, &u_bad),
        Err(StepError::NonFiniteInput)
    );
    assert_same(&f, &twin);
    let c = *f.counters();
    assert_eq!(
        (
            c.rejected_non_finite,
            c.rejected_future,
            c.rejected_too_old,
            c.rejected_duplicate
        ),
        (4, 2, 1, 1)
    );
    // An absurd innovation (GNSS 1 km off) is gated and counted, not applied.
    let t = now + DT;
    f.push(gnss(t, 1000.0)).unwrap();
    f.predict_to(t, &u).unwrap();
    twin.predict_to(t, &u).unwrap();
    assert_eq!(f.counters().gated, 1);
    assert_same(&f, &twin);
    // The filters go on identically.
    for k in 1..=40 {
        let t = now + (1 + k) as f64 * DT;
        for g in [&mut f, &mut twin] {
            g.push(gnss(t, t)).unwrap();
            g.predict_to(t, &u).unwrap();
        }
    }
    assert_same(&f, &twin);
    println!("counters after bad input: {:?}", f.counters());
}

#[test]
fn bad_heave_samples_are_rejected_and_counted() {
    let mut est = HeaveEstimator::new(HeaveConfig::default()).unwrap();
    let ok = |t: f64| HeaveSample {
        t,
        height: 0.3 * (t).sin(),
        vertical_accel: -0.3 * (t).sin(),
    };
    for i in 0..300 {
        est.push(ok(i as f64 * 0.05)).unwrap();
    }
    let before = *est.update().unwrap();
    let last = 299.0 * 0.05;
    let bad = [
        HeaveSample {
            height: f64::NEG_INFINITY,
            ..ok(last + 0.05)
        },
        HeaveSample {
            vertical_accel: f64::INFINITY,
            ..ok(last + 0.05)
        },
        HeaveSample {
            t: f64::NAN,
            ..ok(last + 0.05)
        },
        ok(last),
        // a duplicate of a buffered sample (late samples are inserted in time order,
        // duplicates are not)
        ok(239.0 * 0.05),
    ];
    for s in bad {
        assert!(est.push(s).is_err());
    }
    assert_eq!((est.rejected(), est.len()), (5, 300));
    assert_eq!(*est.update().unwrap(), before);
}

/// Thousands of random messages, most of them garbage (NaN, infinities, huge values, future
/// and ancient timestamps, duplicates, outliers), interleaved with good data: no panic, every
/// rejection is an error, and the estimate stays finite with a symmetric positive definite
/// covariance.
#[test]
fn random_garbage_never_panics_or_corrupts() {
    let model = DroneModel::default();
    let sc = simulate_drone(&DroneScenario {
        model,
        duration: 20.0,
        seed: 41,
        process_noise: true,
        disturbance: None,
        x0: drone_x0(),
    });
    let mut f = drone_filter();
    let mut noise = Noise::new(42);
    let specials = [
        f64::NAN,
        f64::INFINITY,
        -f64::INFINITY,
        1e300,
        -1e300,
        1e6,
        0.0,
    ];
    let mut garbage = 0;
    let mut rejected = 0;
    for st in &sc.steps {
        for m in &st.measurements {
            let _ = f.push(*m);
        }
        for _ in 0..2 {
            let pick = |n: &mut Noise| specials[(n.uniform() * specials.len() as f64) as usize];
            let t = match (noise.uniform() * 4.0) as u32 {
                0 => st.t - noise.uniform() * 2.0,
                1 => st.t + noise.uniform() * 100.0,
                2 => pick(&mut noise),
                _ => st.t,
            };
            let v = Vector3::new(pick(&mut noise), noise.gauss(100.0), pick(&mut noise));
            let m = match (noise.uniform() * 3.0) as u32 {
                0 => DroneMeasurement::Gnss(DroneGnss {
                    t,
                    position: v,
                    velocity: v * 0.1,
                }),
                1 => DroneMeasurement::Imu(DroneImu {
                    t,
                    attitude: v,
                    rates: v,
                }),
                _ => DroneMeasurement::Baro(DroneBaro { t, altitude: v.x }),
            };
            garbage += 1;
            if f.push(m).is_err() {
                rejected += 1;
            }
        }
        f.predict_to(st.t, &st.u).unwrap();
        assert!(f.state().iter().all(|v| v.is_finite()));
    }
    let p = f.covariance();
    assert!((p - p.transpose()).abs().max() == 0.0);
    assert!(p.cholesky().is_some());
    let e = (DroneModel::position(&sc.steps.last().unwrap().truth)
        - DroneModel::position(f.state()))
    .norm();
    let c = f.counters();
    println!(
        "{garbage} garbage messages, {rejected} rejected at push; counters {c:?}; final position error {e:.4} m"
    );
    assert!(rejected > garbage / 2);
    assert!(c.gated > 0 && c.rejected_non_finite > 0 && c.rejected_future > 0);
    assert_eq!(c.numerical_failures, 0);
    // The outliers that passed the push checks were gated; the estimate is still good.
    assert!(e < 0.2, "position error {e}");
}
