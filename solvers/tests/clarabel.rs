//! The interior-point method against Clarabel on random stage-wise QPs (seeded): the same QP in
//! its sparse, uncondensed form (inputs, states and soft-row violations as variables, the
//! dynamics as equalities) goes to Clarabel, and both Newton paths — Riccati and condensed —
//! must agree with it: inputs and states to 1e-6 relative to their scale, the objective to 1e-8
//! relative, as the generated crates' golden tests require. Two sizes: a small coupled system,
//! and one of 8 states in two decoupled blocks (which the Riccati recursion's dot products over
//! the nonzero ranges of A and B take a shortcut through).
#![allow(clippy::needless_range_loop)]

mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use common::{Rng, random_qp, rows};
use mpcgen_solvers::{Ipm, QpSettings, QpStatus, StageQp};

/// Random QPs per size.
const INSTANCES: usize = 12;

/// Clarabel's solution of `qp`: inputs, states x_1 … x_N, objective (with the constant).
struct Reference {
    u: Vec<f64>,
    x: Vec<f64>,
    objective: f64,
    status: SolverStatus,
}

/// A QP in Clarabel's form: ½zᵀPz + qᵀz s.t. A_eq z = b_eq, A_in z ≤ b_in (dense rows).
struct Sparse {
    n: usize,
    p: Vec<Vec<f64>>,
    q: Vec<f64>,
    /// The constant: the data's, plus the stage-0 cost of the fixed x_0.
    constant: f64,
    eq: Vec<(Vec<f64>, f64)>,
    ineq: Vec<(Vec<f64>, f64)>,
}

/// Builds the uncondensed form of `qp`: z = (u_0 … u_{N−1}, x_1 … x_N, one violation per soft
/// side); rows without variables (stage-0 state rows) are left out, as x_0 is fixed.
fn uncondensed<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
) -> Sparse {
    let ui = |k: usize, i: usize| k * NU + i;
    let xi = |k: usize, i: usize| N * NU + (k - 1) * NX + i;
    let base = N * (NU + NX);
    let soft_sides = (0..=N)
        .flat_map(|k| (0..NC).map(move |r| (k, r)))
        .map(|(k, r)| {
            let ((lo, hi), (l1, l2)) = side_data(qp, k, r);
            if l1 > 0.0 || l2 > 0.0 {
                usize::from(lo.is_finite()) + usize::from(hi.is_finite())
            } else {
                0
            }
        })
        .sum::<usize>();
    let n = base + soft_sides;
    let mut s = Sparse {
        n,
        p: vec![vec![0.0; n]; n],
        q: vec![0.0; n],
        constant: qp.constant,
        eq: Vec::new(),
        ineq: Vec::new(),
    };
    // Stage costs; x_0 is data, so its terms with u_0 are linear.
    for k in 0..N {
        for i in 0..NU {
            s.q[ui(k, i)] += qp.qu[k][i];
            for j in 0..NU {
                s.p[ui(k, i)][ui(k, j)] += qp.quu[k][i][j];
            }
            for j in 0..NX {
                if k == 0 {
                    s.q[ui(0, i)] += qp.qux[0][i][j] * qp.x0[j];
                } else {
                    s.p[ui(k, i)][xi(k, j)] += qp.qux[k][i][j];
                    s.p[xi(k, j)][ui(k, i)] += qp.qux[k][i][j];
                }
            }
        }
        if k == 0 {
            for i in 0..NX {
                let qx0: f64 = (0..NX).map(|j| qp.qxx[0][i][j] * qp.x0[j]).sum();
                s.constant += qp.x0[i] * (0.5 * qx0 + qp.qx[0][i]);
            }
        } else {
            for i in 0..NX {
                s.q[xi(k, i)] += qp.qx[k][i];
                for j in 0..NX {
                    s.p[xi(k, i)][xi(k, j)] += qp.qxx[k][i][j];
                }
            }
        }
    }
    for i in 0..NX {
        s.q[xi(N, i)] += qp.qn[i];
        for j in 0..NX {
            s.p[xi(N, i)][xi(N, j)] += qp.qnn[i][j];
        }
    }
    // Dynamics: x_{k+1} − A_k x_k − B_k u_k = c_k (+ A_0 x_0).
    for k in 0..N {
        for i in 0..NX {
            let mut row = vec![0.0; n];
            let mut rhs = qp.c[k][i];
            row[xi(k + 1, i)] = 1.0;
            for j in 0..NX {
                if k == 0 {
                    rhs += qp.a[0][i][j] * qp.x0[j];
                } else {
                    row[xi(k, j)] -= qp.a[k][i][j];
                }
            }
            for j in 0..NU {
                row[ui(k, j)] -= qp.b[k][i][j];
            }
            s.eq.push((row, rhs));
        }
    }
    // Rows: σ·(row − bound) ≤ v for each finite side, v ≥ 0 priced l1·v + l2·v² if soft.
    let mut next_soft = base;
    for k in 0..=N {
        for r in 0..NC {
            let ((lo, hi), (l1, l2)) = side_data(qp, k, r);
            let mut coef = vec![0.0; n];
            let mut offset = 0.0;
            for j in 0..NX {
                let c = if k == N { qp.cxn[r][j] } else { qp.cx[k][r][j] };
                if k == 0 {
                    offset += c * qp.x0[j];
                } else {
                    coef[xi(k, j)] += c;
                }
            }
            if k < N {
                for j in 0..NU {
                    coef[ui(k, j)] += qp.cu[k][r][j];
                }
            }
            if coef.iter().all(|c| *c == 0.0) {
                continue;
            }
            for (sign, bound) in [(-1.0, lo), (1.0, hi)] {
                if !bound.is_finite() {
                    continue;
                }
                let mut row: Vec<f64> = coef.iter().map(|c| sign * c).collect();
                if l1 > 0.0 || l2 > 0.0 {
                    row[next_soft] = -1.0;
                    s.q[next_soft] += l1;
                    s.p[next_soft][next_soft] += 2.0 * l2;
                    let mut nonneg = vec![0.0; n];
                    nonneg[next_soft] = -1.0;
                    s.ineq.push((nonneg, 0.0));
                    next_soft += 1;
                }
                s.ineq.push((row, sign * (bound - offset)));
            }
        }
    }
    s
}

/// Bounds and slack weights of row `r` of stage `k` (k = N: terminal).
fn side_data<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    k: usize,
    r: usize,
) -> ((f64, f64), (f64, f64)) {
    if k < N {
        (qp.bounds[k][r], qp.soft[k][r])
    } else {
        (qp.bounds_n[r], qp.soft_n[r])
    }
}

/// The column-compressed form of the dense `rows` (upper triangle only if `upper`).
fn csc(rows: &[&Vec<f64>], n: usize, upper: bool) -> CscMatrix<f64> {
    let (mut colptr, mut rowval, mut nzval) = (vec![0], vec![], vec![]);
    for j in 0..n {
        for (i, r) in rows.iter().enumerate() {
            if (!upper || i <= j) && r[j] != 0.0 {
                rowval.push(i);
                nzval.push(r[j]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows.len(), n, colptr, rowval, nzval)
}

/// Solves `qp` with Clarabel on its uncondensed form.
fn clarabel<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
) -> Reference {
    let s = uncondensed(qp);
    let p = csc(&s.p.iter().collect::<Vec<_>>(), s.n, true);
    let rows: Vec<&(Vec<f64>, f64)> = s.eq.iter().chain(&s.ineq).collect();
    let a = csc(&rows.iter().map(|r| &r.0).collect::<Vec<_>>(), s.n, false);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let cones = [
        SupportedConeT::ZeroConeT(s.eq.len()),
        SupportedConeT::NonnegativeConeT(s.ineq.len()),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-14)
        .tol_feas(1e-10)
        .tol_ktratio(1e-8)
        .max_iter(200)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &s.q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    let z = &solver.solution.x;
    Reference {
        u: z[..N * NU].to_vec(),
        x: z[N * NU..N * (NU + NX)].to_vec(),
        objective: solver.solution.obj_val + s.constant,
        status: solver.solution.status,
    }
}

fn max_abs<'a>(v: impl Iterator<Item = &'a f64>) -> f64 {
    v.fold(0.0, |a, x| a.max(x.abs()))
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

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
