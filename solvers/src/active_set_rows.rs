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
use super::active_set_hessian::{Gradient, Response};
use super::data::StageQp;
use super::kernels::{dot, fused};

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
    /// Its row's index k·NC + r in the row values ([`ActiveSet::row_values`]).
    pub(crate) row: usize,
    /// The violation of g ≤ 0 that counts: the tolerance relative to the bound.
    pub(crate) tol: f64,
    /// Whether it is in the certificate of primal infeasibility.
    pub(crate) certificate: bool,
    /// The last start (by its count, `ActiveSet::starts`) that held it, other than as an
    /// anchor: a constraint that ends a solve working with an older stamp joined during the
    /// solve's iteration, or was held as an anchor ([`ActiveSet::keep_anchors`]).
    pub(crate) started: u32,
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

    /// g = σ·(row − bound) from the row values `rv` (at a point: [`ActiveSet::row_values`]).
    #[inline(always)]
    pub(crate) fn g<const MC: usize>(&self, rv: &[f64; MC]) -> f64 {
        self.sign * (rv[self.row] - self.bound)
    }

    /// nᵀy = σ·∂row/∂z·y for a trajectory `y` of the homogeneous dynamics (its response).
    #[inline]
    pub(crate) fn linear<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        y: &Response<NX, NU, N>,
    ) -> f64 {
        let row = if self.k == N {
            dot(&qp.cxn[self.r], &y.x[N - 1])
        } else if self.k == 0 {
            dot(&qp.cu[0][self.r], &y.u[0])
        } else {
            dot(&qp.cx[self.k][self.r], &y.x[self.k - 1])
                + dot(&qp.cu[self.k][self.r], &y.u[self.k])
        };
        self.sign * row
    }

    /// Its gradient n at its own stage: σ·∂row/∂x_k and σ·∂row/∂u_k (zero at the terminal
    /// stage, which has no input).
    #[inline]
    pub(crate) fn stage_gradient<
        const NX: usize,
        const NU: usize,
        const NC: usize,
        const N: usize,
    >(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
    ) -> ([f64; NX], [f64; NU]) {
        if self.k == N {
            return (qp.cxn[self.r].map(|v| self.sign * v), [0.0; NU]);
        }
        (
            qp.cx[self.k][self.r].map(|v| self.sign * v),
            qp.cu[self.k][self.r].map(|v| self.sign * v),
        )
    }

    /// Adds w·n (n = σ·∂row/∂z) to a condensed gradient given stage by stage.
    #[inline]
    pub(crate) fn add_to<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        w: f64,
        g: &mut Gradient<NX, NU, N>,
    ) {
        let w = w * self.sign;
        if self.k == N {
            for i in 0..NX {
                g.gn[i] += w * qp.cxn[self.r][i];
            }
        } else {
            for i in 0..NX {
                g.gx[self.k][i] += w * qp.cx[self.k][self.r][i];
            }
            for i in 0..NU {
                g.gu[self.k][i] += w * qp.cu[self.k][self.r][i];
            }
        }
        g.last = g.last.max(self.k);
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

/// What shapes the list of constraints [`ActiveSet::collect`] builds from a QP: the soft
/// prices of every row, which of its sides are finite, and the input coefficients of the rows
/// of stage 0 (those without any are left out). While a QP has the layout of the last one, the
/// list is kept and only its bounds renewed.
#[derive(Clone, Copy)]
pub(crate) struct Layout<const NU: usize, const NC: usize, const N: usize> {
    soft: [[(f64, f64); NC]; N],
    soft_n: [(f64, f64); NC],
    finite: [[[bool; 2]; NC]; N],
    finite_n: [[bool; 2]; NC],
    cu0: [[f64; NU]; NC],
}

impl<const NU: usize, const NC: usize, const N: usize> Layout<NU, NC, N> {
    /// Whether `qp` has this layout, bit for bit: one pass without a branch per value.
    pub(crate) fn holds<const NX: usize>(&self, qp: &StageQp<NX, NU, NC, N>) -> bool {
        let mut diff =
            pair_bits(&self.soft_n, &qp.soft_n) | finite_bits(&self.finite_n, &qp.bounds_n);
        for k in 0..N {
            diff |=
                pair_bits(&self.soft[k], &qp.soft[k]) | finite_bits(&self.finite[k], &qp.bounds[k]);
        }
        for (kept, cu) in self.cu0.iter().zip(&qp.cu[0]) {
            for (a, b) in kept.iter().zip(cu) {
                diff |= a.to_bits() ^ b.to_bits();
            }
        }
        diff == 0
    }

    /// Keeps the layout of `qp`.
    pub(crate) fn keep<const NX: usize>(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.soft = qp.soft;
        self.soft_n = qp.soft_n;
        for k in 0..N {
            self.finite[k] = qp.bounds[k].map(|(lo, hi)| [lo.is_finite(), hi.is_finite()]);
        }
        self.finite_n = qp.bounds_n.map(|(lo, hi)| [lo.is_finite(), hi.is_finite()]);
        self.cu0 = qp.cu[0];
    }
}

/// The bits in which two runs of pairs differ (zero if equal bit for bit).
#[inline]
fn pair_bits(a: &[(f64, f64)], b: &[(f64, f64)]) -> u64 {
    a.iter().zip(b).fold(0, |diff, (x, y)| {
        diff | (x.0.to_bits() ^ y.0.to_bits()) | (x.1.to_bits() ^ y.1.to_bits())
    })
}

/// Nonzero if the finiteness of the bounds differs from the kept one.
#[inline]
fn finite_bits(kept: &[[bool; 2]], bounds: &[(f64, f64)]) -> u64 {
    kept.iter().zip(bounds).fold(0, |diff, (f, (lo, hi))| {
        diff | u64::from(f[0] != lo.is_finite()) | u64::from(f[1] != hi.is_finite())
    })
}

/// aᵀb for a row's coefficients: [`dot`]'s sum without its leading addition of zero (the same
/// value, but for the sign of a zero result), an instruction per product saved in the passes
/// over every row.
#[inline(always)]
fn row_dot<const M: usize>(a: &[f64; M], b: &[f64; M]) -> f64 {
    if M == 0 {
        return 0.0;
    }
    let mut s = a[0] * b[0];
    for i in 1..M {
        s = fused(a[i], b[i], s);
    }
    s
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
    /// part of a soft side, all inactive, or with `carry` in the state the hot start carries
    /// to each ([`Self::carried_state`]).
    pub(crate) fn collect(&mut self, qp: &StageQp<NX, NU, NC, N>, tolerance: f64, carry: bool) {
        self.marked = [0; 3];
        if self.collected && self.layout.holds(qp) {
            self.renew(qp, tolerance, carry);
            if carry {
                self.anchor();
            }
            return;
        }
        // The anchors are indices into the last layout's constraints.
        self.anchored = 0;
        self.layout.keep(qp);
        self.collected = true;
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
                        self.push_side((k, r, sign, bound), (l1, l2), tolerance, carry);
                    }
                }
            }
        }
    }

    /// The constraints of the last [`Self::collect`], for a `qp` of the same layout: each one's
    /// bound and tolerance renewed, and its state as `collect` gives it (a pass over the
    /// constraints that builds none).
    fn renew(&mut self, qp: &StageQp<NX, NU, NC, N>, tolerance: f64, carry: bool) {
        // One loop for each case (the compiler kept the test of `carry` inside the loop).
        if carry {
            for j in 0..self.count.min(MC) {
                Self::renew_bound(&mut self.rows[j], qp, tolerance);
                let state = self.carried_state(&self.rows[j]);
                self.rows[j].state = state;
                self.marked[state as usize] += 1;
            }
        } else {
            for c in &mut self.rows[..self.count.min(MC)] {
                Self::renew_bound(c, qp, tolerance);
            }
        }
    }

    /// Constraint `c`'s bound and tolerance renewed from `qp`, and its state inactive: field by
    /// field in place (a copy of each constraint out and back cost more than the renewal
    /// itself).
    #[inline(always)]
    fn renew_bound(c: &mut Constraint, qp: &StageQp<NX, NU, NC, N>, tolerance: f64) {
        let (lo, hi) = if c.k < N {
            qp.bounds[c.k][c.r]
        } else {
            qp.bounds_n[c.r]
        };
        c.bound = if c.sign > 0.0 { hi } else { lo };
        c.tol = tolerance * (1.0 + c.bound.abs());
        c.certificate = false;
        c.state = State::Inactive;
    }

    /// The constraints of one finite side: one if hard, its L1 and L2 parts if soft.
    fn push_side(
        &mut self,
        (k, r, sign, bound): (usize, usize, f64, f64),
        (l1, l2): (f64, f64),
        tolerance: f64,
        carry: bool,
    ) {
        let soft = l1 > 0.0 || l2 > 0.0;
        // Part 0: the hard side or the L1 part (multiplier bound l1); part 1: the L2 part.
        let parts = [
            (
                !soft || l1 > 0.0,
                if l1 > 0.0 { l1 } else { f64::INFINITY },
                0.0,
            ),
            (
                l2 > 0.0,
                f64::INFINITY,
                if l2 > 0.0 { 0.5 / l2 } else { 0.0 },
            ),
        ];
        for (part, (present, ub, reg)) in parts.into_iter().enumerate() {
            if present && self.count < MC {
                let mut c = Constraint {
                    k,
                    r,
                    sign,
                    bound,
                    ub,
                    reg,
                    state: State::Inactive,
                    slot: slot::<NC>(k, r, sign, part),
                    row: k * NC + r,
                    tol: tolerance * (1.0 + bound.abs()),
                    certificate: false,
                    started: 0,
                };
                if carry {
                    c.state = self.carried_state(&c);
                    self.marked[c.state as usize] += 1;
                }
                self.rows[self.count] = c;
                self.count += 1;
            }
        }
    }

    /// The state a hot start gives constraint `c`: the one its slot had `shift` stages later in
    /// the last solve, or at its terminal stage for the stages the shift moves past the
    /// horizon (the last plan's end is the guess for the new end: a row held there, as at a
    /// touchdown, stays held instead of joining again by an iteration of its own; only the
    /// L1 part of a soft side can stay saturated: the data may have changed), or working if
    /// it would be inactive but the last plan, shifted by the same stages, violates it in this
    /// QP: the rows that come into play as the horizon moves join with the shifted working set
    /// instead of one per iteration. The plan's row values are taken from the last solve's
    /// (`rv`, at its returned inputs and states) a stage on, against this QP's bounds: a guess
    /// (the rows' data shifted with the horizon), which the start's drops and the iteration
    /// correct. (While the layout holds, the anchors are working too: [`Self::anchor`].)
    #[inline(always)]
    fn carried_state(&self, c: &Constraint) -> State {
        let k = (c.k + self.shift).min(N);
        match self.previous[slot::<NC>(k, c.r, c.sign, c.slot % 2)] {
            State::Saturated if !c.ub.is_finite() => State::Inactive,
            State::Inactive
                if c.sign * (self.rv[k * NC + c.r] - c.bound) > c.tol
                    && self.carried_at(k) < NU =>
            {
                State::Working
            }
            state => state,
        }
    }

    /// How many constraints the last solve held at stage `k` (those a shift carries to one
    /// stage): with `NU` of them, the stage takes no constraint that the last plan only
    /// violates (with one input per stage, a second row held at a stage is most often
    /// linearly dependent on the first and those before it: it was skipped at the join, and
    /// joined by a dual ray of its own that removed the other). Out of line: it is asked only
    /// of the few constraints the last plan violates.
    #[inline(never)]
    fn carried_at(&self, k: usize) -> usize {
        let stage = 4 * NC * k;
        self.previous.get(stage..stage + 4 * NC).map_or(0, |slots| {
            slots.iter().filter(|&&s| s == State::Working).count()
        })
    }

    /// The anchors of the last solve ([`ActiveSet::keep_anchors`]: the working constraints of
    /// its latest working stage that joined during its iteration, the shift having not brought
    /// them, or that its start held there) are working at their own stage too, unshifted:
    /// where the end of a run of held rows is tied to the horizon's (at the same stage from
    /// solve to solve, as the touchdown's sink rate near the horizon's end), it is held from
    /// the start instead of joining again.
    fn anchor(&mut self) {
        for &j in &self.anchors[..self.anchored.min(NW)] {
            if let Some(c) = self.rows[..self.count].get_mut(j)
                && c.state == State::Inactive
            {
                c.state = State::Working;
                self.marked[State::Working as usize] += 1;
            }
        }
    }

    /// The row values at inputs `z` (flattened), into `self.rv` (or `self.rvs` when
    /// `saturated`: z is then the saturated minimiser zs).
    pub(crate) fn values(&mut self, qp: &StageQp<NX, NU, NC, N>, z: &[f64; NZ], saturated: bool) {
        let mut u = [[0.0; NU]; N];
        for k in 0..N {
            u[k].copy_from_slice(&z[k * NU..(k + 1) * NU]);
        }
        let mut x = [[0.0; NX]; N];
        qp.simulate(&u, &mut x);
        let out = if saturated {
            // New right-hand sides of the face's system: its kept substitution is stale.
            self.fwd_valid = 0;
            &mut self.rvs
        } else {
            &mut self.rv
        };
        Self::row_values(qp, &qp.x0, &u, &x, out);
    }

    /// The value of every row (k, r) at inputs `u` and states `x0`, `x` (x_1 … x_N), at index
    /// k·NC + r of `out`: one pass over the stages.
    pub(crate) fn row_values(
        qp: &StageQp<NX, NU, NC, N>,
        x0: &[f64; NX],
        u: &[[f64; NU]; N],
        x: &[[f64; NX]; N],
        out: &mut [f64; MC],
    ) {
        Self::each_row_value(qp, x0, u, x, |i, v| out[i] = v);
    }

    /// `out` = `base` less the value of every row along a response `y` (from x_0 = 0): the
    /// row values at zs − y from those at zs, in one pass.
    pub(crate) fn row_values_less(
        qp: &StageQp<NX, NU, NC, N>,
        y: &Response<NX, NU, N>,
        base: &[f64; MC],
        out: &mut [f64; MC],
    ) {
        Self::each_row_value(qp, &[0.0; NX], &y.u, &y.x, |i, v| out[i] = base[i] - v);
    }

    /// The value of every row (k, r) at inputs `u` and states `x0`, `x`, handed to `put` with
    /// its index k·NC + r.
    #[inline(always)]
    fn each_row_value(
        qp: &StageQp<NX, NU, NC, N>,
        x0: &[f64; NX],
        u: &[[f64; NU]; N],
        x: &[[f64; NX]; N],
        mut put: impl FnMut(usize, f64),
    ) {
        for k in 0..N {
            let xk = if k == 0 { x0 } else { &x[k - 1] };
            for r in 0..NC {
                put(
                    k * NC + r,
                    row_dot(&qp.cx[k][r], xk) + row_dot(&qp.cu[k][r], &u[k]),
                );
            }
        }
        for r in 0..NC {
            put(N * NC + r, row_dot(&qp.cxn[r], &x[N - 1]));
        }
    }

    /// The response y = H⁻¹nⱼ of constraint `j` (n its condensed row vector), up to stage
    /// `upto` (N: all of it).
    pub(crate) fn row_response(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        j: usize,
        upto: usize,
    ) -> Response<NX, NU, N> {
        let mut g = Gradient::zero();
        self.rows[j].add_to(qp, 1.0, &mut g);
        self.respond(qp, &g, upto)
    }

    /// The last stage among the working constraints and constraint `j`: how far a response
    /// must reach to give j's couplings with the working set.
    pub(crate) fn working_last(&self, j: usize) -> usize {
        self.work[..self.nw]
            .iter()
            .fold(self.rows[j].k, |last, &i| last.max(self.rows[i].k))
    }
}
