//! Predict and update allocate nothing after construction: a counting global allocator counts
//! the allocations made by this thread while the filters run, with on-time, late, duplicate,
//! gated and invalid measurements, and while the heave estimator pushes, updates and predicts.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::*;
use mpcgen_runtime::estimation::*;
use nalgebra::Vector2;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn the_allocator_counts() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert_eq!(allocations(), before + 1);
    drop(v);
}

#[test]
fn estimation_does_not_allocate_after_construction() {
    // Everything the loop needs is made (and allocated) before counting starts.
    let drone_model = DroneModel::default();
    let boat_model = BoatModel::new(
        BoatParams::default(),
        BoatProcessNoise::default(),
        BoatSensorConfig::rtk(),
    )
    .unwrap();
    let drone = simulate_drone(&DroneScenario {
        model: drone_model,
        duration: 10.0,
        seed: 51,
        process_noise: true,
        disturbance: None,
        x0: drone_x0(),
    });
    let boat = simulate_boat(&BoatScenario {
        model: boat_model,
        duration: 10.0,
        seed: 52,
        process_noise: true,
        drift: None,
        x0: boat_x0(),
    });
    let fc = FilterConfig {
        dt: DT,
        ..FilterConfig::default()
    };
    let cfg = EstimatorConfig {
        drone_model,
        boat_model,
        drone_filter: fc,
        boat_filter: fc,
        heave: HeaveConfig::default(),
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
    let mut horizon = [DeckPoint::default(); 80];
    // Boat data (RTK GNSS 10 Hz, IMU 20 Hz) arrives 15 grid steps (75 ms) late, so every
    // boat message re-propagates.
    let delay = 15;

    let before = allocations();
    for (k, (sd, sb)) in drone.steps.iter().zip(&boat.steps).enumerate() {
        for m in &sd.measurements {
            est.push_drone(*m).unwrap();
        }
        if k >= delay {
            for m in &boat.steps[k - delay].measurements {
                est.push_boat(*m).unwrap();
                // A duplicate, rejected.
                assert!(est.push_boat(*m).is_err());
            }
        }
        // Invalid and absurd measurements.
        let _ = est.push_drone(DroneMeasurement::Baro(DroneBaro {
            t: f64::NAN,
            altitude: 0.0,
        }));
        let _ = est.push_drone(DroneMeasurement::Baro(DroneBaro {
            t: sd.t + 100.0,
            altitude: 0.0,
        }));
        if k % 50 == 7 {
            let _ = est.push_boat(BoatMeasurement::Gnss(BoatGnss {
                t: sd.t - 0.01,
                position: Vector2::new(1e4, 0.0),
                velocity: Vector2::zeros(),
            }));
        }
        let t = sd.t;
        let _ = est.push_heave(HeaveSample {
            t,
            height: 0.5 * (std::f64::consts::TAU * t / 7.0).sin(),
            vertical_accel: -0.5
                * (std::f64::consts::TAU / 7.0).powi(2)
                * (std::f64::consts::TAU * t / 7.0).sin(),
        });
        est.predict_to(t, &sd.u, &sb.u).unwrap();
        if k % 200 == 199 {
            est.update_heave().unwrap();
            est.predict_deck(t, 0.05, &mut horizon).unwrap();
        }
        let _ = est.combined();
        let _ = est.disturbance_parameters();
    }
    let during = allocations() - before;

    let c = *est.boat().counters();
    println!(
        "allocations during {} steps: {during}; boat counters {c:?}",
        drone.steps.len()
    );
    assert!(c.replays > 300 && c.gated > 0 && c.rejected_duplicate > 0);
    assert!(est.drone().counters().rejected_non_finite > 0);
    assert!(est.heave().estimate().is_some());
    assert_eq!(during, 0, "the estimator allocated {during} times");
}
