//! `--message-format json` as a CI script reads it: every line of standard output is one JSON
//! object, the diagnostics first (each located like the human form), then one summary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("compiler/ has a parent")
        .to_path_buf()
}

/// Runs mpcgen in the repository root.
fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpcgen"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the mpcgen binary runs")
}

/// Every line of standard output, parsed; panics on a line that is not a JSON object.
fn json_lines(o: &Output) -> Vec<Value> {
    String::from_utf8(o.stdout.clone())
        .expect("UTF-8 output")
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{l:?}: {e}"));
            assert!(v.is_object(), "{l}");
            v
        })
        .collect()
}

/// The `file:line:col: error[mpcgen::code]: message` form rebuilt from a JSON diagnostic.
fn short_form(d: &Value) -> String {
    format!(
        "{}:{}:{}: error[mpcgen::{}]: {}",
        d["file"].as_str().unwrap(),
        d["line"],
        d["column"],
        d["code"].as_str().unwrap(),
        d["message"].as_str().unwrap()
    )
}

fn fail_fixtures() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("tests/fixtures/fail"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".yaml"))
        .map(|n| format!("tests/fixtures/fail/{n}"))
        .collect();
    v.sort();
    assert!(v.len() >= 25);
    v
}

/// Checks one failed run: diagnostics, then a summary that counts them, exit code 1, and the
/// first diagnostic as the fixture's `.expected` line.
fn check_failed_run(command: &str, fixture: &str, o: &Output) -> Result<(), String> {
    let lines = json_lines(o);
    let (summary, diags) = lines.split_last().ok_or("no output")?;
    let want = std::fs::read_to_string(root().join(fixture.replace(".yaml", ".expected")))
        .map_err(|e| e.to_string())?;
    let first = diags.first().ok_or("no diagnostic")?;
    let checks = [
        (o.status.code() == Some(1), "exit code 1"),
        (summary["reason"] == "summary", "summary last"),
        (summary["command"] == command, "summary names the command"),
        (summary["success"] == false, "summary success false"),
        (
            summary["errors"] == diags.len(),
            "summary counts the diagnostics",
        ),
        (
            diags.iter().all(|d| d["reason"] == "diagnostic"),
            "reason diagnostic",
        ),
        (
            diags.iter().all(|d| d["severity"] == "error"),
            "severity error",
        ),
        (
            short_form(first) == want.trim_end(),
            "first diagnostic is the expected one",
        ),
        (
            first["label"].is_string() && first.get("help").is_some(),
            "label and help",
        ),
        (
            first["rendered"]
                .as_str()
                .is_some_and(|r| r.contains(first["message"].as_str().unwrap())),
            "rendered",
        ),
    ];
    match checks.iter().find(|(ok, _)| !ok) {
        Some((_, what)) => Err(format!("{fixture} ({command}): {what}: {lines:?}")),
        None => Ok(()),
    }
}

#[test]
fn check_and_generate_print_one_json_object_per_diagnostic_then_a_summary() {
    let out = std::env::temp_dir().join(format!("mpcgen-json-{}", std::process::id()));
    let out_s = out.to_string_lossy().into_owned();
    let mut failures = Vec::new();
    for fixture in fail_fixtures() {
        let o = run(&["check", &fixture, "--message-format", "json"]);
        failures.extend(check_failed_run("check", &fixture, &o).err());
        let args = [
            "generate",
            &fixture,
            "--out-dir",
            &out_s,
            "--message-format",
            "json",
        ];
        failures.extend(check_failed_run("generate", &fixture, &run(&args)).err());
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(!out.exists(), "a failed generate wrote {}", out.display());
}

#[test]
fn the_byte_span_and_end_position_locate_the_offending_text() {
    let fixture = "tests/fixtures/fail/unknown_key.yaml";
    let o = run(&["check", fixture, "--message-format", "json"]);
    let d = &json_lines(&o)[0];
    let text = std::fs::read_to_string(root().join(fixture)).unwrap();
    let (start, end) = (
        d["span"]["start"].as_u64().unwrap(),
        d["span"]["end"].as_u64().unwrap(),
    );
    assert_eq!(&text[start as usize..end as usize], "horzon");
    assert_eq!(
        (d["line"].as_u64(), d["end_line"].as_u64()),
        (Some(23), Some(23))
    );
    assert_eq!(
        d["end_column"].as_u64().unwrap() - d["column"].as_u64().unwrap(),
        6
    );
    assert!(d["help"].as_str().unwrap().contains("spelling"));
}

#[test]
fn an_unreadable_spec_is_a_diagnostic_without_location() {
    let o = run(&["check", "no/such/spec.yaml", "--message-format", "json"]);
    let lines = json_lines(&o);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert_eq!(lines[0]["code"], "io");
    assert_eq!(lines[0]["file"], "no/such/spec.yaml");
    assert!(lines[0]["line"].is_null() && lines[0]["span"].is_null());
    assert!(
        o.stderr.is_empty(),
        "JSON mode writes nothing for people on stderr"
    );
}

#[test]
fn success_is_a_lone_summary() {
    let out = std::env::temp_dir().join(format!("mpcgen-json-ok-{}", std::process::id()));
    let spec = "specs/double_integrator.yaml";
    let o = run(&["check", spec, "--message-format", "json"]);
    let lines = json_lines(&o);
    assert!(o.status.success());
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(
        (&lines[0]["success"], &lines[0]["errors"]),
        (&Value::Bool(true), &Value::from(0))
    );
    let out_s = out.to_string_lossy().into_owned();
    let o = run(&[
        "generate",
        spec,
        "--out-dir",
        &out_s,
        "--message-format",
        "json",
    ]);
    let lines = json_lines(&o);
    assert!(o.status.success());
    assert_eq!(lines.len(), 1, "{lines:?}");
    let dir = out.join("double_integrator");
    assert_eq!(lines[0]["generated"], dir.to_string_lossy().as_ref());
    assert!(dir.join("Cargo.toml").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_successful_check_gives_its_warnings_as_json_too() {
    // The human summary warns about hard state bounds; the JSON form carries the same lines.
    let spec = "specs/kinematic_car.yaml";
    let human = String::from_utf8(run(&["check", spec]).stdout).unwrap();
    let o = run(&["check", spec, "--message-format", "json"]);
    let lines = json_lines(&o);
    let (summary, warnings) = lines.split_last().unwrap();
    assert!(o.status.success());
    assert_eq!(
        human.matches("warning: ").count(),
        warnings.len(),
        "{human}"
    );
    assert!(!warnings.is_empty(), "{human}");
    assert_eq!(summary["warnings"], warnings.len());
    for w in warnings {
        assert_eq!(
            (&w["severity"], &w["code"]),
            (&Value::from("warning"), &Value::from("hard_state_bound"))
        );
        let message = w["message"].as_str().unwrap();
        assert!(human.contains(message), "{message}");
    }
}

#[test]
fn an_unknown_message_format_is_refused() {
    let o = run(&[
        "check",
        "specs/double_integrator.yaml",
        "--message-format",
        "xml",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("human"));
}
