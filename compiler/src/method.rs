//! The QP method of a linear problem: the spec's `solver: { method }`, and for `auto` the cost
//! model that chooses at generation time between the interior-point method and the dual
//! active-set method from the sizes and the rows; and how the interior point solves its Newton
//! systems (`solver: { condensing }`, [`condensing`]), for `auto` by the same model's units.
//!
//! The model estimates the instructions of one cold solve (the QP's formation included), with
//! n = N·nu variables, m one-sided rows and s = nx + nu (docs/spec-format.md, "Solver options",
//! states it too):
//!
//! - interior point: `IPM_ITERATIONS` iterations, each `IPM_ROW`·m·s for the passes over the
//!   rows (residuals, weights, step length) plus the Newton system, `IPM_NEWTON`·N·s³ by the
//!   Riccati recursion (`condensing: none`) or `IPM_NEWTON`·(N²·nx²·nu + n³/3) condensed;
//! - active set: `AS_ROW`·m·s + `AS_STAGE`·N·s³ fixed (forming the QP, collecting its rows, the
//!   Riccati factorisation of the condensed Hessian), plus per working-set change
//!   `AS_CHANGE_ROW`·m·s (the row values and the scan for the most violated row) +
//!   `AS_CHANGE_STAGE`·N·nx·s (two passes of the Riccati factorisation) + `AS_FACTOR`·w² (the
//!   working set's factor, w = the changes), over min(n, m / 20) + 2 changes (the mean cold
//!   solve: its median takes one change, its tail about one per variable).
//!
//! **Calibration.** The constants are instructions per unit, fitted to callgrind counts per
//! solve of the generated flagship vertical (nx = 2, nu = 1, 6 rows per stage) replaying the
//! recorded closed loops (`benches/examples/vertical_replay.rs`, cold, N = 10, 20, 40, 80):
//! the interior point's median cold solve (9.4 iterations) costs 328k, 674k, 1457k, 2900k
//! instructions, 3.9k per stage and iteration (estimated: 387k, 774k, 1548k, 3096k); the
//! active set's median cold solve (one iteration: the fixed cost) 22.7k, 44.5k, 87.3k, 174k,
//! 2.2k per stage; its p99 cold solves (10, 21, 41, 82 changes) add 4.3k, 9.9k, 21.7k, 49.7k
//! per change; its mean cold solve (3.4, 7.2, 12.5, 15.7 changes) costs 33k, 105k, 315k, 735k
//! (estimated: 42k, 110k, 333k, 1193k). Rerun them after a change to either method
//! (`benches/peers/instructions.py` reads the counts).
//!
//! `auto` refuses the active set when the condensed Hessian can be singular (an input with no
//! weight in the stage cost: the dual method needs a strictly convex QP), or when the working
//! set's capacity would be large (more L2-priced soft sides than variables); otherwise it takes
//! the method with the smaller estimate.

use crate::ir::{Condensing, CondensingRequest, Located, MethodRequest, Problem, ProblemKind};

/// Interior-point iterations of a typical cold solve (measured: 8.8–9.6 at N = 10–80).
pub const IPM_ITERATIONS: usize = 10;

/// Instructions per interior-point iteration per row and s = nx + nu (the row passes).
pub const IPM_ROW: usize = 155;

/// Instructions per unit of the interior point's Newton system (N·s³ or the condensed count).
pub const IPM_NEWTON: usize = 40;

/// Fixed instructions of an active-set solve per row and s.
pub const AS_ROW: usize = 90;

/// Fixed instructions of an active-set solve per unit N·s³ (the Riccati factorisation).
pub const AS_STAGE: usize = 20;

/// Instructions per working-set change per row and s (row values, the scan).
pub const AS_CHANGE_ROW: usize = 14;

/// Instructions per working-set change per unit N·nx·s (two Riccati passes).
pub const AS_CHANGE_STAGE: usize = 20;

/// Instructions per working-set change per squared working-set size (its LDLᵀ factor).
pub const AS_FACTOR: usize = 14;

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
        "estimated {:.0}k instructions per cold solve for the active set, {:.0}k for the \
         interior point",
        active as f64 / 1e3,
        ipm as f64 / 1e3
    );
    let unweighted = unweighted_inputs(p);
    match p.solver.method {
        MethodRequest::Ipm => Choice {
            method: Method::Ipm,
            reason: "asked for (`method: ipm`, the default)".into(),
        },
        MethodRequest::ActiveSet => Choice {
            method: Method::ActiveSet,
            reason: format!("asked for (`method: active_set`); {figures}"),
        },
        MethodRequest::Auto if !unweighted.is_empty() => Choice {
            method: Method::Ipm,
            reason: format!(
                "auto: the condensed Hessian can be singular, which the active set cannot \
                 solve: no stage cost weighs {}",
                unweighted.join(", ")
            ),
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

/// The cost model's estimates of one cold solve, (interior point, active set), in
/// instructions (calibrated: see the module's documentation).
pub fn estimates(p: &Problem) -> (usize, usize) {
    let (nx, nu, big_n) = (p.nx(), p.nu(), p.horizon);
    let (n, s) = (big_n * nu, nx + nu);
    let (_, m, _) = crate::summary::condensed_sizes(p);
    let newton = newton_units(p, condensing(p).condensing);
    let ipm = IPM_ITERATIONS * (IPM_ROW * m * s + IPM_NEWTON * newton);
    let changes = n.min(m / 20) + 2;
    let per_change =
        AS_CHANGE_ROW * m * s + AS_CHANGE_STAGE * big_n * nx * s + AS_FACTOR * changes * changes;
    let fixed = AS_ROW * m * s + AS_STAGE * big_n * s.pow(3);
    (ipm, fixed + changes * per_change)
}

/// How the interior point of problem `p` solves its Newton systems, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CondensingChoice {
    /// The Riccati recursion (`None`) or the condensed normal matrix (`Full`).
    pub condensing: Condensing,
    /// Why, as `mpcgen check` prints it.
    pub reason: String,
}

/// The condensing problem `p` is generated with: the spec's, or for `auto` (the default) the
/// one with the smaller count of the cost model's units per factorisation
/// ([`newton_units`]); a tie takes the Riccati recursion, whose cost grows only linearly
/// with the horizon.
pub fn condensing(p: &Problem) -> CondensingChoice {
    let (riccati, condensed) = (
        newton_units(p, Condensing::None),
        newton_units(p, Condensing::Full),
    );
    let condensing = match p.solver.condensing {
        CondensingRequest::None => Condensing::None,
        CondensingRequest::Full => Condensing::Full,
        CondensingRequest::Auto if condensed < riccati => Condensing::Full,
        CondensingRequest::Auto => Condensing::None,
    };
    let reason = match p.solver.condensing {
        CondensingRequest::None => "asked for (`condensing: none`)".into(),
        CondensingRequest::Full => "asked for (`condensing: full`)".into(),
        CondensingRequest::Auto => format!(
            "auto: estimated {} units per factorisation (N·(nx + nu)³) against {} condensed \
             (N²·nx²·nu + (N·nu)³/3)",
            thousands(riccati),
            thousands(condensed)
        ),
    };
    CondensingChoice { condensing, reason }
}

/// The cost model's units of one factorisation of the interior point's Newton system with
/// `condensing`: N·s³ (s = nx + nu) for the Riccati recursion, N²·nx²·nu + n³/3 (n = N·nu)
/// for forming and factorising the condensed normal matrix. A unit costs about
/// [`IPM_NEWTON`] instructions either way (the calibration above).
pub fn newton_units(p: &Problem, condensing: Condensing) -> usize {
    let (nx, nu, big_n) = (p.nx(), p.nu(), p.horizon);
    let n = big_n * nu;
    match condensing {
        Condensing::None => big_n * (nx + nu).pow(3),
        Condensing::Full => big_n * big_n * nx * nx * nu + n * n * n / 3,
    }
}

/// `n` as is below a thousand, else in thousands with a `k` (one decimal below 10k).
fn thousands(n: usize) -> String {
    if n < 1_000 {
        n.to_string()
    } else if n < 10_000 {
        format!("{:.1}k", n as f64 / 1e3)
    } else {
        format!("{:.0}k", n as f64 / 1e3)
    }
}

/// The inputs that no stage cost term weighs (no residual with a positive weight on its
/// diagonal mentions them). With one of them the condensed Hessian's block of that input can
/// be zero, which the dual active-set method cannot factorise.
pub fn unweighted_inputs(p: &Problem) -> Vec<String> {
    let mut weighed = vec![false; p.nu()];
    for term in &p.stage_cost {
        for (i, r) in term.residual.iter().enumerate() {
            if term
                .weight
                .get(i)
                .and_then(|w| w.get(i))
                .is_none_or(|w| *w <= 0.0)
            {
                continue;
            }
            r.expr.walk(&mut |e| {
                if let crate::ir::Expr::Input(j) = e
                    && let Some(w) = weighed.get_mut(*j)
                {
                    *w = true;
                }
            });
        }
    }
    p.inputs
        .iter()
        .zip(weighed)
        .filter(|(_, w)| !w)
        .map(|(v, _)| format!("`{}`", v.name))
        .collect()
}

/// One-sided soft rows with an L2 price over the horizon: each is a constraint of the active
/// set that is never linearly dependent, so its working set may hold them beside N·nu others.
pub fn l2_sides(p: &Problem) -> usize {
    soft_sides(p, |s| s.l2 > 0.0)
}

/// One-sided soft rows with an L1 price over the horizon: each is a constraint of the active
/// set whose multiplier may saturate at its price.
pub fn l1_sides(p: &Problem) -> usize {
    soft_sides(p, |s| s.l1 > 0.0)
}

/// One-sided soft rows over the horizon whose soft prices satisfy `priced`, counted as
/// `condensed_sizes` counts rows; with `relax_state_rows` priced so, the hard rows on states it
/// relaxes when a QP is infeasible count too (the relaxed QP is solved by the same method).
fn soft_sides(p: &Problem, priced: fn(&crate::ir::Soft) -> bool) -> usize {
    let n = p.horizon;
    let sides = |lo: &Option<Located>, hi: &Option<Located>| {
        usize::from(lo.is_some()) + usize::from(hi.is_some())
    };
    let relaxed = p.solver.relax_state_rows.as_ref().is_some_and(priced);
    // Whether a row with these soft prices (on the states, or not) counts.
    let counts = |soft: &Option<crate::ir::Soft>, on_states: bool| match soft {
        Some(s) => priced(s),
        None => relaxed && on_states,
    };
    let mut count = 0;
    for v in p.states.iter().filter(|v| counts(&v.soft, true)) {
        count += sides(&v.lower, &v.upper) * n;
    }
    for c in p.path.iter() {
        let mut on_states = false;
        c.expr
            .expr
            .walk(&mut |e| on_states |= matches!(e, crate::ir::Expr::State(_)));
        if counts(&c.soft, on_states) {
            count += sides(&c.lower, &c.upper) * n;
        }
    }
    for c in p.terminal.iter().filter(|c| counts(&c.soft, true)) {
        count += sides(&c.lower, &c.upper);
    }
    for r in p.regions.iter().filter(|r| counts(&r.soft, true)) {
        count += r.k.len() * n;
    }
    if p.touchdown.as_ref().is_some_and(|t| counts(&t.soft, true)) {
        count += 2 * n;
    }
    count
}

#[cfg(test)]
mod tests {
    use super::{condensing as condensing_choice, *};

    /// The checked problem of a linear spec on `auto` whose stage cost is `stage`.
    fn problem(stage: &str) -> Problem {
        let text = format!(
            "name: t\nmodels:\n  m:\n    states: {{ x: {{}} }}\n    inputs: {{ u: {{ lower: -1, upper: 1 }}, v: {{}} }}\n    dynamics:\n      continuous: {{ x: \"u + v - x\" }}\nproblems:\n  p:\n    kind: linear\n    models: [m]\n    dt: 0.1\n    horizon: 20\n    integrator: zoh\n    cost:\n      stage: {stage}\n    solver: {{ method: auto }}\n"
        );
        let source = crate::source::SourceFile::new(std::path::Path::new("t.yaml"), text);
        let compiled = crate::compile_source(source).unwrap_or_else(|d| panic!("{d:?}"));
        compiled.ir.problems[0].clone()
    }

    #[test]
    fn auto_refuses_the_active_set_when_an_input_has_no_weight() {
        let p = problem("[{ residual: [x, u], weight: 1 }]");
        assert_eq!(unweighted_inputs(&p), vec!["`v`".to_string()]);
        let choice = choose(&p);
        assert_eq!(choice.method, Method::Ipm);
        assert!(choice.reason.contains("singular"), "{}", choice.reason);
        assert!(choice.reason.contains("`v`"), "{}", choice.reason);
    }

    #[test]
    fn auto_takes_the_active_set_when_every_input_is_weighed() {
        let p = problem("[{ residual: [x, u, v], weight: 1 }]");
        assert!(unweighted_inputs(&p).is_empty());
        let (ipm, active) = estimates(&p);
        assert!(active < ipm, "active set {active}, interior point {ipm}");
        assert_eq!(choose(&p).method, Method::ActiveSet);
    }

    /// The checked problem of a nonlinear spec with `nx` states and `nu` inputs at horizon
    /// `n`, its `condensing` key as given (`None`: absent).
    fn sized(nx: usize, nu: usize, n: usize, condensing: Option<&str>) -> Problem {
        let states: Vec<String> = (0..nx).map(|i| format!("x{i}: {{}}")).collect();
        let inputs: Vec<String> = (0..nu).map(|i| format!("u{i}: {{}}")).collect();
        let dynamics: Vec<String> = (0..nx)
            .map(|i| format!("x{i}: \"sin(x{}) + u{}\"", (i + 1) % nx, i % nu))
            .collect();
        let residual: Vec<String> = (0..nx)
            .map(|i| format!("x{i}"))
            .chain((0..nu).map(|i| format!("u{i}")))
            .collect();
        let solver = condensing.map_or(String::new(), |c| {
            format!("    solver: {{ condensing: {c} }}\n")
        });
        let text = format!(
            "name: t\nmodels:\n  m:\n    states: {{ {} }}\n    inputs: {{ {} }}\n    dynamics:\n      continuous: {{ {} }}\nproblems:\n  p:\n    kind: nonlinear\n    models: [m]\n    dt: 0.1\n    horizon: {n}\n    cost:\n      stage: [{{ residual: [{}], weight: 1 }}]\n{solver}",
            states.join(", "),
            inputs.join(", "),
            dynamics.join(", "),
            residual.join(", ")
        );
        let source = crate::source::SourceFile::new(std::path::Path::new("t.yaml"), text);
        let compiled = crate::compile_source(source).unwrap_or_else(|d| panic!("{d:?}"));
        compiled.ir.problems[0].clone()
    }

    #[test]
    fn auto_condensing_takes_the_riccati_recursion_at_long_horizons() {
        for condensing in [None, Some("auto")] {
            let p = sized(9, 4, 20, condensing);
            let choice = condensing_choice(&p);
            assert_eq!(choice.condensing, Condensing::None, "{}", choice.reason);
            assert!(
                choice.reason.starts_with("auto: estimated 44k"),
                "{}",
                choice.reason
            );
        }
    }

    #[test]
    fn auto_condensing_condenses_a_short_horizon_with_one_input() {
        let p = sized(10, 1, 5, None);
        assert_eq!(newton_units(&p, Condensing::None), 6655);
        assert_eq!(newton_units(&p, Condensing::Full), 2541);
        assert_eq!(condensing_choice(&p).condensing, Condensing::Full);
    }

    #[test]
    fn an_explicit_condensing_is_kept() {
        let p = sized(10, 1, 5, Some("none"));
        assert_eq!(condensing_choice(&p).condensing, Condensing::None);
        let p = sized(9, 4, 20, Some("full"));
        let choice = condensing_choice(&p);
        assert_eq!(choice.condensing, Condensing::Full);
        assert!(choice.reason.contains("asked for"), "{}", choice.reason);
    }

    #[test]
    fn a_zero_weight_does_not_weigh_an_input() {
        let p = problem("[{ residual: [x, v], weight: [1, 0] }]");
        assert_eq!(
            unweighted_inputs(&p),
            vec!["`u`".to_string(), "`v`".to_string()]
        );
    }
}
