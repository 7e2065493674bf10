//! `landing-sim campaign` and `landing-sim merge` on a tiny campaign (six short runs, some of
//! which fail): the results do not depend on `--jobs`, shards merge into the unsharded
//! summary, each failure file replays its run, bad campaign files get located errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_landing-sim"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "landing-sim-campaign-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Six runs of a short approach; about half of them get 2 s, too short to land (failures), and
/// the rest land in wind and heave with a 30 ms compute delay.
const TINY: &str = "\
name: tiny
count: 6
seed: 12
base:
  name: t
  seed: 1
  duration_s: 25
  boat: { speed: 3.0 }
  drone: { x: -10, y: 2, z: 7, vx: 3.0 }
set:
  compute: { delay: fixed, fixed_ms: 30 }
vary:
  duration_s: { choice: [2, 25] }
  boat.speed: { uniform: [2, 4] }
  drone.vx: { same_as: boat.speed }
  wind.speed: { normal: { mean: 3, std: 2, min: 0, max: 6 } }
  wind.towards_deg: { uniform: [0, 360] }
  waves.amplitude_m: { uniform: [0, 0.4] }
  waves.period_s: { log_uniform: [6, 10] }
  plant.drone.k_w: { scale: { uniform: [0.9, 1.1] } }
";

fn write_campaign(dir: &Path, text: &str) -> PathBuf {
    let f = dir.join("campaign.yaml");
    std::fs::write(&f, text).unwrap();
    f
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn campaign(file: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("campaign")
        .arg(file)
        .arg("--out-dir")
        .arg(out)
        .args(extra)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .unwrap()
}

/// `runs.csv` without its wall-clock columns.
fn deterministic_csv(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let rows: Vec<Vec<String>> = text
        .lines()
        .map(landing_sim::campaign::stats::split_csv)
        .collect();
    let keep: Vec<usize> = rows[0]
        .iter()
        .enumerate()
        .filter(|(_, h)| !landing_sim::campaign::stats::MEASURED_COLUMNS.contains(&h.as_str()))
        .map(|(i, _)| i)
        .collect();
    rows.iter()
        .map(|r| keep.iter().map(|&i| r[i].clone()).collect())
        .collect()
}

/// `summary.json` without its wall-clock part.
fn deterministic_summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(v.as_object_mut().unwrap().remove("measured").is_some());
    v
}

/// The failure files' scenarios (without their comment line), by name.
fn failures(dir: &Path) -> Vec<(String, String)> {
    let mut f: Vec<(String, String)> = std::fs::read_dir(dir.join("failures"))
        .map(|d| {
            d.flatten()
                .map(|e| {
                    let text = std::fs::read_to_string(e.path()).unwrap();
                    let body: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
                    (e.file_name().to_string_lossy().to_string(), body)
                })
                .collect()
        })
        .unwrap_or_default();
    f.sort();
    f
}

#[test]
fn results_do_not_depend_on_jobs_and_shards_merge_into_the_unsharded_summary() {
    let d = temp("determinism");
    let f = write_campaign(&d, TINY);
    ok(campaign(&f, &d.join("j1"), &["--jobs", "1"]));
    ok(campaign(&f, &d.join("j2"), &["--jobs", "2"]));
    let csv = deterministic_csv(&d.join("j1"));
    assert_eq!(csv.len(), 7, "header and six runs");
    assert_eq!(csv, deterministic_csv(&d.join("j2")));
    let summary = deterministic_summary(&d.join("j1"));
    assert_eq!(summary, deterministic_summary(&d.join("j2")));
    // the tiny campaign has failures (the 4 s runs) and successes
    let failed = summary["failed_runs"].as_array().unwrap().len();
    assert!((1..6).contains(&failed), "{summary}");
    assert_eq!(failures(&d.join("j1")).len(), failed);
    assert_eq!(failures(&d.join("j1")), failures(&d.join("j2")));
    for p in [
        "touchdown_error.png",
        "cut_margin.png",
        "touchdown_points.png",
        "wind_heave.png",
    ] {
        let b = std::fs::read(d.join("j1").join(p)).unwrap();
        assert_eq!(&b[1..4], b"PNG", "{p}");
    }
    let report = std::fs::read_to_string(d.join("j1/report.md")).unwrap();
    assert!(report.contains("95 % Wilson interval"), "{report}");
    assert!(report.contains("no touchdown in 2 s"), "{report}");
    // every row of the failed runs' table has the header's cells
    let table: Vec<&str> = report
        .lines()
        .skip_while(|l| !l.starts_with("| run |"))
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert!(table.len() > 2, "{report}");
    let cells = |l: &str| l.matches('|').count();
    assert!(
        table.iter().all(|l| cells(l) == cells(table[0])),
        "{report}"
    );

    // shard 0 by the flag, shard 1 from Slurm's environment, into the same folder
    let shards = d.join("shards");
    ok(campaign(&f, &shards, &["--shard", "0/2", "--jobs", "1"]));
    ok(bin()
        .args(["campaign"])
        .arg(&f)
        .arg("--out-dir")
        .arg(&shards)
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .output()
        .unwrap());
    let (s0, s1) = (shards.join("shard-0-of-2"), shards.join("shard-1-of-2"));
    assert_eq!(deterministic_csv(&s0).len(), 4);
    assert_eq!(deterministic_csv(&s1).len(), 4);
    // one shard alone is refused: runs are missing
    let out = bin()
        .arg("merge")
        .arg(&s0)
        .arg("--out-dir")
        .arg(d.join("half"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("run 3 is in no shard given"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    ok(bin()
        .arg("merge")
        .arg(&s1)
        .arg(&s0)
        .arg("--out-dir")
        .arg(d.join("merged"))
        .output()
        .unwrap());
    let merged = d.join("merged");
    assert_eq!(deterministic_summary(&merged), summary);
    assert_eq!(deterministic_csv(&merged), csv);
    assert_eq!(failures(&merged), failures(&d.join("j1")));
    // the same shard twice is refused
    let out = bin()
        .arg("merge")
        .arg(&s0)
        .arg(&s0)
        .arg(&s1)
        .arg("--out-dir")
        .arg(d.join("twice"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn a_failure_file_replays_its_run_exactly_and_so_does_any_drawn_run() {
    let d = temp("replay");
    let f = write_campaign(&d, TINY);
    ok(campaign(&f, &d.join("out"), &["--jobs", "2"]));
    let csv = deterministic_csv(&d.join("out"));
    let header = &csv[0];
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let failed = csv[1..]
        .iter()
        .filter(|r| r[col("outcome")] != "clean")
        .count();
    assert!((1..6).contains(&failed));
    // the failure files; the clean runs' scenarios (which have touchdowns to compare) are
    // drawn again by the library, as the campaign drew the failures'
    let c = landing_sim::campaign::Campaign::load(&f).unwrap();
    for row in &csv[1..] {
        let file = if row[col("outcome")] != "clean" {
            d.join("out").join(&row[col("scenario")])
        } else {
            assert!(row[col("scenario")].is_empty());
            let p = d.join(format!("clean_{}.yaml", row[0]));
            let text = c.draw(row[0].parse().unwrap()).unwrap().0;
            std::fs::write(&p, format!("# clean run\n{text}")).unwrap();
            p
        };
        let text = std::fs::read_to_string(&file).unwrap();
        // the file is a scenario that reads back to the same text
        let s = landing_sim::Scenario::parse("f.yaml", &text).unwrap();
        let body: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
        assert_eq!(s.to_yaml(), body);
        let out = d.join(format!("replay-{}", row[0]));
        ok(bin()
            .arg(&file)
            .arg("--out-dir")
            .arg(&out)
            .arg("--no-plots")
            .output()
            .unwrap());
        let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
        let r: serde_json::Value = serde_json::from_str(&text).unwrap();
        // numbers from the JSON text parsed by Rust, bit for bit (serde_json's own float
        // parsing may be one ulp off)
        let num = |v: &serde_json::Value| {
            let key = r
                .as_object()
                .unwrap()
                .iter()
                .find(|(_, x)| std::ptr::eq(*x, v))
                .map(|(k, _)| k.clone())
                .unwrap();
            let at = text.find(&format!("\"{key}\": ")).unwrap() + key.len() + 4;
            let raw = text[at..].split([',', '\n']).next().unwrap().trim();
            if raw == "null" {
                String::new()
            } else {
                raw.parse::<f64>().unwrap().to_string()
            }
        };
        assert_eq!(r["seed"].to_string(), row[col("seed")]);
        assert_eq!(r["landed"].to_string(), row[col("landed")]);
        assert_eq!(num(&r["simulated_s"]), row[col("simulated_s")]);
        assert_eq!(num(&r["touchdown_time_s"]), row[col("touchdown_time_s")]);
        assert_eq!(
            num(&r["touchdown_horizontal_error_m"]),
            row[col("touchdown_error_m")]
        );
        assert_eq!(
            num(&r["motor_cut_relative_vertical_velocity_mps"]),
            row[col("cut_w_rel_mps")]
        );
        assert_eq!(r["safety_violations"].to_string(), row[col("violations")]);
        assert_eq!(r["aborts"].to_string(), row[col("aborts")]);
        assert_eq!(
            num(&r["max_command_delay_ms"]),
            row[col("max_command_delay_ms")]
        );
    }
}

fn run_bad(name: &str, text: &str) -> (i32, String) {
    let d = temp(name);
    let f = write_campaign(&d, text);
    let out = campaign(&f, &d.join("out"), &[]);
    assert!(!d.join("out/summary.json").exists());
    (
        out.status.code().unwrap(),
        String::from_utf8_lossy(&out.stderr).replace(&f.display().to_string(), "FILE"),
    )
}

#[test]
fn bad_campaign_files_get_located_errors() {
    let (code, err) = run_bad("unknown", &TINY.replace("count: 6", "count: 6\ncuont: 3"));
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:3:1: error: unknown field `cuont`"),
        "{err}"
    );
    let (code, err) = run_bad(
        "uniform",
        &TINY.replace("uniform: [2, 4]", "uniform: [4, 2]"),
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:14:15: error: `vary.boat.speed` uniform needs finite low <= high"),
        "{err}"
    );
    // a draw that gives a run an out-of-range scenario is reported at the key that drew it
    let (code, err) = run_bad(
        "range",
        &TINY.replace("uniform: [0, 0.4]", "uniform: [1.5, 3]"),
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:18:22: error: `vary.waves.amplitude_m` gives run 0 an invalid scenario: `waves.amplitude_m` must be in [0, 1] m"),
        "{err}"
    );
    let (code, err) = run_bad("typo", &TINY.replace("plant.drone.k_w", "plant.drone.kw"));
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:20:19: error: `vary.plant.drone.kw` scale needs a number"),
        "{err}"
    );
    let (code, err) = run_bad(
        "same_as",
        &TINY.replace("same_as: boat.speed", "same_as: boat.sped"),
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("`vary.drone.vx` same_as `boat.sped`"), "{err}");
    let (code, err) = run_bad("count", &TINY.replace("count: 6", "count: 0"));
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("FILE:2:8: error: `count` must be in [1,"),
        "{err}"
    );
}

#[test]
fn a_folder_not_written_by_a_campaign_is_not_overwritten() {
    let d = temp("overwrite");
    let f = write_campaign(&d, &TINY.replace("count: 6", "count: 1"));
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = campaign(&f, &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to write into it"));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!out.join("runs.csv").exists());
    // a campaign's own folder is rewritten
    let again = d.join("again");
    ok(campaign(&f, &again, &[]));
    ok(campaign(&f, &again, &[]));
    let o = campaign(&f, &d, &["--shard", "2/2"]);
    assert_eq!(o.status.code(), Some(1));
}

/// Issue 13's targets on the shipped paper campaign (1 000 landings: minutes on two cores).
/// `cargo test --release -p landing-sim --test campaign -- --ignored --nocapture`
#[test]
#[ignore = "1 000 closed-loop landings; run with --ignored"]
fn paper_campaign_meets_the_issue_13_targets() {
    use landing_sim::campaign::{self, Campaign, stats::CampaignSummary};
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/campaigns/paper.yaml");
    let c = Campaign::load(&path).unwrap_or_else(|e| panic!("{}", e.short()));
    let wall = std::time::Instant::now();
    let records = campaign::execute(&c, 0..c.count, None, &|_| {}).unwrap();
    let s = CampaignSummary::of(&c.name, &c.fingerprint(), c.count, c.seed, 1e5, &records);
    let failures: Vec<_> = records.iter().filter(|r| !r.success()).collect();
    println!(
        "{}",
        s.report(&failures, Some(wall.elapsed().as_secs_f64()))
    );
    assert!(s.success_rate >= 0.995, "success rate {}", s.success_rate);
    assert_eq!(s.violations, 0);
    assert_eq!(s.cut_beyond_limit, 0);
    assert!(
        s.touchdown_error_m.p50.unwrap() <= 0.10,
        "{:?}",
        s.touchdown_error_m
    );
    assert!(
        s.touchdown_error_m.p99.unwrap() <= 0.30,
        "{:?}",
        s.touchdown_error_m
    );
}

/// The compute model: with a fixed 150 ms, each step's commands take effect 150 ms late, which
/// changes the flight; without one, the commands are free (the delay is 0).
#[test]
fn computation_delays_the_commands() {
    use landing_sim::scenario::{ComputeDelay, ComputeSpec};
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/scenarios/moving_boat.yaml");
    let mut s = landing_sim::Scenario::load(&path).unwrap();
    s.duration_s = 8.0;
    let free = landing_sim::run(&s).unwrap();
    s.compute = ComputeSpec {
        delay: ComputeDelay::Fixed,
        fixed_ms: 150.0,
        factor: 1.0,
    };
    let slow = landing_sim::run(&s).unwrap();
    assert_eq!(free.summary.max_command_delay_ms, 0.0);
    assert_eq!(slow.summary.max_command_delay_ms, 150.0);
    // the first step's commands (t = 0.1 s) act from 0.25 s on: until then both flights hold
    // the same (hover) command, after it they part
    let at = |r: &landing_sim::Run, t: f64| {
        r.log
            .iter()
            .find(|row| (row.t - t).abs() < 1e-6)
            .unwrap()
            .drone_velocity
    };
    assert_ne!(at(&free, 0.2), at(&slow, 0.2));
    assert_ne!(at(&free, 2.0), at(&slow, 2.0));
    let mut hover = s.clone();
    hover.compute.fixed_ms = 1000.0;
    let late = landing_sim::run(&hover).unwrap();
    assert_eq!(
        at(&late, 0.2),
        at(&slow, 0.2),
        "both still hovering at 0.2 s"
    );
    // measured: the delay of a step is its solves' measured time (times the factor)
    hover.compute = ComputeSpec {
        delay: ComputeDelay::Measured,
        fixed_ms: 0.0,
        factor: 2.0,
    };
    let measured = landing_sim::run(&hover).unwrap();
    let longest_ms = measured
        .log
        .iter()
        .map(|r| 2.0 * (r.h_us + r.v_us) * 1e-3)
        .fold(0.0, f64::max);
    let got = measured.summary.max_command_delay_ms;
    assert!(longest_ms > 0.0);
    assert!(
        (got - longest_ms).abs() <= 1e-9 * longest_ms,
        "{got} vs {longest_ms}"
    );
}
