//! The polish of the interior point's answer on its active set, where the curvature is weak.
//!
//! An interior point approaches a pair whose members both tend to zero (a weakly active side,
//! or a bound the unconstrained minimiser just touches) only as √μ, and where the objective
//! curves weakly in the inputs, by c, the pair's slack follows its multiplier as t ≈ λ/c:
//! six inputs of weight 0.01 (c = 0.02) on a bound 0 they reach with a zero multiplier left
//! t = 50·λ = 4.8e-6 when the tests of the tolerance 1e-8 held (`ipm_weak_inputs.yaml`).
//! The polish takes the iterate to the exact solution of the QP on the active set it has
//! found: the sides whose multiplier exceeds their slack are held at their bounds, the others
//! dropped, and one Newton step of full length solves that QP (as OSQP polishes, and as the
//! golden tests polish Clarabel's reference). It is kept only where it is optimal
//! ([`Ipm::polish_holds`]: the dropped sides hold, the held ones' multipliers keep their sign),
//! else the iterate is restored and the iteration goes on.

use super::data::StageQp;
use super::ipm::Ipm;
use super::kernels::smaller;
use super::newton::EQUALITY_WEIGHT;
use super::settings::QpSettings;

/// The barrier weight λ/t a held side has at least in the polish's step (that of a hard
/// equality, [`EQUALITY_WEIGHT`]): the step ends it within |Δλ|/`HOLD_WEIGHT` of its bound.
/// The weights of the sides that are active beyond doubt are larger already (1e13 to 1e15 by
/// the time the tests hold), and are kept.
const HOLD_WEIGHT: f64 = EQUALITY_WEIGHT;

/// The iterate a polish starts from, kept to return to where the polish is not kept: inputs,
/// states, and every side's (t, λ, Δλ, s, t₂, λ₂) (the last step Δλ for the certificate of
/// infeasibility, [`Ipm::primal_infeasible`]).
#[derive(Clone)]
pub(crate) struct KeptIterate<const NX: usize, const NU: usize, const N: usize, const MS: usize> {
    u: [[f64; NU]; N],
    x: [[f64; NX]; N],
    sides: [[f64; 6]; MS],
}

/// The pair (t, λ) of a side in the polish: held at its bound if its multiplier exceeds its
/// slack (its barrier weight raised to [`HOLD_WEIGHT`] at least), else dropped (its multiplier
/// zero, so that it weighs nothing in the Newton system and stays zero along the step).
#[inline(always)]
fn hold_or_drop(t: &mut f64, lambda: &mut f64) {
    if *lambda > *t {
        *t = smaller(*t, *lambda / HOLD_WEIGHT);
    } else {
        *lambda = 0.0;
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
    /// The polish's step from the iterate: the iterate kept, the sides held or dropped
    /// ([`hold_or_drop`]), the Newton system factorised at them, and the affine direction
    /// (complementarity target zero) taken in full. A held side then ends at its bound up to
    /// |Δλ|/[`HOLD_WEIGHT`], a dropped side's slack is its row's distance from its bound
    /// (negative if the row crossed it), and the inputs solve the QP of the held sides as
    /// equalities (a QP's Newton step is exact). False if the factorisation failed.
    pub(crate) fn polish_step(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        settings: &QpSettings,
    ) -> bool {
        self.keep_iterate();
        self.split_active_set();
        let _ = self.residuals(qp);
        if !self.factor(qp, settings) {
            return false;
        }
        let _ = self.direction(qp, true, |s| s.lambda * s.t, |p| p.lambda2 * p.t2);
        self.take_step(1.0, 1.0);
        true
    }

    /// Whether the polished iterate is optimal where the residual tests cannot tell: every
    /// dropped side's row within `tol` of its bound or inside it, and every held side's
    /// multiplier at least −c·`tol` (c the curvature, [`Self::curvature`]: a multiplier of the
    /// wrong sign by ε is a gradient off by ε, and moves the plan by up to ε/c).
    pub(crate) fn polish_holds(&self, tol: f64) -> bool {
        let dual_tol = -self.curvature * tol;
        let pair_holds = |t: f64, lambda: f64| t >= -tol && lambda >= dual_tol;
        self.active()
            .iter()
            .zip(&self.soft)
            .filter(|(s, _)| !s.equality)
            .all(|(s, p)| pair_holds(s.t, s.lambda) && (!s.floor || pair_holds(p.t2, p.lambda2)))
    }

    /// Every side's pair held or dropped ([`hold_or_drop`]); a hard equality has no pair and
    /// is held as it is.
    fn split_active_set(&mut self) {
        let sides = self.sides[..self.count].iter_mut().zip(&mut self.soft);
        for (s, p) in sides.filter(|(s, _)| !s.equality) {
            hold_or_drop(&mut s.t, &mut s.lambda);
            if s.floor {
                hold_or_drop(&mut p.t2, &mut p.lambda2);
            }
        }
    }

    /// Keeps the iterate ([`KeptIterate`]).
    fn keep_iterate(&mut self) {
        self.kept.u = self.u;
        self.kept.x = self.x;
        let sides = self.sides[..self.count].iter().zip(&self.soft);
        for ((s, p), kept) in sides.zip(&mut self.kept.sides) {
            *kept = [s.t, s.lambda, s.dl, p.s, p.t2, p.lambda2];
        }
    }

    /// Restores the iterate [`Self::keep_iterate`] kept (the residuals and barrier weights
    /// are the caller's to recompute).
    pub(crate) fn restore_iterate(&mut self) {
        self.u = self.kept.u;
        self.x = self.kept.x;
        let sides = self.sides[..self.count].iter_mut().zip(&mut self.soft);
        for ((s, p), kept) in sides.zip(&self.kept.sides) {
            [s.t, s.lambda, s.dl, p.s, p.t2, p.lambda2] = *kept;
        }
    }
}
