//! The hard simple bounds in passes of their own: most sides of an MPC problem are a hard
//! bound on one input or one state (`lo ≤ u_k[i] ≤ hi`, `lo ≤ x_k[j] ≤ hi`), and their
//! residuals, barrier weights, right-hand sides and steps need none of the general sides'
//! branches (soft or hard, simple or general, input or state, initial or terminal stage). The
//! sides are collected in three lanes ([`Lane`]), hard input bounds first, then hard state
//! bounds of stages 1 … N−1, then every other side; the passes of the interior-point
//! iteration run the first two lanes here, each side's variable read at its index in the
//! flattened inputs or states ([`Side::at`]), and the general lane as before.

use super::data::StageQp;
use super::ipm::Ipm;
use super::iterate::Side;
use super::kernels::larger;
use super::newton::{hard_recover, hard_weight, pair_rhs};
use super::residuals::{SideResiduals, hard_residual};
use super::rows::GENERAL;
use super::step::StepLimits;

/// The lane a side is collected in, in this order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Lane {
    /// A hard bound on one input of stage k < N.
    Input,
    /// A hard bound on one state of stage 1 ≤ k < N.
    State,
    /// Every other side: soft, general rows, the terminal stage's.
    General,
}

impl Lane {
    /// The three lanes in the order the sides are collected.
    pub(crate) const ORDER: [Lane; 3] = [Lane::Input, Lane::State, Lane::General];

    /// The lane of a side of row (k, r) of `N` stages, whose variable is `unit` (states then
    /// inputs of its stage, or [`GENERAL`]), hard or `soft`, and the index of its variable in
    /// the flattened inputs (input lane) or states x_1 … x_N (state lane).
    pub(crate) fn of<const NX: usize, const NU: usize, const N: usize>(
        k: usize,
        unit: usize,
        soft: bool,
    ) -> (Lane, usize) {
        if soft || unit == GENERAL || k >= N {
            (Lane::General, 0)
        } else if unit >= NX {
            (Lane::Input, k * NU + (unit - NX))
        } else if k >= 1 {
            (Lane::State, (k - 1) * NX + unit)
        } else {
            (Lane::General, 0)
        }
    }
}

/// The arrays one simple lane works on: its sides' variables (`values`, at `at`), and the
/// stage gradient and diagonal barrier weights they add to (at `at + shift`).
struct LaneArrays<'a> {
    values: &'a [f64],
    gradient: &'a mut [f64],
    weights: &'a mut [f64],
    shift: usize,
}

impl LaneArrays<'_> {
    /// The residual pass over one lane's `sides`; returns the largest barrier weight.
    #[inline(always)]
    fn side_pass(self, sides: &mut [Side], r: &mut SideResiduals, gap: &mut f64) -> f64 {
        let mut dmax = 0.0;
        for s in sides {
            let (Some(&v), Some(g), Some(w)) = (
                self.values.get(s.at),
                self.gradient.get_mut(s.at + self.shift),
                self.weights.get_mut(s.at + self.shift),
            ) else {
                continue;
            };
            hard_residual(s, v, r, gap);
            let d = hard_weight(s);
            dmax = larger(dmax, d);
            *g += s.sign * s.lambda;
            *w += d;
        }
        dmax
    }
}

/// The right-hand side terms of one lane's `sides` into its stage gradient (at `at + shift`).
#[inline(always)]
fn lane_rhs(sides: &mut [Side], rc: &impl Fn(&Side) -> f64, gradient: &mut [f64], shift: usize) {
    for s in sides {
        let e1 = pair_rhs(s, rc(s));
        if let Some(g) = gradient.get_mut(s.at + shift) {
            *g += s.sign * e1;
        }
    }
}

/// The steps of one lane's `sides` from the steps of their variables, `steps` (at `at`).
#[inline(always)]
fn lane_recover(sides: &mut [Side], steps: &[f64], limits: &mut StepLimits) {
    for s in sides {
        let dv = steps.get(s.at).copied().unwrap_or(0.0);
        hard_recover(s, s.sign * dv);
        limits.add_hard(s);
    }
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
    /// The residual pass of the simple lanes (see `residuals::side_pass`): each side's
    /// residual, its term σλ of Gᵀλ in the stage gradients, its barrier weight on the diagonal
    /// of its variable. Returns the largest barrier weight.
    pub(crate) fn simple_side_pass(&mut self, r: &mut SideResiduals, gap: &mut f64) -> f64 {
        let (inputs, states) = self.sides[..self.lanes[1]].split_at_mut(self.lanes[0]);
        let input_lane = LaneArrays {
            values: self.u.as_flattened(),
            gradient: self.gu.as_flattened_mut(),
            weights: self.barrier.du.as_flattened_mut(),
            shift: 0,
        };
        let dmax = input_lane.side_pass(inputs, r, gap);
        // A state bound of stage k reads x_k (at `at`) and adds to stage k's gradient and
        // weights, one stage further on in arrays that start at stage 0.
        let state_lane = LaneArrays {
            values: self.x.as_flattened(),
            gradient: self.gx.as_flattened_mut(),
            weights: self.barrier.dx.as_flattened_mut(),
            shift: NX,
        };
        larger(dmax, state_lane.side_pass(states, r, gap))
    }

    /// The right-hand side terms of the simple lanes for complementarity targets `rc` into
    /// the stage gradients `gx`, `gu` (see `newton::rhs_eff`): e₁ = (λ·r_p − rc)/t, kept in
    /// Δλ for the recovery.
    pub(crate) fn simple_rhs(
        &mut self,
        rc: &impl Fn(&Side) -> f64,
        gx: &mut [[f64; NX]; N],
        gu: &mut [[f64; NU]; N],
    ) {
        let (inputs, states) = self.sides[..self.lanes[1]].split_at_mut(self.lanes[0]);
        lane_rhs(inputs, rc, gu.as_flattened_mut(), 0);
        lane_rhs(states, rc, gx.as_flattened_mut(), NX);
    }

    /// The steps of the simple lanes from the input and state steps in `self.du`, `self.dx`
    /// (see `newton::recover_sides`), their limits into `limits`.
    pub(crate) fn simple_recover(&mut self, limits: &mut StepLimits) {
        let (inputs, states) = self.sides[..self.lanes[1]].split_at_mut(self.lanes[0]);
        lane_recover(inputs, self.du.as_flattened(), limits);
        lane_recover(states, self.dx.as_flattened(), limits);
    }

    /// The lane and the variable's index of side (k, r) with variable `unit`, for the
    /// collection of the sides: a soft row's and a hard equality's sides go to the general
    /// lane.
    #[inline]
    pub(crate) fn lane_of(
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        r: usize,
        unit: usize,
    ) -> (Lane, usize) {
        let general = Self::row_is_soft(qp, k, r) || Self::row_is_equality(qp, k, r);
        Lane::of::<NX, NU, N>(k, unit, general)
    }

    /// Whether row (k, r) has slack weights.
    #[inline]
    pub(crate) fn row_is_soft(qp: &StageQp<NX, NU, NC, N>, k: usize, r: usize) -> bool {
        let (l1, l2) = if k < N { qp.soft[k][r] } else { qp.soft_n[r] };
        l1 > 0.0 || l2 > 0.0
    }

    /// Whether row (k, r) is a hard equality: its finite bounds equal, no slack weights.
    #[inline]
    pub(crate) fn row_is_equality(qp: &StageQp<NX, NU, NC, N>, k: usize, r: usize) -> bool {
        let (lo, hi) = if k < N {
            qp.bounds[k][r]
        } else {
            qp.bounds_n[r]
        };
        lo.is_finite() && lo == hi && !Self::row_is_soft(qp, k, r)
    }
}
