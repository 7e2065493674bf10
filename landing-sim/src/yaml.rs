//! A small YAML writer for the values this crate serialises (scenarios drawn by a campaign):
//! block mappings and sequences, `null` entries left out (every optional scenario field
//! defaults to absent), strings double-quoted with JSON escapes (valid YAML), and floats in
//! Rust's shortest round-trip form, so that reading the text back gives the same numbers bit
//! for bit.

use serde_json::Value;

/// `value` as a YAML document (a mapping at the top level gives a block mapping).
pub fn to_yaml(value: &Value) -> String {
    let mut value = value.clone();
    prune(&mut value);
    let mut out = String::new();
    match &value {
        Value::Object(m) if !m.is_empty() => block_map(m, 0, &mut out),
        Value::Array(a) if !a.is_empty() => block_seq(a, 0, &mut out),
        v => {
            out.push_str(&scalar(v));
            out.push('\n');
        }
    }
    out
}

/// Removes the `null` entries of every mapping (a mapping left empty prints as `{}`).
fn prune(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|_, x| !x.is_null());
            m.values_mut().for_each(prune);
        }
        Value::Array(a) => a.iter_mut().for_each(prune),
        _ => {}
    }
}

/// A scalar, or an empty collection, in flow form.
pub fn scalar(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => number(n),
        Value::String(s) => serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into()),
        Value::Array(a) if a.is_empty() => "[]".into(),
        Value::Object(m) if m.is_empty() => "{}".into(),
        // non-empty collections inside a flow context: JSON is valid flow YAML
        v => v.to_string(),
    }
}

fn number(n: &serde_json::Number) -> String {
    if n.is_f64() {
        let f = n.as_f64().unwrap_or(f64::NAN);
        if f.is_nan() {
            ".nan".into()
        } else if f.is_infinite() {
            if f > 0.0 {
                ".inf".into()
            } else {
                "-.inf".into()
            }
        } else {
            // `{:?}` is the shortest representation that parses back to the same f64, and
            // keeps a decimal point or exponent so the value stays a float
            format!("{f:?}")
        }
    } else {
        n.to_string()
    }
}

fn is_block(v: &Value) -> bool {
    matches!(v, Value::Object(m) if !m.is_empty()) || matches!(v, Value::Array(a) if !a.is_empty())
}

fn key(k: &str) -> String {
    let plain = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        && !k.starts_with(['-', '.']);
    if plain {
        k.to_string()
    } else {
        serde_json::to_string(k).unwrap_or_default()
    }
}

fn block_map(m: &serde_json::Map<String, Value>, indent: usize, out: &mut String) {
    for (k, v) in m {
        if v.is_null() {
            continue;
        }
        out.push_str(&" ".repeat(indent));
        out.push_str(&key(k));
        out.push(':');
        match v {
            Value::Object(c) if is_block(v) => {
                out.push('\n');
                block_map(c, indent + 2, out);
            }
            Value::Array(a) if is_block(v) => {
                out.push('\n');
                block_seq(a, indent + 2, out);
            }
            v => {
                out.push(' ');
                out.push_str(&scalar(v));
                out.push('\n');
            }
        }
    }
}

fn block_seq(a: &[Value], indent: usize, out: &mut String) {
    for v in a {
        out.push_str(&" ".repeat(indent));
        out.push('-');
        match v {
            Value::Object(c) if is_block(v) => {
                // the first entry on the dash's line, the others aligned with it
                let mut inner = String::new();
                block_map(c, indent + 2, &mut inner);
                if inner.trim().is_empty() {
                    out.push_str(" {}\n");
                } else {
                    out.push(' ');
                    out.push_str(inner.trim_start());
                }
            }
            Value::Array(c) if is_block(v) => {
                out.push('\n');
                block_seq(c, indent + 2, out);
            }
            v => {
                out.push(' ');
                out.push_str(&scalar(v));
                out.push('\n');
            }
        }
    }
}
