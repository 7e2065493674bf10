//! The condensed Hessian of the dual active-set method: formed by the backward recursion over the
//! dynamics, factorised by Cholesky once per solve (reused while the dynamics and cost Hessians
//! are unchanged), the unconstrained minimiser, and the triangular solves with the factor.

use super::active_set::{ActiveSet, HessianData};
use super::data::{StageQp, adjoint};
use super::kernels::{cholesky, cholesky_solve};

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MC: usize,
    const NW: usize,
> ActiveSet<NX, NU, NC, N, NZ, MC, NW>
{
    /// The Cholesky factor of the condensed Hessian of `qp`, formed unless the data that shape
    /// it are those of the last factor. False if it is not positive definite (a pivot had to be
    /// raised) or not finite: the dual method needs a strictly convex QP.
    pub(crate) fn factor_hessian(&mut self, qp: &StageQp<NX, NU, NC, N>) -> bool {
        let shape = HessianData {
            a: qp.a,
            b: qp.b,
            qxx: qp.qxx,
            qux: qp.qux,
            quu: qp.quu,
            qnn: qp.qnn,
        };
        self.reused_factor = self.factored && shape == self.shape;
        if self.reused_factor {
            return true;
        }
        self.shape = shape;
        self.hessian(qp);
        self.factored = cholesky(&mut self.l, &mut self.ldiag) == Some(false);
        self.factored
    }

    /// The condensed Hessian H = ∂²f/∂z² into `self.l`: P_N = Q_N, P_k = Q_k + A_kᵀP_{k+1}A_k;
    /// diagonal blocks R_j + B_jᵀP_{j+1}B_j; off-diagonal blocks H_ij = B_iᵀA_{i+1}ᵀ…A_{j−1}ᵀG_j
    /// (i < j) with G_j = A_jᵀP_{j+1}B_j + S_jᵀ.
    fn hessian(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.p[N - 1] = qp.qnn;
        for k in (1..N).rev() {
            let (next, a) = (&self.p[k], &qp.a[k]);
            // Y = P_{k+1} A_k, then P_k = Q_k + A_kᵀ Y.
            let mut y = [[0.0; NX]; NX];
            for l in 0..NX {
                for m in 0..NX {
                    for j in 0..NX {
                        y[l][j] += next[l][m] * a[m][j];
                    }
                }
            }
            let mut pk = qp.qxx[k];
            for l in 0..NX {
                for i in 0..NX {
                    for j in 0..NX {
                        pk[i][j] += a[l][i] * y[l][j];
                    }
                }
            }
            self.p[k - 1] = pk;
        }
        for j in 0..N {
            self.diagonal_block(qp, j);
            if j > 0 {
                self.coupling_blocks(qp, j);
            }
        }
    }

    /// The block R_j + B_jᵀP_{j+1}B_j of H.
    fn diagonal_block(&mut self, qp: &StageQp<NX, NU, NC, N>, j: usize) {
        let (pn, b) = (&self.p[j], &qp.b[j]);
        for r in 0..NU {
            for c in 0..NU {
                let mut v = qp.quu[j][r][c];
                for l in 0..NX {
                    for m in 0..NX {
                        v += b[l][r] * pn[l][m] * b[m][c];
                    }
                }
                self.l[j * NU + r][j * NU + c] = v;
            }
        }
    }

    /// The blocks H_ij and H_ji, i < j, of column block j.
    fn coupling_blocks(&mut self, qp: &StageQp<NX, NU, NC, N>, j: usize) {
        // g[l][c] = G_j[l][c] = (A_jᵀ P_{j+1} B_j + S_jᵀ)[l][c], carried back through A.
        let (pn, a, b) = (&self.p[j], &qp.a[j], &qp.b[j]);
        let mut pb = [[0.0; NU]; NX];
        for m in 0..NX {
            for o in 0..NX {
                for c in 0..NU {
                    pb[m][c] += pn[m][o] * b[o][c];
                }
            }
        }
        let mut g = [[0.0; NU]; NX];
        for l in 0..NX {
            for c in 0..NU {
                let mut v = qp.qux[j][c][l];
                for m in 0..NX {
                    v += a[m][l] * pb[m][c];
                }
                g[l][c] = v;
            }
        }
        for i in (0..j).rev() {
            let bi = &qp.b[i];
            for r in 0..NU {
                for c in 0..NU {
                    let mut v = 0.0;
                    for l in 0..NX {
                        v += bi[l][r] * g[l][c];
                    }
                    self.l[i * NU + r][j * NU + c] = v;
                    self.l[j * NU + c][i * NU + r] = v;
                }
            }
            if i > 0 {
                let ai = &qp.a[i];
                let mut next = [[0.0; NU]; NX];
                for l in 0..NX {
                    for c in 0..NU {
                        let mut v = 0.0;
                        for m in 0..NX {
                            v += ai[m][l] * g[m][c];
                        }
                        next[l][c] = v;
                    }
                }
                g = next;
            }
        }
    }

    /// The unconstrained minimiser z0 = −H⁻¹f, with f the condensed gradient at z = 0 (the
    /// stage gradients along the free response, by the adjoint recursion).
    pub(crate) fn unconstrained(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        let zero = [[0.0; NU]; N];
        let mut xf = [[0.0; NX]; N];
        qp.simulate(&zero, &mut xf);
        let mut gx = [[0.0; NX]; N];
        let mut gu = [[0.0; NU]; N];
        for k in 0..N {
            let xk = if k == 0 { qp.x0 } else { xf[k - 1] };
            for i in 0..NX {
                gx[k][i] = qp.qx[k][i];
                for j in 0..NX {
                    gx[k][i] += qp.qxx[k][i][j] * xk[j];
                }
            }
            for i in 0..NU {
                gu[k][i] = qp.qu[k][i];
                for j in 0..NX {
                    gu[k][i] += qp.qux[k][i][j] * xk[j];
                }
            }
        }
        let mut gn = qp.qn;
        for i in 0..NX {
            for j in 0..NX {
                gn[i] += qp.qnn[i][j] * xf[N - 1][j];
            }
        }
        let mut f = [[0.0; NU]; N];
        adjoint(qp, &gx, &gu, &gn, &mut f);
        let f = f.as_flattened();
        for i in 0..NZ {
            self.z0[i] = -f[i];
        }
        cholesky_solve(&self.l, &mut self.z0);
    }

    /// y = L⁻¹b in place (forward substitution along the rows of L).
    #[inline]
    pub(crate) fn forward(&self, y: &mut [f64; NZ]) {
        for i in 0..NZ {
            let mut v = y[i];
            for k in 0..i {
                v -= self.l[i][k] * y[k];
            }
            y[i] = v / self.l[i][i];
        }
    }

    /// y = L⁻ᵀb in place (backward substitution by updates along the rows of L).
    #[inline]
    pub(crate) fn backward(&self, y: &mut [f64; NZ]) {
        for i in (0..NZ).rev() {
            let yi = y[i] / self.l[i][i];
            y[i] = yi;
            for k in 0..i {
                y[k] -= self.l[i][k] * yi;
            }
        }
    }
}
