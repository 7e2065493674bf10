//! The condensed Newton system: the normal matrix Σ Γᵀ W Γ in the inputs by a backward recursion
//! over the dynamics, its product with a vector stage by stage, and the refined solve with its
//! dense Cholesky factor.

use super::data::{StageQp, adjoint};
use super::ipm::Ipm;
use super::kernels::{cholesky_solve, dot};

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    /// The condensed normal matrix Σ Γᵀ W Γ by the backward recursion over the dynamics. All
    /// products are dot products of contiguous rows: A_k and B_k are kept transposed
    /// (`self.at`, `self.bt`), P_k is symmetric, and G is carried transposed.
    pub(crate) fn normal_matrix(&mut self, qp: &StageQp<NX, NU, NC, N>, reg: f64) {
        self.state_weights_to_go(qp);
        for j in 0..N {
            self.input_column(qp, j, reg);
        }
    }

    /// P_k = W_k + A_kᵀ P_{k+1} A_k from P_N = W_N, stored as p[k-1] = P_k for k = 1 … N.
    fn state_weights_to_go(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        let mut wnn = qp.qnn;
        self.add_state_weights(qp, N, &mut wnn);
        self.p[N - 1] = wnn;
        for k in (1..N).rev() {
            let next = &self.p[k];
            let at = &self.at[k];
            // Y = A_kᵀ P: Y[j][l] = A_k[:, j] · P[l] (P symmetric).
            let mut y = [[0.0; NX]; NX];
            for j in 0..NX {
                for l in 0..NX {
                    y[j][l] = dot(&at[j], &next[l]);
                }
            }
            let mut pk = qp.qxx[k];
            self.add_state_weights(qp, k, &mut pk);
            for i in 0..NX {
                for j in 0..NX {
                    pk[i][j] += dot(&y[i], &at[j]);
                }
            }
            self.p[k - 1] = pk;
        }
    }

    /// The blocks of the normal matrix in the inputs of stage j: the diagonal block
    /// R_j + B_jᵀ P_{j+1} B_j (+ `reg`), and the blocks H_ij = H_jiᵀ with the earlier stages
    /// i < j, from Gᵀ = (A_jᵀ P_{j+1} B_j + S_jᵀ)ᵀ carried back through the dynamics.
    fn input_column(&mut self, qp: &StageQp<NX, NU, NC, N>, j: usize, reg: f64) {
        // The input blocks of W_j.
        let (mut wuu, mut wux) = (qp.quu[j], qp.qux[j]);
        self.add_input_weights(qp, j, &mut wuu, &mut wux);
        let pn = &self.p[j];
        let bt = &self.bt[j];
        // (P_{j+1} B_j)ᵀ
        let mut pbt = [[0.0; NX]; NU];
        for c in 0..NU {
            for i in 0..NX {
                pbt[c][i] = dot(&pn[i], &bt[c]);
            }
        }
        for r in 0..NU {
            for c in 0..NU {
                self.h[j * NU + r][j * NU + c] = wuu[r][c] + dot(&bt[r], &pbt[c]);
            }
            self.h[j * NU + r][j * NU + r] += reg;
        }
        if j == 0 {
            return;
        }
        let at = &self.at[j];
        let mut gt = [[0.0; NX]; NU];
        for c in 0..NU {
            for i in 0..NX {
                gt[c][i] = wux[c][i] + dot(&pbt[c], &at[i]);
            }
        }
        for i in (0..j).rev() {
            self.coupling_block(i, j, &gt);
            if i > 0 {
                let ati = &self.at[i];
                let mut next = [[0.0; NX]; NU];
                for c in 0..NU {
                    for l in 0..NX {
                        next[c][l] = dot(&ati[l], &gt[c]);
                    }
                }
                gt = next;
            }
        }
    }

    /// H_ij = B_iᵀ (A_{i+1}ᵀ … A_{j-1}ᵀ) G_j and its mirror H_ji, from that product's
    /// transpose `gt` carried back to stage i.
    #[inline(always)]
    fn coupling_block(&mut self, i: usize, j: usize, gt: &[[f64; NX]; NU]) {
        let bti = &self.bt[i];
        for r in 0..NU {
            for c in 0..NU {
                let v = dot(&bti[r], &gt[c]);
                self.h[i * NU + r][j * NU + c] = v;
                self.h[j * NU + c][i * NU + r] = v;
            }
        }
    }

    /// H·v for the condensed Newton matrix (with the regularisation `reg`), applied stage by
    /// stage: the state response of v, the stage weights, and the adjoint recursion.
    pub(crate) fn hessian_times(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        v: &[[f64; NU]; N],
        reg: f64,
    ) -> [[f64; NU]; N] {
        let mut gx = [[0.0; NX]; N];
        let mut gu = [[0.0; NU]; N];
        let mut x = [0.0; NX];
        for k in 0..N {
            let (wx, mut wu) = self.weight_times(qp, k, &x, &v[k]);
            for c in 0..NU {
                wu[c] += reg * v[k][c];
            }
            (gx[k], gu[k]) = (wx, wu);
            let mut next = [0.0; NX];
            for i in 0..NX {
                next[i] = dot(&qp.a[k][i], &x) + dot(&qp.b[k][i], &v[k]);
            }
            x = next;
        }
        let gn = self.terminal_weight_times(qp, &x);
        let mut out = [[0.0; NU]; N];
        adjoint(qp, &gx, &gu, &gn, &mut out);
        out
    }
}

/// Solves H z = b by the factor in `l` and refines the solution against H (its strict upper
/// triangle in `l`, its diagonal in `diag`); `z` receives the solution, `r` is scratch.
#[inline]
pub(crate) fn solve_refined<const NZ: usize, const NU: usize, const N: usize>(
    l: &[[f64; NZ]; NZ],
    diag: &[f64; NZ],
    b: &[[f64; NU]; N],
    z: &mut [[f64; NU]; N],
    r: &mut [[f64; NU]; N],
    steps: usize,
) {
    *z = *b;
    cholesky_solve(l, z.as_flattened_mut());
    let at = |v: &[[f64; NU]; N], i: usize| v[i / NU][i % NU];
    for _ in 0..steps {
        for i in 0..NZ {
            let mut hz = diag[i] * at(z, i);
            for k in 0..i {
                hz += l[k][i] * at(z, k);
            }
            for k in i + 1..NZ {
                hz += l[i][k] * at(z, k);
            }
            r[i / NU][i % NU] = at(b, i) - hz;
        }
        cholesky_solve(l, r.as_flattened_mut());
        for k in 0..N {
            for i in 0..NU {
                z[k][i] += r[k][i];
            }
        }
    }
}
