//! The paper campaign under model error (issue 15's criterion), behind `--ignored` because it
//! flies 200 landings (about a minute in release): boat up to 5 m/s, wind up to 10 m/s, heave up
//! to 0.8 m, link drops up to 10 %, every Table 1 parameter of the plant within ±15 % of the
//! model's, drag within ±30 %, and the unmodelled effects (quadratic drag, thrust lag, ground
//! effect, vertical gusts, current) on. At least 99 % must land cleanly: on the platform, no
//! safety violation, the motors cut before the touchdown.
//!
//! `cargo test --release -p landing-sim --test envelope -- --ignored --nocapture`

use std::path::PathBuf;

use landing_sim::Scenario;
use landing_sim::envelope::{Envelope, Outcome};

#[test]
#[ignore = "200 closed-loop landings; run with --ignored"]
fn paper_campaign_under_model_error_lands_cleanly_in_99_percent() {
    let base =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/scenarios/moving_boat.yaml");
    let base = Scenario::load(&base).unwrap_or_else(|e| panic!("{}", e.short()));
    let envelope = Envelope::paper_with_model_error();
    let runs = 200;
    let mut clean = 0;
    for seed in 1..=runs {
        let s = envelope.draw(&base, seed);
        let r = landing_sim::run(&s).expect("run starts");
        match Outcome::of(&r.summary) {
            Outcome::Clean => clean += 1,
            o => println!("seed {seed}: {o:?}: {:?}", r.summary),
        }
    }
    println!("{clean} of {runs} clean");
    assert!(
        clean as f64 >= 0.99 * runs as f64,
        "{clean} of {runs} clean"
    );
}

/// Issue 16's targets, behind `--ignored` (100 landings): the issue-15 envelope (boat up to
/// 8 m/s, wind up to 10 m/s, heave up to 0.8 m, link drops up to 10 %; plant = model) with the
/// boat's standard 1 Hz, σ 0.5 m GNSS and the drone's marker camera and UWB on: every run
/// clean, the paper's criterion (below 0.5 m horizontally once within 0.2 m of the deck) in
/// every run, touchdown error median ≤ 5 cm and p99 ≤ 15 cm.
///
/// `cargo test --release -p landing-sim --test envelope standard -- --ignored --nocapture`
#[test]
#[ignore = "100 closed-loop landings; run with --ignored"]
fn standard_gnss_with_relative_sensing_meets_the_issue_16_targets() {
    let base =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/scenarios/moving_boat.yaml");
    let mut base = Scenario::load(&base).unwrap_or_else(|e| panic!("{}", e.short()));
    base.boat.gnss = landing_sim::scenario::Gnss::Standard;
    assert!(base.sensing.camera.enabled && base.sensing.uwb.enabled);
    let envelope = Envelope::issue15();
    let runs = 100;
    let (mut clean, mut criterion, mut errors) = (0, 0, Vec::new());
    for seed in 1..=runs {
        let r = landing_sim::run(&envelope.draw(&base, seed)).expect("run starts");
        let s = &r.summary;
        match Outcome::of(s) {
            Outcome::Clean => clean += 1,
            o => println!("seed {seed}: {o:?}: {s:?}"),
        }
        let below = s
            .max_horizontal_error_below_0_2m_m
            .or(s.touchdown_horizontal_error_m);
        criterion += below.is_some_and(|e| e < 0.5) as u32;
        errors.extend(s.touchdown_horizontal_error_m);
    }
    errors.sort_by(f64::total_cmp);
    let pct = |q: f64| errors[((errors.len() as f64 - 1.0) * q).round() as usize];
    let (median, p99) = (pct(0.5), pct(0.99));
    println!(
        "{clean} of {runs} clean, criterion in {criterion}; touchdown median {median:.3} m, \
         p99 {p99:.3} m"
    );
    assert_eq!(clean, runs, "clean runs");
    assert_eq!(criterion, runs as u32, "the paper's criterion");
    assert_eq!(errors.len(), runs as usize, "a touchdown in every run");
    assert!(median <= 0.05, "median {median} m");
    assert!(p99 <= 0.15, "p99 {p99} m");
}
