//! Randomised landings over the envelope of issue 15 (boat 0–8 m/s, wind 0–10 m/s, heave
//! 0–0.8 m, link drops up to 10 %), with the plant's parameters drawn around the model's:
//!
//! ```text
//! cargo run --release -p landing-sim --example envelope -- RUNS SPREAD DRAG_SPREAD [FIRST_SEED]
//! ```
//!
//! prints one line per run that was not clean and a table of the outcomes. The drone has its
//! marker camera and UWB (the scenarios' default) unless `NO_RELATIVE=1`; `STANDARD=1` gives
//! the boat the real 1 Hz NMEA GNSS; `LOCK=1` requires the relative lock before the descent.

use std::path::PathBuf;

use landing_sim::Scenario;
use landing_sim::envelope::{Envelope, Outcome};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: f64| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(d);
    let runs = arg(0, 100.0) as u64;
    let mut envelope = Envelope::issue15().with_plant_error(arg(1, 0.0), arg(2, 0.0));
    // PAPER=1: the paper campaign's conditions with the unmodelled effects on
    if std::env::var_os("PAPER").is_some() {
        envelope = Envelope {
            plant_spread: envelope.plant_spread,
            drag_spread: envelope.drag_spread,
            ..Envelope::paper_with_model_error()
        };
    }
    let first = arg(3, 1.0) as u64;
    let base =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/scenarios/moving_boat.yaml");
    let mut base = Scenario::load(&base).unwrap_or_else(|e| panic!("{}", e.short()));
    // STANDARD=1: the real boat's 1 Hz NMEA GNSS; NO_RELATIVE=1: without the marker camera
    // and UWB; LOCK=1: the relative lock required before the descent
    if std::env::var_os("STANDARD").is_some() {
        base.boat.gnss = landing_sim::scenario::Gnss::Standard;
    }
    if std::env::var_os("NO_RELATIVE").is_some() {
        base.sensing = landing_sim::relative::SensingSpec::off();
    }
    if std::env::var_os("LOCK").is_some() {
        base.landing.require_relative_lock = Some(true);
    }
    // NO_BACK_OFF=1: fly without the vertical plan's back-off (to see what it does)
    if std::env::var_os("NO_BACK_OFF").is_some() {
        base.landing.touchdown_margin_mps = Some(0.0);
        base.landing.region_margin_m = Some(0.0);
        base.landing.uncertainty_factor = Some(0.0);
    }
    let mut counts = [0u32; 4];
    // the paper's criterion: below 0.5 m horizontally once within 0.2 m of the deck
    let mut criterion = 0u32;
    let mut errors = Vec::new();
    for seed in first..first + runs {
        let s = envelope.draw(&base, seed);
        let run = landing_sim::run(&s).expect("run starts");
        let o = Outcome::of(&run.summary);
        if std::env::var("DUMP_SEED").ok().and_then(|v| v.parse().ok()) == Some(seed) {
            landing_sim::output::write_log(&run, std::path::Path::new("/tmp/dump.csv")).unwrap();
        }
        counts[o as usize] += 1;
        // the largest error once within 0.2 m of the deck (sampled at the control steps; the
        // touchdown error when none of them was that low, after a cut higher up)
        let below = run
            .summary
            .max_horizontal_error_below_0_2m_m
            .or(run.summary.touchdown_horizontal_error_m);
        if below.is_some_and(|e| e < 0.5) {
            criterion += 1;
        } else {
            println!("seed {seed}: the paper's criterion fails, error below 0.2 m {below:?}");
        }
        if let Some(e) = run.summary.touchdown_horizontal_error_m {
            errors.push(e);
        }
        if o != Outcome::Clean {
            let r = &run.summary;
            println!(
                "seed {seed}: {o:?}, violations {}, aborts {}, cut w_rel {:?} (limit {:?}), k_w {:?} tau_w {:?}",
                r.safety_violations,
                r.aborts,
                r.motor_cut_relative_vertical_velocity_mps,
                r.motor_cut_velocity_limit_mps,
                s.plant.drone.k_w,
                s.plant.drone.tau_w
            );
        }
    }
    errors.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        errors
            .get(((errors.len() as f64 - 1.0) * q).round() as usize)
            .copied()
    };
    println!(
        "{runs} runs: clean {}, landed with violations {}, motors on at touchdown {}, not landed {}; \
         touchdown error median {:?} m, p99 {:?} m; paper's criterion in {criterion}",
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        pct(0.5),
        pct(0.99)
    );
}
