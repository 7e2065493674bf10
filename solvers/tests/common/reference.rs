//! Clarabel's solution of a stage-wise QP, on its sparse, uncondensed form (inputs, states and
//! soft-row violations as variables, the dynamics as equalities): the golden reference of the
//! solvers' tests.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use mpcgen_solvers::StageQp;

/// Clarabel's solution of `qp`: inputs, states x_1 … x_N, objective (with the constant).
pub struct Reference {
    /// Inputs u_0 … u_{N−1}, stacked.
    pub u: Vec<f64>,
    /// States x_1 … x_N, stacked.
    pub x: Vec<f64>,
    /// The objective, with the constant.
    pub objective: f64,
    /// Clarabel's status.
    pub status: SolverStatus,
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
pub fn side_data<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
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
pub fn clarabel<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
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

pub fn max_abs<'a>(v: impl Iterator<Item = &'a f64>) -> f64 {
    v.fold(0.0, |a, x| a.max(x.abs()))
}

pub fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}
