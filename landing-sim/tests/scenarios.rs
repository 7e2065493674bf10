//! The paper's outcomes in closed loop on the generated solvers, one seeded run per scenario
//! file of `specs/scenarios/` (Figs. 8–10 and a link loss during the descent).

use std::path::PathBuf;

use landing_sim::{Run, Scenario};

fn run(name: &str) -> Run {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../specs/scenarios")
        .join(format!("{name}.yaml"));
    let scenario = Scenario::load(&path).unwrap_or_else(|e| panic!("{}", e.short()));
    let run = landing_sim::run(&scenario).expect("run starts");
    println!("{name}: {:#?}", run.summary);
    run
}

fn touchdown_phase_rows(run: &Run) -> impl Iterator<Item = &landing_sim::LogRow> {
    run.log.iter().filter(|r| r.phase != 4)
}

#[test]
fn fig8_moving_boat_lands_with_small_error_and_no_violation() {
    let r = run("moving_boat");
    let s = &r.summary;
    assert!(s.landed, "lands on the platform");
    assert_eq!(s.safety_violations, 0);
    assert_eq!(s.aborts, 0);
    // once within 20 cm of the deck, the horizontal error stays below 0.5 m
    let mut below = false;
    let mut worst: f64 = 0.0;
    for row in touchdown_phase_rows(&r) {
        below |= row.height_above_deck < 0.2;
        if below {
            worst = worst.max(row.distance);
        }
    }
    assert!(below, "reached 20 cm above the deck");
    assert!(worst < 0.5, "horizontal error below 0.2 m: {worst}");
    assert!(s.touchdown_horizontal_error_m.unwrap() < 0.5);
    assert_eq!(s.max_horizontal_error_below_0_2m_m, Some(worst));
    // the relative distance converged from 20 m
    assert!(r.log[0].distance > 15.0);
    // every solve within the 100 ms step
    assert!(s.max_horizontal_solve_us < s.step_budget_us);
    assert!(s.max_vertical_solve_us < s.step_budget_us);
}

#[test]
fn fig9_wind_without_compensation_does_not_land_cleanly() {
    let r = run("wind_uncompensated");
    let s = &r.summary;
    assert!(
        s.safety_violations > 0 || s.aborts >= 2,
        "violations {} aborts {}",
        s.safety_violations,
        s.aborts
    );
    // the steady-state offset: after the transient the drone is kept away from the centre
    let late: Vec<f64> = r
        .log
        .iter()
        .filter(|x| x.t > 15.0 && x.phase != 4)
        .map(|x| x.distance)
        .collect();
    if !late.is_empty() {
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        assert!(mean > 0.5, "steady-state offset {mean}");
    }
}

#[test]
fn fig9_wind_with_compensation_lands_without_violation() {
    let r = run("wind");
    let s = &r.summary;
    assert!(s.landed);
    assert_eq!(s.safety_violations, 0);
    assert!(s.touchdown_horizontal_error_m.unwrap() < 0.5);
    // the wind estimate converged to D·v_wind (15 m/s north: 1.5 m/s²)
    let last = touchdown_phase_rows(&r).last().unwrap();
    assert!(
        (last.est_wind[1] - last.true_wind[1]).abs() < 0.4,
        "{last:?}"
    );
}

#[test]
fn fig10_waves_touchdown_velocity_within_the_constraint() {
    let r = run("waves");
    let s = &r.summary;
    assert!(s.landed);
    assert_eq!(s.safety_violations, 0);
    // the powered descent ends inside the touchdown constraint (at the cut height) ...
    let w_cut = s.motor_cut_relative_vertical_velocity_mps.unwrap();
    let limit = s.motor_cut_velocity_limit_mps.unwrap();
    assert!(w_cut >= limit, "at the cut: {w_cut} < {limit}");
    assert!(s.motor_cut_height_m.unwrap() <= 0.2);
    // ... and the impact after the free fall from there stays above w_min
    let w_td = s.touchdown_relative_vertical_velocity_mps.unwrap();
    assert!(w_td >= r.config.touchdown.w_min, "impact {w_td}");
    // the deck did heave during the approach
    let (lo, hi) = r
        .log
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x.deck[0]), b.max(x.deck[0]))
        });
    assert!(hi - lo > 0.8, "deck range {lo}..{hi}");
}

#[test]
fn link_loss_during_descent_goes_around_within_a_second_and_lands_after() {
    let r = run("link_loss");
    let s = &r.summary;
    let (start, end) = (5.0, 9.0);
    // descending when the link went down
    let at_start = r.log.iter().find(|x| x.t >= start).unwrap();
    assert_eq!(at_start.phase, 1, "landing when the link goes down");
    let first = *s.abort_times_s.first().expect("aborted");
    assert!(first >= start && first - start <= 1.0, "abort at {first} s");
    assert_eq!(s.abort_reasons[0], "Unreliable");
    // climbing in the go-around
    let climb = r
        .log
        .iter()
        .filter(|x| x.t > first && x.t < first + 1.0)
        .all(|x| x.drone_cmd[3] > 0.0);
    assert!(climb);
    assert!(s.landed, "lands after the link returns");
    assert!(s.touchdown_time_s.unwrap() > end);
    assert_eq!(s.safety_violations, 0);
}

#[test]
fn runs_are_deterministic_for_a_seed() {
    let a = run("moving_boat");
    let b = run("moving_boat");
    assert_eq!(a.log.len(), b.log.len());
    for (x, y) in a.log.iter().zip(&b.log) {
        let (mut x, mut y) = (*x, *y);
        (x.h_us, x.v_us, y.h_us, y.v_us) = (0.0, 0.0, 0.0, 0.0);
        assert_eq!(x, y);
    }
}
