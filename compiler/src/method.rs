//! The QP method of a linear problem: the spec's `solver: { method }`, and for `auto` the cost
//! model that chooses at generation time between the interior-point method and the dual
//! active-set method from the sizes and the rows.
//!
//! The model estimates the floating-point operations of one cold solve, with n = N·nu
//! variables and m one-sided rows (docs/spec-format.md, "Solver options", states it too):
//!
//! - interior point: `IPM_ITERATIONS` iterations, each `ROW_PASSES`·m·(nx + nu) for the passes
//!   over the rows (residuals, weights, step length) plus the Newton system: N·(nx + nu)³ by the
//!   Riccati recursion (`condensing: none`), N²·nx²·nu + n³/3 condensed;
//! - active set: the condensed Hessian and its factor, N²·nx²·nu + n³/3, plus per working-set
//!   change 3·n² (the triangular solves and the couplings of the joining row) +
//!   m·(nx + nu) + N·nx·(nx + nu) (the violations, the state response), over
//!   min(n, m / 10) + 2 changes (a tenth of the rows active at most: in MPC few rows are).
//!
//! `auto` takes the active-set method when its estimate is the smaller and the working set's
//! capacity stays small (no more L2-priced soft sides than variables, whose constraints never
//! leave room to one another), else the interior-point method.

use crate::ir::{Condensing, Located, MethodRequest, Problem, ProblemKind};

/// Interior-point iterations of a typical solve.
pub const IPM_ITERATIONS: usize = 12;

/// Passes over the rows per interior-point iteration, in units of m·(nx + nu).
pub const ROW_PASSES: usize = 20;

/// The QP method a generated linear solver uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The primal-dual interior-point method.
    Ipm,
    /// The dual active-set method.
    ActiveSet,
}

/// The method of a problem and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Choice {
    /// The method.
    pub method: Method,
    /// Why, as `mpcgen check` prints it.
    pub reason: String,
}

/// The method problem `p` is generated with: the spec's, or the cost model's for `auto`.
pub fn choose(p: &Problem) -> Choice {
    if p.kind == ProblemKind::Nonlinear {
        return Choice {
            method: Method::Ipm,
            reason: "nonlinear problems use the interior-point method".into(),
        };
    }
    let (ipm, active) = estimates(p);
    let l2 = l2_sides(p);
    let n = p.horizon * p.nu();
    let figures = format!(
        "estimated {:.1} kflop per cold solve for the active set, {:.1} for the interior point",
        active as f64 / 1e3,
        ipm as f64 / 1e3
    );
    match p.solver.method {
        MethodRequest::Ipm => Choice {
            method: Method::Ipm,
            reason: "asked for (`method: ipm`, the default)".into(),
        },
        MethodRequest::ActiveSet => Choice {
            method: Method::ActiveSet,
            reason: format!("asked for (`method: active_set`); {figures}"),
        },
        MethodRequest::Auto if l2 > n => Choice {
            method: Method::Ipm,
            reason: format!(
                "auto: {l2} L2-priced soft sides exceed the {n} variables (the active set's \
                 working set would be large); {figures}"
            ),
        },
        MethodRequest::Auto if active < ipm => Choice {
            method: Method::ActiveSet,
            reason: format!("auto: {figures}"),
        },
        MethodRequest::Auto => Choice {
            method: Method::Ipm,
            reason: format!("auto: {figures}"),
        },
    }
}

/// The cost model's estimates of one cold solve, (interior point, active set), in flops.
pub fn estimates(p: &Problem) -> (usize, usize) {
    let (nx, nu, big_n) = (p.nx(), p.nu(), p.horizon);
    let n = big_n * nu;
    let (_, m, _) = crate::summary::condensed_sizes(p);
    let condensed = big_n * big_n * nx * nx * nu + n * n * n / 3;
    let newton = match p.solver.condensing {
        Condensing::None => big_n * (nx + nu).pow(3),
        Condensing::Full => condensed,
    };
    let ipm = IPM_ITERATIONS * (ROW_PASSES * m * (nx + nu) + newton);
    let changes = n.min(m / 10) + 2;
    let per_change = 3 * n * n + m * (nx + nu) + big_n * nx * (nx + nu);
    (ipm, condensed + changes * per_change)
}

/// One-sided soft rows with an L2 price over the horizon (each is one more constraint the
/// active set's working set may hold beyond the n variables): counted as `condensed_sizes`
/// counts rows.
pub fn l2_sides(p: &Problem) -> usize {
    let n = p.horizon;
    let sides = |lo: &Option<Located>, hi: &Option<Located>| {
        usize::from(lo.is_some()) + usize::from(hi.is_some())
    };
    let l2 = |s: &Option<crate::ir::Soft>| s.as_ref().is_some_and(|s| s.l2 > 0.0);
    let mut count = 0;
    for v in p.states.iter().filter(|v| l2(&v.soft)) {
        count += sides(&v.lower, &v.upper) * n;
    }
    for c in p.path.iter().filter(|c| l2(&c.soft)) {
        count += sides(&c.lower, &c.upper) * n;
    }
    for c in p.terminal.iter().filter(|c| l2(&c.soft)) {
        count += sides(&c.lower, &c.upper);
    }
    for r in p.regions.iter().filter(|r| l2(&r.soft)) {
        count += r.k.len() * n;
    }
    if let Some(t) = p.touchdown.as_ref().filter(|t| l2(&t.soft)) {
        count += 2 * t.soft.as_ref().map_or(0, |_| n);
    }
    count
}
