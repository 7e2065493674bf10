//! Every example in `docs/spec-format.md` is checked, so the reference cannot drift from the
//! compiler:
//!
//! - a ` ```yaml ` block is a complete spec that must pass `mpcgen check` (and render);
//! - a ` ```yaml fails ` block must be rejected, and the ` ```text ` block right after it must
//!   contain the first diagnostic exactly (`example.yaml:LINE:COL: error[mpcgen::CODE]: …`);
//! - a ` ```text ` block right after a passing example that starts with `FILE: spec `NAME` is
//!   valid` must be exactly the summary `mpcgen check` prints;
//! - the block after the heading `## Complete example` must be `specs/double_integrator.yaml`
//!   byte for byte.

use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

struct Block {
    info: String,
    text: String,
    /// 1-based line of the opening fence.
    line: usize,
    /// The nearest `## ` heading above the block.
    section: String,
}

fn blocks(doc: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    let mut section = String::new();
    for (i, l) in doc.lines().enumerate() {
        match &mut open {
            Some(b) if l.trim_start().starts_with("```") => {
                out.push(std::mem::replace(
                    b,
                    Block {
                        info: String::new(),
                        text: String::new(),
                        line: 0,
                        section: String::new(),
                    },
                ));
                open = None;
            }
            Some(b) => {
                b.text.push_str(l);
                b.text.push('\n');
            }
            None => {
                if let Some(h) = l.strip_prefix("## ") {
                    section = h.trim().to_string();
                }
                if let Some(info) = l.trim_start().strip_prefix("```") {
                    open = Some(Block {
                        info: info.trim().to_string(),
                        text: String::new(),
                        line: i + 1,
                        section: section.clone(),
                    });
                }
            }
        }
    }
    assert!(
        open.is_none(),
        "docs/spec-format.md: a code block is not closed"
    );
    out
}

fn compile(text: &str) -> Result<mpcgen::Compiled, mpcgen::Diagnostics> {
    mpcgen::syntax::decode_source(Path::new("example.yaml"), text.as_bytes().to_vec())
        .map_err(mpcgen::Diagnostics::from)
        .and_then(mpcgen::compile_source)
}

#[test]
fn every_example_of_the_spec_reference_is_right() {
    let doc = std::fs::read_to_string(root().join("docs/spec-format.md")).unwrap();
    let blocks = blocks(&doc);
    let mut failures = Vec::new();
    let (mut passing, mut failing) = (0, 0);
    for (i, b) in blocks.iter().enumerate() {
        let at = format!("docs/spec-format.md:{} ({})", b.line, b.section);
        match b.info.as_str() {
            "yaml" => {
                passing += 1;
                match compile(&b.text) {
                    Ok(c) => {
                        if let Err(e) = mpcgen::emit::render(&c) {
                            failures
                                .push(format!("{at}: checks but does not render: {}", e.short()));
                        }
                        // A summary shown after the example is what `check` prints.
                        let shown = blocks.get(i + 1).filter(|n| n.info == "text");
                        if let Some(file) = shown.and_then(|n| {
                            n.text
                                .lines()
                                .next()?
                                .split_once(": spec `")
                                .map(|(f, _)| f)
                        }) {
                            let got = mpcgen::summary::summary(&c.ir, file);
                            if shown.is_some_and(|n| n.text != got) {
                                failures.push(format!(
                                    "{at}: the summary shown is not what `mpcgen check` prints:\n{got}"
                                ));
                            }
                        }
                    }
                    Err(d) => failures.push(format!("{at}: should pass `mpcgen check`:\n{d}")),
                }
            }
            "yaml fails" => {
                failing += 1;
                let want = blocks.get(i + 1).filter(|n| n.info == "text");
                match (compile(&b.text), want) {
                    (Ok(_), _) => failures.push(format!("{at}: should fail, but passes")),
                    (Err(_), None) => failures.push(format!(
                        "{at}: a failing example needs a ```text block after it"
                    )),
                    (Err(d), Some(want)) => {
                        let got = d.errors[0].short();
                        if !want.text.lines().any(|l| l == got) {
                            failures.push(format!(
                                "{at}: the diagnostic shown is not the one mpcgen gives:\n  got: {got}"
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    assert!(passing >= 8, "only {passing} passing examples found");
    assert!(failing >= 2, "only {failing} failing examples found");
    let complete: Vec<&Block> = blocks
        .iter()
        .filter(|b| b.section == "Complete example" && b.info == "yaml")
        .collect();
    let spec = std::fs::read_to_string(root().join("specs/double_integrator.yaml")).unwrap();
    match complete.as_slice() {
        [b] if b.text == spec => {}
        [_] => failures.push(
            "docs/spec-format.md: the complete example differs from specs/double_integrator.yaml; copy the spec into the doc"
                .into(),
        ),
        _ => failures.push("docs/spec-format.md: expected one yaml block under `## Complete example`".into()),
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_doc_lists_every_function_and_error_code() {
    let doc = std::fs::read_to_string(root().join("docs/spec-format.md")).unwrap();
    for (name, _) in mpcgen::expr::functions::FUNCTIONS {
        assert!(
            doc.contains(&format!("`{name}(")),
            "function `{name}` is not documented"
        );
    }
    let depth = mpcgen::expr::parser::MAX_DEPTH;
    assert!(
        doc.contains(&format!("{depth} levels")),
        "the nesting limit {depth} is not documented"
    );
    for code in [
        "io",
        "encoding",
        "empty",
        "yaml",
        "expr_syntax",
        "too_deep",
        "undefined_name",
        "duplicate_name",
        "ambiguous_name",
        "unknown_function",
        "arity",
        "shape",
        "range",
        "bound_order",
        "non_finite",
        "not_psd",
        "not_linear",
        "cycle",
        "wrong_kind",
        "dynamics",
        "output",
    ] {
        assert!(
            doc.contains(&format!("`{code}`")),
            "error code `{code}` is not documented"
        );
    }
}
