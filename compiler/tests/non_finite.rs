//! Numbers that are infinite or NaN are rejected wherever a spec gives a constant, also when an
//! expression only evaluates to one (`1 / 0`, `0 / 0`, `sqrt(-1)`).

use std::path::Path;

/// A small valid spec with `{X}` replaced by `value` at the place under test.
fn spec(place: &str, value: &str) -> String {
    let mut s = String::from(
        "name: t
parameters:
  a: { value: {PARAM} }
models:
  m:
    states: { x: { lower: -1, upper: {STATE} } }
    inputs: { u: { lower: -1, upper: {INPUT} } }
    dynamics:
      continuous: { x: u }
problems:
  p:
    kind: linear
    models: [m]
    dt: {DT}
    horizon: 5
    cost:
      stage: [{ residual: x, reference: {REF}, weight: {WEIGHT} }]
    constraints:
      path: [{ expr: \"x + u\", upper: {PATH} }]
",
    );
    for (key, ok) in [
        ("{PARAM}", "1"),
        ("{STATE}", "1"),
        ("{INPUT}", "1"),
        ("{DT}", "0.1"),
        ("{REF}", "0"),
        ("{WEIGHT}", "1"),
        ("{PATH}", "2"),
    ] {
        s = s.replace(key, if key == place { value } else { ok });
    }
    s
}

/// The first error of the spec, or `None` if it compiles.
fn first_error(text: &str) -> Option<String> {
    mpcgen::syntax::decode_source(Path::new("t.yaml"), text.as_bytes().to_vec())
        .map_err(mpcgen::Diagnostics::from)
        .and_then(mpcgen::compile_source)
        .err()
        .map(|d| d.errors[0].short())
}

const BAD: [&str; 3] = ["\"1 / 0\"", "\"0 / 0\"", "\"sqrt(-1)\""];

fn rejected_at(places: &[&str]) -> Vec<String> {
    assert!(
        first_error(&spec("", "")).is_none(),
        "the base spec must compile"
    );
    let mut failures = Vec::new();
    for place in places {
        for bad in BAD {
            match first_error(&spec(place, bad)) {
                Some(e) if e.contains("error[mpcgen::non_finite]") => {}
                Some(e) => failures.push(format!("{place} = {bad}: wrong error: {e}")),
                None => failures.push(format!("{place} = {bad}: accepted")),
            }
        }
    }
    failures
}

#[test]
fn non_finite_constants_are_rejected() {
    let f = rejected_at(&["{PARAM}", "{DT}", "{WEIGHT}"]);
    assert!(f.is_empty(), "{}", f.join("\n"));
}

#[test]
fn non_finite_bounds_and_references_are_rejected() {
    let f = rejected_at(&["{STATE}", "{INPUT}", "{PATH}", "{REF}"]);
    assert!(f.is_empty(), "{}", f.join("\n"));
}
