//! The iterate of the inequality rows (one `Side` per finite bound: slack, multiplier, soft
//! violation and their steps) and what is read off the iterate: objective and violations.

use super::data::StageQp;
use super::ipm::Ipm;

/// One inequality side `σ·(row − bound) ≤ s` (s = 0 for a hard row) in the interior-point
/// method: where it is, its bound, its slack t ≥ 0 and multiplier λ ≥ 0 and their Newton
/// quantities: all that a hard side has. A soft side's violation s ≥ 0, with its own slack t₂
/// and multiplier λ₂, is its [`SoftPart`], kept apart at the same index (`Ipm::soft`). Only
/// sides with a finite bound are stored, contiguously, so each pass touches only those.
///
/// Kept small for the passes over every side (most of them hard simple bounds), which stream
/// the whole array several times an iteration: with the soft quantities in it, a side took 224
/// bytes, and 128 more bytes of padding made the flagship's replayed closed loops 6 % slower.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Side {
    /// Stage (N for the terminal rows) and row.
    pub(crate) k: usize,
    pub(crate) r: usize,
    /// For a simple bound (one coefficient, equal to 1): the index of its variable in the
    /// stage's (x_k, u_k); `GENERAL` for any other row.
    pub(crate) unit: usize,
    /// For a side of the input or state lane ([`super::simple_bounds::Lane`]): the index of its
    /// variable in the flattened inputs u_0 … u_{N−1} or states x_1 … x_N.
    pub(crate) at: usize,
    /// −1 for a lower bound, +1 for an upper bound.
    pub(crate) sign: f64,
    /// The bound.
    pub(crate) bound: f64,
    /// Whether it is soft (slack weights in its [`SoftPart`]).
    pub(crate) soft: bool,
    /// Whether a soft side's violation has its own bound s ≥ 0 (with the pair t₂, λ₂): only
    /// with an L1 weight. With l2 alone the bound is redundant (stationarity in s gives
    /// s = λ/(2·l2) ≥ 0), and its pair tends to (0, 0) at every side whose row is inside its
    /// bound: a degenerate pair, along which the complementarity falls only linearly (on the
    /// cart-pole's soft speed limits, by a factor of about 7 an iteration, for 10 iterations
    /// after the residuals had converged).
    pub(crate) floor: bool,
    /// Whether it is a hard equality (lower = upper): one side without a slack (t = 0) whose
    /// multiplier λ is free, held by a regularised Newton equation (its weight
    /// [`super::newton::EQUALITY_WEIGHT`]) instead of a barrier; never in a simple lane.
    pub(crate) equality: bool,
    pub(crate) t: f64,
    pub(crate) lambda: f64,
    pub(crate) rp: f64,
    /// The barrier weight λ/t.
    pub(crate) d: f64,
    pub(crate) dt: f64,
    pub(crate) dl: f64,
}

/// What a soft side has beyond a hard one ([`Side`]): its slack weights, its violation s with
/// the pair (t₂, λ₂) of the bound s ≥ 0, their residuals, the Newton quantities of the
/// violation's elimination, and their steps. Zero (and unused) for a hard side.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SoftPart {
    /// Slack weights.
    pub(crate) l1: f64,
    pub(crate) l2: f64,
    pub(crate) s: f64,
    pub(crate) t2: f64,
    pub(crate) lambda2: f64,
    pub(crate) rp2: f64,
    pub(crate) rs: f64,
    pub(crate) d2: f64,
    pub(crate) m: f64,
    /// The effective barrier weight of the row, the violation eliminated.
    pub(crate) d_eff: f64,
    pub(crate) ds: f64,
    pub(crate) dt2: f64,
    pub(crate) dl2: f64,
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
    /// The active sides.
    #[inline]
    pub(crate) fn active(&self) -> &[Side] {
        &self.sides[..self.count]
    }

    /// The objective at the iterate: the quadratic part plus the penalties l1·s + l2·s² of the
    /// soft rows' violations s = max(0, lo − row, row − hi) at the iterate's inputs and states.
    pub fn objective(&self, qp: &StageQp<NX, NU, NC, N>) -> f64 {
        let mut f = qp.cost(&self.u, &self.x);
        for (s, p) in self.active().iter().zip(&self.soft).filter(|(s, _)| s.soft) {
            let v = Self::row_at(qp, s.k, s.r, &qp.x0, &self.x, &self.u);
            let g = (s.sign * (v - s.bound)).max(0.0);
            f += p.l1 * g + p.l2 * g * g;
        }
        f
    }

    /// The slack s (soft-constraint violation) of each side ([lower, upper]) of row `r` at stage
    /// `k` (`k == N` for the terminal rows); zero for hard or absent sides.
    pub fn violation(&self, k: usize, r: usize) -> [f64; 2] {
        let mut out = [0.0; 2];
        for (s, p) in self
            .active()
            .iter()
            .zip(&self.soft)
            .filter(|(s, _)| s.k == k && s.r == r && s.soft)
        {
            // Without the bound s ≥ 0 (l2 alone), an iterate's violation can be below zero.
            out[usize::from(s.sign > 0.0)] = p.s.max(0.0);
        }
        out
    }
}
