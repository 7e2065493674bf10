//! The landing state machine on scripted planners (the closed loops on the generated solvers
//! are in `landing-sim/tests`): transitions, binaries, aborts and command validity.

use mpcgen_runtime::estimation::DeckPoint;
use mpcgen_runtime::landing::*;

const N: usize = 40;
const DT: f64 = 0.1;

/// Plans the relative position decaying exponentially towards zero with time constant `tau`;
/// can be told to fail or to return NaN.
struct Scripted {
    tau: f64,
    fail: bool,
    nan: bool,
    resets: usize,
}

impl HorizontalPlanner for Scripted {
    fn horizon(&self) -> usize {
        N
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn plan(
        &mut self,
        r: &HorizontalRequest,
        rel: &mut [[f64; 2]],
    ) -> Result<(HorizontalCommand, SolveReport), PlannerFailure> {
        if self.fail {
            return Err(PlannerFailure {
                status: "Scripted".into(),
                iterations: 3,
            });
        }
        let p = [
            r.drone.position[0] - r.boat.position[0],
            r.drone.position[1] - r.boat.position[1],
        ];
        for (i, q) in rel.iter_mut().enumerate() {
            let f = (-(i as f64) * DT / self.tau).exp();
            *q = [p[0] * f, p[1] * f];
        }
        let v = if self.nan { f64::NAN } else { 0.1 };
        Ok((
            HorizontalCommand {
                roll: 0.0,
                pitch: v,
                yaw_rate: 0.0,
                boat_thrust: 5.0, // above the limit: must be clamped
                boat_yaw_rate: 0.0,
            },
            SolveReport {
                iterations: 1,
                converged: true,
                relaxed: false,
            },
        ))
    }
    fn reset(&mut self) {
        self.resets += 1;
    }
}

/// Sinks at 0.5 m/s where some stage is inside the landing set, holds otherwise; records the
/// stages it was given.
struct Sink {
    fail: bool,
    last: Vec<VerticalStage>,
}

impl VerticalPlanner for Sink {
    fn horizon(&self) -> usize {
        N
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn plan(
        &mut self,
        _h: f64,
        _w: f64,
        s: &[VerticalStage],
    ) -> Result<(f64, SolveReport), PlannerFailure> {
        self.last.clear();
        self.last.extend_from_slice(s);
        if self.fail {
            return Err(PlannerFailure {
                status: "PrimalInfeasible".into(),
                iterations: 7,
            });
        }
        let w = if s.iter().any(|s| s.inside) {
            -0.5
        } else {
            0.0
        };
        Ok((
            w,
            SolveReport {
                iterations: 1,
                converged: true,
                relaxed: false,
            },
        ))
    }
    fn reset(&mut self) {}
}

fn controller() -> LandingController<Scripted, Sink> {
    LandingController::new(
        LandingConfig::default(),
        Scripted {
            tau: 1.0,
            fail: false,
            nan: false,
            resets: 0,
        },
        Sink {
            fail: false,
            last: vec![],
        },
    )
    .unwrap()
}

fn flat_deck(t: f64) -> [DeckPoint; N + 1] {
    core::array::from_fn(|i| DeckPoint {
        t: t + i as f64 * DT,
        height: 1.0,
        vertical_velocity: 0.0,
    })
}

fn obs<'a>(t: f64, x: f64, z: f64, deck: &'a [DeckPoint]) -> Observation<'a> {
    Observation {
        t,
        drone: DroneHorizontalState {
            position: [x, 0.0],
            ..Default::default()
        },
        altitude: z,
        vertical_velocity: 0.0,
        boat: BoatHorizontalState::default(),
        drone_disturbance: [0.0; 2],
        boat_drift: [0.0; 2],
        vertical_disturbance: 0.0,
        vertical_sigma: [0.0; 2],
        deck_sigma: [0.0; 2],
        own_reliable: true,
        other_reliable: true,
        deck: Some(deck),
        mission: BoatMission::default(),
        relative_fix_age: f64::INFINITY,
    }
}

fn assert_valid(o: &ControlOutput, l: &CommandLimits) {
    let d = o.drone;
    for v in [d.roll, d.pitch, d.yaw_rate, d.w] {
        assert!(v.is_finite());
    }
    assert!(d.roll.abs() <= l.tilt_max && d.pitch.abs() <= l.tilt_max);
    assert!(d.yaw_rate.abs() <= l.yaw_rate_max);
    assert!(d.w >= l.w_cmd_min && d.w <= l.w_cmd_max);
    if let Some(b) = o.boat {
        assert!(b.thrust >= l.boat_thrust_min && b.thrust <= l.boat_thrust_max);
        assert!(b.yaw_rate.abs() <= l.boat_yaw_rate_max);
    }
}

#[test]
fn approach_far_away_keeps_the_floor_and_does_not_start() {
    let mut c = controller();
    let deck = flat_deck(0.0);
    let o = c.step(&obs(0.0, 10.0, 9.0, &deck));
    assert_eq!(o.phase, Phase::Approach);
    assert_eq!(o.event, None);
    assert_eq!(o.inside_stages, 0);
    assert!(c.vertical().last.iter().all(|s| !s.inside));
    assert_eq!(o.drone.w, 0.0);
    assert_eq!(o.boat.unwrap().thrust, 2.5, "clamped to the boat's limit");
}

#[test]
fn no_landing_without_a_deck_forecast_or_with_an_unreliable_estimate() {
    let mut c = controller();
    let deck = flat_deck(0.0);
    let mut o = obs(0.0, 1.0, 4.0, &deck);
    o.deck = None;
    assert_eq!(c.step(&o).phase, Phase::Approach);
    let mut o = obs(0.1, 1.0, 4.0, &deck);
    o.other_reliable = false;
    assert_eq!(c.step(&o).phase, Phase::Approach);
    assert_eq!(
        c.step(&obs(0.2, 1.0, 4.0, &deck)).event,
        Some(Event::LandingStarted)
    );
}

#[test]
fn binaries_follow_the_planned_distance() {
    let mut c = controller();
    let deck = flat_deck(0.0);
    // at 2.9 m the plan decays with τ = 1 s: d(i) = 2.9 e^{-0.1 i} < 1.6 from i = 6 on
    let o = c.step(&obs(0.0, 2.9, 5.0, &deck));
    assert_eq!(o.event, Some(Event::LandingStarted));
    let s = &c.vertical().last;
    for (i, st) in s.iter().enumerate() {
        let d = 2.9 * (-(i as f64) * 0.1f64).exp();
        assert!((st.distance - d).abs() < 1e-12);
        assert_eq!(st.inside, d < 1.6, "stage {i}");
    }
    assert_eq!(o.inside_stages, s.iter().filter(|s| s.inside).count());
    assert!(o.inside_stages > 30 && o.inside_stages < 41);
}

#[test]
fn scripted_descent_cuts_the_motors_at_the_cut_height() {
    let mut c = controller();
    let (mut z, mut x) = (4.0, 1.0);
    let mut cut_at = None;
    for k in 0..200 {
        let t = k as f64 * DT;
        let deck = flat_deck(t);
        let o = c.step(&obs(t, x, z, &deck));
        assert_valid(&o, &c.config().limits);
        if o.cut_motors {
            cut_at = Some(z - 1.0);
            break;
        }
        z += o.drone.w * DT;
        x *= 0.9;
    }
    let dh = cut_at.expect("motors cut");
    assert!(dh <= 0.1 && dh > 0.0, "cut at Δh = {dh}");
    assert_eq!(c.phase(), Phase::MotorsCut);
    assert_eq!(c.counters().aborts, 0);
    // terminal: stays cut
    let deck = flat_deck(30.0);
    assert!(c.step(&obs(30.0, 0.0, 1.0, &deck)).cut_motors);
}

#[test]
fn unreliable_other_vehicle_aborts_climbs_and_retries() {
    let mut c = controller();
    let deck = flat_deck(0.0);
    assert_eq!(
        c.step(&obs(0.0, 0.5, 2.0, &deck)).event,
        Some(Event::LandingStarted)
    );
    let mut o = obs(0.1, 0.5, 2.0, &deck);
    o.other_reliable = false;
    let out = c.step(&o);
    assert_eq!(out.event, Some(Event::Aborted(AbortReason::Unreliable)));
    assert_eq!(out.phase, Phase::GoAround);
    assert!(out.drone.w > 1.0, "climbs: {}", out.drone.w);
    // climb while unreliable; no retry before reaching the height and the delay
    let mut z = 3.0;
    let mut retried = None;
    for k in 2..200 {
        let t = k as f64 * DT;
        let deck = flat_deck(t);
        let mut o = obs(t, 0.5, z, &deck);
        o.other_reliable = t > 5.0;
        let out = c.step(&o);
        assert_valid(&out, &c.config().limits);
        if out.event == Some(Event::Retry) {
            retried = Some((t, z - 1.0));
            break;
        }
        z += out.drone.w * DT;
    }
    let (t, dh) = retried.expect("retried");
    assert!(t > 5.0, "not while unreliable");
    assert!(dh > 3.5, "at the go-around height: {dh}");
    assert_eq!(c.counters().aborts, 1);
    let deck = flat_deck(t + 0.1);
    assert_eq!(
        c.step(&obs(t + 0.1, 0.5, z, &deck)).event,
        Some(Event::LandingStarted)
    );
}

#[test]
fn solver_failures_abort_with_valid_commands() {
    // vertical failure
    let mut c = controller();
    let deck = flat_deck(0.0);
    c.step(&obs(0.0, 0.5, 2.0, &deck));
    c.vertical_fail_for_test();
    let out = c.step(&obs(0.1, 0.5, 2.0, &deck));
    assert_eq!(out.event, Some(Event::Aborted(AbortReason::VerticalSolver)));
    assert_valid(&out, &c.config().limits);
    assert!(out.drone.w > 0.0);

    // non-finite horizontal output
    let mut c = LandingController::new(
        LandingConfig::default(),
        Scripted {
            tau: 1.0,
            fail: false,
            nan: true,
            resets: 0,
        },
        Sink {
            fail: false,
            last: vec![],
        },
    )
    .unwrap();
    let out = c.step(&obs(0.0, 0.5, 2.0, &deck));
    assert_eq!(out.phase, Phase::Approach, "no landing without a plan");
    assert!(matches!(out.horizontal, SolveOutcome::Failed(_)));
    assert_eq!(out.boat, None);
    assert_eq!((out.drone.roll, out.drone.pitch), (0.0, 0.0));
    assert_valid(&out, &c.config().limits);
    assert_eq!(c.horizontal().resets, 1);

    // horizontal failure during the landing
    let mut c = controller();
    c.step(&obs(0.0, 0.5, 2.0, &deck));
    c.horizontal_fail_for_test();
    let out = c.step(&obs(0.1, 0.5, 2.0, &deck));
    assert_eq!(
        out.event,
        Some(Event::Aborted(AbortReason::HorizontalSolver))
    );
    assert_valid(&out, &c.config().limits);
}

#[test]
fn leaving_the_feasible_set_aborts() {
    let mut c = controller();
    let deck = flat_deck(0.0);
    c.step(&obs(0.0, 1.0, 3.0, &deck));
    assert_eq!(c.phase(), Phase::Landing);
    // 1.5 m out at 0.5 m above the deck: the cone wants 1.67 m
    let out = c.step(&obs(0.1, 1.5, 1.5, &deck));
    assert_eq!(
        out.event,
        Some(Event::Aborted(AbortReason::LeftFeasibleSet))
    );
}

#[test]
fn nan_state_never_gives_a_nan_command() {
    let mut c = controller();
    let deck = flat_deck(0.0);
    c.step(&obs(0.0, 0.5, 2.0, &deck));
    let out = c.step(&obs(0.1, f64::NAN, f64::NAN, &deck));
    assert_valid(&out, &c.config().limits);
    assert_eq!(out.phase, Phase::GoAround);
    assert_eq!(out.drone.w, c.config().go_around_climb_rate);
}

#[test]
fn mismatched_grids_are_refused() {
    struct Short;
    impl VerticalPlanner for Short {
        fn horizon(&self) -> usize {
            50
        }
        fn dt(&self) -> f64 {
            DT
        }
        fn plan(
            &mut self,
            _: f64,
            _: f64,
            _: &[VerticalStage],
        ) -> Result<(f64, SolveReport), PlannerFailure> {
            unreachable!()
        }
        fn reset(&mut self) {}
    }
    let r = LandingController::new(
        LandingConfig::default(),
        Scripted {
            tau: 1.0,
            fail: false,
            nan: false,
            resets: 0,
        },
        Short,
    );
    assert!(matches!(r, Err(SetupError::Grid { .. })));
}

trait FailForTest {
    fn vertical_fail_for_test(&mut self);
    fn horizontal_fail_for_test(&mut self);
}

impl FailForTest for LandingController<Scripted, Sink> {
    fn vertical_fail_for_test(&mut self) {
        self.vertical_mut().fail = true;
    }
    fn horizontal_fail_for_test(&mut self) {
        self.horizontal_mut().fail = true;
    }
}

/// A planner pair that keeps its plans: the horizontal plan pitches `0.01·(i + 1)` at stage
/// `i`, the vertical plan sinks at `0.3 + 0.01·i` m/s; either can be told to fail or to stop
/// at its cap.
struct Keeping {
    inner: Scripted,
    capped: bool,
}

impl HorizontalPlanner for Keeping {
    fn horizon(&self) -> usize {
        N
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn plan(
        &mut self,
        r: &HorizontalRequest,
        rel: &mut [[f64; 2]],
    ) -> Result<(HorizontalCommand, SolveReport), PlannerFailure> {
        let (c, mut rep) = self.inner.plan(r, rel)?;
        rep.converged = !self.capped;
        Ok((
            HorizontalCommand {
                pitch: 0.01,
                // a roll only the capped solve commands: it must not be flown
                roll: if self.capped { 0.3 } else { 0.0 },
                ..c
            },
            rep,
        ))
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn planned_commands(&self, commands: &mut [HorizontalCommand]) -> usize {
        for (i, c) in commands.iter_mut().enumerate() {
            *c = HorizontalCommand {
                pitch: 0.01 * (i + 1) as f64,
                ..Default::default()
            };
        }
        commands.len()
    }
}

struct KeepingSink {
    fail: bool,
}

impl VerticalPlanner for KeepingSink {
    fn horizon(&self) -> usize {
        N
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn plan(
        &mut self,
        _h: f64,
        _w: f64,
        _s: &[VerticalStage],
    ) -> Result<(f64, SolveReport), PlannerFailure> {
        if self.fail {
            return Err(PlannerFailure {
                status: "NumericalFailure".into(),
                iterations: 4,
            });
        }
        Ok((
            -0.3,
            SolveReport {
                iterations: 1,
                converged: true,
                relaxed: false,
            },
        ))
    }
    fn reset(&mut self) {}
    fn planned_commands(&self, commands: &mut [f64]) -> usize {
        for (i, w) in commands.iter_mut().enumerate() {
            *w = -0.3 - 0.01 * i as f64;
        }
        commands.len()
    }
}

fn keeping(fallback_steps: usize) -> LandingController<Keeping, KeepingSink> {
    LandingController::new(
        LandingConfig {
            fallback_steps,
            ..LandingConfig::default()
        },
        Keeping {
            inner: Scripted {
                tau: 1.0,
                fail: false,
                nan: false,
                resets: 0,
            },
            capped: false,
        },
        KeepingSink { fail: false },
    )
    .unwrap()
}

#[test]
fn a_failed_horizontal_solve_flies_the_last_plan_on_then_aborts() {
    for capped in [false, true] {
        let mut c = keeping(3);
        let deck = flat_deck(0.0);
        let o = c.step(&obs(0.0, 0.5, 2.0, &deck));
        assert_eq!(o.event, Some(Event::LandingStarted));
        assert_eq!(o.horizontal_fallback, 0);
        c.horizontal_mut().inner.fail = !capped;
        c.horizontal_mut().capped = capped;
        for k in 1..=3 {
            let o = c.step(&obs(0.1 * k as f64, 0.5, 2.0, &deck));
            assert_eq!(o.phase, Phase::Landing, "capped {capped}, step {k}");
            assert_eq!(o.event, None);
            assert_eq!(o.horizontal_fallback, k);
            assert!((o.drone.pitch - 0.01 * (k + 1) as f64).abs() < 1e-15);
            assert_eq!(o.drone.roll, 0.0, "the capped command is not flown");
            assert!(o.boat.is_some());
            assert_valid(&o, &c.config().limits);
            assert_eq!(c.counters().horizontal_fallback_steps, k as u64);
            // the vertical stages take the distances of the plan shifted by k
            let d = 0.5 * (-((k + 1) as f64) * DT).exp();
            assert!((c.stages()[1].distance - d).abs() < 1e-12);
        }
        let o = c.step(&obs(0.4, 0.5, 2.0, &deck));
        assert_eq!(o.horizontal_fallback, 0);
        assert_eq!(
            o.event,
            Some(Event::Aborted(AbortReason::HorizontalSolver)),
            "capped {capped}"
        );
        assert!(o.drone.w > 0.0, "climbs");
        assert_eq!(c.counters().horizontal_fallback_steps, 3);
        assert_eq!(c.counters().aborts, 1);
    }
}

#[test]
fn a_failed_vertical_solve_flies_the_last_plan_on_then_aborts() {
    let mut c = keeping(2);
    let deck = flat_deck(0.0);
    let o = c.step(&obs(0.0, 0.5, 2.0, &deck));
    assert_eq!(o.event, Some(Event::LandingStarted));
    assert_eq!(o.drone.w, -0.3);
    c.vertical_mut().fail = true;
    for k in 1..=2 {
        let o = c.step(&obs(0.1 * k as f64, 0.5, 2.0, &deck));
        assert_eq!(o.event, None);
        assert_eq!(o.vertical_fallback, k);
        assert!((o.drone.w - (-0.3 - 0.01 * k as f64)).abs() < 1e-15);
        assert!(matches!(o.vertical, SolveOutcome::Failed(_)));
    }
    let o = c.step(&obs(0.3, 0.5, 2.0, &deck));
    assert_eq!(o.event, Some(Event::Aborted(AbortReason::VerticalSolver)));
    assert_eq!(o.vertical_fallback, 0);
    assert!(o.drone.w > 0.0, "climbs");
    let n = c.counters();
    assert_eq!((n.vertical_fallback_steps, n.vertical_failures), (2, 3));
}

#[test]
fn no_fallback_steps_abort_at_once() {
    let mut c = keeping(0);
    let deck = flat_deck(0.0);
    c.step(&obs(0.0, 0.5, 2.0, &deck));
    c.horizontal_mut().inner.fail = true;
    let o = c.step(&obs(0.1, 0.5, 2.0, &deck));
    assert_eq!(o.event, Some(Event::Aborted(AbortReason::HorizontalSolver)));
    assert_eq!(c.counters().horizontal_fallback_steps, 0);
}

fn controller_with(config: LandingConfig) -> LandingController<Scripted, Sink> {
    LandingController::new(
        config,
        Scripted {
            tau: 1.0,
            fail: false,
            nan: false,
            resets: 0,
        },
        Sink {
            fail: false,
            last: vec![],
        },
    )
    .unwrap()
}

/// With `require_relative_lock`, the landing starts only after the relative sensor has been
/// locked for `relative_lock_hold_s`: not without fixes, not with stale ones, and a break in
/// the lock starts the hold again.
#[test]
fn a_required_lock_is_held_before_the_descent_starts() {
    let mut c = controller_with(LandingConfig {
        require_relative_lock: true,
        relative_lock_hold_s: 1.0,
        ..LandingConfig::default()
    });
    let deck = flat_deck(0.0);
    let at = |t: f64, age: f64| Observation {
        relative_fix_age: age,
        ..obs(t, 1.0, 4.0, &deck)
    };
    let o = c.step(&at(0.0, f64::INFINITY));
    assert_eq!(
        (o.phase, o.relative_lock),
        (Phase::Approach, RelativeLock::Never)
    );
    // locked from 0.1 s on (the fix 0.05 s old), then lost at 0.6 s
    for k in 1..=5 {
        let o = c.step(&at(0.1 * k as f64, 0.05));
        assert_eq!(
            (o.phase, o.relative_lock),
            (Phase::Approach, RelativeLock::Locked)
        );
    }
    let o = c.step(&at(0.6, 0.6));
    assert_eq!(
        (o.phase, o.relative_lock),
        (Phase::Approach, RelativeLock::Lost)
    );
    // locked again from 0.7 s: the hold starts again, so no landing before 1.65 s
    let mut started = None;
    for k in 7..=20 {
        let t = 0.1 * k as f64;
        if c.step(&at(t, 0.05)).event == Some(Event::LandingStarted) {
            started = Some(t);
            break;
        }
    }
    let started = started.expect("lands once the lock is held");
    assert!((started - 1.7).abs() < 1e-9, "started at {started} s");
}

/// Without the requirement the lock does not gate the landing.
#[test]
fn without_the_requirement_the_landing_starts_unlocked() {
    let mut c = controller();
    let deck = flat_deck(0.0);
    let o = c.step(&obs(0.0, 1.0, 4.0, &deck));
    assert_eq!(o.relative_lock, RelativeLock::Never);
    assert_eq!(o.event, Some(Event::LandingStarted));
}

/// A lock once had and lost adds the lost-lock margins to both back-offs; locked or never
/// locked, the back-offs are the configured ones.
#[test]
fn a_lost_lock_widens_the_back_offs() {
    let cfg = LandingConfig {
        lost_lock_margin_m: 0.2,
        lost_lock_margin_mps: 0.1,
        ..LandingConfig::default()
    };
    let base = [cfg.region_margin_m, cfg.touchdown_margin_mps];
    let deck = flat_deck(0.0);
    for (age, extra) in [
        (f64::INFINITY, [0.0, 0.0]),
        (0.1, [0.0, 0.0]),
        (2.0, [0.2, 0.1]),
    ] {
        let mut c = controller_with(cfg);
        let o = c.step(&Observation {
            relative_fix_age: age,
            ..obs(0.0, 1.0, 4.0, &deck)
        });
        for i in 0..2 {
            assert!(
                (o.back_off[i] - base[i] - extra[i]).abs() < 1e-12,
                "age {age}: back-off {:?}",
                o.back_off
            );
        }
        assert!(c.vertical().last.iter().all(|s| {
            (s.height_margin - o.back_off[0]).abs() < 1e-12
                && (s.velocity_margin - o.back_off[1]).abs() < 1e-12
        }));
    }
}
