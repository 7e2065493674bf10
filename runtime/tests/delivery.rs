//! Measurements relayed over the link between the vehicles: late (75 ms mean latency with
//! jitter), out of order, duplicated and dropped. The filter buffers them and re-propagates, so
//! its estimate must equal the one from the same data delivered on time. Staleness: when the
//! link drops, the other vehicle's estimate is flagged unreliable and the combined state is
//! withheld; both come back with the link.

mod common;

use common::*;
use mpcgen_runtime::estimation::*;
use nalgebra::{SMatrix, SVector};

/// Link latency: 45 ms plus an exponential jitter of mean 30 ms (75 ms mean), capped at 0.4 s.
fn latency(noise: &mut Noise) -> f64 {
    (0.045 - 0.030 * (1.0 - noise.uniform()).ln()).min(0.4)
}

/// What the link does to a scenario's measurements: the ones that get through (in time order),
/// and every delivery `(arrival time, measurement)` sorted by arrival, duplicates included.
struct Delivery<M> {
    kept: Vec<Vec<M>>,
    arrivals: Vec<(f64, M)>,
    dropped: usize,
    duplicates: usize,
    reordered: usize,
}

fn relay<const N: usize, const U: usize, M: TimedMeasurement>(
    sc: &Scenario<N, U, M>,
    p_drop: f64,
    p_dup: f64,
    outage: Option<(f64, f64)>,
    seed: u64,
) -> Delivery<M> {
    let mut noise = Noise::new(seed);
    let mut d = Delivery {
        kept: Vec::new(),
        arrivals: Vec::new(),
        dropped: 0,
        duplicates: 0,
        reordered: 0,
    };
    for st in &sc.steps {
        let mut kept = Vec::new();
        for m in &st.measurements {
            let t = m.timestamp();
            let in_outage = outage.is_some_and(|(a, b)| t >= a && t < b);
            if in_outage || noise.uniform() < p_drop {
                d.dropped += 1;
                continue;
            }
            kept.push(*m);
            d.arrivals.push((t + latency(&mut noise), *m));
            if noise.uniform() < p_dup {
                d.duplicates += 1;
                d.arrivals.push((t + latency(&mut noise), *m));
            }
        }
        d.kept.push(kept);
    }
    d.arrivals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut newest = f64::NEG_INFINITY;
    for (_, m) in &d.arrivals {
        if m.timestamp() < newest {
            d.reordered += 1;
        }
        newest = newest.max(m.timestamp());
    }
    d
}

/// Largest difference between two estimates, relative to `1 + |value|` per component.
fn max_rel_diff<const N: usize>(
    a: (&SVector<f64, N>, &SMatrix<f64, N, N>),
    b: (&SVector<f64, N>, &SMatrix<f64, N, N>),
) -> f64 {
    let dx =
        a.0.iter()
            .zip(b.0.iter())
            .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
            .fold(0.0, f64::max);
    let dp =
        a.1.iter()
            .zip(b.1.iter())
            .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
            .fold(0.0, f64::max);
    dx.max(dp)
}

/// Runs one filter with on-time delivery of the kept data and a twin with the link's delivery,
/// and compares them: at every step, the delayed filter's posterior `lag` s ago (by then every
/// measurement up to that time has arrived) against the on-time filter's posterior at that
/// time; and at the end, after the last arrivals, the current estimates.
fn compare_with_on_time<Mo, const N: usize, const U: usize>(
    label: &str,
    make: impl Fn() -> VehicleFilter<Mo, N, U>,
    sc: &Scenario<N, U, Mo::Measurement>,
    d: &Delivery<Mo::Measurement>,
) -> (f64, FilterCounters)
where
    Mo: VehicleModel<N, U>,
{
    let lag = 0.5;
    let mut on_time = make();
    let mut past = Vec::with_capacity(sc.steps.len());
    for (st, kept) in sc.steps.iter().zip(&d.kept) {
        for m in kept {
            on_time.push(*m).unwrap();
        }
        on_time.predict_to(st.t, &st.u).unwrap();
        past.push((*on_time.state(), *on_time.covariance()));
    }
    let mut late = make();
    let mut next = 0;
    let mut worst = 0.0f64;
    let mut compared = 0;
    for (i, st) in sc.steps.iter().enumerate() {
        while next < d.arrivals.len() && d.arrivals[next].0 <= st.t {
            let m = d.arrivals[next].1;
            match late.push(m) {
                Ok(()) | Err(MeasurementError::Duplicate { .. }) => {}
                Err(e) => panic!("{label}: unexpected rejection {e}"),
            }
            next += 1;
        }
        late.predict_to(st.t, &st.u).unwrap();
        let lag_steps = (lag / DT).round() as usize;
        if i >= lag_steps {
            let j = i - lag_steps;
            let (tj, x, p) = late.past_estimate(sc.steps[j].t).unwrap();
            assert!((tj - sc.steps[j].t).abs() < 1e-9);
            worst = worst.max(max_rel_diff((x, p), (&past[j].0, &past[j].1)));
            compared += 1;
        }
    }
    // Whatever is still in flight arrives before the final time is read.
    for (_, m) in &d.arrivals[next..] {
        let _ = late.push(*m);
    }
    let last = sc.steps.last().unwrap();
    late.predict_to(last.t, &last.u).unwrap();
    let end = max_rel_diff(
        (late.state(), late.covariance()),
        (on_time.state(), on_time.covariance()),
    );
    println!(
        "{label}: {} deliveries ({} dropped, {} duplicated, {} out of order); delayed vs on-time: max difference {worst:.2e} over {compared} steps, {end:.2e} at the end",
        d.arrivals.len(),
        d.dropped,
        d.duplicates,
        d.reordered
    );
    println!("{label} counters: {:?}", late.counters());
    assert!(d.reordered > 0 && d.duplicates > 0 && d.dropped > 0);
    assert_eq!(late.counters().rejected_duplicate, d.duplicates as u64);
    assert!(late.counters().replays > 0);
    assert_eq!(late.counters().accepted, on_time.counters().accepted);
    assert_eq!(late.counters().gated, on_time.counters().gated);
    (worst.max(end), *late.counters())
}

fn filter_config() -> FilterConfig {
    FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    }
}

/// The boat as the drone sees it: RTK GNSS at 10 Hz and IMU at 20 Hz over the link.
#[test]
fn late_boat_data_gives_the_on_time_estimate() {
    let model = BoatModel::new(
        BoatParams::default(),
        BoatProcessNoise::default(),
        BoatSensorConfig::rtk(),
    )
    .unwrap();
    let sc = simulate_boat(&BoatScenario {
        model,
        duration: 40.0,
        seed: 31,
        process_noise: true,
        drift: None,
        x0: boat_x0(),
    });
    let d = relay(&sc, 0.05, 0.05, None, 32);
    let (diff, _) = compare_with_on_time(
        "boat over the link",
        || VehicleFilter::new(model, filter_config(), 0.0, boat_x0(), boat_p0()).unwrap(),
        &sc,
        &d,
    );
    assert!(diff < 1e-9, "difference {diff}");
}

/// The drone as the boat sees it: IMU 100 Hz, GNSS 10 Hz and barometer 20 Hz over the link.
#[test]
fn late_drone_data_gives_the_on_time_estimate() {
    let model = DroneModel::default();
    let sc = simulate_drone(&DroneScenario {
        model,
        duration: 20.0,
        seed: 33,
        process_noise: true,
        disturbance: None,
        x0: drone_x0(),
    });
    let d = relay(&sc, 0.05, 0.05, None, 34);
    let (diff, _) = compare_with_on_time(
        "drone over the link",
        || VehicleFilter::new(model, filter_config(), 0.0, drone_x0(), drone_p0()).unwrap(),
        &sc,
        &d,
    );
    assert!(diff < 1e-9, "difference {diff}");
}

/// Applying the same late data at its arrival time instead of its timestamp gives a visibly
/// different estimate: the comparison above is sensitive to the timing.
#[test]
fn applying_late_data_at_arrival_time_would_differ() {
    let model = DroneModel::default();
    let sc = simulate_drone(&DroneScenario {
        model,
        duration: 10.0,
        seed: 35,
        process_noise: true,
        disturbance: None,
        x0: drone_x0(),
    });
    let d = relay(&sc, 0.0, 0.0, None, 36);
    let mut on_time =
        VehicleFilter::new(model, filter_config(), 0.0, drone_x0(), drone_p0()).unwrap();
    let mut restamped = on_time.clone();
    let mut next = 0;
    for (st, kept) in sc.steps.iter().zip(&d.kept) {
        for m in kept {
            on_time.push(*m).unwrap();
        }
        while next < d.arrivals.len() && d.arrivals[next].0 <= st.t {
            let mut m = d.arrivals[next].1;
            match &mut m {
                DroneMeasurement::Imu(x) => x.t = st.t,
                DroneMeasurement::Gnss(x) => x.t = st.t,
                DroneMeasurement::Baro(x) => x.t = st.t,
            }
            let _ = restamped.push(m);
            next += 1;
        }
        on_time.predict_to(st.t, &st.u).unwrap();
        restamped.predict_to(st.t, &st.u).unwrap();
    }
    let pos_diff =
        (DroneModel::position(on_time.state()) - DroneModel::position(restamped.state())).norm();
    let att_diff = (on_time.state()[drone_idx::PHI] - restamped.state()[drone_idx::PHI]).abs();
    println!(
        "restamped at arrival: position differs by {pos_diff:.4} m, roll by {att_diff:.5} rad"
    );
    assert!(pos_diff > 1e-3 || att_diff > 1e-3);
}

/// The drone's estimator (paper Fig. 5): own sensors on time, the boat's over the link. The
/// link is down for boat data taken in [10 s, 12 s). With `stale_after_s` = 0.5 s, the boat
/// estimate must be flagged unreliable from 0.5 s after the newest boat data (allowing one
/// grid step) until the first data after the outage arrives, and reliable at all other times
/// after start-up; `combined` is withheld exactly while it is flagged, and says which vehicle
/// is stale.
#[test]
fn staleness_is_raised_and_cleared_with_the_link() {
    let drone_model = DroneModel::default();
    let boat_model = BoatModel::default();
    let drone = simulate_drone(&DroneScenario {
        model: drone_model,
        duration: 20.0,
        seed: 37,
        process_noise: true,
        disturbance: None,
        x0: drone_x0(),
    });
    let boat = simulate_boat(&BoatScenario {
        model: boat_model,
        duration: 20.0,
        seed: 38,
        process_noise: true,
        drift: None,
        x0: boat_x0(),
    });
    let (t_down, t_up) = (10.0, 12.0);
    let link = relay(&boat, 0.02, 0.0, Some((t_down, t_up)), 39);
    let stale_after = 0.5;
    let cfg = EstimatorConfig {
        drone_model,
        boat_model,
        drone_filter: filter_config(),
        boat_filter: FilterConfig {
            stale_after_s: stale_after,
            ..filter_config()
        },
        ..EstimatorConfig::default()
    };
    let mut est = CooperativeEstimator::new(
        Role::OnDrone,
        cfg,
        0.0,
        drone_x0(),
        drone_p0(),
        boat_x0(),
        boat_p0(),
    )
    .unwrap();
    assert!(est.combined().is_err(), "no data yet: not reliable");
    let newest_before = link
        .arrivals
        .iter()
        .map(|(_, m)| m.timestamp())
        .filter(|t| *t < t_down)
        .fold(0.0, f64::max);
    let first_after = link
        .arrivals
        .iter()
        .filter(|(_, m)| m.timestamp() >= t_up)
        .map(|(a, _)| *a)
        .fold(f64::INFINITY, f64::min);
    let mut next = 0;
    let (mut raised, mut cleared) = (None, None);
    for (sd, sb) in drone.steps.iter().zip(&boat.steps) {
        let t = sd.t;
        for m in &sd.measurements {
            est.push_drone(*m).unwrap();
        }
        while next < link.arrivals.len() && link.arrivals[next].0 <= t {
            est.push_boat(link.arrivals[next].1).unwrap();
            next += 1;
        }
        est.predict_to(t, &sd.u, &sb.u).unwrap();
        if t < 1.0 {
            continue;
        }
        let reliable = est.other_reliable();
        assert!(est.own_reliable(), "own estimate stale at {t}");
        match est.combined() {
            Ok(c) => {
                assert!(reliable && c.reliable);
                assert!((c.t - t).abs() < 1e-9);
            }
            Err(u) => {
                assert!(!reliable, "combined withheld at {t} while reliable");
                assert!(u.boat_stale && !u.drone_stale);
                assert!(u.boat_data_age > stale_after);
                assert!(!est.snapshot().reliable);
            }
        }
        if !reliable && raised.is_none() {
            raised = Some(t);
        }
        if reliable && raised.is_some() && cleared.is_none() {
            cleared = Some(t);
        }
        let expect_stale = t > newest_before + stale_after + DT && t < first_after;
        let expect_fresh = t <= newest_before + stale_after || t >= first_after + DT;
        if expect_stale {
            assert!(!reliable, "boat not flagged at {t}");
        }
        if expect_fresh {
            assert!(reliable, "boat flagged at {t}");
        }
    }
    let (raised, cleared) = (raised.unwrap(), cleared.unwrap());
    println!(
        "link down for data in [{t_down}, {t_up}) s: newest boat data {newest_before:.3} s, flag raised at {raised:.3} s, first data after the outage arrives {first_after:.3} s, flag cleared at {cleared:.3} s"
    );
    // The boat estimate kept predicting through the outage and re-converged.
    let last = boat.steps.last().unwrap();
    let err = (BoatModel::position(&last.truth) - BoatModel::position(est.boat().state())).norm();
    assert!(
        err < 3.0 * boat_model.sensors.gnss_sigma_position,
        "boat error {err}"
    );
}

/// Without the link, the own vehicle's sensors failing also withholds the combined state.
#[test]
fn own_sensors_failing_withholds_the_combined_state() {
    let cfg = EstimatorConfig {
        drone_filter: filter_config(),
        boat_filter: filter_config(),
        ..EstimatorConfig::default()
    };
    let mut est = CooperativeEstimator::new(
        Role::OnBoat,
        cfg,
        0.0,
        drone_x0(),
        drone_p0(),
        boat_x0(),
        boat_p0(),
    )
    .unwrap();
    let zero_d = SVector::<f64, DRONE_NU>::zeros();
    let zero_b = SVector::<f64, BOAT_NU>::zeros();
    for k in 1..=100 {
        let t = k as f64 * DT;
        est.push_drone(DroneMeasurement::Baro(DroneBaro { t, altitude: 10.0 }))
            .unwrap();
        if t <= 0.2 {
            est.push_boat(BoatMeasurement::Imu(BoatImu {
                t,
                heading: 0.3,
                yaw_rate: 0.0,
                accel: nalgebra::Vector2::zeros(),
            }))
            .unwrap();
        }
        est.predict_to(t, &zero_d, &zero_b).unwrap();
    }
    // At 0.5 s the boat's own data is 0.3 s old: still fresh (0.5 s staleness).
    assert!(est.own_reliable() && est.combined().is_ok());
    for k in 101..=200 {
        let t = k as f64 * DT;
        est.push_drone(DroneMeasurement::Baro(DroneBaro { t, altitude: 10.0 }))
            .unwrap();
        est.predict_to(t, &zero_d, &zero_b).unwrap();
    }
    let u = est.combined().unwrap_err();
    assert!(!est.own_reliable() && est.other_reliable());
    assert!(u.boat_stale && !u.drone_stale);
    assert!((u.boat_data_age - 0.8).abs() < 1e-9, "{}", u.boat_data_age);
    println!("{u}");
}
