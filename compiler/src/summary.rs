//! The summary `mpcgen check` prints for a valid spec.

use std::fmt::Write;

use crate::ir::{Integrator, Problem, ProblemKind, Spec};

/// A human-readable summary: each problem's sizes, horizon, sample time and constraint counts.
pub fn summary(spec: &Spec, source_name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{source_name}: spec `{}` is valid", spec.name);
    let _ = writeln!(
        s,
        "  {} parameters, {} models, {} problems",
        spec.parameters.len(),
        spec.models.len(),
        spec.problems.len()
    );
    for p in &spec.problems {
        sizes(&mut s, p);
        qp_methods(&mut s, p);
        cost(&mut s, p);
        relaxation(&mut s, p);
    }
    s
}

/// The problem's line, its sizes, horizon, sample time and integrator, and its constraint
/// counts.
fn sizes(s: &mut String, p: &Problem) {
    let kind = match p.kind {
        ProblemKind::Linear => "linear",
        ProblemKind::Nonlinear => "nonlinear",
    };
    let integ = match p.integrator {
        Integrator::Rk4 { substeps } => format!("rk4 × {substeps}"),
        Integrator::Zoh => "exact zoh".into(),
        Integrator::Discrete => "discrete".into(),
    };
    let _ = writeln!(
        s,
        "  problem `{}` ({kind}, models: {})",
        p.name,
        p.models.join(", ")
    );
    let _ = writeln!(
        s,
        "    nx = {}, nu = {}, online parameters = {}, N = {}, dt = {} s, integrator: {integ}",
        p.nx(),
        p.nu(),
        p.np(),
        p.horizon,
        p.dt
    );
    let c = p.constraint_counts();
    let _ = writeln!(
        s,
        "    constraints per stage: {} state bounds, {} input bounds, {} path, {} region rows, {} touchdown rows; {} terminal; {} soft",
        c.state_bounds, c.input_bounds, c.path, c.region_rows, c.touchdown_rows, c.terminal, c.soft
    );
}

/// The condensed QP's sizes, the QP method a linear problem gets and why, and how the
/// interior point solves its Newton systems and why.
fn qp_methods(s: &mut String, p: &Problem) {
    let (n_var, n_rows, n_soft) = condensed_sizes(p);
    let what = if p.kind == ProblemKind::Linear {
        "condensed QP"
    } else {
        "condensed QP per iteration"
    };
    let _ = writeln!(
        s,
        "    {what}: {n_var} variables (the inputs), {n_rows} inequality rows ({n_soft} soft)"
    );
    if p.kind == ProblemKind::Linear {
        let choice = crate::method::choose(p);
        let method = match choice.method {
            crate::method::Method::Ipm => "interior point",
            crate::method::Method::ActiveSet => "dual active set",
        };
        let _ = writeln!(s, "    QP method: {method} ({})", choice.reason);
    }
    let newton = crate::method::condensing(p);
    let how = match newton.condensing {
        crate::ir::Condensing::None => "Riccati recursion",
        crate::ir::Condensing::Full => "condensed normal matrix",
    };
    let _ = writeln!(
        s,
        "    interior point's Newton systems: {how} ({})",
        newton.reason
    );
}

/// The cost's terms and residuals, stage and terminal.
fn cost(s: &mut String, p: &Problem) {
    let _ = writeln!(
        s,
        "    cost: {} stage terms ({} residuals), {} terminal terms ({} residuals)",
        p.stage_cost.len(),
        p.stage_cost.iter().map(|t| t.residual.len()).sum::<usize>(),
        p.terminal_cost.len(),
        p.terminal_cost
            .iter()
            .map(|t| t.residual.len())
            .sum::<usize>()
    );
}

/// How an infeasible QP's hard rows on states are relaxed, or the warnings about hard state
/// bounds when they are not.
fn relaxation(s: &mut String, p: &Problem) {
    match p.solver.relax_state_rows {
        Some(w) => {
            let _ = writeln!(
                s,
                "    hard rows on states are relaxed (l1 {}, l2 {}) when a QP is infeasible with them",
                w.l1, w.l2
            );
        }
        None => {
            for w in hard_state_bounds(p) {
                let _ = writeln!(s, "    warning: {w}");
            }
        }
    }
    for w in unweighted_inputs(p) {
        let _ = writeln!(s, "    warning: {w}");
    }
    for w in crate::stiffness::rk4_unstable(p) {
        let _ = writeln!(s, "    warning: {w}");
    }
}

/// The warnings `check` gives for `p`, each with its code: [`hard_state_bounds`]
/// (`hard_state_bound`), unless the problem relaxes its hard rows on states when a QP is
/// infeasible, then [`unweighted_inputs`] (`unweighted_input`), then
/// [`crate::stiffness::rk4_unstable`] (`rk4_unstable`).
pub fn warnings(p: &crate::ir::Problem) -> Vec<(&'static str, String)> {
    let hard = match p.solver.relax_state_rows {
        Some(_) => Vec::new(),
        None => hard_state_bounds(p),
    };
    let hard = hard.into_iter().map(|w| ("hard_state_bound", w));
    hard.chain(
        unweighted_inputs(p)
            .into_iter()
            .map(|w| ("unweighted_input", w)),
    )
    .chain(
        crate::stiffness::rk4_unstable(p)
            .into_iter()
            .map(|w| ("rk4_unstable", w)),
    )
    .collect()
}

/// A warning when some input of `p` is weighed by no stage cost term: the (condensed or
/// Gauss–Newton) Hessian can then be singular, the optimal plan need not be unique, and the
/// dual active set cannot solve the QP (`check` rejects `method: active_set` for it, and
/// `auto` chooses the interior point). None when every input is weighed.
pub fn unweighted_inputs(p: &crate::ir::Problem) -> Vec<String> {
    let unweighted = crate::method::unweighted_inputs(p);
    if unweighted.is_empty() {
        return Vec::new();
    }
    vec![format!(
        "no stage cost weighs {}: the QP's Hessian can be singular, and then the plan is not \
         unique (the interior point returns one of the optimal plans; the dual active set \
         cannot solve it); weigh every input in the stage cost, even lightly \
         (`- {{ residual: [{}], weight: 1e-4 }}`)",
        unweighted.join(", "),
        p.inputs
            .iter()
            .filter(|v| unweighted.contains(&format!("`{}`", v.name)))
            .map(|v| v.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    )]
}

/// A warning for every state of `p` with a hard bound. The measured initial state is data, not
/// a decision: a gust or an estimate can put it outside a state bound, and when the bounded
/// inputs cannot bring the state back within one stage, every QP is primal infeasible and the
/// controller gets no command. A soft bound (an exact L1 penalty: the solution is unchanged
/// whenever the hard bound can hold) keeps a command coming.
pub fn hard_state_bounds(p: &crate::ir::Problem) -> Vec<String> {
    p.states
        .iter()
        .filter(|v| v.soft.is_none() && (v.lower.is_some() || v.upper.is_some()))
        .map(|v| {
            format!(
                "state `{}` has hard bounds: a measured state outside them (a gust, an \
                 estimate) leaves the QP infeasible and the controller without a command unless \
                 the inputs bring it back within one stage; make them soft \
                 (`soft: {{ l1: … }}`, an exact penalty) unless the state cannot leave them, or \
                 relax them only when infeasible (`solver: {{ relax_state_rows: {{ l1: … }} }}`)",
                v.name
            )
        })
        .collect()
}

/// Variables and one-sided inequality rows of the condensed QP over the horizon: inputs at
/// stages 0 … N−1; state bounds, region and touchdown rows at stages 1 … N; path constraints at
/// stages 0 … N−1 and terminal constraints at stage N. Also how many rows are soft (their slacks
/// are eliminated in the interior-point method's Newton system, so they add no variables).
pub fn condensed_sizes(p: &crate::ir::Problem) -> (usize, usize, usize) {
    let n = p.horizon;
    let sides = |lo: &Option<crate::ir::Located>, hi: &Option<crate::ir::Located>| {
        usize::from(lo.is_some()) + usize::from(hi.is_some())
    };
    let (mut rows, mut soft) = (0, 0);
    for v in &p.states {
        let k = sides(&v.lower, &v.upper) * n;
        rows += k;
        if v.soft.is_some() {
            soft += k;
        }
    }
    for v in &p.inputs {
        rows += sides(&v.lower, &v.upper) * n;
    }
    for c in &p.path {
        let k = sides(&c.lower, &c.upper) * n;
        rows += k;
        if c.soft.is_some() {
            soft += k;
        }
    }
    for c in &p.terminal {
        let k = sides(&c.lower, &c.upper);
        rows += k;
        if c.soft.is_some() {
            soft += k;
        }
    }
    for r in &p.regions {
        let k = r.k.len() * n;
        rows += k;
        if r.soft.is_some() {
            soft += k;
        }
    }
    if let Some(t) = &p.touchdown {
        rows += 2 * n;
        if t.soft.is_some() {
            soft += 2 * n;
        }
    }
    (p.horizon * p.nu(), rows, soft)
}
