//! Checking problems: stacking models, costs, constraints and solver options.

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::Checker;
use super::models::{
    CheckedModel, bound_order, constant, declare, expression, problem_online, soft,
};
use super::params::ParamTable;
use super::scope::{Allow, Scope, VarEntry, VarKind};
use crate::diagnostic::{ErrorCode, SpecError};
use crate::ir::{
    self, CondensingRequest, Constraint, CostTerm, Expr, Integrator, Located, ParamValue,
    ProblemKind, Region, SolverOptions, TimeKind, Touchdown, Variable,
};
use crate::source::Span;
use crate::syntax::{
    CondensingDecl, CostTermDecl, IntegratorDecl, MethodDecl, OrderedMap, PathConstraintDecl,
    ProblemDecl, ProblemKindDecl, SValue, Value, span_of,
};

/// Names a problem cannot have: every problem is the module `src/<problem>.rs` of the generated
/// crate, beside the crate's own modules and files (and the crates its code names by path).
pub const RESERVED_MODULES: [&str; 8] = [
    "lib", "main", "params", "solvers", "capi", "std", "core", "num_dual",
];

/// The longest horizon accepted.
pub const MAX_HORIZON: i64 = 10_000;

/// Checks every problem; problems with errors are left out of the result.
pub fn check_problems(
    c: &mut Checker<'_>,
    params: &ParamTable,
    models: &[CheckedModel],
    declared: &[&str],
    decls: &OrderedMap<ProblemDecl>,
) -> Vec<ir::Problem> {
    let mut out = Vec::new();
    for (name, span, decl) in decls.iter() {
        if let Some(e) = c.identifier_error(name, span, "problem name") {
            c.diags.push(e);
            continue;
        }
        if RESERVED_MODULES.contains(&name) {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    span,
                    format!("`{name}` cannot be a problem name: the generated crate has a module or file of that name"),
                )
                .label("reserved name")
                .help(format!(
                    "rename the problem, for example `{name}_mpc` (reserved: {})",
                    RESERVED_MODULES.map(|m| format!("`{m}`")).join(", ")
                )),
            );
            continue;
        }
        let before = c.diags.errors.len();
        let p = check_problem(c, params, models, declared, name, span, decl);
        if c.diags.errors.len() == before
            && let Some(p) = p
        {
            out.push(p);
        }
    }
    out
}

/// Checks one problem, concept by concept: its models, their stacked variables and the scope,
/// sampling, integrator, extra bounds, costs, constraints, regions, touchdown, solver options.
fn check_problem(
    c: &mut Checker<'_>,
    params: &ParamTable,
    models: &[CheckedModel],
    declared: &[&str],
    name: &str,
    _span: Span,
    decl: &ProblemDecl,
) -> Option<ir::Problem> {
    let kind = match decl.kind.value {
        ProblemKindDecl::Linear => ProblemKind::Linear,
        ProblemKindDecl::Nonlinear => ProblemKind::Nonlinear,
    };
    let used = listed_models(c, models, declared, name, decl)?;
    let time = common_time(c, name, &used, span_of(&decl.models))?;
    let Stacked {
        mut states,
        mut inputs,
        mut online,
        dynamics,
        entries,
    } = stack(&used);
    if inputs.is_empty() {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                span_of(&decl.models),
                format!("problem `{name}` has no inputs: its models declare none, so there is nothing to optimise"),
            )
            .label("no model here has an input")
            .help("declare the controlled inputs under `inputs:` of a model (a model without inputs, such as a disturbance, can be coupled with one that has them)"),
        );
        return None;
    }
    let scope = problem_scope(c, params, &used, entries, &mut online, decl);
    let (dt, horizon) = sampling(c, &scope, decl);
    let integrator = integrator(c, decl, kind, time);
    extra_bounds(c, &scope, decl, &mut states, &mut inputs);
    let (stage_cost, terminal_cost) = costs(c, &scope, decl);
    let path = constraints(c, &scope, &decl.constraints.path, false);
    let terminal = constraints(c, &scope, &decl.constraints.terminal, true);
    let regions = decl
        .constraints
        .regions
        .iter()
        .filter_map(|r| region(c, &scope, r))
        .collect();
    let touchdown = touchdown(c, &scope, decl);
    let solver = solver_options(c, &scope, decl, kind);
    let problem = ir::Problem {
        name: name.to_string(),
        description: decl.description.clone(),
        kind,
        models: used.iter().map(|m| m.model.name.clone()).collect(),
        dt,
        horizon,
        integrator: integrator?,
        time,
        states,
        inputs,
        online,
        dynamics,
        stage_cost,
        terminal_cost,
        path,
        terminal,
        regions,
        touchdown,
        solver,
    };
    active_set_is_strictly_convex(c, &problem, decl);
    Some(problem)
}

/// `method: active_set` needs a strictly convex QP: every input weighed in the stage cost (else
/// the condensed Hessian can be singular and every solve fails). `auto` avoids it by itself.
fn active_set_is_strictly_convex(c: &mut Checker<'_>, p: &ir::Problem, decl: &ProblemDecl) {
    let Some(m) = decl.solver.method.as_ref() else {
        return;
    };
    if p.solver.method != ir::MethodRequest::ActiveSet {
        return;
    }
    let unweighted = crate::method::unweighted_inputs(p);
    if unweighted.is_empty() {
        return;
    }
    c.diags.push(
        SpecError::new(
            ErrorCode::Range,
            span_of(m),
            format!(
                "`method: active_set` needs every input weighed in the stage cost; no stage cost \
                 weighs {}",
                unweighted.join(", ")
            ),
        )
        .label("the condensed Hessian can be singular")
        .help("add a positive weight on each input to the stage cost, or use `method: ipm`"),
    );
}

/// The problem's models, in stacking order; `None` (reported) if one is listed twice or
/// undefined, or if there is none.
fn listed_models<'m>(
    c: &mut Checker<'_>,
    models: &'m [CheckedModel],
    declared: &[&str],
    name: &str,
    decl: &ProblemDecl,
) -> Option<Vec<&'m CheckedModel>> {
    let mut used: Vec<&CheckedModel> = Vec::new();
    let mut failed = false;
    for m in &decl.models.value {
        let ms = span_of(m);
        if used.iter().any(|u| u.model.name == m.value) {
            c.diags.push(
                SpecError::new(
                    ErrorCode::DuplicateName,
                    ms,
                    format!("model `{}` is listed twice", m.value),
                )
                .label("listed again")
                .help("list each model once"),
            );
            failed = true;
            continue;
        }
        match models.iter().find(|x| x.model.name == m.value) {
            Some(x) => used.push(x),
            None => {
                // A declared model that failed its own checks is already reported.
                if !declared.contains(&m.value.as_str()) {
                    let names: Vec<&str> = models.iter().map(|x| x.model.name.as_str()).collect();
                    let mut e = SpecError::new(
                        ErrorCode::UndefinedName,
                        ms,
                        format!("undefined model `{}`", m.value),
                    )
                    .label("no such model");
                    e = match super::lower::suggest(&m.value, names.iter().copied()) {
                        Some(s) => e.help(format!("did you mean `{s}`?")),
                        None => e.help(format!("the models are: {}", names.join(", "))),
                    };
                    c.diags.push(e);
                }
                failed = true;
            }
        }
    }
    if decl.models.value.is_empty() {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                span_of(&decl.models),
                format!("problem `{name}` uses no model"),
            )
            .label("empty list")
            .help("list the models the problem couples, for example `models: [drone, boat]`"),
        );
        return None;
    }
    if failed {
        return None;
    }
    Some(used)
}

/// The time base all the models share; `None` (reported) if they mix continuous and discrete.
fn common_time(
    c: &mut Checker<'_>,
    name: &str,
    used: &[&CheckedModel],
    models_span: Span,
) -> Option<TimeKind> {
    let time = used[0].model.time;
    if let Some(other) = used.iter().find(|m| m.model.time != time) {
        c.diags.push(
            SpecError::new(
                ErrorCode::Dynamics,
                models_span,
                format!(
                    "problem `{name}` mixes continuous and discrete models (`{}` and `{}`)",
                    used[0].model.name, other.model.name
                ),
            )
            .label("mixed time bases")
            .help("make all models of one problem continuous or all discrete"),
        );
        return None;
    }
    Some(time)
}

/// The models' variables and dynamics stacked in order, indices shifted past the models before.
struct Stacked {
    states: Vec<Variable>,
    inputs: Vec<Variable>,
    online: Vec<Variable>,
    dynamics: Vec<Located>,
    entries: Vec<VarEntry>,
}

/// Stacks the models' states, inputs, online parameters, dynamics and scope entries.
fn stack(used: &[&CheckedModel]) -> Stacked {
    let (mut states, mut inputs, mut online, mut dynamics, mut entries) =
        (vec![], vec![], vec![], vec![], vec![]);
    for m in used {
        let (dx, du, dp) = (states.len(), inputs.len(), online.len());
        let shift = |v: &Variable| Variable {
            lower: v.lower.as_ref().map(|l| Located {
                expr: l.expr.shifted(dx, du, dp),
                span: l.span,
            }),
            upper: v.upper.as_ref().map(|l| Located {
                expr: l.expr.shifted(dx, du, dp),
                span: l.span,
            }),
            ..v.clone()
        };
        states.extend(m.model.states.iter().map(shift));
        inputs.extend(m.model.inputs.iter().map(shift));
        online.extend(m.model.online.iter().map(shift));
        dynamics.extend(m.model.dynamics.iter().map(|d| Located {
            expr: d.expr.shifted(dx, du, dp),
            span: d.span,
        }));
        entries.extend(m.entries.iter().map(|e| VarEntry {
            index: e.index
                + match e.kind {
                    VarKind::State => dx,
                    VarKind::Input => du,
                    VarKind::Online => dp,
                },
            ..e.clone()
        }));
    }
    Stacked {
        states,
        inputs,
        online,
        dynamics,
        entries,
    }
}

/// The problem's scope: the models' variables, then the problem's own online parameters
/// (declared here and appended to `online`).
fn problem_scope<'t>(
    c: &mut Checker<'_>,
    params: &'t ParamTable,
    used: &[&CheckedModel],
    mut entries: Vec<VarEntry>,
    online: &mut Vec<Variable>,
    decl: &ProblemDecl,
) -> Scope<'t> {
    let mut seen: BTreeMap<String, (Span, &'static str)> = BTreeMap::new();
    for e in &entries {
        seen.entry(e.name.clone())
            .or_insert((e.span, "a variable of a model of this problem"));
    }
    let model_online = online.len();
    let mut own = Vec::new();
    declare(
        c,
        params,
        &mut seen,
        &mut own,
        None,
        VarKind::Online,
        &decl.online,
    );
    entries.extend(own.into_iter().map(|e| VarEntry {
        index: e.index + model_online,
        ..e
    }));
    let scope = Scope {
        vars: entries,
        params,
        models: used.iter().map(|m| m.model.name.clone()).collect(),
    };
    online.extend(problem_online(c, &scope, &decl.online));
    scope
}

/// The sample time dt (positive) and the horizon N (1 … `MAX_HORIZON`, clamped there after
/// an error is reported).
fn sampling(c: &mut Checker<'_>, scope: &Scope<'_>, decl: &ProblemDecl) -> (f64, usize) {
    let dt_span = span_of(&decl.dt);
    let dt = constant(c, scope, &decl.dt, "the sample time").unwrap_or(1.0);
    if dt <= 0.0 {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                dt_span,
                format!("the sample time dt must be positive, found {dt}"),
            )
            .label("dt <= 0")
            .help("write the sample time in seconds, for example `dt: 0.1`"),
        );
    }
    let horizon = decl.horizon.value;
    if !(1..=MAX_HORIZON).contains(&horizon) {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                span_of(&decl.horizon),
                format!("the horizon N must be between 1 and {MAX_HORIZON}, found {horizon}"),
            )
            .label("N out of range")
            .help("the horizon counts intervals; write for example `horizon: 40`"),
        );
    }
    (dt, horizon.clamp(1, MAX_HORIZON) as usize)
}

/// The problem's extra bounds (`constraints.bounds`) on stacked states and inputs; only state
/// bounds may be soft.
fn extra_bounds(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    decl: &ProblemDecl,
    states: &mut [Variable],
    inputs: &mut [Variable],
) {
    for (bname, bspan, b) in decl.constraints.bounds.iter() {
        let path: Vec<String> = bname.split('.').map(str::to_string).collect();
        let target = match scope.resolve(&path, &[], bspan, Allow::Everything, "a bound") {
            Ok(Expr::State(i)) => states.get_mut(i),
            Ok(Expr::Input(i)) => inputs.get_mut(i),
            Ok(_) => {
                c.diags.push(
                    SpecError::new(ErrorCode::WrongKind, bspan, format!("`{bname}` is not a state or an input"))
                        .label("cannot be bounded here")
                        .help("bounds apply to states and inputs; give online parameters their values at run time"),
                );
                None
            }
            Err(e) => {
                c.diags.push(e);
                None
            }
        };
        let Some(var) = target else { continue };
        let what = format!("the bound of `{bname}`");
        if let Some(v) = &b.lower {
            var.lower = expression(c, scope, v, Allow::OnlineOnly, &what);
        }
        if let Some(v) = &b.upper {
            var.upper = expression(c, scope, v, Allow::OnlineOnly, &what);
        }
        bound_order(c, &var.lower, &var.upper, &format!("`{bname}`"));
        if let Some(s) = &b.soft {
            var.soft = soft(c, scope, s, bspan);
        }
    }
    for (bname, bspan, b) in decl.constraints.bounds.iter() {
        if b.soft.is_some()
            && let Ok(Expr::Input(_)) = scope.resolve(
                &bname.split('.').map(str::to_string).collect::<Vec<_>>(),
                &[],
                bspan,
                Allow::Everything,
                "",
            )
        {
            c.diags.push(
                SpecError::new(
                    ErrorCode::WrongKind,
                    bspan,
                    format!("only state bounds can be soft, and `{bname}` is an input"),
                )
                .label("soft input bound")
                .help("remove `soft:`; input bounds are always hard"),
            );
        }
    }
}

/// The stage and terminal cost terms.
fn costs(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    decl: &ProblemDecl,
) -> (Vec<CostTerm>, Vec<CostTerm>) {
    let stage = decl
        .cost
        .stage
        .iter()
        .filter_map(|t| cost_term(c, scope, t, false))
        .collect();
    let terminal = decl
        .cost
        .terminal
        .iter()
        .filter_map(|t| cost_term(c, scope, t, true))
        .collect();
    (stage, terminal)
}

/// The touchdown rows' data (`constraints.touchdown`), if given.
fn touchdown(c: &mut Checker<'_>, scope: &Scope<'_>, decl: &ProblemDecl) -> Option<Touchdown> {
    let t = decl.constraints.touchdown.as_ref()?;
    let s = span_of(t);
    let t = &t.value;
    let height = expression(
        c,
        scope,
        &t.height,
        Allow::Everything,
        "the touchdown height",
    )?;
    let velocity = expression(
        c,
        scope,
        &t.velocity,
        Allow::Everything,
        "the touchdown velocity",
    )?;
    let w_min = constant(c, scope, &t.w_min, "w_min")?;
    let k1 = constant(c, scope, &t.k1, "k1")?;
    let w_min_land = constant(c, scope, &t.w_min_land, "w_min_land")?;
    if w_min >= 0.0 {
        c.diags.push(
            SpecError::new(ErrorCode::Range, span_of(&t.w_min), format!("w_min is the lowest relative vertical velocity (a sink rate, downwards) and must be negative, found {w_min}"))
                .label("not negative")
                .help("write it with its sign, for example -3 (m/s): w_rel >= w_min"),
        );
    }
    if k1 >= 0.0 {
        c.diags.push(
            SpecError::new(ErrorCode::Range, span_of(&t.k1), format!("k1 is the slope of the altitude-dependent sink-rate limit and must be negative, found {k1}"))
                .label("not negative")
                .help("write it with its sign, for example -0.5 (1/s): w_rel >= k1 · Δh - w_min_land"),
        );
    }
    if w_min_land < 0.0 {
        c.diags.push(
            SpecError::new(ErrorCode::Range, span_of(&t.w_min_land), format!("w_min_land is the allowed sink rate at the deck and must be >= 0, found {w_min_land}"))
                .label("negative")
                .help("write the sink rate as a positive number, for example 0.5 (m/s)"),
        );
    }
    let soft = t.soft.as_ref().and_then(|d| soft(c, scope, d, s));
    Some(Touchdown {
        height,
        velocity,
        w_min,
        k1,
        w_min_land,
        soft,
    })
}

fn integrator(
    c: &mut Checker<'_>,
    decl: &ProblemDecl,
    kind: ProblemKind,
    time: TimeKind,
) -> Option<Integrator> {
    let Some(i) = &decl.integrator else {
        return Some(match (time, kind) {
            (TimeKind::Discrete, _) => Integrator::Discrete,
            (TimeKind::Continuous, ProblemKind::Linear) => Integrator::Zoh,
            (TimeKind::Continuous, ProblemKind::Nonlinear) => Integrator::Rk4 { substeps: 1 },
        });
    };
    let ispan = span_of(i);
    if time == TimeKind::Discrete {
        c.diags.push(
            SpecError::new(
                ErrorCode::WrongKind,
                ispan,
                "discrete-time models need no integrator",
            )
            .label("integrator for discrete dynamics")
            .help("remove `integrator:` or make the models continuous"),
        );
        return None;
    }
    match &i.value {
        IntegratorDecl::Rk4 { substeps } => {
            if !(1..=1000).contains(&substeps.value) {
                c.diags.push(
                    SpecError::new(
                        ErrorCode::Range,
                        span_of(substeps),
                        format!(
                            "substeps must be between 1 and 1000, found {}",
                            substeps.value
                        ),
                    )
                    .label("out of range")
                    .help("write for example `integrator: { rk4: { substeps: 2 } }`"),
                );
                return None;
            }
            Some(Integrator::Rk4 {
                substeps: substeps.value as usize,
            })
        }
        IntegratorDecl::Zoh if kind == ProblemKind::Nonlinear => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::WrongKind,
                    ispan,
                    "exact zero-order hold is only for linear problems",
                )
                .label("zoh on a nonlinear problem")
                .help("use `integrator: { rk4: { substeps: 1 } }`"),
            );
            None
        }
        IntegratorDecl::Zoh => Some(Integrator::Zoh),
    }
}

/// A scalar or a list of scalar expressions.
fn expression_list(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    v: &SValue,
    allow: Allow,
    what: &str,
) -> Option<Vec<Located>> {
    match &v.value {
        Value::List(items) => {
            if items.is_empty() {
                c.diags.push(
                    SpecError::new(
                        ErrorCode::Shape,
                        span_of(v),
                        format!("{what} is an empty list"),
                    )
                    .help("give at least one expression"),
                );
                return None;
            }
            let mut out = Vec::new();
            for it in items {
                out.push(expression(c, scope, it, allow, what)?);
            }
            Some(out)
        }
        _ => Some(vec![expression(c, scope, v, allow, what)?]),
    }
}

/// A constant scalar, vector or matrix value.
fn array(c: &mut Checker<'_>, scope: &Scope<'_>, v: &SValue, what: &str) -> Option<ParamValue> {
    match &v.value {
        Value::Text(t)
            if scope
                .params
                .get(t.trim())
                .is_some_and(|p| !matches!(p.value, ParamValue::Scalar(_))) =>
        {
            scope.params.get(t.trim()).map(|p| p.value.clone())
        }
        Value::List(items) if items.iter().any(|x| matches!(x.value, Value::List(_))) => {
            let mut rows = Vec::new();
            for r in items {
                let Value::List(cells) = &r.value else {
                    c.diags.push(
                        SpecError::new(
                            ErrorCode::Shape,
                            span_of(r),
                            format!("a row of {what} must be a list"),
                        )
                        .help("write a matrix as a list of rows: [[1, 0], [0, 1]]"),
                    );
                    return None;
                };
                let mut row = Vec::new();
                for x in cells {
                    row.push(constant(c, scope, x, what)?);
                }
                rows.push((row, span_of(r)));
            }
            let cols = rows[0].0.len();
            if let Some((r, s)) = rows.iter().find(|(r, _)| r.len() != cols) {
                c.diags.push(
                    SpecError::new(
                        ErrorCode::Shape,
                        *s,
                        format!(
                            "the rows of {what} have different lengths: {} and {cols}",
                            r.len()
                        ),
                    )
                    .label(format!("{} elements", r.len()))
                    .help("every row of a matrix must have the same number of elements"),
                );
                return None;
            }
            Some(ParamValue::Matrix(
                rows.into_iter().map(|(r, _)| r).collect(),
            ))
        }
        Value::List(items) => {
            let mut out = Vec::new();
            for x in items {
                out.push(constant(c, scope, x, what)?);
            }
            Some(ParamValue::Vector(out))
        }
        _ => Some(ParamValue::Scalar(constant(c, scope, v, what)?)),
    }
}

/// A cost term: its residual (no inputs in a terminal term), its reference (zero if not
/// given) and its weight matrix, of matching sizes and positive semidefinite.
fn cost_term(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    t: &CostTermDecl,
    terminal: bool,
) -> Option<CostTerm> {
    let name = t
        .name
        .as_ref()
        .map_or_else(|| "cost".to_string(), |n| n.value.clone());
    let residual = expression_list(c, scope, &t.residual, Allow::Everything, "a cost residual")?;
    if terminal {
        no_inputs(c, scope, &residual, "a terminal cost")?;
    }
    let reference = cost_reference(c, scope, t, &residual)?;
    let wspan = span_of(&t.weight);
    let weight = cost_weight(c, scope, t, residual.len())?;
    psd(c, &weight, wspan)?;
    Some(CostTerm {
        name,
        residual,
        reference,
        weight,
    })
}

/// The reference of cost term `t`, one online expression per component of its `residual`,
/// or zero for each where it has none.
fn cost_reference(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    t: &CostTermDecl,
    residual: &[Located],
) -> Option<Vec<Located>> {
    let n = residual.len();
    let Some(r) = &t.reference else {
        return Some(
            residual
                .iter()
                .map(|r| Located {
                    expr: Expr::Const(0.0),
                    span: r.span,
                })
                .collect(),
        );
    };
    let refs = expression_list(c, scope, r, Allow::OnlineOnly, "a cost reference")?;
    if refs.len() != n {
        c.diags.push(
            SpecError::new(
                ErrorCode::Shape,
                span_of(r),
                format!(
                    "the reference has {} components but the residual has {n}",
                    refs.len()
                ),
            )
            .label(format!("{} components", refs.len()))
            .help("give one reference per residual component, or omit `reference` for zero"),
        );
        return None;
    }
    Some(refs)
}

/// The weight matrix of cost term `t` over its `n` residual components: a scalar or a vector
/// as a diagonal, or an n × n matrix.
fn cost_weight(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    t: &CostTermDecl,
    n: usize,
) -> Option<Vec<Vec<f64>>> {
    let diagonal = |d: &dyn Fn(usize) -> f64| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| (0..n).map(|j| if i == j { d(i) } else { 0.0 }).collect())
            .collect()
    };
    match array(c, scope, &t.weight, "a weight")? {
        ParamValue::Scalar(s) => Some(diagonal(&|_| s)),
        ParamValue::Vector(v) if v.len() == n => Some(diagonal(&|i| v[i])),
        ParamValue::Matrix(m) if m.len() == n && m[0].len() == n => Some(m),
        other => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Shape,
                    span_of(&t.weight),
                    format!(
                        "the weight is {} but the residual has {n} component{}",
                        other.describe(),
                        if n == 1 { "" } else { "s" }
                    ),
                )
                .label("weight size does not match")
                .help(format!(
                    "write a scalar, a vector of length {n} (diagonal) or a {n}×{n} matrix"
                )),
            );
            None
        }
    }
}

/// Checks that a weight matrix is symmetric positive semidefinite.
fn psd(c: &mut Checker<'_>, w: &[Vec<f64>], span: Span) -> Option<()> {
    let n = w.len();
    let m = DMatrix::from_fn(n, n, |i, j| w[i][j]);
    let scale = m.amax().max(1.0);
    let asym = (&m - m.transpose()).amax();
    if asym > 1e-12 * scale {
        c.diags.push(
            SpecError::new(
                ErrorCode::NotPsd,
                span,
                "the weight matrix is not symmetric",
            )
            .label("W ≠ Wᵀ")
            .help("a least-squares weight must be symmetric positive semidefinite"),
        );
        return None;
    }
    let min = m.symmetric_eigenvalues().min();
    if min < -1e-12 * scale {
        c.diags.push(
            SpecError::new(
                ErrorCode::NotPsd,
                span,
                format!("the weight is not positive semidefinite (smallest eigenvalue {min:.6})"),
            )
            .label("indefinite weight")
            .help("use non-negative weights; a matrix weight needs all eigenvalues >= 0"),
        );
        return None;
    }
    Some(())
}

fn no_inputs(c: &mut Checker<'_>, scope: &Scope<'_>, es: &[Located], what: &str) -> Option<()> {
    for e in es {
        let mut input = None;
        e.expr.walk(&mut |x| {
            if let Expr::Input(i) = x {
                input.get_or_insert(*i);
            }
        });
        if let Some(i) = input {
            let name = scope
                .vars
                .iter()
                .find(|v| v.kind == VarKind::Input && v.index == i)
                .map_or("?", |v| v.name.as_str());
            c.diags.push(
                SpecError::new(ErrorCode::WrongKind, e.span, format!("{what} may depend on states only, not on the input `{name}`"))
                    .label("uses an input")
                    .help("the terminal stage has no input; move this term to the stage cost or constraints"),
            );
            return None;
        }
    }
    Some(())
}

fn constraints(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    decls: &[PathConstraintDecl],
    terminal: bool,
) -> Vec<Constraint> {
    let mut out = Vec::new();
    for (k, d) in decls.iter().enumerate() {
        let name = d.name.as_ref().map_or_else(
            || format!("{}{k}", if terminal { "terminal_" } else { "path_" }),
            |n| n.value.clone(),
        );
        let Some(expr) = expression(c, scope, &d.expr, Allow::Everything, "a constraint") else {
            continue;
        };
        if terminal
            && no_inputs(
                c,
                scope,
                std::slice::from_ref(&expr),
                "a terminal constraint",
            )
            .is_none()
        {
            continue;
        }
        let what = format!("the bound of constraint `{name}`");
        let lower = d
            .lower
            .as_ref()
            .and_then(|v| expression(c, scope, v, Allow::OnlineOnly, &what));
        let upper = d
            .upper
            .as_ref()
            .and_then(|v| expression(c, scope, v, Allow::OnlineOnly, &what));
        if d.lower.is_none() && d.upper.is_none() {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    expr.span,
                    format!("constraint `{name}` has neither `lower` nor `upper`"),
                )
                .label("unconstrained")
                .help("add `lower:`, `upper:` or both"),
            );
            continue;
        }
        bound_order(c, &lower, &upper, &format!("constraint `{name}`"));
        let soft = d.soft.as_ref().and_then(|s| soft(c, scope, s, expr.span));
        out.push(Constraint {
            name,
            expr,
            lower,
            upper,
            soft,
        });
    }
    out
}

/// Checks one big-M region: coordinates, A, k, M, that their shapes agree, the binaries and the
/// cap on active ones, and the soft weights.
fn region(c: &mut Checker<'_>, scope: &Scope<'_>, d: &crate::syntax::RegionDecl) -> Option<Region> {
    let name = d
        .name
        .as_ref()
        .map_or_else(|| "region".to_string(), |n| n.value.clone());
    let coordinates = expression_list(
        c,
        scope,
        &d.coordinates,
        Allow::Everything,
        "a region coordinate",
    )?;
    let a = match array(c, scope, &d.a, "the region matrix A")? {
        ParamValue::Matrix(m) => m,
        ParamValue::Vector(v) => vec![v],
        ParamValue::Scalar(s) => vec![vec![s]],
    };
    let k = region_k(c, scope, d)?;
    let big_m = region_big_m(c, scope, d)?;
    region_shapes(c, d, &a, &k, coordinates.len())?;
    let binaries = region_binaries(c, scope, d)?;
    let max_active = region_max_active(c, d, binaries.len())?;
    let soft = d
        .soft
        .as_ref()
        .and_then(|s| soft(c, scope, s, span_of(&d.binaries)));
    Some(Region {
        name,
        coordinates,
        a,
        k,
        big_m,
        binaries,
        max_active,
        soft,
    })
}

/// The region vector k (a scalar is a vector of one).
fn region_k(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    d: &crate::syntax::RegionDecl,
) -> Option<Vec<f64>> {
    match array(c, scope, &d.k, "the region vector k")? {
        ParamValue::Vector(v) => Some(v),
        ParamValue::Scalar(s) => Some(vec![s]),
        m @ ParamValue::Matrix(_) => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Shape,
                    span_of(&d.k),
                    format!("k must be a vector, found {}", m.describe()),
                )
                .label("not a vector")
                .help("write k as a list, one entry per row of A"),
            );
            None
        }
    }
}

/// The big-M constant (positive).
fn region_big_m(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    d: &crate::syntax::RegionDecl,
) -> Option<f64> {
    let big_m = constant(c, scope, &d.big_m, "the big-M constant")?;
    if big_m <= 0.0 {
        c.diags.push(
            SpecError::new(
                ErrorCode::Range,
                span_of(&d.big_m),
                format!("M must be positive, found {big_m}"),
            )
            .label("M <= 0")
            .help("M must be large enough to relax a row: for example 100"),
        );
        return None;
    }
    Some(big_m)
}

/// That A has one row per entry of k and per binary, and one column per coordinate.
fn region_shapes(
    c: &mut Checker<'_>,
    d: &crate::syntax::RegionDecl,
    a: &[Vec<f64>],
    k: &[f64],
    coordinates: usize,
) -> Option<()> {
    if a.len() != k.len() {
        c.diags.push(
            SpecError::new(
                ErrorCode::Shape,
                span_of(&d.k),
                format!("A has {} rows but k has {} entries", a.len(), k.len()),
            )
            .label(format!("{} entries", k.len()))
            .help("k needs one entry per row of A"),
        );
        return None;
    }
    if a[0].len() != coordinates {
        c.diags.push(
            SpecError::new(
                ErrorCode::Shape,
                span_of(&d.a),
                format!(
                    "A has {} columns but the region has {} coordinates",
                    a[0].len(),
                    coordinates
                ),
            )
            .label(format!("{} columns", a[0].len()))
            .help("A needs one column per coordinate"),
        );
        return None;
    }
    let bspan = span_of(&d.binaries);
    if d.binaries.value.len() != a.len() {
        c.diags.push(
            SpecError::new(
                ErrorCode::Shape,
                bspan,
                format!(
                    "the region has {} binaries but A has {} rows",
                    d.binaries.value.len(),
                    a.len()
                ),
            )
            .label(format!("{} binaries", d.binaries.value.len()))
            .help("name one online binary parameter per row of A"),
        );
        return None;
    }
    Some(())
}

/// The binaries: one online parameter per row of A, by index.
fn region_binaries(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    d: &crate::syntax::RegionDecl,
) -> Option<Vec<usize>> {
    let mut binaries = Vec::new();
    for b in &d.binaries.value {
        let path: Vec<String> = b.value.split('.').map(str::to_string).collect();
        match scope.resolve(&path, &[], span_of(b), Allow::Everything, "a binary") {
            Ok(Expr::Online(i)) => binaries.push(i),
            Ok(_) => {
                c.diags.push(
                    SpecError::new(ErrorCode::WrongKind, span_of(b), format!("binary `{}` must be an online parameter", b.value))
                        .label("not an online parameter")
                        .help("declare the binaries under the problem's `online:`; their values come from the horizontal plan"),
                );
                return None;
            }
            Err(e) => {
                c.diags.push(e);
                return None;
            }
        }
    }
    Some(binaries)
}

/// The cap on the binaries active at one stage (0 … their number), if given.
fn region_max_active(
    c: &mut Checker<'_>,
    d: &crate::syntax::RegionDecl,
    binaries: usize,
) -> Option<Option<usize>> {
    let max_active = match &d.max_active {
        Some(m) if m.value < 0 || m.value as usize > binaries => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    span_of(m),
                    format!(
                        "max_active must be between 0 and {}, found {}",
                        binaries, m.value
                    ),
                )
                .label("out of range")
                .help("Eq. 11 of the paper is `max_active: 1`"),
            );
            return None;
        }
        Some(m) => Some(m.value as usize),
        None => None,
    };
    Some(max_active)
}

/// The problem's solver options, checked in the order of their keys: the iteration caps, the
/// tolerance, the Levenberg–Marquardt term, the QP method, the relaxation of state rows; a
/// wrong value is reported and replaced by its default.
fn solver_options(
    c: &mut Checker<'_>,
    scope: &Scope<'_>,
    decl: &ProblemDecl,
    kind: ProblemKind,
) -> SolverOptions {
    let s = &decl.solver;
    let default_cap = if kind == ProblemKind::Linear { 30 } else { 50 };
    let max_iterations = iteration_cap(c, &s.max_iterations, default_cap, "max_iterations");
    let qp_max_iterations = iteration_cap(c, &s.qp_max_iterations, 100, "qp_max_iterations");
    let tolerance = tolerance(c, scope, s.tolerance.as_ref());
    let levenberg_marquardt = levenberg_marquardt(c, scope, s.levenberg_marquardt.as_ref());
    let method = method_request(c, s.method.as_ref(), kind);
    SolverOptions {
        method,
        max_iterations,
        qp_max_iterations,
        tolerance,
        warm_start: s.warm_start.unwrap_or(true),
        condensing: match s.condensing {
            Some(CondensingDecl::None) => CondensingRequest::None,
            Some(CondensingDecl::Full) => CondensingRequest::Full,
            Some(CondensingDecl::Auto) | None => CondensingRequest::Auto,
        },
        levenberg_marquardt,
        relax_state_rows: s
            .relax_state_rows
            .as_ref()
            .and_then(|d| soft(c, scope, &d.value, span_of(d))),
    }
}

/// An iteration cap `key` (1 … 100000), or `default` if it is not given (or wrong).
fn iteration_cap(
    c: &mut Checker<'_>,
    v: &Option<serde_saphyr::Spanned<i64>>,
    default: usize,
    key: &str,
) -> usize {
    match v {
        Some(x) if !(1..=100_000).contains(&x.value) => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    span_of(x),
                    format!("`{key}` must be between 1 and 100000, found {}", x.value),
                )
                .label("out of range")
                .help("iteration caps bound the solve time; write for example 30"),
            );
            default
        }
        Some(x) => x.value as usize,
        None => default,
    }
}

/// The tolerance (positive), 1e-8 if it is not given (or wrong).
fn tolerance(c: &mut Checker<'_>, scope: &Scope<'_>, v: Option<&SValue>) -> f64 {
    let Some(v) = v else { return 1e-8 };
    match constant(c, scope, v, "the tolerance") {
        Some(t) if t > 0.0 => t,
        Some(t) => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    span_of(v),
                    format!("the tolerance must be positive, found {t}"),
                )
                .label("tolerance <= 0")
                .help("write for example `tolerance: 1e-8`"),
            );
            1e-8
        }
        None => 1e-8,
    }
}

/// The Levenberg–Marquardt term (≥ 0), 0 if it is not given (or wrong).
fn levenberg_marquardt(c: &mut Checker<'_>, scope: &Scope<'_>, v: Option<&SValue>) -> f64 {
    let Some(v) = v else { return 0.0 };
    match constant(c, scope, v, "the Levenberg–Marquardt term") {
        Some(t) if t >= 0.0 => t,
        Some(t) => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    span_of(v),
                    format!("levenberg_marquardt must be >= 0, found {t}"),
                )
                .label("negative")
                .help("write 0 to disable it"),
            );
            0.0
        }
        None => 0.0,
    }
}

/// The QP method asked for: `ipm` (the default), `active_set` or `auto`; the last two are for
/// linear problems only (a nonlinear problem's QPs change every iteration and are solved by the
/// interior-point method).
fn method_request(
    c: &mut Checker<'_>,
    decl: Option<&serde_saphyr::Spanned<MethodDecl>>,
    kind: ProblemKind,
) -> ir::MethodRequest {
    let Some(m) = decl else {
        return ir::MethodRequest::Ipm;
    };
    match (m.value, kind) {
        (MethodDecl::Ipm, _) => ir::MethodRequest::Ipm,
        (_, ProblemKind::Nonlinear) => {
            c.diags.push(
                SpecError::new(
                    ErrorCode::Range,
                    span_of(m),
                    "`method` of a nonlinear problem must be `ipm`".to_string(),
                )
                .label("a nonlinear problem")
                .help("the dual active-set method is for `kind: linear` problems; remove the key"),
            );
            ir::MethodRequest::Ipm
        }
        (MethodDecl::ActiveSet, _) => ir::MethodRequest::ActiveSet,
        (MethodDecl::Auto, _) => ir::MethodRequest::Auto,
    }
}
