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
