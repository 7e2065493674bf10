//! The JSON Schema of the spec format as an editor uses it: `docs/spec.schema.json` is what
//! `mpcgen schema` prints, every shipped spec points at it, every spec that mpcgen accepts
//! validates against it (with an independent validator, boon), and the fixtures that fail in the
//! YAML reader on keys or types fail it too.

use std::path::{Path, PathBuf};
use std::process::Command;

const REGENERATE: &str = "cargo run -p mpcgen -- schema > docs/spec.schema.json";
const SCHEMA_URL: &str = "file:///mpcgen/docs/spec.schema.json";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("compiler/ has a parent")
        .to_path_buf()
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

/// The checked-in schema, compiled by boon.
fn validator() -> (boon::Schemas, boon::SchemaIndex) {
    let text = std::fs::read_to_string(root().join("docs/spec.schema.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).expect("the schema is JSON");
    let mut schemas = boon::Schemas::new();
    let mut compiler = boon::Compiler::new();
    compiler.add_resource(SCHEMA_URL, json).unwrap();
    let index = compiler
        .compile(SCHEMA_URL, &mut schemas)
        .unwrap_or_else(|e| panic!("the schema is not a valid JSON Schema: {e}"));
    (schemas, index)
}

/// The YAML file as the JSON an editor validates, or `None` when it is not YAML a JSON value
/// can hold (syntax errors, duplicate keys, `.inf`). Editors read YAML 1.2, where only `true`
/// and `false` are booleans (`n`, say, is a model's name).
fn as_json(path: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(path).ok()?;
    let options = serde_saphyr::options! { strict_booleans: true };
    serde_saphyr::from_str_with_options::<serde_json::Value>(&text, options).ok()
}

/// `Err(message)` when `path` does not validate.
fn validate(v: &(boon::Schemas, boon::SchemaIndex), path: &Path) -> Result<(), String> {
    let json = as_json(path).unwrap_or_else(|| panic!("{}: not YAML", path.display()));
    v.0.validate(&json, v.1).map_err(|e| format!("{e:#}"))
}

#[test]
fn checked_in_schema_is_what_mpcgen_schema_prints() {
    let want = mpcgen::schema::spec_schema_text();
    let have = std::fs::read_to_string(root().join("docs/spec.schema.json")).unwrap_or_default();
    assert!(
        have == want,
        "docs/spec.schema.json is out of date with compiler/src/syntax/spec.rs; regenerate it with\n    {REGENERATE}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_mpcgen"))
        .arg("schema")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8(out.stdout).unwrap(), want);
}

#[test]
fn schema_carries_the_field_docs() {
    let text = mpcgen::schema::spec_schema_text();
    for doc in [
        "Horizon length N (number of intervals).",
        "Sample time in seconds.",
    ] {
        assert!(
            text.contains(doc),
            "the schema lacks the description {doc:?}"
        );
    }
}

#[test]
fn shipped_specs_name_the_schema_on_their_first_line() {
    let schema = root().join("docs/spec.schema.json").canonicalize().unwrap();
    for dir in ["specs", "benches/specs"] {
        for path in yaml_files(dir) {
            let text = std::fs::read_to_string(&path).unwrap();
            let first = text.lines().next().unwrap_or_default();
            let rel = first
                .strip_prefix("# yaml-language-server: $schema=")
                .unwrap_or_else(|| panic!("{}: first line is {first:?}", path.display()));
            let target = path.parent().unwrap().join(rel).canonicalize();
            assert_eq!(target.ok().as_ref(), Some(&schema), "{}", path.display());
        }
    }
}

#[test]
fn specs_and_pass_fixtures_validate() {
    let v = validator();
    let mut failures = Vec::new();
    for dir in ["specs", "benches/specs", "tests/fixtures/pass"] {
        for path in yaml_files(dir) {
            if let Err(e) = validate(&v, &path) {
                failures.push(format!("{}: {e}", path.display()));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The fail fixtures split by their expected diagnostic: YAML-reader errors on keys and types
/// (`mpcgen::yaml` on JSON-representable YAML) must fail the schema, errors found by the checker
/// must pass it (the schema checks structure only).
#[test]
fn fail_fixtures_fail_the_schema_exactly_when_they_are_schema_errors() {
    let v = validator();
    let (mut rejected, mut failures) = (Vec::new(), Vec::new());
    for path in yaml_files("tests/fixtures/fail") {
        let expected = std::fs::read_to_string(path.with_extension("expected")).unwrap();
        let code = expected.split("error[mpcgen::").nth(1).unwrap_or_default();
        let Some(json) = as_json(&path) else { continue };
        if code.starts_with("empty]") {
            continue;
        }
        let ok = v.0.validate(&json, v.1).is_ok();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        match (code.starts_with("yaml]"), ok) {
            (true, true) => failures.push(format!("{name}: a schema error, but validates")),
            (false, false) => failures.push(format!(
                "{name}: a checker error, but fails the schema: {}",
                validate(&v, &path).unwrap_err()
            )),
            (true, false) => rejected.push(name),
            (false, true) => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    for name in ["unknown_key", "wrong_type", "missing_key"] {
        assert!(
            rejected.iter().any(|r| r == name),
            "{name} was not checked: {rejected:?}"
        );
    }
}
