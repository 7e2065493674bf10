//! The constraints of the dual active-set method: one per finite side of every row (two for a
//! soft side, its L1 and its L2 part), their values at a point, and their condensed row vectors.
//!
//! A side is g = σ·(row − bound) ≤ 0 (σ = −1 for a lower bound, +1 for an upper one). A hard
//! side is one constraint g ≤ 0 with multiplier λ ≥ 0. A soft side priced l1·s + l2·s² at its
//! violation s = max(0, g) is, exactly, two constraints on the same row: its L1 part g ≤ 0 with
//! a bounded multiplier 0 ≤ λ ≤ l1 (l1·max(0, g) = max over such λ of λ·g), and its L2 part
//! g − σ₂ ≤ 0 with a free slack σ₂ priced l2·σ₂² (l2·max(0, g)² = min over σ₂ ≥ g of l2·σ₂²),
//! whose elimination leaves the constraint g − λ/(2·l2) ≤ 0: a regularisation `reg` = 1/(2·l2)
//! on its diagonal of the dual matrix.

use super::active_set::ActiveSet;
use super::data::{StageQp, adjoint};
use super::kernels::dot;

/// Where a constraint is in the dual active-set method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum State {
    /// λ = 0: not held.
    #[default]
    Inactive = 0,
    /// In the working set: held at equality, λ free.
    Working,
    /// λ at its upper bound l1 (an L1 part only): priced, and allowed to be violated.
    Saturated,
}

/// One side of one row: stage (N for the terminal rows), row, and which bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowSide {
    /// Stage k (N: the terminal rows).
    pub stage: usize,
    /// Row r of the stage.
    pub row: usize,
    /// True for the upper bound, false for the lower.
    pub upper: bool,
}

/// One constraint σ·(row − bound) − reg·λ ≤ 0 with 0 ≤ λ ≤ `ub`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Constraint {
    /// Stage (N for the terminal rows) and row.
    pub(crate) k: usize,
    pub(crate) r: usize,
    /// −1 for a lower bound, +1 for an upper bound.
    pub(crate) sign: f64,
    /// The bound.
    pub(crate) bound: f64,
    /// Upper bound of the multiplier: l1 for the L1 part of a soft side, else ∞.
    pub(crate) ub: f64,
    /// 1/(2·l2) for the L2 part of a soft side, else 0.
    pub(crate) reg: f64,
    /// Where it is.
    pub(crate) state: State,
    /// Its slot in the per-slot arrays of the hot start.
    pub(crate) slot: usize,
    /// g = σ·(row − bound) at the current primal z(λ), and at the saturated minimiser zs.
    pub(crate) value: f64,
    pub(crate) value_s: f64,
    /// Whether it is in the certificate of primal infeasibility.
    pub(crate) certificate: bool,
}

impl Constraint {
    /// Whether it is part of a soft side.
    #[inline]
    pub(crate) fn is_soft(&self) -> bool {
        self.ub.is_finite() || self.reg > 0.0
    }

    /// Its share of the objective at violation `s` ≥ 0: l1·s (L1 part) or l2·s² (L2 part).
    #[inline]
    pub(crate) fn penalty(&self, s: f64) -> f64 {
        if self.ub.is_finite() {
            self.ub * s
        } else if self.reg > 0.0 {
            s * s / (2.0 * self.reg)
        } else {
            0.0
        }
    }

    /// Where it is, for a caller.
    pub(crate) fn side(&self) -> RowSide {
        RowSide {
            stage: self.k,
            row: self.r,
            upper: self.sign > 0.0,
        }
    }

    /// g = σ·(row − bound) at states `x` (x_1 … x_N; x_0 from the data) and inputs `u`.
    #[inline]
    pub(crate) fn value_at<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        x: &[[f64; NX]; N],
        u: &[[f64; NU]; N],
    ) -> f64 {
        let row = if self.k == N {
            dot(&qp.cxn[self.r], &x[N - 1])
        } else {
            let xk = if self.k == 0 { &qp.x0 } else { &x[self.k - 1] };
            dot(&qp.cx[self.k][self.r], xk) + dot(&qp.cu[self.k][self.r], &u[self.k])
        };
        self.sign * (row - self.bound)
    }
}

/// Slot of part `part` (0: hard or L1, 1: L2) of side (stage k, row r, lower/upper) in
/// per-slot arrays of length 4·NC·(N + 1).
#[inline(always)]
pub(crate) fn slot<const NC: usize>(k: usize, r: usize, sign: f64, part: usize) -> usize {
    ((k * NC + r) * 2 + usize::from(sign > 0.0)) * 2 + part
}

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
    /// Collects the constraints of `qp`: every finite side of every row (leaving out rows of
    /// stage 0 that do not involve u_0: x_0 is given), one constraint per hard side and one per
    /// part of a soft side, all inactive.
    pub(crate) fn collect(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.count = 0;
        for k in 0..=N {
            for r in 0..NC {
                let ((lo, hi), (l1, l2)) = if k < N {
                    (qp.bounds[k][r], qp.soft[k][r])
                } else {
                    (qp.bounds_n[r], qp.soft_n[r])
                };
                if k == 0 && qp.cu[0][r].iter().all(|c| *c == 0.0) {
                    continue;
                }
                for (sign, bound) in [(-1.0, lo), (1.0, hi)] {
                    if bound.is_finite() {
                        self.push_side(k, r, sign, bound, l1, l2);
                    }
                }
            }
        }
    }

    /// The constraints of one finite side: one if hard, its L1 and L2 parts if soft.
    fn push_side(&mut self, k: usize, r: usize, sign: f64, bound: f64, l1: f64, l2: f64) {
        let soft = l1 > 0.0 || l2 > 0.0;
        let base = Constraint {
            k,
            r,
            sign,
            bound,
            ub: f64::INFINITY,
            ..Constraint::default()
        };
        let mut parts = [None, None];
        if !soft {
            parts[0] = Some(base);
        }
        if l1 > 0.0 {
            parts[0] = Some(Constraint { ub: l1, ..base });
        }
        if l2 > 0.0 {
            parts[1] = Some(Constraint {
                reg: 0.5 / l2,
                ..base
            });
        }
        for (part, c) in parts.into_iter().enumerate() {
            if let Some(c) = c
                && self.count < MC
            {
                self.rows[self.count] = Constraint {
                    slot: slot::<NC>(k, r, sign, part),
                    ..c
                };
                self.count += 1;
            }
        }
    }

    /// The values g of every constraint at inputs `z` (flattened), into `value` (or `value_s`
    /// when `saturated`: z is then the saturated minimiser zs).
    pub(crate) fn values(&mut self, qp: &StageQp<NX, NU, NC, N>, z: &[f64; NZ], saturated: bool) {
        let mut u = [[0.0; NU]; N];
        for k in 0..N {
            u[k].copy_from_slice(&z[k * NU..(k + 1) * NU]);
        }
        let mut x = [[0.0; NX]; N];
        qp.simulate(&u, &mut x);
        for c in &mut self.rows[..self.count] {
            let g = c.value_at(qp, &x, &u);
            if saturated {
                c.value_s = g;
            } else {
                c.value = g;
            }
        }
    }

    /// The condensed row vector n = σ·∂row/∂z of constraint `j` (the adjoint recursion of its
    /// one stage's coefficients), into `out`.
    pub(crate) fn row_vector(&self, qp: &StageQp<NX, NU, NC, N>, j: usize, out: &mut [f64; NZ]) {
        let c = &self.rows[j];
        let mut gx = [[0.0; NX]; N];
        let mut gu = [[0.0; NU]; N];
        let mut gn = [0.0; NX];
        if c.k == N {
            for i in 0..NX {
                gn[i] = c.sign * qp.cxn[c.r][i];
            }
        } else {
            for i in 0..NX {
                gx[c.k][i] = c.sign * qp.cx[c.k][c.r][i];
            }
            for i in 0..NU {
                gu[c.k][i] = c.sign * qp.cu[c.k][c.r][i];
            }
        }
        let mut n = [[0.0; NU]; N];
        adjoint(qp, &gx, &gu, &gn, &mut n);
        out.copy_from_slice(n.as_flattened());
    }
}
