//! The simulated world: equilibria, determinism, contact with the deck, integration accuracy
//! and speed, and the sensors and link driven by it.

use std::time::Instant;

use mpcgen_runtime::estimation::TimedMeasurement;
use mpcgen_runtime::estimation::sensors::{BoatSensorConfig, DroneSensorConfig};
use mpcgen_runtime::sim::boat::{cruising_state, idx as bidx};
use mpcgen_runtime::sim::drone::{hover_state, idx as didx};
use mpcgen_runtime::sim::*;
use nalgebra::Vector2;

fn gusty_config(seed: u64) -> WorldConfig {
    WorldConfig {
        seed,
        wind: WindConfig::steady(6.0, 0.5).with_gusts(1.5, 2.0),
        deck: DeckMotion::heave_only(Waves::paper_landing()),
        boat_initial: cruising_state(0.0, 0.0, 0.0, 5.0),
        drone_initial: hover_state(-20.0, 3.0, 12.0, 0.0),
        ..WorldConfig::default()
    }
}

/// A command sequence that exercises every input.
fn commands(k: u64) -> (DroneCommand, BoatCommand) {
    let t = k as f64 * 0.005;
    (
        DroneCommand {
            phi: 0.1 * (0.7 * t).sin(),
            theta: 0.15 * (0.3 * t).cos(),
            psi_rate: 0.2 * (0.2 * t).sin(),
            w: 0.5 * (0.1 * t).sin(),
        },
        BoatCommand {
            thrust: 0.5 + 0.2 * (0.05 * t).sin(),
            yaw_rate: 0.05 * (0.1 * t).cos(),
        },
    )
}

#[test]
fn calm_world_with_zero_commands_stays_put() {
    let mut w = World::new(WorldConfig::default()).unwrap();
    let t0 = *w.truth();
    let t = *w.run(200 * 600, &DroneCommand::HOVER, &BoatCommand::default());
    assert_eq!(t.drone, t0.drone, "hover is exact: no drift in 10 min");
    assert_eq!(t.boat, t0.boat);
    assert_eq!(t.drone_mode, DroneMode::Flying);
    assert!((t.t - 600.0).abs() < 1e-9);
    assert_eq!(w.steps(), 120_000);
}

#[test]
fn same_seed_same_world_other_seed_other_gusts() {
    let mut a = World::new(gusty_config(17)).unwrap();
    let mut b = World::new(gusty_config(17)).unwrap();
    let mut c = World::new(gusty_config(18)).unwrap();
    let mut max_diff: f64 = 0.0;
    for k in 0..200 * 60 {
        let (dc, bc) = commands(k);
        let (x, y, z) = (*a.step(&dc, &bc), *b.step(&dc, &bc), *c.step(&dc, &bc));
        assert_eq!(x, y, "bitwise identical at step {k}");
        max_diff = max_diff.max((x.drone - z.drone).abs().max());
    }
    assert!(max_diff > 0.1, "other seed, other gusts: {max_diff}");
}

#[test]
fn rk4_at_200_hz_agrees_with_1000_hz() {
    let mut coarse = World::new(WorldConfig {
        boat_initial: cruising_state(0.0, 0.0, 0.0, 5.0),
        ..WorldConfig::default()
    })
    .unwrap();
    let mut fine = World::new(WorldConfig {
        rate_hz: 1000.0,
        ..*coarse.config()
    })
    .unwrap();
    for k in 0..200 * 30 {
        let (dc, bc) = commands(k);
        coarse.step(&dc, &bc);
        for _ in 0..5 {
            fine.step(&dc, &bc);
        }
    }
    let (c, f) = (coarse.truth(), fine.truth());
    assert!((c.t - f.t).abs() < 1e-9);
    let dd = (c.drone - f.drone).abs().max();
    let db = (c.boat - f.boat).abs().max();
    println!("30 s, 200 Hz vs 1 kHz: drone {dd:.2e}, boat {db:.2e}");
    assert!(dd < 1e-6 && db < 1e-8, "drone {dd}, boat {db}");
}

#[test]
fn rejects_slow_integration_and_bad_states() {
    let slow = WorldConfig {
        rate_hz: 100.0,
        ..WorldConfig::default()
    };
    assert!(World::new(slow).is_err());
    let mut bad = WorldConfig::default();
    bad.drone_initial[didx::VX] = f64::NAN;
    assert!(World::new(bad).is_err());
    let mut w = World::new(WorldConfig::default()).unwrap();
    let mut s = hover_state(0.0, 0.0, 5.0, 0.0);
    s[didx::Z] = f64::INFINITY;
    assert!(w.reset_drone(s).is_err());
}

#[test]
fn nan_commands_are_applied_as_hover() {
    let mut w = World::new(WorldConfig::default()).unwrap();
    let nan = DroneCommand {
        phi: f64::NAN,
        theta: f64::NAN,
        psi_rate: f64::NAN,
        w: f64::NAN,
    };
    let t = *w.step(
        &nan,
        &BoatCommand {
            thrust: f64::NAN,
            yaw_rate: f64::NAN,
        },
    );
    assert_eq!(t.drone_command, DroneCommand::HOVER);
    assert_eq!(t.boat_command, BoatCommand::default());
    assert!(t.drone.iter().chain(t.boat.iter()).all(|v| v.is_finite()));
}

/// Pitch that holds 5 m/s against the drag: g tan θ = D·5.
fn cruise_pitch() -> f64 {
    (0.1f64 * 5.0 / 9.81).atan()
}

/// A drone over the platform of a boat cruising east at 5 m/s, moving with it at the pitch
/// that holds that speed.
fn above_platform(height_above_deck: f64, heave: Waves) -> WorldConfig {
    let boat = BoatParams::default();
    let mut drone = hover_state(0.2, -0.1, boat.deck_height + height_above_deck, 0.0);
    drone[didx::VX] = 5.0;
    drone[didx::THETA] = cruise_pitch();
    WorldConfig {
        deck: DeckMotion::heave_only(heave),
        boat_initial: cruising_state(0.0, 0.0, 0.0, 5.0),
        drone_initial: drone,
        ..WorldConfig::default()
    }
}

/// Boat thrust that holds 5 m/s against the drag.
const CRUISE: BoatCommand = BoatCommand {
    thrust: 0.5,
    yaw_rate: 0.0,
};

#[test]
fn slow_descent_touches_down_on_the_platform_and_rides_with_the_boat() {
    let mut w = World::new(above_platform(3.0, Waves::calm())).unwrap();
    let descend = DroneCommand {
        theta: cruise_pitch() / 1.02, // k_θ θ_cmd = θ

        w: -0.5,
        ..DroneCommand::HOVER
    };
    let mut steps = 0;
    while w.touchdown().is_none() && steps < 200 * 30 {
        w.step(&descend, &CRUISE);
        steps += 1;
    }
    let td = *w.touchdown().expect("touched down");
    println!("{td:?}");
    // 3 m at 0.5 m/s after the 0.4 s lag: ≈ 6.4 s
    assert!((td.t - 6.4).abs() < 0.1, "touchdown at {}", td.t);
    assert!((td.relative_vertical_velocity + 0.5).abs() < 1e-3);
    assert!(td.on_platform && !td.motors_cut);
    assert!(td.horizontal_error < 0.3);
    assert!(td.relative_horizontal_velocity.norm() < 0.05);
    // then it rides on the deck while the boat turns
    let turn = BoatCommand {
        thrust: 0.5,
        yaw_rate: 0.2,
    };
    for _ in 0..200 * 10 {
        let t = *w.step(&descend, &turn);
        assert!(matches!(t.drone_mode, DroneMode::Landed { .. }));
        assert!((t.height_above_deck()).abs() < 1e-9);
        let fl = boat::Boat::to_boat_frame(&t.boat, &Vector2::new(t.drone[0], t.drone[1]));
        assert!((fl - td.deck_position).norm() < 1e-9, "fixed on the deck");
    }
    assert!(w.truth().boat[bidx::PSI] > 1.0, "the boat did turn");
}

#[test]
fn cut_motors_fall_onto_a_heaving_deck() {
    // deck rising at its fastest (phase 0: ḣ = 2π/10·0.8 ≈ 0.50 m/s at t = 0)
    let mut w = World::new(above_platform(0.1, Waves::paper_landing())).unwrap();
    w.cut_motors();
    let mut n = 0;
    while w.touchdown().is_none() && n < 400 {
        w.step(&DroneCommand::HOVER, &CRUISE);
        n += 1;
    }
    let td = *w.touchdown().expect("touched down");
    // relative fall: 0.1 = ½ g t² + 0.5 t → t ≈ 0.101 s; the step grid delays detection ≤ 5 ms
    assert!(td.motors_cut && td.on_platform);
    assert!((td.t - 0.101).abs() < 0.01, "{}", td.t);
    let expected = -9.81 * td.t
        - 0.8 * std::f64::consts::TAU / 10.0 * (td.t * 0.2 * std::f64::consts::PI).cos();
    assert!(
        (td.relative_vertical_velocity - expected).abs() < 0.02,
        "{td:?}"
    );
}

#[test]
fn descending_beside_the_boat_ends_in_the_water() {
    let mut cfg = above_platform(3.0, Waves::calm());
    cfg.drone_initial[didx::Y] = 10.0; // 10 m to the side of the deck
    let mut w = World::new(cfg).unwrap();
    let down = DroneCommand {
        w: -2.0,
        ..DroneCommand::HOVER
    };
    w.run(200 * 5, &down, &CRUISE);
    assert!(w.touchdown().is_none());
    assert!(matches!(w.drone_mode(), DroneMode::Crashed { .. }));
    let z = w.truth().drone[didx::Z];
    w.run(100, &DroneCommand::HOVER, &CRUISE);
    assert_eq!(w.truth().drone[didx::Z], z, "stays in the water");
}

#[test]
fn level_drone_drifts_with_the_mean_wind() {
    let cfg = WorldConfig {
        wind: WindConfig::steady(5.0, 0.0).with_gusts(1.0, 2.0),
        drone_initial: hover_state(0.0, 0.0, 50.0, 0.0),
        seed: 3,
        ..WorldConfig::default()
    };
    let mut w = World::new(cfg).unwrap();
    w.run(200 * 60, &DroneCommand::HOVER, &BoatCommand::default());
    // average over 20 min: the velocity follows the air, low-passed by the drag (τ = 10 s)
    let (mut vx, mut vy, n) = (0.0, 0.0, 200 * 1200);
    for _ in 0..n {
        let t = w.step(&DroneCommand::HOVER, &BoatCommand::default());
        vx += t.drone[didx::VX];
        vy += t.drone[didx::VY];
    }
    let (vx, vy) = (vx / n as f64, vy / n as f64);
    println!("mean drift ({vx:.3}, {vy:.3}) m/s in a 5 m/s wind with 1 m/s gusts");
    assert!((vx - 5.0).abs() < 0.3 && vy.abs() < 0.3);
}

#[test]
fn sensors_and_link_in_the_loop_are_deterministic() {
    fn run(seed: u64) -> (Vec<f64>, LinkStats) {
        let mut w = World::new(gusty_config(seed)).unwrap();
        let mut ds = DroneSensors::new(
            DroneSensorConfig::default(),
            derive_seed(seed, streams::DRONE_SENSORS),
        )
        .unwrap();
        let mut bs = BoatSensors::new(
            BoatSensorConfig::default(),
            DeckSensorConfig::default(),
            derive_seed(seed, streams::BOAT_SENSORS),
        )
        .unwrap();
        let mut link = Link::new(
            LinkConfig::default(),
            derive_seed(seed, streams::LINK_BOAT_TO_DRONE),
        )
        .unwrap();
        let mut trace = Vec::new();
        let (mut n_drone, mut n_boat) = (0, 0);
        for k in 0..=200 * 30 {
            // the initial state at t = 0 first, then after each step
            let truth = if k == 0 {
                *w.truth()
            } else {
                let (dc, bc) = commands(k - 1);
                *w.step(&dc, &bc)
            };
            for m in ds.sample_truth(&truth).iter() {
                assert_eq!(m.timestamp(), truth.t);
                n_drone += 1;
            }
            let b = bs.sample_truth(&truth);
            for m in b.iter() {
                // the boat sends its measurements to the drone
                link.send(truth.t, m);
                n_boat += 1;
            }
            if let Some(h) = b.heave {
                trace.push(h.height);
            }
            while let Some(d) = link.poll(truth.t) {
                assert!(d.arrived_at >= d.sent_at && d.payload.timestamp() == d.sent_at);
                trace.push(d.arrived_at);
            }
        }
        // 0 to 30 s inclusive: drone 100 + 10 + 20 Hz, boat 1 + 20 Hz, one more each at t = 0
        assert_eq!(n_drone, 30 * 130 + 3);
        assert_eq!(n_boat, 30 * 21 + 2);
        (trace, link.stats())
    }
    let (a, sa) = run(5);
    let (b, sb) = run(5);
    let (c, _) = run(6);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    assert_ne!(a, c);
    assert!(sa.delivered > 0);
}

/// Ten simulated minutes at 200 Hz with gusts and both vehicles' sensors: the world and the
/// sensors stay finite and keep producing samples. (How fast it runs is wall-clock time of
/// this machine: printed, not asserted.)
#[test]
fn ten_simulated_minutes_with_sensors_stay_finite() {
    let mut w = World::new(gusty_config(1)).unwrap();
    let mut ds = DroneSensors::new(DroneSensorConfig::default(), 1).unwrap();
    let mut bs =
        BoatSensors::new(BoatSensorConfig::default(), DeckSensorConfig::default(), 2).unwrap();
    let seconds = 600u64;
    let start = Instant::now();
    let mut samples = 0usize;
    for k in 0..200 * seconds {
        let (dc, bc) = commands(k);
        let t = *w.step(&dc, &bc);
        assert!(
            t.drone.iter().chain(t.boat.iter()).all(|v| v.is_finite()),
            "step {k}: the world is not finite"
        );
        samples += ds.sample_truth(&t).iter().count();
        samples += bs.sample_truth(&t).iter().count();
    }
    let elapsed = start.elapsed().as_secs_f64();
    println!(
        "{seconds} s simulated at 200 Hz with sensors in {:.1} ms: {:.0}× real time",
        elapsed * 1e3,
        seconds as f64 / elapsed
    );
    assert!(
        samples as u64 > seconds,
        "{samples} sensor samples in {seconds} s"
    );
}

#[test]
fn a_pitched_deck_is_met_where_the_drone_is() {
    // pitch ≈ 0.1 rad held for the test (a very slow sinusoid at its crest): the bow side of the
    // platform, 0.9 m forward, is 0.9·sin 0.1 ≈ 0.09 m lower than the centre
    let mut cfg = above_platform(1.0, Waves::calm());
    cfg.deck.pitch = Waves::single(10_000.0, 0.1, std::f64::consts::FRAC_PI_2).unwrap();
    cfg.drone_initial[didx::X] = 0.9;
    cfg.drone_initial[didx::Y] = 0.0;
    let mut w = World::new(cfg).unwrap();
    let descend = DroneCommand {
        theta: cruise_pitch() / 1.02,
        w: -0.3,
        ..DroneCommand::HOVER
    };
    let mut lowest_flying: f64 = f64::INFINITY;
    while w.touchdown().is_none() && w.time() < 20.0 {
        let t = *w.step(&descend, &CRUISE);
        if t.drone_mode == DroneMode::Flying {
            lowest_flying = lowest_flying.min(t.height_above_deck());
        }
    }
    let td = *w.touchdown().expect("touched down");
    let t = w.truth();
    let local_drop = td.deck_position.x * 0.1f64.sin();
    // the drone went below the centre's height before it met the deck under it
    assert!(lowest_flying < -0.8 * local_drop, "lowest {lowest_flying}");
    assert!(
        (t.height_above_deck() + local_drop).abs() < 2e-3,
        "{}",
        t.height_above_deck()
    );
    assert!(td.on_platform);
}
