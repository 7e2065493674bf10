//! The Newton system by a Riccati recursion over the stages: factorisation of the stage-wise
//! system and the solve for given linear terms.
//!
//! The factorisation is the classical (non-square-root) recursion of HPIPM's `d_ric_trf`
//! written as row operations: every product of a dense matrix (P, Y, X) runs along its
//! contiguous rows of length NX as an update `y ← y + α·x` of fixed length, which the compiler
//! unrolls and vectorises, accumulated in a local row that it keeps in registers. The sparse
//! factors A_k and B_k only ever supply the scalars α, from lists of their nonzeros found once
//! per solve ([`Sparsity`]): a zero of A_k or B_k costs nothing, and no test runs in an inner
//! loop. Per stage:
//!
//! - Z = AᵀP (row j of Z sums the rows of P where column j of A is nonzero), Y = Zᵀ = P·A;
//! - R̃ = R + BᵀPB and S̃ = S + BᵀY, with the barrier weights of the stage;
//! - the Cholesky factor L of R̃ and X = L⁻¹S̃ (the feedback K = −L⁻ᵀX is never formed: the
//!   solve applies L⁻ᵀ to vectors instead);
//! - P ← Q + AᵀY − XᵀX with the barrier weights, made exactly symmetric.
//!
//! The stage weights are never copied: the cost Hessians are read from the data and the
//! barrier weights added on top of them ([`super::rows::BarrierWeights`]).

use super::data::StageQp;
use super::ipm::Ipm;
use super::kernels::{axpy_in, cholesky_in, cholesky_small_in, dot_in, fused_in};
use super::vector_unit::dispatch;

/// The largest R̃_k factorised by [`cholesky_small_in`] (completely unrolled); larger ones by the
/// general factorisation, whose dot products vectorise.
const SMALL_FACTOR: usize = 8;

/// The nonzeros of every A_k and B_k by column, found once per solve: the recursion's products
/// with them visit only those.
#[derive(Clone)]
pub(crate) struct Sparsity<const NX: usize, const NU: usize, const N: usize> {
    /// Rows l with A_k[l][j] ≠ 0, for every stage k and column j: the first
    /// `a_count[k][j]` entries.
    a_rows: [[[u16; NX]; NX]; N],
    a_count: [[u16; NX]; N],
    /// Rows l with B_k[l][c] ≠ 0, for every stage k and column c.
    b_rows: [[[u16; NX]; NU]; N],
    b_count: [[u16; NU]; N],
}

impl<const NX: usize, const NU: usize, const N: usize> Sparsity<NX, NU, N> {
    const ROWS_FIT: () = assert!(NX <= u16::MAX as usize, "NX must fit a u16");

    /// Finds the nonzeros of the dynamics of `qp`.
    pub(crate) fn find<const NC: usize>(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        let () = Self::ROWS_FIT;
        for k in 0..N {
            self.a_count[k] = [0; NX];
            self.b_count[k] = [0; NU];
            for l in 0..NX {
                for j in 0..NX {
                    if qp.a[k][l][j] != 0.0 {
                        let c = &mut self.a_count[k][j];
                        self.a_rows[k][j][usize::from(*c)] = l as u16;
                        *c += 1;
                    }
                }
                for j in 0..NU {
                    if qp.b[k][l][j] != 0.0 {
                        let c = &mut self.b_count[k][j];
                        self.b_rows[k][j][usize::from(*c)] = l as u16;
                        *c += 1;
                    }
                }
            }
        }
    }

    /// The rows where column `j` of A_k is nonzero.
    #[inline(always)]
    fn a_column(&self, k: usize, j: usize) -> &[u16] {
        &self.a_rows[k][j][..usize::from(self.a_count[k][j])]
    }

    /// The rows where column `c` of B_k is nonzero.
    #[inline(always)]
    fn b_column(&self, k: usize, c: usize) -> &[u16] {
        &self.b_rows[k][c][..usize::from(self.b_count[k][c])]
    }

    /// `init` plus row `j` of MᵀV = Σ_l M_lj·V_l over the nonzeros of column j of M (M = A_k
    /// or B_k, given by `column`), accumulated in a local row.
    #[inline(always)]
    fn column_times<const FMA: bool, const M: usize>(
        column: &[u16],
        m: &[[f64; M]; NX],
        j: usize,
        v: &[[f64; NX]; NX],
        init: [f64; NX],
    ) -> [f64; NX] {
        let mut acc = init;
        for &l in column {
            let l = usize::from(l);
            axpy_in::<FMA, _>(&mut acc, m[l][j], &v[l]);
        }
        acc
    }
}

/// The products of one stage of the factorisation: Y = P·A, BᵀP, the reduced blocks R̃ and S̃
/// (then their factor L and X = L⁻¹S̃).
struct StageProducts<const NX: usize, const NU: usize> {
    y: [[f64; NX]; NX],
    btp: [[f64; NX]; NU],
    re: [[f64; NU]; NU],
    se: [[f64; NX]; NU],
}

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    dispatch! {
        /// Factorises the Newton system by the Riccati recursion over the stage weights W_k,
        /// from P_N = W_N: the Cholesky factor L_k of R̃_k and X_k = L_k⁻¹S̃_k of every stage
        /// into `ric_l`, `ric_x`. False if some R̃_k is not positive definite. Not inlined: it
        /// runs once per iteration, and on its own it profiles as itself; on AVX2 in its
        /// clone for it ([`super::vector_unit`]).
        #[inline(never)]
        pub(crate) fn riccati_factor / riccati_factor_avx2 => factor_recursion
            (&mut self, qp: &StageQp<NX, NU, NC, N>, reg: f64) -> bool
    }

    /// The recursion of [`Self::riccati_factor`], inlined into each of its clones.
    #[inline(always)]
    fn factor_recursion<const FMA: bool>(&mut self, qp: &StageQp<NX, NU, NC, N>, reg: f64) -> bool {
        let mut p = qp.qnn;
        self.add_state_weights(qp, N, &mut p);
        let mut w = StageProducts {
            y: [[0.0; NX]; NX],
            btp: [[0.0; NX]; NU],
            re: [[0.0; NU]; NU],
            se: [[0.0; NX]; NU],
        };
        for k in (0..N).rev() {
            self.stage_products::<FMA>(qp, k, &p, reg, &mut w);
            // Cholesky of R̃ (NU × NU); a pivot at the floor means R̃ is not positive definite.
            let mut inv = [0.0; NU];
            let factored = if NU <= SMALL_FACTOR {
                cholesky_small_in::<FMA, NU>(&mut w.re, &mut inv)
            } else {
                let factored = cholesky_in::<FMA, NU>(&mut w.re, &mut [0.0; NU]);
                inv = core::array::from_fn(|c| 1.0 / w.re[c][c]);
                factored
            };
            if factored != Some(false) {
                return false;
            }
            forward_rows::<FMA, NX, NU>(&w.re, &inv, &mut w.se);
            self.ric_x[k] = w.se;
            self.ric_l[k] = w.re;
            self.ric_l_inv[k] = inv;
            if k == 0 {
                break;
            }
            self.next_cost_to_go::<FMA>(qp, k, &w.y, &w.se, &mut p);
        }
        true
    }

    /// Y = P·A (through Z = AᵀP, whose rows are sums of rows of P), BᵀP, R̃ = R + BᵀPB + reg·I
    /// and S̃ = S + BᵀY with stage k's barrier weights, for P = P_{k+1}.
    #[inline(always)]
    fn stage_products<const FMA: bool>(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        p: &[[f64; NX]; NX],
        reg: f64,
        w: &mut StageProducts<NX, NU>,
    ) {
        let (sp, a, b) = (&self.sparsity, &qp.a[k], &qp.b[k]);
        for j in 0..NX {
            let z = Sparsity::<NX, NU, N>::column_times::<FMA, NX>(
                sp.a_column(k, j),
                a,
                j,
                p,
                [0.0; NX],
            );
            for i in 0..NX {
                w.y[i][j] = z[i];
            }
        }
        for c in 0..NU {
            let column = sp.b_column(k, c);
            w.btp[c] = Sparsity::<NX, NU, N>::column_times::<FMA, NU>(column, b, c, p, [0.0; NX]);
            w.se[c] =
                Sparsity::<NX, NU, N>::column_times::<FMA, NU>(column, b, c, &w.y, qp.qux[k][c]);
        }
        // R̃_cd = R_cd + Σ_l (BᵀP)_cl·B_ld over the nonzeros of column d of B, the lower
        // triangle, mirrored.
        w.re = qp.quu[k];
        for d in 0..NU {
            for &l in sp.b_column(k, d) {
                let l = usize::from(l);
                let bld = b[l][d];
                for c in d..NU {
                    w.re[c][d] = fused_in::<FMA>(w.btp[c][l], bld, w.re[c][d]);
                }
            }
            w.re[d][d] += reg;
        }
        for c in 0..NU {
            for d in 0..c {
                w.re[d][c] = w.re[c][d];
            }
        }
        self.add_input_weights(qp, k, &mut w.re, &mut w.se);
    }

    /// P ← Q_k + AᵀY − XᵀX (Y = P·A, X = L⁻¹S̃) with stage k's barrier weights, row by row
    /// (row i sums the rows of Y where column i of A is nonzero), then made exactly symmetric.
    /// Only the lower triangle is computed, by rows of fixed width: row i takes the first
    /// 4·(⌊i/4⌋ + 1) columns ([`cost_to_go_row`]), so the first rows cost a fraction of a full
    /// row; the upper triangle is mirrored from it.
    #[inline(always)]
    fn next_cost_to_go<const FMA: bool>(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        y: &[[f64; NX]; NX],
        x: &[[f64; NX]; NU],
        p: &mut [[f64; NX]; NX],
    ) {
        let (sp, a, q) = (&self.sparsity, &qp.a[k], &qp.qxx[k]);
        for i in 0..NX {
            let column = sp.a_column(k, i);
            let row = &mut p[i];
            let done = match i / 4 {
                0 => cost_to_go_row::<FMA, NX, NU, 4>(column, a, i, y, x, q, row),
                1 => cost_to_go_row::<FMA, NX, NU, 8>(column, a, i, y, x, q, row),
                2 => cost_to_go_row::<FMA, NX, NU, 12>(column, a, i, y, x, q, row),
                3 => cost_to_go_row::<FMA, NX, NU, 16>(column, a, i, y, x, q, row),
                _ => false,
            };
            if !done {
                cost_to_go_row::<FMA, NX, NU, NX>(column, a, i, y, x, q, row);
            }
        }
        self.add_state_weights(qp, k, p);
        // Mirror the lower triangle: P is exactly symmetric, and the columns a row left out
        // are filled.
        for i in 0..NX {
            for j in 0..i {
                p[j][i] = p[i][j];
            }
        }
    }

    dispatch! {
        /// Solves the factorised Newton system for the stage-wise linear terms (gx, gu, gn):
        /// the input steps minimising Σ ½ΔᵀW_kΔ + gᵀΔ along Δx_{k+1} = A_kΔx_k + B_kΔu_k,
        /// Δx_0 = 0, into `self.du`, and the state steps its forward pass produces on the way
        /// (Δx_1 … Δx_N) into `self.dx`.
        ///
        /// With K = −L⁻ᵀX: the backward pass keeps h_k = L⁻¹s̃_k (s̃ = g_u + Bᵀp) and updates
        /// p ← g_x + Aᵀp + Kᵀs̃ = g_x + Aᵀp − Xᵀh; the forward pass takes
        /// Δu = −R̃⁻¹s̃ + KΔx = −L⁻ᵀ(h + XΔx).
        /// On AVX2 in its clone for it ([`super::vector_unit`]).
        pub(crate) fn riccati_solve / riccati_solve_avx2 => solve_recursion
            (&mut self, qp: &StageQp<NX, NU, NC, N>, gx: &[[f64; NX]; N], gu: &[[f64; NU]; N], gn: &[f64; NX])
    }

    /// The two passes of [`Self::riccati_solve`], inlined into each of its clones.
    #[inline(always)]
    fn solve_recursion<const FMA: bool>(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        gx: &[[f64; NX]; N],
        gu: &[[f64; NU]; N],
        gn: &[f64; NX],
    ) {
        let mut pv = *gn;
        let mut h = [[0.0; NU]; N];
        for k in (0..N).rev() {
            // s̃ = g_u + Bᵀp, by the rows of Bᵀ, then h = L⁻¹s̃.
            let mut hk = gu[k];
            for c in 0..NU {
                hk[c] += dot_in::<FMA, _>(&self.bt[k][c], &pv);
            }
            forward_solve(&self.ric_l[k], &self.ric_l_inv[k], &mut hk);
            h[k] = hk;
            if k > 0 {
                // p ← g_x + Aᵀp − Xᵀh, as sums of the rows of A and X.
                let mut next = gx[k];
                for l in 0..NX {
                    axpy_in::<FMA, _>(&mut next, pv[l], &qp.a[k][l]);
                }
                for c in 0..NU {
                    axpy_in::<FMA, _>(&mut next, -hk[c], &self.ric_x[k][c]);
                }
                pv = next;
            }
        }
        let mut x = [0.0; NX];
        for k in 0..N {
            let mut u = h[k];
            for c in 0..NU {
                u[c] += dot_in::<FMA, _>(&self.ric_x[k][c], &x);
            }
            backward_solve_negated(&self.ric_l[k], &self.ric_l_inv[k], &mut u);
            self.du[k] = u;
            // x ← A·x + B·u, as sums of the rows of Aᵀ and Bᵀ.
            let mut next = [0.0; NX];
            for j in 0..NX {
                axpy_in::<FMA, _>(&mut next, x[j], &self.at[k][j]);
            }
            for c in 0..NU {
                axpy_in::<FMA, _>(&mut next, u[c], &self.bt[k][c]);
            }
            self.dx[k] = next;
            x = next;
        }
    }
}

/// z ← L⁻¹z by forward substitution (L lower triangular, NU × NU, `inv` the reciprocals of
/// its diagonal).
#[inline(always)]
fn forward_solve<const NU: usize>(l: &[[f64; NU]; NU], inv: &[f64; NU], z: &mut [f64; NU]) {
    for i in 0..NU {
        let mut v = z[i];
        for j in 0..i {
            v -= l[i][j] * z[j];
        }
        z[i] = v * inv[i];
    }
}

/// z ← −L⁻ᵀz by backward substitution (L lower triangular, NU × NU, `inv` the reciprocals of
/// its diagonal).
#[inline(always)]
fn backward_solve_negated<const NU: usize>(
    l: &[[f64; NU]; NU],
    inv: &[f64; NU],
    z: &mut [f64; NU],
) {
    for i in (0..NU).rev() {
        let mut v = z[i];
        for j in i + 1..NU {
            // (Lᵀ)_ij = L_ji; the entries j > i already hold −(L⁻ᵀz)_j.
            v += l[j][i] * z[j];
        }
        z[i] = -v * inv[i];
    }
}

/// The first `W` columns of row i of Q + AᵀY − XᵀX into `row` (the rest untouched): a local
/// row of fixed width that the compiler keeps in registers, summed from the rows of Y where
/// column i of A is nonzero (`column`) and the rows of X. False (and nothing written) if the
/// rows are shorter than `W`, for the caller to take full rows instead.
#[inline(always)]
fn cost_to_go_row<const FMA: bool, const NX: usize, const NU: usize, const W: usize>(
    column: &[u16],
    a: &[[f64; NX]; NX],
    i: usize,
    y: &[[f64; NX]; NX],
    x: &[[f64; NX]; NU],
    q: &[[f64; NX]; NX],
    row: &mut [f64; NX],
) -> bool {
    let Some(&init) = q[i].first_chunk::<W>() else {
        return false;
    };
    let mut acc = init;
    for &l in column {
        let l = usize::from(l);
        if let Some(yl) = y[l].first_chunk::<W>() {
            axpy_in::<FMA, _>(&mut acc, a[l][i], yl);
        }
    }
    for xc in x {
        if let Some(head) = xc.first_chunk::<W>() {
            axpy_in::<FMA, _>(&mut acc, -xc[i], head);
        }
    }
    if let Some(out) = row.first_chunk_mut::<W>() {
        *out = acc;
    }
    true
}

/// X = L⁻¹S̃ in place by forward substitution on whole rows (L lower triangular, NU × NU, `inv`
/// the reciprocals of its diagonal).
#[inline(always)]
fn forward_rows<const FMA: bool, const NX: usize, const NU: usize>(
    l: &[[f64; NU]; NU],
    inv: &[f64; NU],
    x: &mut [[f64; NX]; NU],
) {
    for c in 0..NU {
        for d in 0..c {
            let (done, rest) = x.split_at_mut(c);
            axpy_in::<FMA, _>(&mut rest[0], -l[c][d], &done[d]);
        }
        for v in x[c].iter_mut() {
            *v *= inv[c];
        }
    }
}
