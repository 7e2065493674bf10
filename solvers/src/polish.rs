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
//! else the iterate is restored and the iteration goes on. It is tried once as soon as the
//! residuals meet the tolerance, at any curvature (it then saves the iterations that would
//! resolve the pairs: [`Ipm::polish_early`]), and near the end of the iteration where the
//! curvature is below 1 ([`Ipm::polished`]); at a curvature of 1 or more the tests of the
//! residuals bound the plan's error already.

use super::data::StageQp;
use super::ipm::Ipm;
use super::settings::QpSettings;

/// The barrier weight λ/t every held side has in the polish's step: the step ends it within
/// |Δλ|/`HOLD_WEIGHT` of its bound, and its multiplier's step Δλ = d·(its row's change) carries
/// the rounding of the row's value times d. Held at their own weights (up to 2e16 by then) the
/// sides made the Newton system too stiff to solve: on the two-zone thermal problem
/// (`ipm_weakly_active_row.yaml`, tolerance 1e-9, curvature 0.16) the polished dual residual was
/// 2.7e-5 against 3.8e-8 allowed. Held at a common weight, all 55 polishes of its golden random
/// instances (then tried only once the residuals' tests held) were kept at any weight from 1e4
/// to 1e10: the largest held side's |Δλ| was 5.6e-7, its end point within 4e-11 (at 1e4) to
/// 4e-17 (at 1e10) of its bound, and the dual residual 7e-7 of what the tests allow at weights
/// up to 1e8, 1.1e-5 of it at 1e10.
const HOLD_WEIGHT: f64 = 1e8;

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
/// slack (its barrier weight λ/t set to [`HOLD_WEIGHT`]: the slack's value is no part of the
/// step's equations, which end the row at −Δλ/d from its bound whatever t was), else dropped (its
/// multiplier zero, so that it weighs nothing in the Newton system and stays zero along the
/// step).
#[inline(always)]
fn hold_or_drop(t: &mut f64, lambda: &mut f64) {
    if *lambda > *t {
        *t = *lambda / HOLD_WEIGHT;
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

#[cfg(test)]
mod tests {
    use super::super::active_set::ActiveSet;
    use super::super::data::StageQp;
    use super::super::ipm::Ipm;
    use super::super::settings::QpSettings;
    use super::super::status::QpStatus;

    const N: usize = 5;

    /// The QP of `ipm_weak_inputs.yaml` (its golden test failed before the polish): six
    /// inputs of weight 0.01 (R = 0.02·I) on two states, `a` within ±1 and `b` tracking 1 with
    /// weight 10; five of the inputs in a budget row ≤ 2.5, `u3` bounded below by 0. Nothing
    /// weighs the terminal state, so the last stages' `u3` sits on its bound 0 with a zero
    /// multiplier: a pair (t, λ) that the interior point resolves only as √μ, with t = λ/0.02.
    fn weak_inputs(x0: [f64; 2]) -> Box<StageQp<2, 6, 8, N>> {
        let mut qp = StageQp::<2, 6, 8, N>::boxed();
        let input_bounds = [
            (-1.0, 1.0),
            (-1.0, 1.0),
            (0.0, 2.0),
            (-0.3, 0.3),
            (-1.0, 1.0),
            (-1.0, 1.0),
        ];
        for k in 0..N {
            qp.a[k] = [[0.9, 0.0], [0.1, 1.0]];
            qp.b[k] = [
                [0.1, -0.05, 0.02, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.1, 0.03, -0.03],
            ];
            qp.qxx[k] = [[0.0, 0.0], [0.0, 20.0]];
            qp.qx[k] = [0.0, -20.0];
            for (i, bounds) in input_bounds.into_iter().enumerate() {
                qp.quu[k][i][i] = 0.02;
                qp.cu[k][i][i] = 1.0;
                qp.bounds[k][i] = bounds;
            }
            qp.cu[k][6] = [1.0, 1.0, 1.0, 0.0, 1.0, 1.0];
            qp.bounds[k][6] = (f64::NEG_INFINITY, 2.5);
            qp.cx[k][7] = [1.0, 0.0];
            qp.bounds[k][7] = (-1.0, 1.0);
        }
        qp.cxn[7] = [1.0, 0.0];
        qp.bounds_n[7] = (-1.0, 1.0);
        qp.x0 = x0;
        qp
    }

    /// The dual active set's plan of `qp`: exact on its working set, to rounding.
    fn active_set_plan(qp: &StageQp<2, 6, 8, N>) -> [[f64; 6]; N] {
        let mut solver = ActiveSet::<
            2,
            6,
            8,
            N,
            { N * 6 },
            { 4 * 8 * (N + 1) },
            { N * 6 + 2 * 8 * (N + 1) },
        >::boxed();
        let settings = QpSettings {
            max_iterations: 500,
            tolerance: 1e-9,
            regularisation: 0.0,
            riccati: false,
        };
        assert_eq!(solver.solve(qp, &settings), QpStatus::Solved);
        solver.u
    }

    /// At unit curvature (R = I, where no polish near the end is tried), the early polish
    /// ends the solve as soon as the residuals meet the tolerance, with the plan that of its
    /// active set: within the tolerance 1e-8 of the dual active set's (the held sides end
    /// within |Δλ|/[`super::HOLD_WEIGHT`] of their bounds), by both Newton paths, in fewer
    /// iterations than the interior point needs without it (counted by the same solve with the
    /// early polishes used up).
    #[test]
    fn the_early_polish_ends_a_well_curved_solve_exactly() {
        for x0 in [[0.3, -0.5], [-0.8, 2.0], [0.0, -3.0]] {
            let mut qp = weak_inputs(x0);
            for k in 0..N {
                for i in 0..6 {
                    qp.quu[k][i][i] = 1.0;
                }
            }
            let exact = active_set_plan(&qp);
            let mut ipm = Ipm::<2, 6, 8, N, { N * 6 }, { 2 * 8 * (N + 1) }>::boxed();
            for riccati in [true, false] {
                let settings = QpSettings {
                    max_iterations: 30,
                    tolerance: 1e-8,
                    regularisation: 1e-11,
                    riccati,
                };
                ipm.u = [[0.0; 6]; N];
                assert_eq!(ipm.solve(&qp, &settings), QpStatus::Solved);
                assert!(
                    ipm.ended_early,
                    "x0 {x0:?}, Riccati {riccati}: no early polish kept"
                );
                let error = ipm
                    .u
                    .iter()
                    .flatten()
                    .zip(exact.iter().flatten())
                    .fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
                assert!(
                    error <= 1e-8,
                    "x0 {x0:?}, Riccati {riccati}: plan {error:e} off"
                );
                let early = ipm.iterations;
                ipm.u = [[0.0; 6]; N];
                assert_eq!(
                    ipm.solve_without_early_polish(&qp, &settings),
                    QpStatus::Solved
                );
                assert!(
                    early < ipm.iterations,
                    "x0 {x0:?}, Riccati {riccati}: {early} iterations with the early polish, {} without",
                    ipm.iterations
                );
            }
        }
    }

    /// With R = 0.02·I the residual tests at the tolerance 1e-8 left the interior point's plan
    /// 2–5e-6 from the exact one (the last stages' `u3` at t = 50·λ); measured by the plan's
    /// error and polished on its active set, it is within 1e-7, by both Newton paths, from
    /// several initial states.
    #[test]
    fn a_weakly_curved_plan_is_exact_to_the_tolerance() {
        for x0 in [[0.3, -0.5], [-0.8, 2.0], [0.9, 0.0], [0.0, -3.0]] {
            let qp = weak_inputs(x0);
            let exact = active_set_plan(&qp);
            let mut ipm = Ipm::<2, 6, 8, N, { N * 6 }, { 2 * 8 * (N + 1) }>::boxed();
            for riccati in [true, false] {
                let settings = QpSettings {
                    max_iterations: 30,
                    tolerance: 1e-8,
                    regularisation: 1e-11,
                    riccati,
                };
                ipm.u = [[0.0; 6]; N];
                assert_eq!(ipm.solve(&qp, &settings), QpStatus::Solved);
                let error = ipm
                    .u
                    .iter()
                    .flatten()
                    .zip(exact.iter().flatten())
                    .fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
                assert!(
                    error <= 1e-7,
                    "x0 {x0:?}, Riccati {riccati}: plan {error:e} off"
                );
            }
        }
    }
}
