//! The interior-point method against Clarabel on random stage-wise QPs (seeded): the same QP in
//! its sparse, uncondensed form (inputs, states and soft-row violations as variables, the
//! dynamics as equalities) goes to Clarabel, and both Newton paths — Riccati and condensed —
//! must agree with it: inputs and states to 1e-6 relative to their scale, the objective to 1e-8
//! relative, as the generated crates' golden tests require. Two sizes: a small coupled system,
//! and one of 8 states in two decoupled blocks (which the Riccati recursion's dot products over
//! the nonzero ranges of A and B take a shortcut through).
#![allow(clippy::needless_range_loop)]

mod common;

use clarabel::solver::SolverStatus;
use common::reference::{Reference, clarabel, max_abs, max_difference, side_data};
use common::{Rng, random_qp, rows};
use mpcgen_solvers::{Ipm, QpSettings, QpStatus, StageQp};

/// Random QPs per size.
const INSTANCES: usize = 12;

/// What the solutions exercised: hard sides active (within 1e-7) and soft sides violated
/// (by more than 1e-4) at Clarabel's solution, over all instances.
#[derive(Default)]
struct Coverage {
    active: usize,
    violated: usize,
}

impl Coverage {
    fn count<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        reference: &Reference,
    ) {
        for k in 1..=N {
            for r in 0..NC {
                let ((lo, hi), (l1, l2)) = side_data(qp, k, r);
                let mut v = 0.0;
                for j in 0..NX {
                    let c = if k == N { qp.cxn[r][j] } else { qp.cx[k][r][j] };
                    v += c * reference.x[(k - 1) * NX + j];
                }
                if k < N {
                    for j in 0..NU {
                        v += qp.cu[k][r][j] * reference.u[k * NU + j];
                    }
                }
                if l1 > 0.0 || l2 > 0.0 {
                    self.violated += usize::from(v < lo - 1e-4 || v > hi + 1e-4);
                } else {
                    self.active += usize::from((v - lo).abs() < 1e-7 || (v - hi).abs() < 1e-7);
                }
            }
        }
    }

    /// Fails unless both kinds occur at least `at_least` times.
    fn check(&self, at_least: usize) {
        assert!(
            self.active >= at_least && self.violated >= at_least,
            "the instances exercise too little: {} active hard sides, {} violated soft sides",
            self.active,
            self.violated
        );
    }
}

/// Solves `qp` by both Newton paths and compares each with Clarabel; the failures, described.
fn compare<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
>(
    qp: &StageQp<NX, NU, NC, N>,
    ipm: &mut Ipm<NX, NU, NC, N, NZ, MS>,
    case: usize,
    coverage: &mut Coverage,
) -> Vec<String> {
    let reference = clarabel(qp);
    if reference.status != SolverStatus::Solved {
        return vec![format!("case {case}: Clarabel {:?}", reference.status)];
    }
    coverage.count(qp, &reference);
    let mut failures = Vec::new();
    for riccati in [true, false] {
        let settings = QpSettings {
            max_iterations: 100,
            tolerance: 1e-8,
            regularisation: 1e-11,
            riccati,
        };
        ipm.u = [[0.0; NU]; N];
        ipm.warm_start_duals(None);
        let status = ipm.solve(qp, &settings);
        let what = format!("case {case} (riccati: {riccati})");
        if status != QpStatus::Solved {
            failures.push(format!("{what}: {status:?}"));
            continue;
        }
        let uscale = 1.0 + max_abs(reference.u.iter());
        let du = max_difference(ipm.u.as_flattened(), &reference.u);
        let xscale = 1.0 + max_abs(reference.x.iter());
        let dx = max_difference(ipm.x.as_flattened(), &reference.x);
        let objective = ipm.objective(qp);
        let dobj = (objective - reference.objective).abs();
        if du > 1e-6 * uscale || dx > 1e-6 * xscale || dobj > 1e-8 * (1.0 + objective.abs()) {
            failures.push(format!(
                "{what}: inputs differ by {du:e}, states by {dx:e}, objective {objective} vs {}",
                reference.objective
            ));
        }
    }
    failures
}

#[test]
fn small_coupled_qps_agree_with_clarabel() {
    const NX: usize = 3;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 8;
    let mut ipm = Ipm::<NX, NU, NC, N, { N * NU }, { 2 * NC * (N + 1) }>::boxed();
    let mut rng = Rng(0x5EED_0001);
    let mut failures = Vec::new();
    let mut coverage = Coverage::default();
    for case in 0..INSTANCES {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, None);
        failures.extend(compare(&qp, &mut ipm, case, &mut coverage));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    coverage.check(INSTANCES);
}

#[test]
fn decoupled_qps_agree_with_clarabel() {
    const NX: usize = 8;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 6;
    let mut ipm = Ipm::<NX, NU, NC, N, { N * NU }, { 2 * NC * (N + 1) }>::boxed();
    let mut rng = Rng(0x5EED_0002);
    let mut failures = Vec::new();
    let mut coverage = Coverage::default();
    for case in 0..INSTANCES {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, Some(5));
        failures.extend(compare(&qp, &mut ipm, case, &mut coverage));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    coverage.check(INSTANCES);
}

/// Hard rows that cannot all hold (2·u_0[0] ≥ 5 against u_0[0] ≤ 1): Clarabel and both paths
/// report primal infeasibility.
#[test]
fn contradictory_rows_are_primal_infeasible() {
    const NX: usize = 3;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 4;
    let mut ipm = Ipm::<NX, NU, NC, N, { N * NU }, { 2 * NC * (N + 1) }>::boxed();
    let mut rng = Rng(0x5EED_0003);
    let mut qp = random_qp::<NX, NU, NC, N>(&mut rng, None);
    let general = NX + NU;
    qp.bounds[0][NX] = (-1.0, 1.0);
    qp.cx[0][general] = [0.0; NX];
    qp.cu[0][general] = [2.0, 0.0];
    qp.bounds[0][general] = (5.0, f64::INFINITY);
    let reference = clarabel(&*qp);
    assert!(
        matches!(
            reference.status,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        ),
        "Clarabel: {:?}",
        reference.status
    );
    for riccati in [true, false] {
        let settings = QpSettings {
            max_iterations: 100,
            tolerance: 1e-8,
            regularisation: 1e-11,
            riccati,
        };
        ipm.u = [[0.0; NU]; N];
        let status = ipm.solve(&qp, &settings);
        assert_eq!(status, QpStatus::PrimalInfeasible, "riccati: {riccati}");
    }
}

/// A reproduction, not a check that passes today: on these longer, degenerate QPs (N = 40, 8
/// states; many hard rows active at once) the method stops with `NumericalFailure` on about
/// half of the solves, both Newton paths, where Clarabel solves them all. The iterate is close
/// (primal residual below the tolerance, dual residual a few times above it) when the barrier
/// weights reach 1e16–1e20 and the factorisation fails. Run with `--ignored`.
#[test]
#[ignore = "known: NumericalFailure on about half of these N = 40 degenerate QPs"]
fn long_degenerate_qps_agree_with_clarabel() {
    const NX: usize = 8;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 40;
    let mut ipm = Ipm::<NX, NU, NC, N, { N * NU }, { 2 * NC * (N + 1) }>::boxed();
    let mut rng = Rng(0xBE4C_0002);
    let mut failures = Vec::new();
    let mut coverage = Coverage::default();
    for case in 0..20 {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, Some(5));
        failures.extend(compare(&qp, &mut ipm, case, &mut coverage));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
