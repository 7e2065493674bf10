//! The constraint rows: their values at a point, simple bounds recognised, and their
//! coefficients added into stage-wise gradients.

use super::data::StageQp;
use super::ipm::Ipm;
use super::iterate::Side;
use super::kernels::dot;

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
    /// `GENERAL`.
    pub(crate) fn unit_of(qp: &StageQp<NX, NU, NC, N>, k: usize, r: usize) -> usize {
        let (mut found, mut count) = (GENERAL, 0);
        let mut look = |i: usize, c: f64| {
            if c != 0.0 {
                count += 1;
                found = if c == 1.0 { i } else { GENERAL };
            }
        };
        if k == N {
            for (i, c) in qp.cxn[r].iter().enumerate() {
                look(i, *c);
            }
        } else {
            for (i, c) in qp.cx[k][r].iter().enumerate() {
                look(i, *c);
            }
            for (i, c) in qp.cu[k][r].iter().enumerate() {
                look(NX + i, *c);
            }
        }
        if count == 1 { found } else { GENERAL }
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
