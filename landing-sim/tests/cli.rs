//! The `landing-sim` binary: bad scenario files give located errors and exit code 1; a good
//! one writes the log, the summary and the plots.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_landing-sim"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("landing-sim-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const GOOD: &str = "name: t\nseed: 1\nduration_s: 20\nboat:\n  speed: 3.0\ndrone:\n  x: -10\n  y: 2\n  z: 7\n  vx: 3.0\n";

fn run_bad(name: &str, text: &str) -> (i32, String) {
    let d = temp(name);
    let f = d.join("bad.yaml");
    std::fs::write(&f, text).unwrap();
    let out = bin()
        .arg(&f)
        .arg("--out-dir")
        .arg(d.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!d.join("out/summary.json").exists());
    (
        out.status.code().unwrap(),
        err.replace(&format!("{}", f.display()), "FILE"),
    )
}

#[test]
fn unknown_key_is_located() {
    let text = GOOD.replace("  speed: 3.0\n", "  speed: 3.0\n  sped: 4\n");
    let (code, err) = run_bad("unknown", &text);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:6:3: error: unknown field `sped`"),
        "{err}"
    );
}

#[test]
fn wrong_type_is_located() {
    let text = GOOD.replace("z: 7", "z: high");
    let (code, err) = run_bad("type", &text);
    assert_eq!(code, 1, "{err}");
    assert!(err.starts_with("FILE:9:6: error:"), "{err}");
}

#[test]
fn out_of_range_values_are_located_at_their_key() {
    let text = format!("{GOOD}waves: {{ period_s: 10, amplitude_m: 3.5 }}\n");
    let (code, err) = run_bad("range", &text);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:11:37: error: `waves.amplitude_m` must be in [0, 1] m"),
        "{err}"
    );
    let text = format!("{GOOD}landing:\n  cut_height: -0.2\n");
    let (code, err) = run_bad("landing", &text);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:12:15: error: `landing.cut_height`"),
        "{err}"
    );
    let text = format!("{GOOD}plant:\n  drone:\n    k_w: 1.1\n    tau_w: -0.4\n");
    let (code, err) = run_bad("plant", &text);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:14:12: error: `plant.drone.tau_w` must be finite and > 0"),
        "{err}"
    );
    let text =
        format!("{GOOD}waves: {{ spectrum: {{ significant_height_m: 1.0, peak_period_s: 2 }} }}\n");
    let (code, err) = run_bad("spectrum", &text);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:11:64: error: `waves.spectrum.peak_period_s` must be at least 4 s"),
        "{err}"
    );
    let text = format!("{GOOD}sensing:\n  camera: {{ dropout_probability: 1.5 }}\n");
    let (code, err) = run_bad("sensing", &text);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:12:34: error: `sensing.camera.dropout_probability`"),
        "{err}"
    );
    let (code, err) = run_bad("missing", "name: t\nseed: 1\n");
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("missing field"), "{err}");
}

/// The safety region is compiled into the generated vertical solver: a scenario that asks for
/// another one is refused at its key (it could only change the controller's checks, not what the
/// solver plans), while the compiled value itself is accepted.
#[test]
fn a_safety_region_the_compiled_solver_cannot_honour_is_refused() {
    let text = format!("{GOOD}landing:\n  d_safe: 3.0\n");
    let (code, err) = run_bad("unhonourable", &text);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with(
            "FILE:12:11: error: `landing.d_safe` is 3, but the generated vertical solver was \
             compiled with d_safe = 2"
        ),
        "{err}"
    );
    let text = format!("{GOOD}landing:\n  h_safe: 2.5\n  d_land: 0.5\n");
    let s = landing_sim::Scenario::parse("t.yaml", &text).expect("the compiled values");
    assert_eq!(s.landing_config().region.h_safe, 2.5);
}

#[test]
fn missing_file_exits_with_1() {
    let out = bin().arg("/nonexistent/scenario.yaml").output().unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn good_scenario_writes_log_summary_and_plots() {
    let d = temp("good");
    let f = d.join("good.yaml");
    std::fs::write(&f, GOOD).unwrap();
    let out = bin()
        .arg(&f)
        .arg("--out-dir")
        .arg(d.join("out"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = std::fs::read_to_string(d.join("out/summary.json")).unwrap();
    for key in [
        "\"landed\"",
        "\"touchdown_time_s\"",
        "\"touchdown_horizontal_error_m\"",
        "\"touchdown_relative_vertical_velocity_mps\"",
        "\"safety_violations\"",
        "\"aborts\"",
        "\"max_horizontal_solve_us\"",
        "\"max_vertical_solve_us\"",
    ] {
        assert!(summary.contains(key), "{key} in {summary}");
    }
    let log = std::fs::read_to_string(d.join("out/log.csv")).unwrap();
    let mut lines = log.lines();
    let header = lines.next().unwrap();
    let cols = header.split(',').count();
    assert!(lines.clone().count() > 10);
    assert!(lines.all(|l| l.split(',').count() == cols));
    for p in [
        "relative_distance.png",
        "height_over_deck.png",
        "vertical_velocity.png",
        "altitude.png",
        "solve_times.png",
    ] {
        let b = std::fs::read(d.join("out").join(p)).unwrap();
        assert_eq!(&b[1..4], b"PNG", "{p}");
    }
}
