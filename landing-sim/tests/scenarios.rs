//! The paper's outcomes in closed loop on the generated solvers, for each scenario file of
//! `specs/scenarios/` (Figs. 8–10 and a link loss during the descent): once with the simulated
//! vehicles exactly the controller's model, and for three seeds with every Table 1 parameter of
//! the plant drawn within ±15 % of the model's and its drag within ±30 % (the controller keeps
//! the spec's model, so these are model errors). Every assertion holds for every variant.

use std::path::PathBuf;

use landing_sim::{Run, Scenario};
use rand::SeedableRng;

/// Seeds of the drawn plants.
const PLANT_SEEDS: [u64; 3] = [1, 2, 3];

fn load(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../specs/scenarios")
        .join(format!("{name}.yaml"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{}", e.short()))
}

fn run(scenario: &Scenario) -> Run {
    let run = landing_sim::run(scenario).expect("run starts");
    println!("{}: {:#?}", scenario.name, run.summary);
    run
}

/// The scenario as written, then with each drawn plant: `(label, run)`.
fn variants(name: &str) -> Vec<(String, Run)> {
    let nominal = load(name);
    let mut out = vec![(format!("{name} (plant = model)"), run(&nominal))];
    for seed in PLANT_SEEDS {
        let mut s = nominal.clone();
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        s.plant = nominal.plant.drawn(&mut rng, 0.15, 0.30);
        s.name = format!("{name} (plant drawn, seed {seed})");
        out.push((s.name.clone(), run(&s)));
    }
    out
}

fn flying_rows(run: &Run) -> impl Iterator<Item = &landing_sim::LogRow> {
    run.log.iter().filter(|r| r.phase != 4)
}

/// Lands on the platform, no safety violation, the motors cut before the touchdown.
fn assert_clean_landing(label: &str, r: &Run) {
    let s = &r.summary;
    assert!(s.landed, "{label}: lands on the platform");
    assert_eq!(s.safety_violations, 0, "{label}: safety violations");
    assert_eq!(
        s.touchdown_motors_cut,
        Some(true),
        "{label}: motors cut before the touchdown"
    );
}

#[test]
fn fig8_moving_boat_lands_with_small_error_and_no_violation() {
    for (label, r) in variants("moving_boat") {
        let s = &r.summary;
        assert_clean_landing(&label, &r);
        assert_eq!(s.aborts, 0, "{label}");
        // once within 20 cm of the deck, the horizontal error stays below 0.5 m
        let mut below = false;
        let mut worst: f64 = 0.0;
        for row in flying_rows(&r) {
            below |= row.height_above_deck < 0.2;
            if below {
                worst = worst.max(row.distance);
            }
        }
        assert!(below, "{label}: reached 20 cm above the deck");
        assert!(
            worst < 0.5,
            "{label}: horizontal error below 0.2 m: {worst}"
        );
        assert!(s.touchdown_horizontal_error_m.unwrap() < 0.5, "{label}");
        assert_eq!(s.max_horizontal_error_below_0_2m_m, Some(worst), "{label}");
        // the relative distance converged from 20 m
        assert!(r.log[0].distance > 15.0, "{label}");
        // Solve times are wall-clock figures of this machine: benches/ shows them (and
        // summary.json reports them); a test does not assert them.
    }
}

/// Mean absolute cross-track offset (m, boat frame, left) over `rows`.
fn mean_cross_track<'a>(rows: impl Iterator<Item = &'a landing_sim::LogRow>) -> Option<f64> {
    let v: Vec<f64> = rows.map(|x| x.rel_boat_frame[1].abs()).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Fig. 9, left: without disturbance compensation the 15 m/s crosswind leaves a steady
/// cross-track offset the MPC cannot remove, so the drone does not land in the minute in which
/// the compensated run (right, same wind, same seed) lands after about 11 s.
#[test]
fn fig9_wind_without_compensation_keeps_an_offset_and_does_not_land() {
    let (with, without) = (load("wind"), load("wind_uncompensated"));
    // the same conditions but for the compensation
    assert_eq!(with.seed, without.seed);
    assert_eq!(with.wind.speed, without.wind.speed);
    assert_eq!(with.wind.towards_deg, without.wind.towards_deg);
    assert_eq!(with.duration_s, without.duration_s);
    assert!(with.landing.compensate_disturbances && !without.landing.compensate_disturbances);
    for (label, r) in variants("wind_uncompensated") {
        let s = &r.summary;
        assert!(!s.landed, "{label}: landed without compensation");
        assert!(s.simulated_s >= without.duration_s - 0.1, "{label}");
        // the steady offset after the transient: the paper's δy
        let offset = mean_cross_track(r.log.iter().filter(|x| x.t > 15.0)).unwrap();
        assert!(offset > 0.5, "{label}: steady cross-track offset {offset}");
        // and it is the wind the MPC was not told about: the estimate was there
        let late = r.log.last().unwrap();
        assert!(late.est_wind[1] > 0.5 * late.true_wind[1], "{label}");
    }
}

/// Fig. 9, right: with the estimated wind in the MPC the offset goes (offset-free tracking),
/// the wind estimate is within 10 % of the truth, and the drone lands without a violation.
#[test]
fn fig9_wind_with_compensation_lands_offset_free_without_violation() {
    for (label, r) in variants("wind") {
        let s = &r.summary;
        assert_clean_landing(&label, &r);
        assert!(s.touchdown_horizontal_error_m.unwrap() < 0.5, "{label}");
        // the steady cross-track offset over the 3 s before the motor cut
        let cut = s.motor_cut_time_s.unwrap();
        let offset = mean_cross_track(r.log.iter().filter(|x| x.t > cut - 3.0 && x.t <= cut));
        let offset = offset.unwrap();
        assert!(offset < 0.15, "{label}: cross-track offset {offset}");
        // the wind estimate over the descent against D·v_wind (15 m/s north: about 1.5 m/s²)
        let descent: Vec<_> = r.log.iter().filter(|x| x.phase == 1).collect();
        let mean = |f: &dyn Fn(&landing_sim::LogRow) -> f64| {
            descent.iter().map(|x| f(x)).sum::<f64>() / descent.len() as f64
        };
        let (est, truth) = (mean(&|x| x.est_wind[1]), mean(&|x| x.true_wind[1]));
        assert!(
            (est - truth).abs() <= 0.1 * truth.abs(),
            "{label}: wind estimate {est} against {truth}"
        );
    }
}

#[test]
fn fig10_waves_touchdown_velocity_within_the_constraint() {
    for (label, r) in variants("waves") {
        let s = &r.summary;
        assert_clean_landing(&label, &r);
        // the powered descent ends inside the touchdown constraint (at the cut height) ...
        let w_cut = s.motor_cut_relative_vertical_velocity_mps.unwrap();
        let limit = s.motor_cut_velocity_limit_mps.unwrap();
        assert!(w_cut >= limit, "{label}: at the cut: {w_cut} < {limit}");
        assert!(s.motor_cut_height_m.unwrap() <= 0.2, "{label}");
        // ... and the impact after the free fall from there stays above w_min
        let w_td = s.touchdown_relative_vertical_velocity_mps.unwrap();
        assert!(w_td >= r.config.touchdown.w_min, "{label}: impact {w_td}");
        // the deck did heave during the approach
        let (lo, hi) = r
            .log
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x.deck[0]), b.max(x.deck[0]))
            });
        assert!(hi - lo > 0.8, "{label}: deck range {lo}..{hi}");
    }
}

#[test]
fn link_loss_during_descent_goes_around_within_a_second_and_lands_after() {
    for (label, r) in variants("link_loss") {
        let s = &r.summary;
        let (start, end) = (5.0, 9.0);
        // descending when the link went down
        let at_start = r.log.iter().find(|x| x.t >= start).unwrap();
        assert_eq!(
            at_start.phase, 1,
            "{label}: landing when the link goes down"
        );
        let first = *s.abort_times_s.first().expect("aborted");
        assert!(
            first >= start && first - start <= 1.0,
            "{label}: abort at {first} s"
        );
        assert_eq!(s.abort_reasons[0], "Unreliable", "{label}");
        // climbing in the go-around
        let climb = r
            .log
            .iter()
            .filter(|x| x.t > first && x.t < first + 1.0)
            .all(|x| x.drone_cmd[3] > 0.0);
        assert!(climb, "{label}");
        assert_clean_landing(&label, &r);
        assert!(
            s.touchdown_time_s.unwrap() > end,
            "{label}: lands after the link returns"
        );
    }
}

/// The same outage with the drone's marker camera and UWB on (the scenarios' default): the
/// camera's fixes keep the boat's estimate on the drone fresh, so the descent goes on through
/// the outage without an abort and lands cleanly.
#[test]
fn link_loss_with_relative_sensing_lands_through_the_outage() {
    let off = load("link_loss");
    assert!(!off.sensing.any_on(), "the file keeps the sensors off");
    let on = Scenario {
        sensing: Default::default(),
        ..off
    };
    let r = run(&on);
    let s = &r.summary;
    assert_eq!(s.aborts, 0, "no abort: {:?}", s.abort_reasons);
    assert_clean_landing("link loss, relative sensing on", &r);
    let descending = r
        .log
        .iter()
        .filter(|x| x.t >= 5.0 && x.t < 9.0)
        .all(|x| x.phase == 1);
    assert!(descending, "landing throughout the outage");
}

#[test]
fn runs_are_deterministic_for_a_seed() {
    let s = load("moving_boat");
    let (a, b) = (run(&s), run(&s));
    assert_eq!(a.log.len(), b.log.len());
    for (x, y) in a.log.iter().zip(&b.log) {
        let (mut x, mut y) = (*x, *y);
        (x.h_us, x.v_us, y.h_us, y.v_us) = (0.0, 0.0, 0.0, 0.0);
        assert_eq!(x, y);
    }
}

/// Issue 16's scenario: the real boat's 1 Hz, σ 0.5 m NMEA GNSS. With the drone's marker
/// camera and UWB the horizontal touchdown error is a few centimetres; without them (the same
/// file with both sensors turned off) it is the NMEA fix's decimetres.
#[test]
fn standard_gnss_with_relative_sensing_touches_down_within_centimetres() {
    let with = load("standard_gnss");
    assert!(with.sensing.camera.enabled && with.sensing.uwb.enabled);
    assert_eq!(with.landing.require_relative_lock, Some(true));
    let mut without = Scenario {
        sensing: landing_sim::relative::SensingSpec::off(),
        ..with.clone()
    };
    without.landing.require_relative_lock = None;
    let (a, b) = (run(&with), run(&without));
    assert_clean_landing("standard GNSS with relative sensing", &a);
    let start = a
        .log
        .iter()
        .find(|x| x.phase == 1)
        .expect("landing started");
    assert_eq!(start.relative_lock, 1, "locked when the descent starts");
    let (ea, eb) = (
        a.summary.touchdown_horizontal_error_m.unwrap(),
        b.summary.touchdown_horizontal_error_m.unwrap(),
    );
    assert!(a.summary.landed && b.summary.landed);
    assert!(ea < 0.1, "with the camera and UWB: {ea} m");
    assert!(eb > 2.0 * ea, "without: {eb} m against {ea} m");
}
