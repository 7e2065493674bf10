//! Machine-readable diagnostics: `--message-format json`, one JSON object per line, as cargo does.
//!
//! Each error is one object with `"reason": "diagnostic"`; the last line is the summary, with
//! `"reason": "summary"`. Fields of a diagnostic:
//!
//! | field | what it is |
//! |---|---|
//! | `code` | the stable error code (`unknown_key` is `yaml`, …; see `docs/spec-format.md`) |
//! | `severity` | `"error"`, or `"warning"` (codes `hard_state_bound`, `unweighted_input`, after a successful `check`) |
//! | `message` | the one-sentence message |
//! | `file` | the spec's path, as given on the command line |
//! | `line`, `column` | 1-based start (`null` for errors about the whole file) |
//! | `end_line`, `end_column` | 1-based end, exclusive |
//! | `span` | `{"start": …, "end": …}`, byte offsets into the file (`null` without a location) |
//! | `label` | the text shown under the offending source |
//! | `help` | what would be valid, or `null` |
//! | `rendered` | the human-readable form, as printed without `--message-format json` |

use serde_json::{Value, json};

use crate::diagnostic::{Diagnostics, SpecError};

/// The JSON object of one error; `file` names the spec when the error has no source file (it
/// could not be read), `rendered` is the error's human-readable form.
pub fn diagnostic_json(e: &SpecError, file: &str, rendered: &str) -> Value {
    let file = e.source.as_ref().map_or(file, |s| s.name.as_str());
    let (start, end) = match (&e.source, e.span) {
        (Some(src), Some(span)) => (Some(src.line_col(span.start)), Some(src.line_col(span.end))),
        _ => (None, None),
    };
    json!({
        "reason": "diagnostic",
        "code": e.code.as_str(),
        "severity": "error",
        "message": e.message,
        "file": file,
        "line": start.map(|p| p.0),
        "column": start.map(|p| p.1),
        "end_line": end.map(|p| p.0),
        "end_column": end.map(|p| p.1),
        "span": e.span.map(|s| json!({ "start": s.start, "end": s.end })),
        "label": e.label,
        "help": e.help,
        "rendered": rendered,
    })
}

/// The JSON object of one warning of a successful `check` (`code` `hard_state_bound` or
/// `unweighted_input`): about
/// problem `problem` of the spec `file`, without a location.
pub fn warning_json(code: &str, message: &str, file: &str, problem: &str) -> Value {
    json!({
        "reason": "diagnostic",
        "code": code,
        "severity": "warning",
        "message": message,
        "problem": problem,
        "file": file,
        "line": null,
        "column": null,
        "end_line": null,
        "end_column": null,
        "span": null,
        "label": "",
        "help": null,
        "rendered": format!("{file}: warning[mpcgen::{code}]: problem `{problem}`: {message}"),
    })
}

/// The summary object that ends the output: whether the command succeeded, how many errors it
/// found, and `extra` fields of the command (`generated`: the crate's folder).
pub fn summary_json(command: &str, spec: &str, errors: usize, extra: Value) -> Value {
    let mut v = json!({
        "reason": "summary",
        "command": command,
        "spec": spec,
        "success": errors == 0,
        "errors": errors,
    });
    if let (Some(map), Value::Object(more)) = (v.as_object_mut(), extra) {
        map.extend(more);
    }
    v
}

/// The lines of the JSON output for failed diagnostics `d`, `render` giving each human form.
pub fn diagnostics_lines(
    command: &str,
    spec: &str,
    d: &Diagnostics,
    render: impl Fn(&SpecError) -> String,
) -> Vec<String> {
    let mut lines: Vec<String> = d
        .errors
        .iter()
        .map(|e| diagnostic_json(e, spec, &render(e)).to_string())
        .collect();
    lines.push(summary_json(command, spec, d.errors.len(), json!({})).to_string());
    lines
}
