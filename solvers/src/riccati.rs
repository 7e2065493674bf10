//! The Newton system by a Riccati recursion over the stages: factorisation of the stage-wise
//! system and the solve for given linear terms.
//!
//! The factorisation is the classical (non-square-root) recursion of HPIPM's `d_ric_trf`
//! written as row operations: every product of a dense matrix (P, Y, X) runs along its
//! contiguous rows of length NX as an update `y ← y + α·x` of fixed length, which the compiler
//! unrolls and vectorises, accumulated in a local row that it keeps in registers. The sparse
//! factors A_k and B_k only ever supply the scalars α, from lists of their nonzeros found once
//! per solve ([`Sparsity`]): a zero of A_k or B_k costs nothing, and no test runs in an inner
//! loop. (Flat code emitted over the step's structural nonzeros instead of the lists was
//! tried: 18 % fewer instructions, but 2.6 times the code, and 5 % slower on the flagship's
//! replay, likely held back by instruction fetch. Judge a change here by wall-clock time,
//! not instruction counts.) Per stage:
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
use super::kernels::{axpy_in, cholesky_in, cholesky_small_in, fused_in};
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

    /// Finds the nonzeros of `qp`'s A_k and B_k.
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

    /// `acc += Σ_l a[l][j]·v[l]` (the first `W` entries of each row `v[l]`, `W ≤ NX`) over
    /// the nonzeros of column `j` of `a` = A_k: row j of AᵀV.
    #[inline(always)]
    fn a_column_times<const FMA: bool, const W: usize>(
        &self,
        k: usize,
        j: usize,
        a: &[[f64; NX]; NX],
        v: &[[f64; NX]; NX],
        acc: &mut [f64; W],
    ) {
        for &l in self.a_column(k, j) {
            let l = usize::from(l);
            column_term::<FMA, NX, W>(acc, a[l][j], &v[l]);
        }
    }

    /// `acc += Σ_l b[l][c]·v[l]` over the nonzeros of column `c` of `b` = B_k: row c of BᵀV.
    #[inline(always)]
    fn b_column_times<const FMA: bool>(
        &self,
        k: usize,
        c: usize,
        b: &[[f64; NU]; NX],
        v: &[[f64; NX]; NX],
        acc: &mut [f64; NX],
    ) {
        for &l in self.b_column(k, c) {
            let l = usize::from(l);
            axpy_in::<FMA, _>(acc, b[l][c], &v[l]);
        }
    }

    /// `init + Σ_l row[l]·b[l][d]` over the nonzeros of column `d` of `b` = B_k, summed in
    /// the order of the rows.
    #[inline(always)]
    fn b_column_dot<const FMA: bool>(
        &self,
        k: usize,
        d: usize,
        b: &[[f64; NU]; NX],
        row: &[f64; NX],
        init: f64,
    ) -> f64 {
        let mut s = init;
        for &l in self.b_column(k, d) {
            let l = usize::from(l);
            s = fused_in::<FMA>(row[l], b[l][d], s);
        }
        s
    }
}

/// `acc += alpha·v[..W]`: one term of a column product.
#[inline(always)]
fn column_term<const FMA: bool, const NX: usize, const W: usize>(
    acc: &mut [f64; W],
    alpha: f64,
    v: &[f64; NX],
) {
    if let Some(head) = v.first_chunk::<W>() {
        axpy_in::<FMA, W>(acc, alpha, head);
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
            for (i, row) in self.ric_xt[k].iter_mut().enumerate() {
                *row = core::array::from_fn(|c| w.se[c][i]);
            }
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
        let (sparsity, a, b) = (&self.sparsity, &qp.a[k], &qp.b[k]);
        for j in 0..NX {
            let mut z = [0.0; NX];
            sparsity.a_column_times::<FMA, NX>(k, j, a, p, &mut z);
            for i in 0..NX {
                w.y[i][j] = z[i];
            }
        }
        for c in 0..NU {
            let mut btp = [0.0; NX];
            sparsity.b_column_times::<FMA>(k, c, b, p, &mut btp);
            w.btp[c] = btp;
            let mut se = qp.qux[k][c];
            sparsity.b_column_times::<FMA>(k, c, b, &w.y, &mut se);
            w.se[c] = se;
        }
        // R̃_cd = R_cd + Σ_l (BᵀP)_cl·B_ld over the nonzeros of column d of B, the lower
        // triangle, mirrored.
        w.re = qp.quu[k];
        for d in 0..NU {
            for c in d..NU {
                w.re[c][d] = sparsity.b_column_dot::<FMA>(k, d, b, &w.btp[c], w.re[c][d]);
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
        let (sparsity, a, q) = (&self.sparsity, &qp.a[k], &qp.qxx[k]);
        // Rows 4b … 4b + 3 take the first 4(b + 1) columns, each group of rows a loop of its
        // own (in one loop the compiler merges the groups' stores and splits their last
        // vector into single lanes); rows past 16, or past a row shorter than its group's
        // width, take full rows.
        let mut from = cost_to_go_rows::<FMA, NX, NU, 4, N>(sparsity, k, a, 0, y, x, q, p);
        from = cost_to_go_rows::<FMA, NX, NU, 8, N>(sparsity, k, a, from, y, x, q, p);
        from = cost_to_go_rows::<FMA, NX, NU, 12, N>(sparsity, k, a, from, y, x, q, p);
        from = cost_to_go_rows::<FMA, NX, NU, 16, N>(sparsity, k, a, from, y, x, q, p);
        for i in from..NX {
            cost_to_go_row::<FMA, NX, NU, NX, N>(sparsity, k, a, i, y, x, q, &mut p[i]);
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
            // s̃ = g_u + Bᵀp as a sum of the rows of B (NU wide: as dot products of the rows of
            // Bᵀ, the compiler ran them across the inputs, one lane at a time), then h = L⁻¹s̃.
            let mut hk = gu[k];
            for l in 0..NX {
                axpy_in::<FMA, _>(&mut hk, pv[l], &qp.b[k][l]);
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
            // u = h + X·Δx as a sum of the rows of Xᵀ.
            let mut u = h[k];
            for i in 0..NX {
                axpy_in::<FMA, _>(&mut u, x[i], &self.ric_xt[k][i]);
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

/// Rows `from` … `W − 1` of Q + AᵀY − XᵀX, their first `W` columns, into `p`
/// ([`cost_to_go_row`]), if `from` is below `W` and the rows are as long: returns the row
/// after the last one written (`from` if none was).
#[inline(always)]
fn cost_to_go_rows<
    const FMA: bool,
    const NX: usize,
    const NU: usize,
    const W: usize,
    const N: usize,
>(
    sparsity: &Sparsity<NX, NU, N>,
    k: usize,
    a: &[[f64; NX]; NX],
    from: usize,
    y: &[[f64; NX]; NX],
    x: &[[f64; NX]; NU],
    q: &[[f64; NX]; NX],
    p: &mut [[f64; NX]; NX],
) -> usize {
    if W > NX {
        return from;
    }
    for i in from..W {
        cost_to_go_row::<FMA, NX, NU, W, N>(sparsity, k, a, i, y, x, q, &mut p[i]);
    }
    W.max(from)
}

/// The first `W` columns of row i of Q + AᵀY − XᵀX into `row` (the rest untouched): a local
/// row of fixed width that the compiler keeps in registers, summed from the rows of Y where
/// column i of A_k is nonzero (`sparsity`) and the rows of X. Nothing is written if the rows
/// are shorter than `W` ([`cost_to_go_rows`] takes `W ≤ NX` only).
#[inline(always)]
fn cost_to_go_row<
    const FMA: bool,
    const NX: usize,
    const NU: usize,
    const W: usize,
    const N: usize,
>(
    sparsity: &Sparsity<NX, NU, N>,
    k: usize,
    a: &[[f64; NX]; NX],
    i: usize,
    y: &[[f64; NX]; NX],
    x: &[[f64; NX]; NU],
    q: &[[f64; NX]; NX],
    row: &mut [f64; NX],
) {
    let Some(&init) = q[i].first_chunk::<W>() else {
        return;
    };
    let mut acc = init;
    sparsity.a_column_times::<FMA, W>(k, i, a, y, &mut acc);
    for xc in x {
        column_term::<FMA, NX, W>(&mut acc, -xc[i], xc);
    }
    if let Some(out) = row.first_chunk_mut::<W>() {
        *out = acc;
    }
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
