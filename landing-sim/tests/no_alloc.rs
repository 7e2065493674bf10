//! The control step of Algorithm 1 on the generated solvers allocates nothing after
//! construction: a counting allocator (this thread only) sees zero allocations over many steps
//! of the landing controller with the real horizontal and vertical adapters.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use landing_sim::horizontal::ShipLandingHorizontal;
use landing_sim::vertical::ShipLandingVertical;
use mpcgen_runtime::estimation::DeckPoint;
use mpcgen_runtime::landing::{
    BoatHorizontalState, BoatMission, DroneHorizontalState, LandingConfig, LandingController,
    Observation,
};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: forwards to the system allocator and only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn controller_step_does_not_allocate() {
    let mut controller = LandingController::new(
        LandingConfig::default(),
        ShipLandingHorizontal::new(),
        ShipLandingVertical::new(),
    )
    .expect("the generated solvers fit the controller");
    let deck = [DeckPoint {
        t: 0.0,
        height: 1.0,
        vertical_velocity: 0.0,
    }; 41];
    let mission = BoatMission {
        speed: 5.0,
        heading: 0.0,
    };
    // A drone closing in on a cruising boat, stepped on a crude kinematic model.
    let (mut x, mut altitude) = (-12.0f64, 6.0f64);
    let mut boat_x = 0.0f64;
    COUNTING.with(|c| c.set(true));
    drop(std::hint::black_box(Vec::<u8>::with_capacity(8)));
    COUNTING.with(|c| c.set(false));
    assert_eq!(
        ALLOCATIONS.load(Ordering::SeqCst),
        1,
        "the counter does not count"
    );
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    let mut finite = true;
    let (mut horizontal_iterations, mut vertical_iterations) = (0, 0);
    for step in 0..60 {
        let t = step as f64 * 0.1;
        let obs = Observation {
            t,
            drone: DroneHorizontalState {
                position: [x, 0.0],
                velocity: [6.0, 0.0],
                ..Default::default()
            },
            altitude,
            vertical_velocity: -0.5,
            boat: BoatHorizontalState {
                position: [boat_x, 0.0],
                velocity: [5.0, 0.0],
                heading: [0.0, 0.0],
            },
            drone_disturbance: [0.0; 2],
            boat_drift: [0.0; 2],
            vertical_disturbance: 0.0,
            vertical_sigma: [0.0; 2],
            deck_sigma: [0.0; 2],
            own_reliable: true,
            other_reliable: true,
            deck: Some(&deck),
            mission,
            relative_fix_age: f64::INFINITY,
        };
        let out = controller.step(&obs);
        finite &= format_free_is_finite(&out);
        horizontal_iterations += out.horizontal.iterations();
        vertical_iterations += out.vertical.iterations();
        x += 0.6;
        boat_x += 0.5;
        altitude = (altitude - 0.05).max(1.2);
    }
    COUNTING.with(|c| c.set(false));
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(finite, "a command was not finite");
    assert!(horizontal_iterations > 0, "the horizontal solver never ran");
    assert!(vertical_iterations > 0, "the vertical solver never ran");
    assert_eq!(after - before, 0, "the control step allocated");
}

/// Whether every drone command of a step is finite (without formatting, which allocates).
fn format_free_is_finite(out: &mpcgen_runtime::landing::ControlOutput) -> bool {
    let d = out.drone;
    [d.roll, d.pitch, d.yaw_rate, d.w]
        .iter()
        .all(|v| v.is_finite())
}
