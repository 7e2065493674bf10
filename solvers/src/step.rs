//! The step: its length to the boundary of the non-negative slacks and multipliers, the
//! complementarity it reaches, and the update of the iterate.

use super::ipm::Ipm;

/// Largest fraction of the way to the boundary a step may go, near the solution.
pub(crate) const MAX_STEP_FRACTION: f64 = 0.9999;

/// Fraction of the way to the boundary a step may go.
pub(crate) const STEP_FRACTION: f64 = 0.995;

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    /// The largest step in (0, 1] that keeps every slack and multiplier non-negative. A side
    /// limits the step only if it would cross zero within the current bound, so most sides cost
    /// a comparison, not a division.
    #[inline]
    pub(crate) fn step_length(&self) -> f64 {
        self.step_length_unbounded().min(1.0)
    }

    /// The largest step that keeps every slack and multiplier non-negative (up to 10, when no
    /// side limits it before).
    pub(crate) fn step_length_unbounded(&self) -> f64 {
        let mut alpha = 10.0f64;
        let mut limit = |v: f64, dv: f64| {
            if dv < 0.0 && v < -alpha * dv {
                alpha = -v / dv;
            }
        };
        for s in self.active() {
            limit(s.t, s.dt);
            limit(s.lambda, s.dl);
            if s.soft {
                limit(s.t2, s.dt2);
                limit(s.lambda2, s.dl2);
            }
        }
        if alpha > 0.0 { alpha } else { 0.0 }
    }

    /// Σ tλ after a step of length `alpha`.
    #[inline]
    pub(crate) fn mu_after(&self, alpha: f64) -> f64 {
        let mut gap = 0.0;
        for s in self.active() {
            gap += (s.t + alpha * s.dt) * (s.lambda + alpha * s.dl);
            if s.soft {
                gap += (s.t2 + alpha * s.dt2) * (s.lambda2 + alpha * s.dl2);
            }
        }
        gap
    }

    /// Moves the iterate (inputs, slacks, multipliers, soft violations) `alpha` along the step.
    pub(crate) fn take_step(&mut self, alpha: f64) {
        for k in 0..N {
            for i in 0..NU {
                self.u[k][i] += alpha * self.du[k][i];
            }
        }
        for s in &mut self.sides[..self.count] {
            s.t += alpha * s.dt;
            s.lambda += alpha * s.dl;
            if s.soft {
                s.s += alpha * s.ds;
                s.t2 += alpha * s.dt2;
                s.lambda2 += alpha * s.dl2;
            }
        }
    }
}
