//! Checking models: their variables, bounds and dynamics.

use std::collections::BTreeMap;

use super::Checker;
use super::lower::lower;
use super::params::ParamTable;
use super::scope::{Allow, Scope, VarEntry, VarKind};
use crate::diagnostic::{ErrorCode, SpecError};
use crate::expr::eval::eval_const;
use crate::ir::{self, Located, Soft, TimeKind, Variable};
use crate::source::Span;
use crate::syntax::{DynamicsDecl, ModelDecl, OrderedMap, SValue, SoftDecl, VariableDecl, span_of};

/// A checked model with the spans the problem checks need.
pub struct CheckedModel {
    /// The lowered model.
    pub model: ir::Model,
    /// Where the model's name is.
    pub span: Span,
    /// Its variables as scope entries (model-local indices).
    pub entries: Vec<VarEntry>,
}

/// Checks every model; models with errors are left out of the result.
pub fn check_models(
    c: &mut Checker<'_>,
    params: &ParamTable,
    decls: &OrderedMap<ModelDecl>,
) -> Vec<CheckedModel> {
    let mut out = Vec::new();
    for (name, span, decl) in decls.iter() {
        if let Some(e) = c.identifier_error(name, span, "model name") {
            c.diags.push(e);
            continue;
        }
        if let Some(m) = check_model(c, params, name, span, decl) {
            out.push(m);
        }
    }
    out
}

/// Declares the variables of one block (states, inputs or online), checking names.
pub fn declare(
    c: &mut Checker<'_>,
    params: &ParamTable,
    seen: &mut BTreeMap<String, (Span, &'static str)>,
    entries: &mut Vec<VarEntry>,
    model: Option<&str>,
    kind: VarKind,
    decls: &OrderedMap<Option<VariableDecl>>,
) {
    for (i, (name, span, _)) in decls.iter().enumerate() {
        if let Some(e) = c.reserved_name(name, span) {
            c.diags.push(e);
        } else if let Some(&ps) = params.spans.get(name) {
            let (line, _) = c.src.line_col(ps.start);
            c.diags.push(
                SpecError::new(
                    ErrorCode::DuplicateName,
                    span,
                    format!("`{name}` is already defined as a parameter (line {line})"),
                )
                .label(format!("this {} shadows a parameter", kind.noun()))
                .help("give the variable or the parameter another name"),
            );
        } else if let Some((prev, what)) = seen.get(name) {
            let (line, _) = c.src.line_col(prev.start);
            c.diags.push(
                SpecError::new(
                    ErrorCode::DuplicateName,
                    span,
                    format!("`{name}` is already defined as {what} (line {line})"),
                )
                .label("defined twice")
                .help("every state, input and online parameter in one scope needs its own name"),
            );
        } else {
            let what = match kind {
                VarKind::State => "a state",
                VarKind::Input => "an input",
                VarKind::Online => "an online parameter",
            };
            seen.insert(name.to_string(), (span, what));
        }
        entries.push(VarEntry {
            name: name.to_string(),
            model: model.map(str::to_string),
            kind,
            index: i,
            span,
        });
    }
}

/// Checks one model: its variables declared (names unique across states, inputs and online
/// parameters), a dynamics equation for every state and for states only, each a valid
/// expression; `None` if any of it was in error (the diagnostics say what).
fn check_model(
    c: &mut Checker<'_>,
    params: &ParamTable,
    name: &str,
    span: Span,
    decl: &ModelDecl,
) -> Option<CheckedModel> {
    let before = c.diags.errors.len();
    let entries = declare_variables(c, params, name, span, decl);
    let scope = Scope {
        vars: entries.clone(),
        params,
        models: vec![name.to_string()],
    };
    let states = variables(c, &scope, &decl.states, VarKind::State, Some(name));
    let inputs = variables(c, &scope, &decl.inputs, VarKind::Input, Some(name));
    let online = variables(c, &scope, &decl.online, VarKind::Online, Some(name));
    let (time, dynamics) = dynamics_of(c, &scope, name, decl, &entries);
    if c.diags.errors.len() > before {
        return None;
    }
    Some(CheckedModel {
        model: ir::Model {
            name: name.to_string(),
            description: decl.description.clone(),
            states,
            inputs,
            online,
            time,
            dynamics,
        },
        span,
        entries,
    })
}

/// The model's states, inputs and online parameters declared in that order (a name declared
/// twice is an error), and an error if it has no states.
fn declare_variables(
    c: &mut Checker<'_>,
    params: &ParamTable,
    name: &str,
    span: Span,
    decl: &ModelDecl,
) -> Vec<VarEntry> {
    let mut seen = BTreeMap::new();
    let mut entries = Vec::new();
    for (kind, vars) in [
        (VarKind::State, &decl.states),
        (VarKind::Input, &decl.inputs),
        (VarKind::Online, &decl.online),
    ] {
        declare(c, params, &mut seen, &mut entries, Some(name), kind, vars);
    }
    if decl.states.is_empty() {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                span,
                format!("model `{name}` has no states"),
            )
            .label("this model")
            .help("declare at least one state under `states:`"),
        );
    }
    entries
}

/// The model's time kind and its right-hand sides in the order of its states: an equation
/// for a name that is not a state is an error (naming what it is), as is a state without
/// one.
fn dynamics_of(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    name: &str,
    decl: &ModelDecl,
    entries: &[VarEntry],
) -> (TimeKind, Vec<Located>) {
    let (time, eqs) = match &decl.dynamics.value {
        DynamicsDecl::Continuous(m) => (TimeKind::Continuous, m),
        DynamicsDecl::Discrete(m) => (TimeKind::Discrete, m),
    };
    let mut rhs: Vec<Option<Located>> = vec![None; decl.states.len()];
    for (state, sspan, value) in eqs.iter() {
        let Some(i) = decl.states.iter().position(|(n, _, _)| n == state) else {
            not_a_state(c, name, decl, entries, state, sspan);
            continue;
        };
        if let Some(e) = expression(c, scope, value, Allow::Everything, "dynamics") {
            rhs[i] = Some(e);
        }
    }
    let missing: Vec<&str> = decl
        .states
        .iter()
        .filter(|(n, _, _)| !eqs.iter().any(|(s, _, _)| s == *n))
        .map(|(n, _, _)| n)
        .collect();
    if !missing.is_empty() {
        missing_dynamics(c, name, span_of(&decl.dynamics), time, &missing);
    }
    (time, rhs.into_iter().flatten().collect())
}

/// The error for a dynamics equation of `state`, which is not a state of model `name`.
fn not_a_state(
    c: &mut Checker<'_>,
    name: &str,
    decl: &ModelDecl,
    entries: &[VarEntry],
    state: &str,
    sspan: Span,
) {
    let what = entries
        .iter()
        .find(|e| e.name == state)
        .map(|e| e.kind.noun());
    let msg = match what {
        Some(k) => {
            format!("`{state}` is an {k}, not a state of model `{name}`: only states have dynamics")
        }
        None => format!("`{state}` is not a state of model `{name}`"),
    };
    let states: Vec<&str> = decl.states.iter().map(|(n, _, _)| n).collect();
    c.diags.push(
        SpecError::new(ErrorCode::Dynamics, sspan, msg)
            .label("no such state")
            .help(format!("the states are: {}", states.join(", "))),
    );
}

/// The error for the states of model `name` without a dynamics equation (`missing`).
fn missing_dynamics(
    c: &mut Checker<'_>,
    name: &str,
    dyn_span: Span,
    time: TimeKind,
    missing: &[&str],
) {
    let kw = if time == TimeKind::Continuous {
        "continuous"
    } else {
        "discrete"
    };
    c.diags.push(
        SpecError::new(
            ErrorCode::Dynamics,
            dyn_span,
            format!("model `{name}` has no dynamics for {}", quote_list(missing)),
        )
        .label("dynamics incomplete")
        .help(format!(
            "add an equation for each state under `{kw}:`, for example `{}: 0`",
            missing[0]
        )),
    );
}

/// `a`, `b` and `c` for messages.
pub fn quote_list(names: &[&str]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match q.len() {
        0 => String::new(),
        1 => q[0].clone(),
        _ => format!("{} and {}", q[..q.len() - 1].join(", "), q[q.len() - 1]),
    }
}

/// Lowers one expression value in `scope`, recording any error.
pub fn expression(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    v: &SValue,
    allow: Allow,
    what: &str,
) -> Option<Located> {
    let r = c.expr_ast(v).and_then(|ast| {
        let mut resolve = |p: &[String], i: &[usize], s: Span| scope.resolve(p, i, s, allow, what);
        lower(&ast, &mut resolve).map(|e| (e, ast.span))
    });
    match r {
        // A constant expression (of parameters and literals) must evaluate to a finite number:
        // `0/0`, `1/0` or `sqrt(-1)` in a bound or a reference is an error, not generated code.
        Ok((expr, span)) if expr.is_constant() => match c.finite(eval_const(&expr), span) {
            Ok(_) => Some(Located { expr, span }),
            Err(e) => {
                c.diags.push(e);
                None
            }
        },
        Ok((expr, span)) => Some(Located { expr, span }),
        Err(e) => {
            c.diags.push(e);
            None
        }
    }
}

/// Lowers a value that must be a constant (parameters only) and evaluates it.
pub fn constant(c: &mut Checker<'_>, scope: &Scope<'_>, v: &SValue, what: &str) -> Option<f64> {
    let e = expression(c, scope, v, Allow::ConstantOnly, what)?;
    let x = eval_const(&e.expr);
    match c.finite(x, e.span) {
        Ok(x) => Some(x),
        Err(err) => {
            c.diags.push(err);
            None
        }
    }
}

/// Checks slack weights: both finite and >= 0, at least one > 0.
pub fn soft(c: &mut Checker<'_>, scope: &Scope<'_>, d: &SoftDecl, span: Span) -> Option<Soft> {
    let mut w = [0.0; 2];
    for (k, (v, key)) in [(&d.l1, "l1"), (&d.l2, "l2")].into_iter().enumerate() {
        if let Some(v) = v {
            let x = constant(c, scope, v, "a slack weight")?;
            if x < 0.0 {
                c.diags.push(
                    SpecError::new(
                        ErrorCode::Range,
                        span_of(v),
                        format!("slack weight `{key}` is negative ({x})"),
                    )
                    .label("must be >= 0")
                    .help("slack weights penalise violations; write a value >= 0"),
                );
                return None;
            }
            w[k] = x;
        }
    }
    if w[0] == 0.0 && w[1] == 0.0 {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                span,
                "a soft constraint needs a positive `l1` or `l2` slack weight",
            )
            .label("no penalty")
            .help("write for example `soft: { l1: 500 }`"),
        );
        return None;
    }
    Some(Soft { l1: w[0], l2: w[1] })
}

/// Checks that a constant lower bound does not exceed a constant upper bound.
pub fn bound_order(
    c: &mut Checker<'_>,
    lower: &Option<Located>,
    upper: &Option<Located>,
    what: &str,
) {
    if let (Some(l), Some(u)) = (lower, upper)
        && l.expr.is_constant()
        && u.expr.is_constant()
    {
        let (lo, hi) = (eval_const(&l.expr), eval_const(&u.expr));
        if lo > hi {
            c.diags.push(
                SpecError::new(
                    ErrorCode::BoundOrder,
                    l.span,
                    format!("the lower bound of {what} ({lo}) is above its upper bound ({hi})"),
                )
                .label(format!("lower bound {lo}"))
                .help("swap the bounds or correct one of them; lower <= upper is required"),
            );
        }
    }
}

/// The variables of one kind declared in `decls` (of `model`, if any), checked: their
/// bounds (online expressions, in order), soft bounds (states only) and defaults (online
/// parameters only).
fn variables(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    decls: &OrderedMap<Option<VariableDecl>>,
    kind: VarKind,
    model: Option<&str>,
) -> Vec<Variable> {
    let mut out = Vec::new();
    let empty = VariableDecl::default();
    for (name, span, d) in decls.iter() {
        let d = d.as_ref().unwrap_or(&empty);
        let what = format!("the bound of {} `{name}`", kind.noun());
        let lower = d
            .lower
            .as_ref()
            .and_then(|v| expression(c, scope, v, Allow::OnlineOnly, &what));
        let upper = d
            .upper
            .as_ref()
            .and_then(|v| expression(c, scope, v, Allow::OnlineOnly, &what));
        bound_order(c, &lower, &upper, &format!("{} `{name}`", kind.noun()));
        let soft = soft_bound(c, scope, d, kind, (name, span));
        let default = default_value(c, scope, d, kind, name, (&lower, &upper));
        out.push(Variable {
            name: name.to_string(),
            model: model.map(str::to_string),
            lower,
            upper,
            soft,
            default,
            unit: d.unit.clone(),
            description: d.description.clone(),
        });
    }
    out
}

/// The soft bound of variable `name` (declared at `span`) of `kind`: only a state with a
/// bound can have one.
fn soft_bound(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    d: &VariableDecl,
    kind: VarKind,
    (name, span): (&str, Span),
) -> Option<Soft> {
    match &d.soft {
        Some(s) if kind != VarKind::State => {
            let sp = s.l1.as_ref().or(s.l2.as_ref()).map_or(span, span_of);
            c.diags.push(
                SpecError::new(
                    ErrorCode::WrongKind,
                    sp,
                    format!(
                        "only state bounds can be soft, and `{name}` is an {}",
                        kind.noun()
                    ),
                )
                .label("soft bound on a non-state")
                .help("remove `soft:`; input bounds are always hard"),
            );
            None
        }
        Some(_) if d.lower.is_none() && d.upper.is_none() => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    span,
                    format!("state `{name}` is soft but has no bound"),
                )
                .label("soft without bounds")
                .help("add `lower:` or `upper:`, or remove `soft:`"),
            );
            None
        }
        Some(s) => soft(c, scope, s, span),
        None => None,
    }
}

/// The default of variable `name` of `kind`: only an online parameter can have one, a
/// constant inside its range `bounds` (0 where it has none, or it is wrong).
fn default_value(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    d: &VariableDecl,
    kind: VarKind,
    name: &str,
    bounds: (&Option<Located>, &Option<Located>),
) -> f64 {
    match &d.default {
        Some(v) if kind != VarKind::Online => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::WrongKind,
                    span_of(v),
                    format!(
                        "only online parameters have defaults, and `{name}` is a {}",
                        kind.noun()
                    ),
                )
                .label("default on a non-online variable")
                .help("remove `default:`"),
            );
            0.0
        }
        Some(v) => {
            let value = constant(c, scope, v, "a default value").unwrap_or(0.0);
            default_in_range(c, name, value, span_of(v), bounds);
            value
        }
        None => 0.0,
    }
}

/// An online parameter's default must lie in its declared range (where the range's ends are
/// constants): it is the value a solve uses when the flight loop gives none.
fn default_in_range(
    c: &mut Checker<'_>,
    name: &str,
    value: f64,
    span: Span,
    (lower, upper): (&Option<Located>, &Option<Located>),
) {
    let end = |b: &Option<Located>| {
        b.as_ref()
            .filter(|b| b.expr.is_constant())
            .map(|b| eval_const(&b.expr))
    };
    let (lo, hi) = (end(lower), end(upper));
    if lo.is_some_and(|lo| value < lo) || hi.is_some_and(|hi| value > hi) {
        let range = |v: Option<f64>| v.map_or("unbounded".to_string(), |v| v.to_string());
        c.diags.push(
            SpecError::new(
                ErrorCode::BoundOrder,
                span,
                format!(
                    "the default {value} of online parameter `{name}` is outside its range [{}, {}]",
                    range(lo),
                    range(hi)
                ),
            )
            .label("outside the range")
            .help("write a default within `lower:` and `upper:`"),
        );
    }
}

/// Variables of a problem's own `online:` block.
pub fn problem_online(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    decls: &OrderedMap<Option<VariableDecl>>,
) -> Vec<Variable> {
    variables(c, scope, decls, VarKind::Online, None)
}
