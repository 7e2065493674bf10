//! The C API of a generated crate as a C program uses it: `generated/double_integrator` built as
//! a static library (`cargo rustc --crate-type staticlib`, in a copy so the workspace builds no
//! extra artifacts), `tests/capi.c` compiled against `include/double_integrator.h` with the
//! system C compiler and linked with it, and its plan compared with the Rust solver's; the C++
//! control loop of `docs/c-api.md` compiled, linked and flown.

use std::path::{Path, PathBuf};
use std::process::Command;

use double_integrator::regulator::{self, solver::Input, solver::Solver};
use mpcgen_tests::repo_root;

/// The work folder, kept between runs so the library's dependencies build once.
fn work() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("capi")
}

/// Copies the checked-in crate to `work/crate` as a workspace of its own.
fn copy_crate(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    for entry in walk(from) {
        let rel = entry.strip_prefix(from).unwrap();
        let dest = to.join(rel);
        std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
        std::fs::copy(&entry, &dest).unwrap();
    }
    let manifest = to.join("Cargo.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, format!("{text}\n[workspace]\n")).unwrap();
    std::fs::copy(repo_root().join("Cargo.lock"), to.join("Cargo.lock")).unwrap();
}

/// Every file below `dir` but build folders.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() && p.file_name().is_some_and(|n| n != "target") {
            out.extend(walk(&p));
        } else if p.is_file() {
            out.push(p);
        }
    }
    out
}

/// Builds the static library; returns its path and the native libraries it needs.
fn build_staticlib(krate: &Path) -> (PathBuf, Vec<String>) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let target = work().join("target");
    let o = Command::new(cargo)
        .args([
            "rustc",
            "--offline",
            "--lib",
            "--crate-type",
            "staticlib",
            "--manifest-path",
        ])
        .arg(krate.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target)
        .args(["--", "--print", "native-static-libs"])
        .output()
        .expect("cargo runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "cargo rustc failed:\n{err}");
    let libs = err
        .lines()
        .find_map(|l| l.split("native-static-libs:").nth(1))
        .map_or_else(
            || vec!["-lpthread".into(), "-lm".into(), "-ldl".into()],
            |l| l.split_whitespace().map(str::to_string).collect(),
        );
    (target.join("debug/libdouble_integrator.a"), libs)
}

/// Compiles and links `tests/capi.c`; returns the program.
fn build_program(krate: &Path, lib: &Path, libs: &[String]) -> PathBuf {
    let exe = work().join("capi_test");
    let o = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .arg(repo_root().join("tests/capi.c"))
        .arg("-I")
        .arg(krate.join("include"))
        .arg(lib)
        .args(libs)
        .output()
        .expect("the C compiler runs");
    assert!(
        o.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    exe
}

/// The program's output as `key → numbers`.
fn parse(out: &str) -> std::collections::BTreeMap<String, Vec<f64>> {
    out.lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            let key = w.next()?.to_string();
            Some((key, w.map(|x| x.parse().unwrap()).collect()))
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

/// The crate copy, its static library and the native libraries, built once per test run.
fn library() -> &'static (PathBuf, PathBuf, Vec<String>) {
    static LIB: std::sync::OnceLock<(PathBuf, PathBuf, Vec<String>)> = std::sync::OnceLock::new();
    LIB.get_or_init(|| {
        let krate = work().join("crate");
        copy_crate(&repo_root().join("generated/double_integrator"), &krate);
        let (lib, libs) = build_staticlib(&krate);
        (krate, lib, libs)
    })
}

/// The one C++ block of `docs/c-api.md`.
fn doc_cpp() -> String {
    let doc = std::fs::read_to_string(repo_root().join("docs/c-api.md")).unwrap();
    let start = doc
        .find("```cpp\n")
        .expect("a ```cpp block in docs/c-api.md")
        + 7;
    let len = doc[start..].find("```").unwrap();
    doc[start..start + len].to_string()
}

#[test]
fn the_cpp_control_loop_of_the_docs_compiles_links_and_reaches_its_reference() {
    let (krate, lib, libs) = library();
    let src = work().join("control_loop.cpp");
    std::fs::write(&src, doc_cpp()).unwrap();
    let exe = work().join("control_loop");
    let o = Command::new(std::env::var("CXX").unwrap_or_else(|_| "c++".into()))
        .args(["-std=c++17", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .arg(&src)
        .arg("-I")
        .arg(krate.join("include"))
        .arg(lib)
        .args(libs)
        .output()
        .expect("the C++ compiler runs");
    assert!(
        o.status.success(),
        "c++ failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let run = Command::new(&exe).output().unwrap();
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "the loop did not reach p_ref = 1: {out}"
    );
}

#[test]
fn a_c_program_linked_with_the_static_library_solves_like_rust() {
    let (krate, lib, libs) = library();
    let exe = build_program(krate, lib, libs);
    let (x0, p_ref) = ([1.5, -0.5], 0.25);
    let o = Command::new(&exe)
        .args(["1.5", "-0.5", "0.25"])
        .output()
        .unwrap();
    assert!(o.status.success(), "the C program failed: {o:?}");
    let got = parse(&String::from_utf8(o.stdout).unwrap());

    let mut input = Input::new(x0);
    for k in 0..=regulator::N {
        input.online[k][regulator::online::P_REF] = p_ref;
    }
    let mut solver = Solver::new();
    let want = *solver.solve(&input).expect("the instance solves");
    assert_eq!(
        got["status"],
        [0.0, 0.0],
        "Solved, returned and in the info"
    );
    assert_eq!(got["iterations"], [want.iterations as f64]);
    assert!(close(got["objective"][0], want.objective));
    let (u, x) = (&got["u"], &got["x"]);
    assert_eq!(
        (u.len(), x.len()),
        (
            regulator::N * regulator::NU,
            (regulator::N + 1) * regulator::NX
        )
    );
    for (k, uk) in want.u.iter().enumerate() {
        for (j, &v) in uk.iter().enumerate() {
            assert!(close(u[k * regulator::NU + j], v), "u[{k}][{j}]");
        }
    }
    for (k, xk) in want.x.iter().enumerate() {
        for (i, &v) in xk.iter().enumerate() {
            assert!(close(x[k * regulator::NX + i], v), "x[{k}][{i}]");
        }
    }
    assert_eq!(got["null_solver"], [6.0]);
    assert_eq!(got["null_x0"], [6.0, 6.0]);
    assert_eq!(
        got["invalid"],
        [5.0, 1.0],
        "InvalidInput, the plan untouched"
    );
    assert!(got["defaults"][0] <= 1.0, "defaults: {:?}", got["defaults"]);
}
