//! The simulator's step path does not allocate: a counting global allocator (this test binary
//! only) sees no allocation while the world steps, the sensors sample and the link carries
//! messages.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mpcgen_runtime::estimation::sensors::{BoatSensorConfig, DroneSensorConfig};
use mpcgen_runtime::sim::boat::cruising_state;
use mpcgen_runtime::sim::*;

struct Counting;

thread_local! {
    // per thread, so that tests running in parallel do not count each other's allocations
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    if COUNTING.with(|c| c.get()) {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
    }
}

/// Allocations made by this thread while running `f`.
fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|a| a.get());
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|a| a.get()) - before
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_sampling_and_link_do_not_allocate() {
    let cfg = WorldConfig {
        wind: WindConfig::steady(6.0, 0.5).with_gusts(1.5, 2.0),
        deck: DeckMotion::heave_only(Waves::paper_landing()),
        boat_initial: cruising_state(0.0, 0.0, 0.0, 5.0),
        ..WorldConfig::default()
    };
    let mut world = World::new(cfg).unwrap();
    let mut ds = DroneSensors::new(DroneSensorConfig::default(), 1).unwrap();
    let mut bs = BoatSensors::new(BoatSensorConfig::rtk(), DeckSensorConfig::default(), 2).unwrap();
    let outages = vec![Outage {
        start: 10.0,
        end: 12.0,
    }];
    let mut link = Link::new(
        LinkConfig {
            outages,
            ..LinkConfig::default()
        },
        3,
    )
    .unwrap();
    let drone_cmd = DroneCommand {
        theta: 0.05,
        w: -0.2,
        ..DroneCommand::HOVER
    };
    let boat_cmd = BoatCommand {
        thrust: 0.5,
        yaw_rate: 0.02,
    };
    let mut received = 0usize;

    let allocations = allocations_in(|| {
        for _ in 0..200 * 30 {
            let t = *world.step(&drone_cmd, &boat_cmd);
            let d = ds.sample_truth(&t);
            for m in d.iter() {
                link.send(t.t, m);
            }
            let _ = bs.sample_truth(&t);
            while let Some(m) = link.poll(t.t) {
                received += usize::from(m.arrived_at >= m.sent_at);
            }
            if t.height_above_deck() < 0.5 {
                world.cut_motors();
            }
        }
    });

    assert_eq!(allocations, 0);
    assert!(received > 1000);
}

#[test]
fn the_counter_sees_allocations() {
    let n = allocations_in(|| {
        let v: Vec<u64> = (0..100).collect();
        std::hint::black_box(v);
    });
    assert!(n >= 1);
}
