//! Checking a parsed spec and lowering it to the IR.
//!
//! Order: parameters (evaluated, cycles found) → models (variables, dynamics) → problems
//! (stacking, costs, constraints, options) → linearity of problems declared linear.
//! Errors are collected rather than stopping at the first, so a user sees them all at once.

pub mod linearity;
pub mod lower;
pub mod models;
pub mod params;
pub mod problems;
pub mod scope;

use crate::diagnostic::{Diagnostics, ErrorCode, SpecError};
use crate::expr::ast;
use crate::expr::functions::Func;
use crate::expr::parser::parse_expr;
use crate::ir;
use crate::source::{SourceFile, Span};
use crate::syntax::{SValue, SpecDecl, Value, span_of};

/// Rust keywords that cannot be used as names in specs (they would not survive emission).
const RUST_KEYWORDS: [&str; 51] = [
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
];

/// Names a spec cannot have: its crate (`name` with `-` for `_`) depends on these, or would
/// shadow them.
pub const RESERVED_CRATES: [&str; 3] = ["num_dual", "clarabel", "criterion"];

/// State of one check run: the file and the errors found so far.
pub struct Checker<'a> {
    /// The spec file.
    pub src: &'a SourceFile,
    /// Errors found so far.
    pub diags: Diagnostics,
}

/// Checks a parsed spec and lowers it, or returns every error found.
pub fn check(src: &SourceFile, decl: &SpecDecl) -> Result<ir::Spec, Diagnostics> {
    let mut c = Checker {
        src,
        diags: Diagnostics::default(),
    };
    let name_span = span_of(&decl.name);
    if let Some(e) = c.identifier_error(&decl.name.value, name_span, "spec name") {
        c.diags.push(e);
    } else if RESERVED_CRATES.contains(&decl.name.value.as_str()) {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                name_span,
                format!(
                    "`{}` cannot be a spec name: the generated crate of that name would clash with a crate it depends on",
                    decl.name.value
                ),
            )
            .label("reserved name")
            .help(format!(
                "rename the spec, for example `{}_mpc` (reserved: {})",
                decl.name.value,
                RESERVED_CRATES.map(|m| format!("`{m}`")).join(", ")
            )),
        );
    }
    let params = params::evaluate(&mut c, &decl.parameters);
    let models = models::check_models(&mut c, &params, &decl.models);
    let declared: Vec<&str> = decl.models.iter().map(|(n, _, _)| n).collect();
    let problems = problems::check_problems(&mut c, &params, &models, &declared, &decl.problems);
    if decl.problems.is_empty() {
        c.diags.push(
            SpecError::new(ErrorCode::Range, name_span, "the spec defines no problem")
                .label("this spec")
                .help("add at least one entry under `problems:`"),
        );
    }
    if c.diags.is_empty() {
        for p in &problems {
            if p.kind == ir::ProblemKind::Linear {
                linearity::check_linear(&mut c, p);
            }
        }
    }
    if c.diags.is_empty() {
        for (p, (_, _, d)) in problems.iter().zip(decl.problems.iter()) {
            linearity::check_discretisation(&mut c, p, span_of(&d.dt));
        }
    }
    if !c.diags.is_empty() {
        return Err(c.diags.finish(src));
    }
    Ok(ir::Spec {
        name: decl.name.value.clone(),
        description: decl.description.clone(),
        parameters: params.list,
        models: models.into_iter().map(|m| m.model).collect(),
        problems,
    })
}

impl Checker<'_> {
    /// The span of the expression text inside a YAML string value (after an opening quote).
    pub fn text_span(&self, v: &SValue) -> Span {
        let span = span_of(v);
        match &v.value {
            Value::Text(t) => Span::new(
                self.text_base(span.start, t),
                self.text_base(span.start, t) + t.len(),
            ),
            _ => span,
        }
    }

    /// Byte offset in the file where the text `t` of a scalar starting at `start` begins.
    fn text_base(&self, start: usize, t: &str) -> usize {
        let rest = self.src.text.get(start..).unwrap_or("");
        if rest.starts_with(t) {
            start
        } else if (rest.starts_with('"') || rest.starts_with('\'')) && rest[1..].starts_with(t) {
            start + 1
        } else if let Some(i) = rest
            .get(..rest.len().min(t.len() + 256))
            .and_then(|w| w.find(t))
        {
            start + i
        } else {
            start
        }
    }

    /// Parses a scalar value (number or expression string) into a syntax tree.
    pub fn expr_ast(&self, v: &SValue) -> Result<ast::Expr, SpecError> {
        let span = span_of(v);
        match &v.value {
            Value::Number(x) => {
                let x = self.finite(*x, span)?;
                Ok(ast::Expr {
                    kind: ast::ExprKind::Number(x),
                    span,
                })
            }
            Value::Text(t) => {
                let base = self.text_base(span.start, t);
                let rest = self.src.text.get(base..).unwrap_or("");
                if rest.starts_with(t.as_str()) {
                    parse_expr(t, base)
                } else {
                    // Escapes or folding changed the text: locate errors at the value as a whole.
                    parse_expr(t, 0)
                        .map(|mut e| {
                            relocate(&mut e, span);
                            e
                        })
                        .map_err(|mut err| {
                            err.span = Some(span);
                            err
                        })
                }
            }
            Value::List(_) => Err(SpecError::new(
                ErrorCode::WrongKind,
                span,
                "expected a single expression, found a list",
            )
            .label("a list")
            .help("write one number or expression here, such as `0.5` or `\"k_w * w_cmd\"`")),
        }
    }

    /// `x` if it is finite, else a located error.
    pub fn finite(&self, x: f64, span: Span) -> Result<f64, SpecError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(SpecError::new(ErrorCode::NonFinite, span, format!("the value {x} is not a finite number"))
                .label("not finite")
                .help("write a finite number; infinite or NaN values are not allowed (omit a bound instead of making it infinite)"))
        }
    }

    /// An error if `name` is not a valid identifier for the given role.
    pub fn identifier_error(&self, name: &str, span: Span, role: &str) -> Option<SpecError> {
        let mut chars = name.chars();
        let ok_start = chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
        if !ok_start || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Some(
                SpecError::new(ErrorCode::Range, span, format!("`{name}` is not a valid {role}"))
                    .label("invalid name")
                    .help("names start with an ASCII letter or `_` and continue with letters, digits or `_` (write φ as `phi`)"),
            );
        }
        if RUST_KEYWORDS.contains(&name) {
            return Some(
                SpecError::new(
                    ErrorCode::Range,
                    span,
                    format!("`{name}` is a reserved word and cannot be a {role}"),
                )
                .label("reserved word")
                .help(format!("rename it, for example `{name}_`")),
            );
        }
        None
    }

    /// An error if `name` cannot name a parameter or variable (invalid, or a function or constant).
    pub fn reserved_name(&self, name: &str, span: Span) -> Option<SpecError> {
        if let Some(e) = self.identifier_error(name, span, "name") {
            return Some(e);
        }
        if Func::lookup(name).is_some() || params::CONSTANTS.iter().any(|(c, _)| *c == name) {
            return Some(
                SpecError::new(
                    ErrorCode::DuplicateName,
                    span,
                    format!("`{name}` is already a built-in function or constant"),
                )
                .label("built-in name")
                .help(format!("rename it, for example `{name}_0`")),
            );
        }
        None
    }
}

/// Moves every span of `e` to `span` (when the text inside the file cannot be mapped exactly).
fn relocate(e: &mut ast::Expr, span: Span) {
    e.span = span;
    match &mut e.kind {
        ast::ExprKind::Neg(a) => relocate(a, span),
        ast::ExprKind::Binary(_, a, b) => {
            relocate(a, span);
            relocate(b, span);
        }
        ast::ExprKind::Call {
            args, func_span, ..
        } => {
            *func_span = span;
            args.iter_mut().for_each(|a| relocate(a, span));
        }
        _ => {}
    }
}
