//! The step: its lengths to the boundary of the non-negative slacks (primal) and multipliers
//! (dual), the complementarity they reach, and the update of the iterate.

use super::data::StageQp;
use super::ipm::Ipm;
use super::iterate::{Side, SoftPart};
use super::kernels::smaller;

/// Largest fraction of the way to the boundary a step may go, near the solution.
pub(crate) const MAX_STEP_FRACTION: f64 = 0.9999;

/// Fraction of the way to the boundary a step may go.
pub(crate) const STEP_FRACTION: f64 = 0.995;

/// The largest steps, primal and dual, that keep every slack (t, t₂) and every multiplier
/// (λ, λ₂) non-negative, accumulated side by side as the sides' steps are recovered (no pass of
/// its own): (α_p, α_d), each up to 10 when no side limits it before. A side limits a step
/// only if it would cross zero within the current bound, so most sides cost a comparison, not
/// a division.
pub(crate) struct StepLimits {
    primal: f64,
    dual: f64,
}

/// The step at which `v + step·dv` reaches zero, +∞ if `dv` does not decrease it. Without a
/// branch on the sign (a step's sign is as often one as the other): a quotient for every side,
/// the selects and minima the compiler makes branch-free.
#[inline(always)]
fn ratio(v: f64, dv: f64) -> f64 {
    if dv < 0.0 { -v / dv } else { f64::INFINITY }
}

impl StepLimits {
    /// No side seen yet.
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Self {
            primal: 10.0,
            dual: 10.0,
        }
    }

    /// Limits the steps by side `s`'s slacks and multipliers (with its soft part `p`) and their
    /// steps.
    #[inline(always)]
    pub(crate) fn add(&mut self, s: &Side, p: &SoftPart) {
        self.add_hard(s);
        if s.floor {
            self.primal = smaller(self.primal, ratio(p.t2, p.dt2));
            self.dual = smaller(self.dual, ratio(p.lambda2, p.dl2));
        }
    }

    /// Limits the steps by side `s`'s pair (t, λ) and its steps: all of a hard side.
    #[inline(always)]
    pub(crate) fn add_hard(&mut self, s: &Side) {
        self.primal = smaller(self.primal, ratio(s.t, s.dt));
        self.dual = smaller(self.dual, ratio(s.lambda, s.dl));
    }

    /// (α_p, α_d) over the sides seen.
    #[inline(always)]
    pub(crate) fn lengths(&self) -> (f64, f64) {
        (self.primal.max(0.0), self.dual.max(0.0))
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
    /// Σ tλ after a step of `primal` along the slacks and `dual` along the multipliers.
    #[inline]
    pub(crate) fn mu_after(&self, primal: f64, dual: f64) -> f64 {
        let mut gap = 0.0;
        for (s, p) in self.active().iter().zip(&self.soft) {
            gap += (s.t + primal * s.dt) * (s.lambda + dual * s.dl);
            if s.floor {
                gap += (p.t2 + primal * p.dt2) * (p.lambda2 + dual * p.dl2);
            }
        }
        gap
    }

    /// Moves the primal iterate (inputs, states, slacks, soft violations) `primal` along the
    /// step and the multipliers `dual` along it. The states follow the inputs exactly: they
    /// are linear in them, and Δx is the state step of Δu.
    pub(crate) fn take_step(&mut self, primal: f64, dual: f64) {
        for k in 0..N {
            for i in 0..NU {
                self.u[k][i] += primal * self.du[k][i];
            }
            for i in 0..NX {
                self.x[k][i] += primal * self.dx[k][i];
            }
        }
        for (s, p) in self.sides[..self.count].iter_mut().zip(&mut self.soft) {
            s.t += primal * s.dt;
            s.lambda += dual * s.dl;
            if s.soft {
                p.s += primal * p.ds;
                p.t2 += primal * p.dt2;
                p.lambda2 += dual * p.dl2;
            }
        }
    }
}

/// Most centrality correctors per iteration ([`Ipm::centrality_correctors`]).
const CORRECTORS: usize = 3;

/// Correctors are tried while the shorter step is below this length.
const CORRECT_BELOW: f64 = 0.2;

/// How much longer than the current steps the correctors' trial steps are.
const TRIAL_LENGTHEN: f64 = 0.2;

/// The gain in the sum of the step lengths, as a fraction of the trial lengthening, that a
/// corrected direction must bring to be kept.
const ACCEPT_GAIN: f64 = 0.1;

/// The box [BETA_MIN·σμ, BETA_MAX·σμ] a corrector aims the products t·λ into.
const BETA_MIN: f64 = 0.1;
const BETA_MAX: f64 = 10.0;

/// The complementarity residual of one pair (t, λ) with step (Δt, Δλ) amended by Gondzio's
/// centrality corrector. The residual c the step was solved for is read back from its
/// linearised complementarity equation λ·Δt + t·Δλ = −c (no copy kept); the amendment moves
/// the pair's product at the trial steps `(tp, td)` into the box `(lo, hi)`, a large product
/// pulled down by at most `hi`.
#[inline(always)]
fn amended(
    t: f64,
    dt: f64,
    lambda: f64,
    dl: f64,
    (tp, td): (f64, f64),
    (lo, hi): (f64, f64),
) -> f64 {
    let c = -(lambda * dt + t * dl);
    let v = (t + tp * dt) * (lambda + td * dl);
    let w = if v < lo {
        lo - v
    } else if v > hi {
        hi - v
    } else {
        0.0
    };
    c - w.max(-hi)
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
    /// Gondzio's multiple centrality correctors on the direction just computed, whose steps
    /// to the boundary are (`primal`, `dual`): while the shorter step is short, the pairs whose
    /// products t·λ at somewhat longer trial steps would leave the box around the centring
    /// `target` have their complementarity residuals amended towards it ([`amended`]), and the
    /// direction is solved again on the same factorisation. A corrected direction is kept only
    /// if its steps are longer; returns the steps of the direction kept.
    ///
    /// Only short steps are corrected: a corrector costs a solve and two passes over the sides
    /// (about a fifth of an iteration) and gains a few hundredths of step length on average,
    /// worth it only where an iteration would otherwise gain little. On the flagship's
    /// replayed closed loops (callgrind, one pass over the shipped recordings), correcting
    /// below a step of 0.2: N = 40 2 797 → 2 753 QP iterations, p99 per step 19 → 17, all
    /// instructions −0.2 %; N = 10 2 381 → 2 363, p99 14 → 13, instructions +0.04 %. Below
    /// 0.5: N = 40 2 717 iterations but instructions +0.4 %; below 0.9 (with the cube of
    /// the centring, then in use) 2 808 → 2 638 iterations for +3 % instructions.
    pub(crate) fn centrality_correctors(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        target: f64,
        mut primal: f64,
        mut dual: f64,
    ) -> (f64, f64) {
        let bounds = (BETA_MIN * target, BETA_MAX * target);
        for _ in 0..CORRECTORS {
            let (p, d) = (primal.min(1.0), dual.min(1.0));
            if p.min(d) >= CORRECT_BELOW || target <= 0.0 {
                break;
            }
            let trial = ((p + TRIAL_LENGTHEN).min(1.0), (d + TRIAL_LENGTHEN).min(1.0));
            self.keep_direction();
            let (p2, d2) = self.direction(
                qp,
                true,
                |s| amended(s.t, s.dt, s.lambda, s.dl, trial, bounds),
                |p| amended(p.t2, p.dt2, p.lambda2, p.dl2, trial, bounds),
            );
            if p2.min(1.0) + d2.min(1.0) < p + d + ACCEPT_GAIN * TRIAL_LENGTHEN {
                self.restore_direction();
                break;
            }
            (primal, dual) = (p2, d2);
        }
        (primal, dual)
    }

    /// Keeps the current direction (inputs, states, every side's step).
    fn keep_direction(&mut self) {
        self.kept_du = self.du;
        self.kept_dx = self.dx;
        let sides = self.sides[..self.count].iter().zip(&self.soft);
        for ((s, p), kept) in sides.zip(&mut self.kept_sides) {
            // A hard side's soft part is not read: its steps stay where they are.
            *kept = if s.soft {
                [s.dt, s.dl, p.ds, p.dt2, p.dl2]
            } else {
                [s.dt, s.dl, 0.0, 0.0, 0.0]
            };
        }
    }

    /// Restores the direction [`Self::keep_direction`] kept.
    fn restore_direction(&mut self) {
        self.du = self.kept_du;
        self.dx = self.kept_dx;
        let sides = self.sides[..self.count].iter_mut().zip(&mut self.soft);
        for ((s, p), kept) in sides.zip(&self.kept_sides) {
            [s.dt, s.dl] = [kept[0], kept[1]];
            if s.soft {
                [p.ds, p.dt2, p.dl2] = [kept[2], kept[3], kept[4]];
            }
        }
    }
}
