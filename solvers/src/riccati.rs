//! The Newton system by a Riccati recursion over the stages: factorisation of the stage-wise
//! system and the solve for given linear terms.
//!
//! The factorisation is the classical (non-square-root) recursion of HPIPM's `d_ric_trf`
//! written as row operations: every product runs along contiguous rows of length NX (or NU) as
//! an update `y ← y + α·x`, which the compiler unrolls and vectorises, instead of as dot
//! products, which end in a horizontal sum each. Each row of a product is accumulated in a
//! local row that the compiler keeps in registers (updating a row in memory term by term would
//! wait on its own stores). Zero rows and entries of A_k are skipped (a decoupled model's A is
//! block diagonal, so AᵀY skips about half of its terms), as are the zero coefficients of B_k
//! (an input moves few states); the solve reads the rows of A_k over the range of their
//! nonzeros. Per stage: Y = P·A, R̃ = R + BᵀPB, S̃ = S + BᵀY, the Cholesky factor L of R̃,
//! X = L⁻¹S̃, K = −L⁻ᵀX and P ← Q + AᵀY − XᵀX.

use super::data::StageQp;
use super::ipm::Ipm;
use super::kernels::{axpy, axpy_in, cholesky, cholesky_solve, dot, dot_in};

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    /// Factorises the Newton system by the Riccati recursion over the stage weights W_k, from
    /// P_N = W_N: the Cholesky factor of R̃_k and the feedback K_k of every stage into
    /// `ric_l`, `ric_k`. False if some R̃_k is not positive definite.
    pub(crate) fn riccati_factor(&mut self, qp: &StageQp<NX, NU, NC, N>, reg: f64) -> bool {
        let mut p = self.wnn;
        for k in (0..N).rev() {
            let (a, b, rows) = (&qp.a[k], &qp.b[k], &self.a_range[k]);
            let y = times_dynamics(&p, a, rows);
            let mut re = self.wuu[k];
            add_input_curvature(&mut re, &p, b, reg);
            let mut se = self.wux[k];
            add_input_coupling(&mut se, b, &y);
            // Cholesky of R̃ (NU × NU); a pivot at the floor means R̃ is not positive definite.
            let mut l = re;
            let mut diag = [0.0; NU];
            if cholesky(&mut l, &mut diag) != Some(false) {
                return false;
            }
            let x = forward_rows(&l, &se);
            self.ric_k[k] = feedback_gain(&l, &x);
            self.ric_l[k] = l;
            if k == 0 {
                break;
            }
            p = next_cost_to_go(&self.wxx[k], a, &y, &x);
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
            let (a, b, rows) = (&qp.a[k], &qp.b[k], &self.a_range[k]);
            // s̃ = g_u + Bᵀp.
            let mut se = gu[k];
            for l in 0..NX {
                axpy(&mut se, pv[l], &b[l]);
            }
            let mut f = se;
            for c in 0..NU {
                f[c] = -f[c];
            }
            cholesky_solve(&self.ric_l[k], &mut f);
            kff[k] = f;
            if k > 0 {
                // p ← g_x + Aᵀp + Kᵀs̃.
                let mut next = gx[k];
                for l in 0..NX {
                    axpy_in(&mut next, pv[l], &a[l], rows[l]);
                }
                for c in 0..NU {
                    axpy(&mut next, se[c], &self.ric_k[k][c]);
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
                next[i] = dot_in(&qp.a[k][i], &x, self.a_range[k][i]) + dot(&qp.b[k][i], &u);
            }
            x = next;
        }
    }
}

/// Y = P·A for a symmetric P, row by row: Y_i = Σ_l P_il·A_l, accumulated in a local row (held
/// in registers) over the rows of A that are not all zero.
#[inline(always)]
fn times_dynamics<const NX: usize>(
    p: &[[f64; NX]; NX],
    a: &[[f64; NX]; NX],
    rows: &[(usize, usize); NX],
) -> [[f64; NX]; NX] {
    let mut y = [[0.0; NX]; NX];
    for i in 0..NX {
        let mut acc = [0.0; NX];
        for l in 0..NX {
            if rows[l].0 < rows[l].1 {
                axpy(&mut acc, p[i][l], &a[l]);
            }
        }
        y[i] = acc;
    }
    y
}

/// R̃ ← R̃ + BᵀPB + reg·I: first the rows of BᵀP (as Σ_l B_lc·P_l over the nonzero B_lc), then
/// their products with B.
#[inline(always)]
fn add_input_curvature<const NX: usize, const NU: usize>(
    re: &mut [[f64; NU]; NU],
    p: &[[f64; NX]; NX],
    b: &[[f64; NU]; NX],
    reg: f64,
) {
    let mut btp = [[0.0; NX]; NU];
    for l in 0..NX {
        for c in 0..NU {
            if b[l][c] != 0.0 {
                axpy(&mut btp[c], b[l][c], &p[l]);
            }
        }
    }
    for c in 0..NU {
        for l in 0..NX {
            axpy(&mut re[c], btp[c][l], &b[l]);
        }
        re[c][c] += reg;
    }
}

/// S̃ ← S̃ + BᵀY (Y = P·A), over the nonzero coefficients of B.
#[inline(always)]
fn add_input_coupling<const NX: usize, const NU: usize>(
    se: &mut [[f64; NX]; NU],
    b: &[[f64; NU]; NX],
    y: &[[f64; NX]; NX],
) {
    for l in 0..NX {
        for c in 0..NU {
            if b[l][c] != 0.0 {
                axpy(&mut se[c], b[l][c], &y[l]);
            }
        }
    }
}

/// X = L⁻¹S̃ by forward substitution on whole rows (L lower triangular, NU × NU).
#[inline(always)]
fn forward_rows<const NX: usize, const NU: usize>(
    l: &[[f64; NU]; NU],
    se: &[[f64; NX]; NU],
) -> [[f64; NX]; NU] {
    let mut x = *se;
    for c in 0..NU {
        for d in 0..c {
            let (done, rest) = x.split_at_mut(c);
            axpy(&mut rest[0], -l[c][d], &done[d]);
        }
        let inv = 1.0 / l[c][c];
        for v in x[c].iter_mut() {
            *v *= inv;
        }
    }
    x
}

/// K = −R̃⁻¹S̃ = −L⁻ᵀX by backward substitution on whole rows.
#[inline(always)]
fn feedback_gain<const NX: usize, const NU: usize>(
    l: &[[f64; NU]; NU],
    x: &[[f64; NX]; NU],
) -> [[f64; NX]; NU] {
    let mut kk = [[0.0; NX]; NU];
    for c in (0..NU).rev() {
        let mut row = x[c];
        for d in c + 1..NU {
            // (Lᵀ)_cd = L_dc; the rows d > c of K hold −(L⁻ᵀX)_d.
            axpy(&mut row, l[d][c], &kk[d]);
        }
        let inv = -1.0 / l[c][c];
        for v in row.iter_mut() {
            *v *= inv;
        }
        kk[c] = row;
    }
    kk
}

/// P ← W + AᵀY − XᵀX (Y = P·A, X = L⁻¹S̃), row by row: row i accumulates, in a local row,
/// Σ_l A_li·Y_l over the nonzero A_li (a decoupled model's A is block diagonal, so about half
/// of them are skipped) and −Σ_c X_ci·X_c; then P is made exactly symmetric.
#[inline(always)]
fn next_cost_to_go<const NX: usize, const NU: usize>(
    w: &[[f64; NX]; NX],
    a: &[[f64; NX]; NX],
    y: &[[f64; NX]; NX],
    x: &[[f64; NX]; NU],
) -> [[f64; NX]; NX] {
    let mut p = [[0.0; NX]; NX];
    for i in 0..NX {
        let mut acc = w[i];
        for l in 0..NX {
            if a[l][i] != 0.0 {
                axpy(&mut acc, a[l][i], &y[l]);
            }
        }
        for c in 0..NU {
            axpy(&mut acc, -x[c][i], &x[c]);
        }
        p[i] = acc;
    }
    for i in 0..NX {
        for j in 0..i {
            let v = 0.5 * (p[i][j] + p[j][i]);
            p[i][j] = v;
            p[j][i] = v;
        }
    }
    p
}
