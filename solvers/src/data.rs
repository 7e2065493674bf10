//! The problem data: one stage-wise QP (dynamics, stage costs, rows), what its inputs give
//! (states, cost), and the condensed gradient of stage-wise linear terms (the adjoint recursion).

use super::kernels::{axpy_in, dot_in};
use super::vector_unit::dispatch;
use super::workspace::zeroed_box;

/// The data of one stage-wise QP. Rows with an infinite bound on a side have no such side.
#[derive(Clone, Copy)]
pub struct StageQp<const NX: usize, const NU: usize, const NC: usize, const N: usize> {
    /// Dynamics A_k.
    pub a: [[[f64; NX]; NX]; N],
    /// Dynamics B_k.
    pub b: [[[f64; NU]; NX]; N],
    /// Dynamics offset c_k.
    pub c: [[f64; NX]; N],
    /// Initial state x_0.
    pub x0: [f64; NX],
    /// Stage Hessian blocks Q_k (states).
    pub qxx: [[[f64; NX]; NX]; N],
    /// Stage Hessian blocks S_k (input × state).
    pub qux: [[[f64; NX]; NU]; N],
    /// Stage Hessian blocks R_k (inputs).
    pub quu: [[[f64; NU]; NU]; N],
    /// Stage gradients q_k (states).
    pub qx: [[f64; NX]; N],
    /// Stage gradients r_k (inputs).
    pub qu: [[f64; NU]; N],
    /// Terminal Hessian Q_N.
    pub qnn: [[f64; NX]; NX],
    /// Terminal gradient q_N.
    pub qn: [f64; NX],
    /// Constant part of the objective.
    pub constant: f64,
    /// Row coefficients on the states, stages 0 … N−1.
    pub cx: [[[f64; NX]; NC]; N],
    /// Row coefficients on the inputs.
    pub cu: [[[f64; NU]; NC]; N],
    /// Lower and upper bounds of each row.
    pub bounds: [[(f64, f64); NC]; N],
    /// Slack weights (L1, L2) of each row; (0, 0) for a hard row.
    pub soft: [[(f64, f64); NC]; N],
    /// Terminal row coefficients.
    pub cxn: [[f64; NX]; NC],
    /// Terminal row bounds.
    pub bounds_n: [(f64, f64); NC],
    /// Terminal row slack weights.
    pub soft_n: [(f64, f64); NC],
}

impl<const NX: usize, const NU: usize, const NC: usize, const N: usize> StageQp<NX, NU, NC, N> {
    /// All-zero data with every row inactive (infinite bounds).
    pub fn new() -> Self {
        let free = (f64::NEG_INFINITY, f64::INFINITY);
        Self {
            a: [[[0.0; NX]; NX]; N],
            b: [[[0.0; NU]; NX]; N],
            c: [[0.0; NX]; N],
            x0: [0.0; NX],
            qxx: [[[0.0; NX]; NX]; N],
            qux: [[[0.0; NX]; NU]; N],
            quu: [[[0.0; NU]; NU]; N],
            qx: [[0.0; NX]; N],
            qu: [[0.0; NU]; N],
            qnn: [[0.0; NX]; NX],
            qn: [0.0; NX],
            constant: 0.0,
            cx: [[[0.0; NX]; NC]; N],
            cu: [[[0.0; NU]; NC]; N],
            bounds: [[free; NC]; N],
            soft: [[(0.0, 0.0); NC]; N],
            cxn: [[0.0; NX]; NC],
            bounds_n: [free; NC],
            soft_n: [(0.0, 0.0); NC],
        }
    }

    /// All-zero data with every row inactive, built directly on the heap (the data of a long
    /// horizon does not fit a thread's stack comfortably).
    pub fn boxed() -> Box<Self> {
        // SAFETY: every field is an array (or tuple, or array of tuples) of `f64`, for which
        // the all-zero bit pattern is a valid value (0.0).
        let mut b = unsafe { zeroed_box::<Self>() };
        let free = (f64::NEG_INFINITY, f64::INFINITY);
        b.bounds = [[free; NC]; N];
        b.bounds_n = [free; NC];
        b
    }

    /// The states x_1 … x_N that the inputs `u` give (x_0 from the data); on AVX2 in its
    /// clone for it ([`super::vector_unit`]: every state is two dot products of whole rows).
    pub fn simulate(&self, u: &[[f64; NU]; N], x: &mut [[f64; NX]; N]) {
        simulate_stages(self, u, x);
    }

    /// The quadratic part of the objective at inputs `u` and states `x` (x_1 … x_N), without
    /// the slack penalties.
    pub fn cost(&self, u: &[[f64; NU]; N], x: &[[f64; NX]; N]) -> f64 {
        let mut f = self.constant;
        for k in 0..N {
            let xk = if k == 0 { &self.x0 } else { &x[k - 1] };
            let uk = &u[k];
            for i in 0..NX {
                let mut qx = 0.0;
                for j in 0..NX {
                    qx += self.qxx[k][i][j] * xk[j];
                }
                f += xk[i] * (0.5 * qx + self.qx[k][i]);
            }
            for i in 0..NU {
                let mut v = 0.0;
                for j in 0..NX {
                    v += self.qux[k][i][j] * xk[j];
                }
                for j in 0..NU {
                    v += 0.5 * self.quu[k][i][j] * uk[j];
                }
                f += uk[i] * (v + self.qu[k][i]);
            }
        }
        let xn = &x[N - 1];
        for i in 0..NX {
            let mut qx = 0.0;
            for j in 0..NX {
                qx += self.qnn[i][j] * xn[j];
            }
            f += xn[i] * (0.5 * qx + self.qn[i]);
        }
        f
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, const N: usize> Default
    for StageQp<NX, NU, NC, N>
{
    fn default() -> Self {
        Self::new()
    }
}

dispatch! {
    /// The forward simulation of [`StageQp::simulate`].
    fn simulate_stages / simulate_stages_avx2 => forward_simulation
        <const NX: usize, const NU: usize, const NC: usize, const N: usize>
        (qp: &StageQp<NX, NU, NC, N>, u: &[[f64; NU]; N], x: &mut [[f64; NX]; N])
}

/// The body of [`simulate_stages`], inlined into each of its clones.
#[inline(always)]
fn forward_simulation<
    const FMA: bool,
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
>(
    qp: &StageQp<NX, NU, NC, N>,
    u: &[[f64; NU]; N],
    x: &mut [[f64; NX]; N],
) {
    let mut prev = qp.x0;
    for k in 0..N {
        let mut next = qp.c[k];
        for i in 0..NX {
            next[i] +=
                dot_in::<FMA, NX>(&qp.a[k][i], &prev) + dot_in::<FMA, NU>(&qp.b[k][i], &u[k]);
        }
        x[k] = next;
        prev = next;
    }
}

dispatch! {
    /// The condensed gradient of Σ gx_kᵀx_k + gu_kᵀu_k + gnᵀx_N with respect to the inputs, by
    /// the adjoint recursion; on AVX2 in its clone for it ([`super::vector_unit`]).
    pub(crate) fn adjoint / adjoint_avx2 => adjoint_recursion
        <const NX: usize, const NU: usize, const NC: usize, const N: usize>
        (
            qp: &StageQp<NX, NU, NC, N>,
            gx: &[[f64; NX]; N],
            gu: &[[f64; NU]; N],
            gn: &[f64; NX],
            out: &mut [[f64; NU]; N],
        )
}

/// The recursion of [`adjoint`], inlined into each of its clones.
#[inline(always)]
fn adjoint_recursion<
    const FMA: bool,
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
>(
    qp: &StageQp<NX, NU, NC, N>,
    gx: &[[f64; NX]; N],
    gu: &[[f64; NU]; N],
    gn: &[f64; NX],
    out: &mut [[f64; NU]; N],
) {
    // Bᵀλ and Aᵀλ as sums of the rows of B and A (contiguous updates of fixed length).
    let mut lam = *gn;
    for k in (0..N).rev() {
        let mut v = gu[k];
        for l in 0..NX {
            axpy_in::<FMA, _>(&mut v, lam[l], &qp.b[k][l]);
        }
        out[k] = v;
        if k > 0 {
            let mut next = gx[k];
            for l in 0..NX {
                axpy_in::<FMA, _>(&mut next, lam[l], &qp.a[k][l]);
            }
            lam = next;
        }
    }
}

/// The largest gradient entry of the data: the scale of the cost's part of the dual residual.
pub(crate) fn max_abs_gradient<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
>(
    qp: &StageQp<NX, NU, NC, N>,
) -> f64 {
    qp.qx
        .iter()
        .flatten()
        .chain(qp.qu.iter().flatten())
        .chain(qp.qn.iter())
        .fold(0.0f64, |a, v| a.max(v.abs()))
}

/// A lower bound on the curvature of the QP's objective in the inputs (the smallest eigenvalue
/// of its condensed Hessian H), read off the stage blocks; 0 where they give none. The cost is
/// Σ_k (x_k, u_k)ᵀW_k(x_k, u_k) + x_NᵀQ_N x_N over the states the inputs give, W_k the stage
/// block [[Q_k, S_kᵀ], [S_k, R_k]]. With no cross terms (S_k = 0) and the state weights Q_k,
/// Q_N positive semidefinite, as a least-squares cost's are, uᵀHu ≥ Σ u_kᵀR_k u_k, so the least
/// Gershgorin bound R_ii − Σ_{j≠i} |R_ij| over the R_k bounds it. A stage with cross terms
/// counts by the Gershgorin bound of its whole block W_k (positive, it bounds the block's form
/// below by that times ‖x_k‖² + ‖u_k‖² ≥ ‖u_k‖²).
pub(crate) fn curvature_bound<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
) -> f64 {
    let mut least = f64::INFINITY;
    for k in 0..N {
        let cross = qp.qux[k].iter().flatten().any(|v| *v != 0.0);
        let bound = if cross {
            stage_block_bound(qp, k)
        } else {
            input_block_bound(&qp.quu[k], &[[0.0; NX]; NU])
        };
        // A NaN weight gives no bound.
        if bound.is_nan() {
            return 0.0;
        }
        least = least.min(bound);
    }
    least.max(0.0)
}

/// The smaller of `a` and `b`, or NaN if `b` is (`f64::min` would drop it): a NaN weight
/// reaches [`curvature_bound`], which then bounds nothing.
#[inline]
fn nan_or_smaller(a: f64, b: f64) -> f64 {
    if b.is_nan() || b < a { b } else { a }
}

/// The Gershgorin bound of the input rows of a stage block: min over i of
/// R_ii − Σ_{j≠i} |R_ij| − Σ_j |S_ij|.
fn input_block_bound<const NX: usize, const NU: usize>(
    r: &[[f64; NU]; NU],
    s: &[[f64; NX]; NU],
) -> f64 {
    let mut least = f64::INFINITY;
    for (i, (row, cross)) in r.iter().zip(s).enumerate() {
        let off: f64 = row
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, v)| v.abs())
            .sum::<f64>()
            + cross.iter().map(|v| v.abs()).sum::<f64>();
        let diagonal = row.get(i).copied().unwrap_or(0.0);
        least = nan_or_smaller(least, diagonal - off);
    }
    least
}

/// The Gershgorin bound of stage k's whole block [[Q_k, S_kᵀ], [S_k, R_k]]: its input rows'
/// ([`input_block_bound`]) and its state rows', Q_ii − Σ_{j≠i} |Q_ij| − Σ_c |S_ci|.
fn stage_block_bound<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    k: usize,
) -> f64 {
    let (q, s) = (&qp.qxx[k], &qp.qux[k]);
    let mut least = input_block_bound(&qp.quu[k], s);
    for (i, row) in q.iter().enumerate() {
        let off: f64 = row
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, v)| v.abs())
            .sum::<f64>()
            + s.iter()
                .map(|c| c.get(i).copied().unwrap_or(0.0).abs())
                .sum::<f64>();
        let diagonal = row.get(i).copied().unwrap_or(0.0);
        least = nan_or_smaller(least, diagonal - off);
    }
    least
}

#[cfg(test)]
mod tests {
    use super::{StageQp, curvature_bound};

    /// The bound is the least Gershgorin bound of the input blocks without cross terms, of
    /// the whole stage block with them, and zero for a NaN weight.
    #[test]
    fn the_curvature_bound_reads_the_stage_blocks() {
        let mut qp = StageQp::<2, 2, 1, 3>::new();
        for k in 0..3 {
            qp.quu[k] = [[0.2, 0.04], [0.04, 0.2]];
            qp.qxx[k] = [[1.0, 0.0], [0.0, 1.0]];
        }
        assert!((curvature_bound(&qp) - 0.16).abs() < 1e-15);
        qp.quu[1] = [[0.02, 0.0], [0.0, 3.0]];
        assert!((curvature_bound(&qp) - 0.02).abs() < 1e-15);
        // A cross term of stage 2: its block's rows, 0.2 − 0.04 − 0.1 for the inputs and
        // 1 − 0.1 for the states; the least is stage 1's still.
        qp.qux[2] = [[0.1, 0.0], [0.0, 0.0]];
        assert!((curvature_bound(&qp) - 0.02).abs() < 1e-15);
        qp.qxx[2] = [[0.05, 0.0], [0.0, 1.0]];
        // Its state row 0.05 − 0.1 is below zero: no bound.
        assert_eq!(curvature_bound(&qp), 0.0);
        qp.qxx[2] = [[1.0, 0.0], [0.0, 1.0]];
        qp.quu[0][0][0] = f64::NAN;
        assert_eq!(curvature_bound(&qp), 0.0);
    }
}
