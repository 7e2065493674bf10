//! The `mpcgen` binary as a user runs it: exit codes, located diagnostics on stderr, and what
//! `generate` writes (only inside `--out-dir`, deterministically, never over a hand-written file).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (the compiler crate lives in `compiler/`).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("compiler/ has a parent")
        .to_path_buf()
}

/// Runs the binary with `args` in the folder `cwd`.
fn run(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpcgen"))
        .args(args)
        .current_dir(cwd)
        .env("NO_COLOR", "1")
        .output()
        .expect("the mpcgen binary runs")
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("mpcgen was not killed by a signal")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The `*.yaml` files of a folder of the repository, sorted.
fn yaml_files(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no specs in {dir}");
    v
}

/// A fresh, empty temporary folder, unique to this test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mpcgen-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file below `dir`, by path relative to `dir`, with its bytes.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p
                    .strip_prefix(base)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The spec's `name:` (the folder `generate` writes), read from its first `name:` line.
fn spec_name(spec: &Path) -> String {
    let text = std::fs::read_to_string(spec).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("name:"))
        .map(|n| n.trim().to_string())
        .unwrap_or_else(|| panic!("{}: no `name:` line", spec.display()))
}

#[test]
fn check_accepts_every_spec_and_prints_a_summary() {
    for spec in yaml_files("specs") {
        let o = run(&root(), &["check", spec.to_str().unwrap()]);
        assert_eq!(code(&o), 0, "{}: {}", spec.display(), stderr(&o));
        let out = stdout(&o);
        let name = spec_name(&spec);
        assert!(
            out.contains(&format!("spec `{name}` is valid")),
            "{}: {out}",
            spec.display()
        );
        assert!(out.contains("nx = "), "{}: {out}", spec.display());
        assert!(stderr(&o).is_empty(), "{}: {}", spec.display(), stderr(&o));
    }
}

#[test]
fn check_warns_about_hard_state_bounds() {
    // The kinematic car's speed bound is hard; so are the flagship's tilt and yaw-rate limits,
    // but its horizontal problem relaxes them when they cannot hold (`relax_state_rows`), which
    // `check` says instead; the double integrator's speed bound is soft.
    for (spec, states) in [
        ("specs/kinematic_car.yaml", &["v"][..]),
        ("specs/ship_landing.yaml", &[][..]),
        ("specs/double_integrator.yaml", &[][..]),
    ] {
        let o = run(&root(), &["check", spec]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let out = stdout(&o);
        let warnings: Vec<&str> = out.lines().filter(|l| l.contains("warning:")).collect();
        assert_eq!(warnings.len(), states.len(), "{spec}: {out}");
        for (w, s) in warnings.iter().zip(states) {
            assert!(
                w.contains(&format!("state `{s}` has hard bounds")),
                "{spec}: {w}"
            );
        }
    }
    let out = stdout(&run(&root(), &["check", "specs/ship_landing.yaml"]));
    assert!(
        out.contains("hard rows on states are relaxed (l1 1000, l2 0) when a QP is infeasible"),
        "{out}"
    );
}

#[test]
fn check_warns_about_unweighted_inputs() {
    // `a` is in no stage cost: the Hessian can be singular. Human output and JSON both warn;
    // the shipped specs weigh every input and do not.
    let dir = temp_dir("unweighted");
    let spec = "name: unweighted\nmodels:\n  m:\n    states: { x: {} }\n    inputs: { a: { lower: -1, upper: 1 }, b: {} }\n    dynamics:\n      discrete: { x: \"x + a + b\" }\nproblems:\n  p:\n    kind: linear\n    models: [m]\n    dt: 1\n    horizon: 3\n    cost:\n      stage: [{ residual: [x, b], weight: 1 }]\n";
    std::fs::write(dir.join("u.yaml"), spec).unwrap();
    let o = run(&dir, &["check", "u.yaml"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let warnings: Vec<&str> = out.lines().filter(|l| l.contains("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{out}");
    assert!(warnings[0].contains("no stage cost weighs `a`"), "{out}");
    assert!(warnings[0].contains("residual: [a]"), "{out}");
    let o = run(&dir, &["check", "u.yaml", "--message-format", "json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let json = stdout(&o);
    assert!(json.contains("\"code\":\"unweighted_input\""), "{json}");
    for spec in yaml_files("specs") {
        let out = stdout(&run(&root(), &["check", spec.to_str().unwrap()]));
        assert!(
            !out.contains("no stage cost weighs"),
            "{}: {out}",
            spec.display()
        );
    }
}

#[test]
fn the_rk4_order_test_allows_for_kinks_only_in_dynamics_that_have_them() {
    // |v|·v is once differentiable at v = 0: where a step crosses it RK4 is not fourth order,
    // and the golden test asks most cases, not every one, to show RK4's order. A smooth model
    // (and `abs` of a constant) keeps the test on every case.
    let dir = temp_dir("rk4-kinks");
    let spec = |drag: &str| {
        format!(
            "name: drag\nmodels:\n  boat:\n    states:\n      p: {{}}\n      v: {{}}\n    inputs:\n      f: {{ lower: -1, upper: 1 }}\n    dynamics:\n      continuous:\n        p: v\n        v: \"f - {drag}\"\nproblems:\n  p:\n    kind: nonlinear\n    models: [boat]\n    dt: 0.1\n    horizon: 5\n    cost:\n      stage: [{{ residual: [p, f], weight: 1 }}]\n"
        )
    };
    for (name, drag, kinked) in [
        ("kinked", "0.5 * abs(v) * v", true),
        ("smooth", "0.5 * v * v * v", false),
        ("constant", "abs(-0.5) * v", false),
    ] {
        std::fs::write(dir.join(format!("{name}.yaml")), spec(drag)).unwrap();
        let out = dir.join(name);
        let o = run(
            &dir,
            &[
                "generate",
                &format!("{name}.yaml"),
                "--out-dir",
                out.to_str().unwrap(),
            ],
        );
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let golden = std::fs::read_to_string(out.join("drag/tests/golden_p.rs")).unwrap();
        assert_eq!(
            golden.contains("2 * fourth_order > judged"),
            kinked,
            "{name}"
        );
        assert!(
            golden.contains("fn step_is_rk4_of_the_dynamics_at_fourth_order"),
            "{name}"
        );
    }
}

#[test]
fn check_warns_about_an_unstable_rk4_substep() {
    // A chemostat whose substrate, exhausted at high biomass, has a mode of rate -100/h: RK4 at
    // substeps of 0.25 h is unstable there (|λ|·h = 25); at 0.0125 h (20 substeps) it is not.
    // The shipped specs' substeps are stable.
    let dir = temp_dir("rk4-unstable");
    let spec = |substeps: usize| {
        format!(
            "name: chemostat\nmodels:\n  tank:\n    states:\n      X: {{ lower: 0, upper: 20 }}\n      S: {{ lower: 0, upper: 10 }}\n    inputs:\n      D: {{ lower: 0, upper: 0.45 }}\n    dynamics:\n      continuous:\n        X: \"0.5 * S / (0.2 + S) * X - D * X\"\n        S: \"-0.5 * S / (0.2 + S) * X / 0.5 + D * (10 - S)\"\nproblems:\n  p:\n    kind: nonlinear\n    models: [tank]\n    dt: 0.5\n    horizon: 10\n    integrator: {{ rk4: {{ substeps: {substeps} }} }}\n    cost:\n      stage: [{{ residual: [X, D], weight: 1 }}]\n"
        )
    };
    std::fs::write(dir.join("c2.yaml"), spec(2)).unwrap();
    std::fs::write(dir.join("c40.yaml"), spec(40)).unwrap();
    let o = run(&dir, &["check", "c2.yaml"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("warning: the RK4 substep h = dt/substeps = 0.25 s is unstable"),
        "{out}"
    );
    assert!(out.contains("X = 20.000, S = 0.000"), "{out}");
    let o = run(&dir, &["check", "c2.yaml", "--message-format", "json"]);
    assert!(
        stdout(&o).contains("\"code\":\"rk4_unstable\""),
        "{}",
        stdout(&o)
    );
    let out = stdout(&run(&dir, &["check", "c40.yaml"]));
    assert!(!out.contains("RK4 substep"), "{out}");
    for spec in yaml_files("specs") {
        let out = stdout(&run(&root(), &["check", spec.to_str().unwrap()]));
        assert!(!out.contains("RK4 substep"), "{}: {out}", spec.display());
    }
}

#[test]
fn generate_writes_only_inside_its_out_dir() {
    for spec in yaml_files("specs") {
        let name = spec_name(&spec);
        let cwd = temp_dir(&format!("only-{name}"));
        let o = run(
            &cwd,
            &["generate", spec.to_str().unwrap(), "--out-dir", "out"],
        );
        assert_eq!(code(&o), 0, "{}: {}", spec.display(), stderr(&o));
        // The working folder holds `out/` only, and `out/` holds the spec's crate only.
        let top: Vec<String> = std::fs::read_dir(&cwd)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(top, ["out"], "{}: files outside --out-dir", spec.display());
        let files = tree(&cwd.join("out"));
        assert!(!files.is_empty());
        for path in files.keys() {
            assert!(
                path.starts_with(&format!("{name}/")),
                "{}: `{path}` is outside out/{name}/",
                spec.display()
            );
        }
        assert!(files.contains_key(&format!("{name}/Cargo.toml")));
        assert!(files.contains_key(&format!("{name}/src/lib.rs")));
        for (path, bytes) in &files {
            let first = String::from_utf8_lossy(bytes)
                .lines()
                .next()
                .unwrap_or("")
                .to_string();
            assert!(
                first.contains("@generated by mpcgen"),
                "{path}: no provenance header: {first}"
            );
        }
        std::fs::remove_dir_all(&cwd).ok();
    }
}

#[test]
fn generate_defaults_to_generated_in_the_working_folder() {
    let spec = root().join("specs/double_integrator.yaml");
    let cwd = temp_dir("default-out");
    let o = run(&cwd, &["generate", spec.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let files = tree(&cwd);
    assert!(files.contains_key("generated/double_integrator/src/lib.rs"));
    assert!(
        files
            .keys()
            .all(|p| p.starts_with("generated/double_integrator/"))
    );
    std::fs::remove_dir_all(&cwd).ok();
}

#[test]
fn generate_is_deterministic() {
    for spec in yaml_files("specs") {
        let name = spec_name(&spec);
        let dir = temp_dir(&format!("det-{name}"));
        let spec = spec.to_str().unwrap();
        for sub in ["a", "b"] {
            let o = run(&dir, &["generate", spec, "--out-dir", sub]);
            assert_eq!(code(&o), 0, "{spec}: {}", stderr(&o));
        }
        let a = tree(&dir.join("a"));
        assert!(!a.is_empty());
        assert!(
            a == tree(&dir.join("b")),
            "{spec}: two runs gave different bytes"
        );
        // Generating again over its own output changes nothing.
        let o = run(&dir, &["generate", spec, "--out-dir", "a"]);
        assert_eq!(code(&o), 0, "{spec}: {}", stderr(&o));
        assert!(
            a == tree(&dir.join("a")),
            "{spec}: regenerating changed the crate"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn generate_refuses_to_overwrite_a_file_it_did_not_write() {
    let spec = root().join("specs/double_integrator.yaml");
    let dir = temp_dir("refuse");
    let lib = dir.join("out/double_integrator/src/lib.rs");
    std::fs::create_dir_all(lib.parent().unwrap()).unwrap();
    let mine = "// my own code, not generated\npub fn keep() {}\n";
    std::fs::write(&lib, mine).unwrap();
    let o = run(
        &dir,
        &["generate", spec.to_str().unwrap(), "--out-dir", "out"],
    );
    assert_ne!(code(&o), 0, "generate overwrote a hand-written file");
    assert!(
        stderr(&o).contains("refusing to overwrite"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&lib).unwrap(), mine);
    // It refuses before writing anything.
    let files = tree(&dir);
    assert_eq!(
        files.keys().collect::<Vec<_>>(),
        ["out/double_integrator/src/lib.rs"],
        "generate wrote files although it refused"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn failure_fixtures_exit_1_with_their_located_diagnostic() {
    let fixtures = yaml_files("tests/fixtures/fail");
    assert!(fixtures.len() >= 25);
    for path in fixtures {
        let rel = path
            .strip_prefix(root())
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        let want = std::fs::read_to_string(path.with_extension("expected"))
            .unwrap_or_else(|e| panic!("{rel}: no .expected file: {e}"));
        let want = want.trim_end();
        for cmd in ["check", "generate"] {
            let out = temp_dir("fail-out");
            let args = if cmd == "check" {
                vec![cmd, rel.as_str()]
            } else {
                vec![cmd, rel.as_str(), "--out-dir", out.to_str().unwrap()]
            };
            let o = run(&root(), &args);
            let err = stderr(&o);
            assert_eq!(code(&o), 1, "{cmd} {rel}: {err}");
            let first = err.lines().next().unwrap_or("");
            assert_eq!(first, want, "{cmd} {rel}: first line of stderr");
            // `file:line:col: ` — a location, not just a file name.
            let loc = first.strip_prefix(&format!("{rel}:")).unwrap_or("");
            let mut parts = loc.splitn(3, ':');
            let line = parts.next().unwrap_or("");
            let col = parts.next().unwrap_or("");
            assert!(
                line.parse::<usize>().is_ok_and(|l| l >= 1)
                    && col.parse::<usize>().is_ok_and(|c| c >= 1),
                "{cmd} {rel}: `{first}` has no file:line:col"
            );
            assert!(
                err.contains("problem") && err.contains("found in the spec"),
                "{err}"
            );
            assert!(stdout(&o).is_empty(), "{cmd} {rel}: {}", stdout(&o));
            assert!(
                tree(&out).is_empty(),
                "{cmd} {rel}: wrote files for a bad spec"
            );
            std::fs::remove_dir_all(&out).ok();
        }
    }
}

#[test]
fn a_missing_spec_file_is_a_spec_error() {
    let o = run(&root(), &["check", "specs/no_such_spec.yaml"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot read"), "{}", stderr(&o));
}

#[test]
fn usage_errors_exit_2() {
    let spec = "specs/double_integrator.yaml";
    let cases: [&[&str]; 7] = [
        &[],
        &["frobnicate", spec],
        &["check"],
        &["generate"],
        &["check", spec, "--bogus"],
        &["generate", spec, "--out-dir"],
        &["check", spec, "extra.yaml"],
    ];
    for args in cases {
        let o = run(&root(), args);
        assert_eq!(code(&o), 2, "mpcgen {args:?}: {}", stderr(&o));
        assert!(!stderr(&o).is_empty(), "mpcgen {args:?}: no message");
        assert!(stdout(&o).is_empty(), "mpcgen {args:?}: {}", stdout(&o));
    }
}

#[test]
fn help_and_version_exit_0() {
    let o = run(&root(), &["--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("check") && stdout(&o).contains("generate"));
    let o = run(&root(), &["--version"]);
    assert_eq!(code(&o), 0);
    assert!(
        stdout(&o).contains(env!("CARGO_PKG_VERSION")),
        "{}",
        stdout(&o)
    );
}

/// A hand-written `mpcgen-qp-1` dump in two inputs: z₀ ≤ 1 and z₁ ≤ 1 (hard), a hard row
/// z₀ + z₁ ≥ 3 that they forbid, and a soft row that takes no part.
const INFEASIBLE_DUMP: &str = r#"{
 "format": "mpcgen-qp-1", "problem": "toy", "n": 2, "m": 4,
 "P": [[1,0],[0,1]], "q": [0,0], "constant": 0,
 "A": [[1,0],[0,1],[1,1],[1,-1]],
 "l": [-1e308,-1e308,3,-1e308], "u": [1,1,1e308,-10],
 "soft": [[0,0],[0,0],[0,0],[100,0]],
 "stage": [0,1,2,2], "row": [1,1,4,5],
 "names": ["bound of input u","bound of input u","path constraint reach","path constraint gap"]
}"#;

#[test]
fn explain_names_the_hard_rows_that_conflict() {
    let dir = temp_dir("explain");
    std::fs::write(dir.join("qp.json"), INFEASIBLE_DUMP).unwrap();
    let o = run(&dir, &["explain", "qp.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("toy: primal infeasible: these 3 hard constraints"),
        "{out}"
    );
    for line in [
        "stage   0: bound of input u, <= 1",
        "stage   1: bound of input u, <= 1",
        "stage   2: path constraint reach, >= 3",
    ] {
        assert!(out.contains(line), "{line:?} missing from:\n{out}");
    }
    assert!(!out.contains("gap"), "a soft row is never blamed:\n{out}");

    let feasible = INFEASIBLE_DUMP.replace("\"l\": [-1e308,-1e308,3,", "\"l\": [-1e308,-1e308,1,");
    std::fs::write(dir.join("ok.json"), feasible).unwrap();
    let o = run(&dir, &["explain", "ok.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("toy: feasible"), "{}", stdout(&o));

    std::fs::write(dir.join("bad.json"), "{\"format\": \"other\"}").unwrap();
    for (file, message) in [
        ("bad.json", "not an mpcgen-qp-1 dump"),
        ("missing.json", "missing.json"),
    ] {
        let o = run(&dir, &["explain", file]);
        assert_eq!(code(&o), 1, "{file}");
        assert!(stderr(&o).contains(message), "{file}: {}", stderr(&o));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A reader that goes away (`mpcgen schema | head -1`) ends the output, not the process: the
/// standard print macros panicked on the closed pipe (exit code 101, a panic message on
/// stderr). The pipe is closed before the binary has started, so its first write fails.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    for args in [
        &["schema"][..],
        &["check", "specs/double_integrator.yaml"][..],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_mpcgen"))
            .args(args)
            .current_dir(root())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("the mpcgen binary runs");
        drop(child.stdout.take());
        let o = child.wait_with_output().expect("mpcgen ends");
        assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
    }
}
