//! Reading a spec file: bytes → UTF-8 → YAML → [`SpecDecl`], every failure located.

pub mod spec;
pub mod value;

pub use spec::*;
pub use value::{OrderedMap, Value, span_of};

use crate::diagnostic::{ErrorCode, SpecError};
use crate::source::{SourceFile, Span};
use std::path::Path;

/// Reads and decodes a spec file; non-UTF-8 bytes get an error at the first bad byte.
pub fn read_source(path: &Path) -> Result<SourceFile, SpecError> {
    let bytes = std::fs::read(path).map_err(|e| {
        // Named by its path (with no text): the one-line form starts with the file.
        SpecError::whole_file(
            ErrorCode::Io,
            format!("cannot read `{}`: {e}", path.display()),
        )
        .in_file(&SourceFile::new(path, String::new()))
    })?;
    decode_source(path, bytes)
}

/// Decodes spec bytes as UTF-8.
pub fn decode_source(path: &Path, bytes: Vec<u8>) -> Result<SourceFile, SpecError> {
    match String::from_utf8(bytes) {
        Ok(text) => Ok(SourceFile::new(path, text)),
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let lossy = String::from_utf8_lossy(e.as_bytes()).into_owned();
            // In the lossy text the bad byte became U+FFFD at the same offset.
            let src = SourceFile::new(path, lossy);
            Err(SpecError::new(
                ErrorCode::Encoding,
                Span::new(at, at + 1),
                "the spec is not valid UTF-8",
            )
            .label("invalid byte")
            .help("save the spec as UTF-8 text")
            .in_file(&src))
        }
    }
}

/// Parses the YAML of a spec into its declaration structs.
pub fn parse(src: &SourceFile) -> Result<SpecDecl, SpecError> {
    if src
        .text
        .trim()
        .lines()
        .all(|l| l.trim().is_empty() || l.trim_start().starts_with('#'))
    {
        return Err(SpecError::new(ErrorCode::Empty, Span::new(0, 0), "the spec file is empty")
            .label("no YAML document here")
            .help("a spec needs at least `name`, `models` and `problems`; see docs/spec-format.md")
            .in_file(src));
    }
    let options = serde_saphyr::options! { with_snippet: false };
    serde_saphyr::from_str_with_options::<SpecDecl>(&src.text, options)
        .map_err(|e| yaml_error(src, &e))
}

/// Turns a YAML reader error into a located [`SpecError`].
fn yaml_error(src: &SourceFile, e: &serde_saphyr::Error) -> SpecError {
    let mut msg = e.without_snippet().to_string();
    if let Some(i) = msg.rfind(" at line ") {
        msg.truncate(i);
    }
    if let Some(i) = msg.find(", set DuplicateKeyPolicy") {
        msg.truncate(i);
    }
    let msg = msg.trim().trim_start_matches("error: ").to_string();
    let msg = match msg.as_str() {
        "invalid i64" | "invalid u64" | "invalid i32" | "invalid u32" | "invalid usize" => {
            "expected a whole number".to_string()
        }
        "invalid f64" | "invalid f32" => "expected a number".to_string(),
        "invalid bool" => "expected `true` or `false`".to_string(),
        _ => msg,
    };
    let span = e
        .location()
        .and_then(|l| {
            let s = l.span();
            match s.byte_offset() {
                Some(b) => Some(Span::new(
                    b as usize,
                    b as usize + s.byte_len().unwrap_or(1).max(1) as usize,
                )),
                None if l.line() > 0 => Some(line_col_to_span(
                    src,
                    l.line() as usize,
                    l.column() as usize,
                )),
                None => None,
            }
        })
        .unwrap_or_else(|| Span::new(src.text.len().saturating_sub(1), src.text.len()));
    // An error at the very end of the file (a truncated document) is shown on its last
    // character, so that the span stays inside the file and the label is drawn.
    let len = src.text.len();
    let span = if span.start >= len && len > 0 {
        let last = src.text[..len].char_indices().last().map_or(0, |(i, _)| i);
        Span::new(last, len)
    } else {
        Span::new(span.start, span.end.min(len))
    };
    let help = if msg.contains("unknown field") {
        "remove the key or correct its spelling; the keys allowed here are listed above"
    } else if msg.contains("missing field") {
        "add the missing key; see docs/spec-format.md"
    } else if msg.contains("invalid type: boolean") {
        "YAML reads bare `y`, `n`, `yes`, `no`, `on`, `off`, `true` and `false` as booleans: quote a name such as \"y\""
    } else if msg.contains("invalid type") || msg.starts_with("expected") {
        "write a value of the type named in the message"
    } else if msg.contains("duplicate") {
        "every key of a mapping must be unique"
    } else {
        "see docs/spec-format.md for the spec format"
    };
    SpecError::new(ErrorCode::Yaml, span, msg)
        .label("here")
        .help(help)
        .in_file(src)
}

/// The byte span of one character at a 1-based line and column.
fn line_col_to_span(src: &SourceFile, line: usize, col: usize) -> Span {
    let mut offset = 0;
    for (i, l) in src.text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            let c = l
                .char_indices()
                .nth(col.saturating_sub(1))
                .map_or(l.len(), |(b, _)| b);
            return Span::new(offset + c, offset + c + 1);
        }
        offset += l.len();
    }
    Span::new(src.text.len(), src.text.len())
}
