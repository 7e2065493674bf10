//! The checked-in crates in `generated/` are byte-for-byte what `mpcgen generate` writes today.
//!
//! Every spec in `specs/` is rendered in memory with the library (`mpcgen::emit::render`) and
//! compared with `generated/<spec name>/`, file by file in both directions: a file that differs,
//! one that is missing and a stale file that `generate` would not write all fail. `generated/`
//! must hold a crate for each spec and nothing else. A second test checks that the in-memory
//! rendering is exactly what `write_crate` (the CLI's `generate`) puts on disk.
//!
//! Set `MPCGEN_GENERATED_DIR` to compare against another folder (for example the output of
//! `mpcgen generate SPEC --out-dir DIR`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("compiler/ has a parent")
        .to_path_buf()
}

fn generated_dir() -> PathBuf {
    std::env::var_os("MPCGEN_GENERATED_DIR").map_or_else(|| root().join("generated"), PathBuf::from)
}

fn specs() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("specs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    v.sort();
    assert!(v.len() >= 3, "expected the shipped specs, found {v:?}");
    v
}

/// Every file below `dir`, by `/`-separated path relative to `dir`, with its bytes.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries {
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

/// The crate of a spec as `generate` would write it, by relative path.
fn rendered(c: &mpcgen::Compiled) -> BTreeMap<String, Vec<u8>> {
    let files =
        mpcgen::emit::render(c).unwrap_or_else(|e| panic!("{}: {}", c.source.name, e.short()));
    let mut out = BTreeMap::new();
    for f in files {
        let prev = out.insert(f.path.clone(), f.contents.into_bytes());
        assert!(
            prev.is_none(),
            "{}: `{}` rendered twice",
            c.source.name,
            f.path
        );
    }
    out
}

/// The first line where two texts differ, for the failure message.
fn first_difference(want: &[u8], got: &[u8]) -> String {
    let (w, g) = (String::from_utf8_lossy(want), String::from_utf8_lossy(got));
    let mut wl = w.lines();
    let mut gl = g.lines();
    for n in 1.. {
        match (wl.next(), gl.next()) {
            (Some(a), Some(b)) if a == b => {}
            (None, None) => return "they differ in line endings".into(),
            (a, b) => {
                return format!(
                    "line {n}:\n      generate writes: {}\n      on disk:         {}",
                    a.unwrap_or("<end of file>"),
                    b.unwrap_or("<end of file>")
                );
            }
        }
    }
    unreachable!()
}

/// How the crate folder `dir` differs from the rendered files `want`, one line per file.
fn differences(name: &str, want: &BTreeMap<String, Vec<u8>>, dir: &Path) -> Vec<String> {
    let have = tree(dir);
    let mut diffs = Vec::new();
    for (path, bytes) in want {
        match have.get(path) {
            None => diffs.push(format!("  {name}/{path}: missing")),
            Some(b) if b != bytes => diffs.push(format!(
                "  {name}/{path}: differs at {}",
                first_difference(bytes, b)
            )),
            Some(_) => {}
        }
    }
    for path in have.keys().filter(|p| !want.contains_key(*p)) {
        diffs.push(format!(
            "  {name}/{path}: not written by `generate` (stale?)"
        ));
    }
    diffs
}

#[test]
fn generated_crates_are_up_to_date() {
    let gen_dir = generated_dir();
    let mut problems = Vec::new();
    let mut crates = Vec::new();
    for spec in specs() {
        let rel = spec.strip_prefix(root()).unwrap().display().to_string();
        let c = mpcgen::compile_file(&spec).unwrap_or_else(|d| panic!("{rel}:\n{d}"));
        let name = c.ir.name.clone();
        crates.push(name.clone());
        let want = rendered(&c);
        let dir = gen_dir.join(&name);
        let diffs = differences(&name, &want, &dir);
        if !diffs.is_empty() {
            problems.push(format!(
                "{}/ is out of date with {rel}; run `cargo run -- generate {rel}`\n{}",
                dir.display(),
                diffs.join("\n")
            ));
        }
    }
    // Nothing else in generated/: a crate of a spec that no longer exists is stale.
    if let Ok(entries) = std::fs::read_dir(&gen_dir) {
        for e in entries {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            if !crates.contains(&n) {
                problems.push(format!(
                    "{}/{n} belongs to no spec in specs/; remove it",
                    gen_dir.display()
                ));
            }
        }
    } else {
        problems.push(format!("{} does not exist", gen_dir.display()));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n\n"));
}

#[test]
fn rendering_in_memory_is_what_generate_writes() {
    let out = std::env::temp_dir().join(format!("mpcgen-regenerate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    for spec in specs() {
        let c = mpcgen::compile_file(&spec).unwrap_or_else(|d| panic!("{}:\n{d}", spec.display()));
        let dir = mpcgen::emit::write_crate(&c, &out).unwrap_or_else(|d| panic!("{d}"));
        assert_eq!(dir, out.join(&c.ir.name));
        let written = tree(&dir);
        let want = rendered(&c);
        assert_eq!(
            written.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "{}: files written vs rendered",
            spec.display()
        );
        for (path, bytes) in &want {
            assert!(
                written[path] == *bytes,
                "{}: {path} differs",
                spec.display()
            );
        }
        // Rendering is deterministic.
        assert!(
            rendered(&c) == want,
            "{}: two renderings differ",
            spec.display()
        );
    }
    std::fs::remove_dir_all(&out).ok();
}

/// The comparison catches a changed, a missing and a stale file (it is not vacuous).
#[test]
fn the_comparison_notices_changes() {
    let spec = root().join("specs/double_integrator.yaml");
    let c = mpcgen::compile_file(&spec).unwrap();
    let want = rendered(&c);
    let out = std::env::temp_dir().join(format!("mpcgen-regenerate-neg-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let dir = mpcgen::emit::write_crate(&c, &out).unwrap();
    let name = c.ir.name.as_str();
    assert!(differences(name, &want, &dir).is_empty());
    // A changed file.
    let lib = dir.join("src/lib.rs");
    let original = std::fs::read(&lib).unwrap();
    let mut changed = original.clone();
    changed.extend_from_slice(b"// edited by hand\n");
    std::fs::write(&lib, &changed).unwrap();
    let d = differences(name, &want, &dir);
    assert!(
        d.len() == 1 && d[0].contains("src/lib.rs: differs"),
        "{d:?}"
    );
    assert!(d[0].contains("edited by hand"), "{d:?}");
    // A missing file.
    std::fs::remove_file(&lib).unwrap();
    let d = differences(name, &want, &dir);
    assert!(
        d.len() == 1 && d[0].contains("src/lib.rs: missing"),
        "{d:?}"
    );
    // A stale file.
    std::fs::write(&lib, &original).unwrap();
    std::fs::write(dir.join("src/old.rs"), "// stale").unwrap();
    let d = differences(name, &want, &dir);
    assert!(
        d.len() == 1 && d[0].contains("src/old.rs: not written"),
        "{d:?}"
    );
    std::fs::remove_dir_all(&out).ok();
}
