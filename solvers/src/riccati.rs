//! The Newton system by a Riccati recursion over the stages: factorisation of the stage-wise
//! system and the solve for given linear terms.

use super::data::StageQp;
use super::ipm::Ipm;
use super::kernels::{cholesky, cholesky_solve, dot, dot_in};

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    /// Factorises the Newton system by the Riccati recursion over the stage weights W_k:
    /// R̃ = R + BᵀPB (Cholesky), S̃ = S + BᵀPA, K = −R̃⁻¹S̃, P ← Q + AᵀPA + S̃ᵀK, from
    /// P_N = W_N. False if some R̃_k is not positive definite.
    pub(crate) fn riccati_factor(&mut self, reg: f64) -> bool {
        let mut p = self.wnn;
        for k in (0..N).rev() {
            let (at, bt) = (&self.at[k], &self.bt[k]);
            // BᵀP (P symmetric, so its columns are its rows).
            let mut btp = [[0.0; NX]; NU];
            for c in 0..NU {
                for l in 0..NX {
                    btp[c][l] = dot_in(&bt[c], &p[l], self.bt_range[k][c]);
                }
            }
            let mut re = self.wuu[k];
            let mut se = self.wux[k];
            for r in 0..NU {
                for c in 0..NU {
                    re[r][c] += dot_in(&btp[r], &bt[c], self.bt_range[k][c]);
                }
                re[r][r] += reg;
                for j in 0..NX {
                    se[r][j] += dot_in(&btp[r], &at[j], self.at_range[k][j]);
                }
            }
            // Cholesky of R̃ (NU × NU); a pivot at the floor means R̃ is not positive definite.
            let mut l = re;
            let mut diag = [0.0; NU];
            if cholesky(&mut l, &mut diag) != Some(false) {
                return false;
            }
            // K = −R̃⁻¹ S̃, column by column.
            let mut kk = [[0.0; NX]; NU];
            for j in 0..NX {
                let mut col = [0.0; NU];
                for i in 0..NU {
                    col[i] = -se[i][j];
                }
                cholesky_solve(&l, &mut col);
                for i in 0..NU {
                    kk[i][j] = col[i];
                }
            }
            self.ric_l[k] = l;
            self.ric_k[k] = kk;
            if k == 0 {
                break;
            }
            // P ← Q + AᵀPA + S̃ᵀK.
            let mut y = [[0.0; NX]; NX];
            for i in 0..NX {
                for l2 in 0..NX {
                    y[i][l2] = dot_in(&at[i], &p[l2], self.at_range[k][i]);
                }
            }
            let mut next = self.wxx[k];
            for i in 0..NX {
                for j in 0..NX {
                    let mut v = dot_in(&y[i], &at[j], self.at_range[k][j]);
                    for c in 0..NU {
                        v += se[c][i] * kk[c][j];
                    }
                    next[i][j] += v;
                }
            }
            // Keep P exactly symmetric.
            for i in 0..NX {
                for j in 0..i {
                    let v = 0.5 * (next[i][j] + next[j][i]);
                    next[i][j] = v;
                    next[j][i] = v;
                }
            }
            p = next;
        }
        true
    }

    /// Solves the factorised Newton system for the stage-wise linear terms (gx, gu, gn):
    /// the input steps minimising Σ ½ΔᵀW_kΔ + gᵀΔ along Δx_{k+1} = A_kΔx_k + B_kΔu_k,
    /// Δx_0 = 0, into `self.du`.
    pub(crate) fn riccati_solve(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        gx: &[[f64; NX]; N],
        gu: &[[f64; NU]; N],
        gn: &[f64; NX],
    ) {
        let mut pv = *gn;
        let mut kff = [[0.0; NU]; N];
        for k in (0..N).rev() {
            let (at, bt) = (&self.at[k], &self.bt[k]);
            let mut se = [0.0; NU];
            for c in 0..NU {
                se[c] = gu[k][c] + dot_in(&bt[c], &pv, self.bt_range[k][c]);
            }
            let mut f = se;
            for c in 0..NU {
                f[c] = -f[c];
            }
            cholesky_solve(&self.ric_l[k], &mut f);
            kff[k] = f;
            if k > 0 {
                let mut next = gx[k];
                for i in 0..NX {
                    next[i] += dot_in(&at[i], &pv, self.at_range[k][i]);
                    for c in 0..NU {
                        next[i] += self.ric_k[k][c][i] * se[c];
                    }
                }
                pv = next;
            }
        }
        let mut x = [0.0; NX];
        for k in 0..N {
            let mut u = kff[k];
            for c in 0..NU {
                u[c] += dot(&self.ric_k[k][c], &x);
            }
            self.du[k] = u;
            let mut next = [0.0; NX];
            for i in 0..NX {
                next[i] = dot(&qp.a[k][i], &x) + dot(&qp.b[k][i], &u);
            }
            x = next;
        }
    }
}
