//! The JSON Schema of the spec format, derived from the serde types of [`crate::syntax`].
//!
//! Editors that complete YAML from a JSON Schema (the YAML language server behind VS Code, Neovim,
//! Helix, …) read it from `docs/spec.schema.json` when a spec's first line is
//! `# yaml-language-server: $schema=../docs/spec.schema.json`. Regenerate the file with
//!
//! ```text
//! cargo run -p mpcgen -- schema > docs/spec.schema.json
//! ```
//!
//! The schema checks what the YAML reader checks (keys, types, required keys); names, shapes and
//! values are checked by `mpcgen check`.

use schemars::generate::SchemaSettings;

use crate::syntax::SpecDecl;

/// The `$id` the schema is published under (its path in the repository).
pub const SCHEMA_PATH: &str = "docs/spec.schema.json";

/// The schema as a JSON value (JSON Schema draft 7, which every YAML editor understands).
pub fn spec_schema() -> serde_json::Value {
    let mut schema = SchemaSettings::draft07()
        .into_generator()
        .into_root_schema_for::<SpecDecl>();
    schema.insert("title".into(), "mpcgen spec".into());
    schema.insert(
        "description".into(),
        "A YAML model predictive control spec compiled by mpcgen (docs/spec-format.md).".into(),
    );
    schema.to_value()
}

/// The schema as pretty-printed JSON with a final newline: the bytes of `docs/spec.schema.json`.
pub fn spec_schema_text() -> String {
    let mut text = serde_json::to_string_pretty(&spec_schema())
        .expect("a JSON value always serialises to a string");
    text.push('\n');
    text
}
