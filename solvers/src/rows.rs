//! The constraint rows: their values at a point, simple bounds recognised, and their
//! coefficients added into stage-wise gradients.

use super::data::StageQp;
use super::ipm::Ipm;
use super::iterate::Side;
use super::kernels::{axpy, dot, larger};
use super::newton::effective_weight;

/// `Side::unit` of a row that is not a simple bound.
pub(crate) const GENERAL: usize = usize::MAX;

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    /// Row `r` of stage `k` (k = N: terminal) at states `x` (x_1 … x_N) and inputs `u`, with
    /// x_0 given.
    #[inline]
    pub(crate) fn row_at(
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        r: usize,
        x0: &[f64; NX],
        x: &[[f64; NX]; N],
        u: &[[f64; NU]; N],
    ) -> f64 {
        if k == N {
            return dot(&qp.cxn[r], &x[N - 1]);
        }
        let xk = if k == 0 { x0 } else { &x[k - 1] };
        dot(&qp.cx[k][r], xk) + dot(&qp.cu[k][r], &u[k])
    }

    /// The index of the only coefficient of row (k, r) if it is 1 (a simple bound), else
    /// `GENERAL` ([`Self::row_shape`]).
    #[inline]
    pub(crate) fn unit_of(qp: &StageQp<NX, NU, NC, N>, k: usize, r: usize) -> usize {
        Self::row_shape(qp, k, r).0
    }

    /// The variable of row (k, r) (see [`Self::unit_of`]) and its largest coefficient in
    /// magnitude, in one scan of its coefficients. Counts the nonzero coefficients and keeps
    /// the index of a 1 without a branch per coefficient: with exactly one nonzero, that index
    /// is the simple bound's variable. A NaN coefficient counts as nonzero and is skipped by
    /// the largest ([`larger`]).
    #[inline]
    pub(crate) fn row_shape(qp: &StageQp<NX, NU, NC, N>, k: usize, r: usize) -> (usize, f64) {
        let (mut found, mut count, mut scale) = (GENERAL, 0usize, 0.0f64);
        let mut look = |coefficients: &[f64], first: usize| {
            for (i, &c) in coefficients.iter().enumerate() {
                count += usize::from(c != 0.0);
                scale = larger(scale, c.abs());
                if c == 1.0 {
                    found = first + i;
                }
            }
        };
        if k == N {
            look(&qp.cxn[r], 0);
        } else {
            look(&qp.cx[k][r], 0);
            look(&qp.cu[k][r], NX);
        }
        (if count == 1 { found } else { GENERAL }, scale)
    }

    /// Projects inputs `u` onto the QP's hard simple input bounds: every hard row of a stage
    /// k < N whose only coefficient is a 1 on an input (`lo ≤ u_k[i] ≤ hi`) clips that input.
    /// A solve starts from the projection of its guess and returns the projection of its last
    /// iterate, so that every input a solution holds satisfies these bounds exactly, whatever
    /// the status (rows on several inputs, or on states, are not projected).
    pub fn project_inputs(qp: &StageQp<NX, NU, NC, N>, u: &mut [[f64; NU]; N]) {
        for k in 0..N {
            for r in 0..NC {
                let (lo, hi) = qp.bounds[k][r];
                if qp.soft[k][r] != (0.0, 0.0) || !(lo.is_finite() || hi.is_finite()) {
                    continue;
                }
                // Rows on states are not projected: most rows are, and this skips them at
                // their first state coefficient.
                if qp.cx[k][r].iter().any(|c| *c != 0.0) {
                    continue;
                }
                let unit = Self::unit_of(qp, k, r);
                if unit == GENERAL || unit < NX {
                    continue;
                }
                let v = &mut u[k][unit - NX];
                // Not `clamp`: it panics on lo > hi (infeasible bounds), and a NaN stays NaN.
                if *v > hi {
                    *v = hi;
                }
                if *v < lo {
                    *v = lo;
                }
            }
        }
    }

    /// The value of side `s`'s row at states `x` (x_1 … x_N) and inputs `u`, x_0 given; a
    /// simple bound reads its variable.
    #[inline(always)]
    pub(crate) fn side_value(
        qp: &StageQp<NX, NU, NC, N>,
        s: &Side,
        x0: &[f64; NX],
        x: &[[f64; NX]; N],
        u: &[[f64; NU]; N],
    ) -> f64 {
        if s.unit == GENERAL {
            return Self::row_at(qp, s.k, s.r, x0, x, u);
        }
        if s.unit < NX {
            if s.k == 0 {
                x0[s.unit]
            } else {
                x[s.k - 1][s.unit]
            }
        } else {
            u[s.k][s.unit - NX]
        }
    }

    /// Adds `w` times side `s`'s row coefficients to the stage gradients.
    #[inline(always)]
    pub(crate) fn add_side(
        qp: &StageQp<NX, NU, NC, N>,
        s: &Side,
        w: f64,
        gx: &mut [[f64; NX]; N],
        gu: &mut [[f64; NU]; N],
        gn: &mut [f64; NX],
    ) {
        match s.unit {
            GENERAL => Self::add_row(qp, s.k, s.r, w, gx, gu, gn),
            i if i < NX && s.k == N => gn[i] += w,
            i if i < NX => gx[s.k][i] += w,
            i => gu[s.k][i - NX] += w,
        }
    }

    /// Adds `w` times side `s`'s row coefficients to the stage gradients (as
    /// [`Self::add_side`]) and, for a simple bound, its barrier weight `d` to the diagonal
    /// increment of its variable (a general row's weight enters the stage weights as a
    /// rank-one term instead, from the side itself).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn add_side_and_weight(
        qp: &StageQp<NX, NU, NC, N>,
        s: &Side,
        w: f64,
        d: f64,
        gx: &mut [[f64; NX]; N],
        gu: &mut [[f64; NU]; N],
        gn: &mut [f64; NX],
        barrier: &mut BarrierWeights<NX, NU, N, MS>,
    ) {
        let k = s.k;
        match s.unit {
            GENERAL => Self::add_row(qp, k, s.r, w, gx, gu, gn),
            i if i < NX && k == N => {
                gn[i] += w;
                barrier.dn[i] += d;
            }
            i if i < NX => {
                gx[k][i] += w;
                barrier.dx[k][i] += d;
            }
            i => {
                gu[k][i - NX] += w;
                barrier.du[k][i - NX] += d;
            }
        }
    }

    /// Adds `w` times row (k, r)'s coefficients to the stage gradients gx/gu (or gn).
    #[inline]
    fn add_row(
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        r: usize,
        w: f64,
        gx: &mut [[f64; NX]; N],
        gu: &mut [[f64; NU]; N],
        gn: &mut [f64; NX],
    ) {
        if k == N {
            for j in 0..NX {
                gn[j] += w * qp.cxn[r][j];
            }
        } else {
            for j in 0..NX {
                gx[k][j] += w * qp.cx[k][r][j];
            }
            for j in 0..NU {
                gu[k][j] += w * qp.cu[k][r][j];
            }
        }
    }
}

/// The barrier weights of the rows at the iterate, kept as increments on the cost Hessians of
/// the data instead of copies of them: the simple bounds (most rows) add to the diagonal, and
/// every other row adds a rank-one term d·ccᵀ, applied where its stage is processed from the
/// list of its sides (grouped by stage once per solve). The stage weight W_k is
/// `[[Q_k, S_kᵀ], [S_k, R_k]] + diag(dx_k, du_k) + Σ d·ccᵀ` over stage k's general sides.
#[derive(Clone)]
pub(crate) struct BarrierWeights<const NX: usize, const NU: usize, const N: usize, const MS: usize>
{
    /// Diagonal increments on the states of stages 0 … N−1.
    pub(crate) dx: [[f64; NX]; N],
    /// Diagonal increments on the inputs.
    pub(crate) du: [[f64; NU]; N],
    /// Diagonal increments on the terminal states.
    pub(crate) dn: [f64; NX],
    /// Indices (into the sides) of the sides of general rows, by stage: stage k's are
    /// `general[from[k]..]` up to the next stage's start, the terminal ones from `terminal`
    /// to `count`.
    pub(crate) general: [usize; MS],
    pub(crate) from: [usize; N],
    pub(crate) terminal: usize,
    pub(crate) count: usize,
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
    /// Groups the sides of general rows by stage (a counting sort, once per solve), for the
    /// rank-one terms of the stage weights.
    pub(crate) fn group_general_sides(&mut self) {
        let w = &mut self.barrier;
        let mut per_stage = [0usize; N];
        let mut terminal = 0;
        for s in self.sides[..self.count]
            .iter()
            .filter(|s| s.unit == GENERAL)
        {
            match per_stage.get_mut(s.k) {
                Some(c) => *c += 1,
                None => terminal += 1,
            }
        }
        let mut next = 0;
        for k in 0..N {
            w.from[k] = next;
            next += per_stage[k];
        }
        w.terminal = next;
        w.count = next + terminal;
        let mut at = w.from;
        let mut at_terminal = w.terminal;
        for (i, s) in self.sides[..self.count].iter().enumerate() {
            if s.unit != GENERAL {
                continue;
            }
            let slot = match at.get_mut(s.k) {
                Some(slot) => slot,
                None => &mut at_terminal,
            };
            w.general[*slot] = i;
            *slot += 1;
        }
    }

    /// The general sides of stage `k` (k = N: the terminal rows).
    #[inline(always)]
    pub(crate) fn general_sides(&self, k: usize) -> &[usize] {
        let w = &self.barrier;
        let (lo, hi) = if k >= N {
            (w.terminal, w.count)
        } else if k + 1 < N {
            (w.from[k], w.from[k + 1])
        } else {
            (w.from[k], w.terminal)
        };
        &w.general[lo..hi]
    }

    /// Side `i` of a general row and its effective barrier weight, for its rank-one term.
    #[inline(always)]
    fn general_weight(&self, i: usize) -> (&Side, f64) {
        let s = &self.sides[i];
        (s, effective_weight(s, &self.soft[i]))
    }

    /// Adds the input blocks of stage k's general rows, Σ d·cu·cuᵀ and Σ d·cu·cxᵀ, and the
    /// diagonal increments on the inputs to `re` (NU × NU) and `se` (NU × NX).
    #[inline]
    pub(crate) fn add_input_weights(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        re: &mut [[f64; NU]; NU],
        se: &mut [[f64; NX]; NU],
    ) {
        for c in 0..NU {
            re[c][c] += self.barrier.du[k][c];
        }
        for &i in self.general_sides(k) {
            let (s, d) = self.general_weight(i);
            let (cx, cu) = (&qp.cx[k][s.r], &qp.cu[k][s.r]);
            for a in 0..NU {
                if cu[a] == 0.0 {
                    continue;
                }
                let w = d * cu[a];
                axpy(&mut se[a], w, cx);
                axpy(&mut re[a], w, cu);
            }
        }
    }

    /// Adds the state block of stage k's rows (k = N: the terminal rows), the diagonal
    /// increments and Σ d·cx·cxᵀ, to `p` (NX × NX). Inlined: the Riccati factorisation calls
    /// it at every stage, in its AVX2 clone.
    #[inline(always)]
    pub(crate) fn add_state_weights(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        p: &mut [[f64; NX]; NX],
    ) {
        let diagonal = if k < N {
            &self.barrier.dx[k]
        } else {
            &self.barrier.dn
        };
        for i in 0..NX {
            p[i][i] += diagonal[i];
        }
        for &i in self.general_sides(k) {
            let (s, d) = self.general_weight(i);
            let cx = if k < N { &qp.cx[k][s.r] } else { &qp.cxn[s.r] };
            for a in 0..NX {
                if cx[a] != 0.0 {
                    axpy(&mut p[a], d * cx[a], cx);
                }
            }
        }
    }

    /// W_k·(x, u) for stage k < N: the cost Hessian blocks of the data, the diagonal increments
    /// and the general rows' rank-one terms; returns the state and input parts.
    #[inline]
    pub(crate) fn weight_times(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        x: &[f64; NX],
        u: &[f64; NU],
    ) -> ([f64; NX], [f64; NU]) {
        // The zero rows of Q_k and S_k skipped ([`super::residuals::CostRows`]).
        let diagonal = core::array::from_fn(|i| self.barrier.dx[k][i] * x[i]);
        let (mut gx, sx) = self
            .cost_rows
            .hessian_times::<false, NC>(qp, k, diagonal, x, u);
        let mut gu = [0.0; NU];
        for c in 0..NU {
            gu[c] = sx[c] + dot(&qp.quu[k][c], u) + self.barrier.du[k][c] * u[c];
        }
        for &i in self.general_sides(k) {
            let (s, d) = self.general_weight(i);
            let (cx, cu) = (&qp.cx[k][s.r], &qp.cu[k][s.r]);
            let v = d * (dot(cx, x) + dot(cu, u));
            axpy(&mut gx, v, cx);
            axpy(&mut gu, v, cu);
        }
        (gx, gu)
    }

    /// W_N·x for the terminal stage.
    #[inline]
    pub(crate) fn terminal_weight_times(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        x: &[f64; NX],
    ) -> [f64; NX] {
        let mut g = [0.0; NX];
        for i in 0..NX {
            g[i] = dot(&qp.qnn[i], x) + self.barrier.dn[i] * x[i];
        }
        for &i in self.general_sides(N) {
            let (s, d) = self.general_weight(i);
            let cx = &qp.cxn[s.r];
            axpy(&mut g, d * dot(cx, x), cx);
        }
        g
    }
}
