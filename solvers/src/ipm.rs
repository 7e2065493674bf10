//! The interior-point method: its workspace and the Mehrotra predictor–corrector iteration.

use super::data::{StageQp, curvature_bound, max_abs_gradient};
use super::iterate::{Side, SoftPart};
use super::kernels::{all_finite, larger, smaller};
use super::polish::KeptIterate;
use super::residuals::CostRows;
use super::riccati::Sparsity;
use super::rows::BarrierWeights;
use super::settings::QpSettings;
use super::status::QpStatus;
use super::step::{MAX_STEP_FRACTION, STEP_FRACTION};
use super::workspace::zeroed_box;

/// Workspace and iterate of the interior-point method, allocated once. `NZ` must equal `N · NU`
/// and `MS` (the capacity for inequality sides) `2 · NC · (N + 1)`.
#[derive(Clone)]
pub struct Ipm<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> {
    /// Inputs (the primal iterate).
    pub u: [[f64; NU]; N],
    /// States x_1 … x_N of the iterate.
    pub x: [[f64; NX]; N],
    pub(crate) sides: [Side; MS],
    /// The soft quantities of the side at the same index (zero for a hard side).
    pub(crate) soft: [SoftPart; MS],
    pub(crate) count: usize,
    /// Where the input lane and the state lane of the sides end (the general lane follows to
    /// `count`: [`super::simple_bounds`]).
    pub(crate) lanes: [usize; 2],
    /// The variable of every row (k, r) at `k·NC + r` ([`Self::unit_of`]), or [`super::initialise::NO_SIDES`] if
    /// it has no side to collect: found once per solve, for the lanes' passes over the rows.
    pub(crate) row_unit: [usize; MS],
    /// The largest coefficient of the rows with sides: the scale of the multipliers' part of
    /// the dual residual (found with `row_unit`).
    pub(crate) coefficient_scale: f64,
    /// Condensed normal matrix, then its Cholesky factor (lower triangle).
    pub(crate) h: [[f64; NZ]; NZ],
    pub(crate) hdiag: [f64; NZ],
    pub(crate) refine: bool,
    pub(crate) riccati: bool,
    pub(crate) reg: f64,
    pub(crate) dmax: f64,
    pub(crate) scratch: [[f64; NU]; N],
    pub(crate) rd: [[f64; NU]; N],
    pub(crate) rhs: [[f64; NU]; N],
    pub(crate) du: [[f64; NU]; N],
    pub(crate) dx: [[f64; NX]; N],
    /// The direction kept while a centrality corrector is tried: input and state steps, and
    /// every side's (Δt, Δλ, Δs, Δt₂, Δλ₂).
    pub(crate) kept_du: [[f64; NU]; N],
    pub(crate) kept_dx: [[f64; NX]; N],
    pub(crate) kept_sides: [[f64; 5]; MS],
    /// The barrier weights on top of the cost Hessians (the stage weights W_k, never copied).
    pub(crate) barrier: BarrierWeights<NX, NU, N, MS>,
    pub(crate) p: [[[f64; NX]; NX]; N],
    pub(crate) at: [[[f64; NX]; NX]; N],
    pub(crate) bt: [[[f64; NX]; NU]; N],
    /// The nonzeros of every A_k and B_k, found once per solve: the Riccati recursion visits
    /// only those, which skips the zero blocks of decoupled models (the drone's states never
    /// move the boat's).
    pub(crate) sparsity: Sparsity<NX, NU, N>,
    /// The nonzero rows of every stage's cost Hessian blocks, found once per solve: the dual
    /// residual skips the zero ones.
    pub(crate) cost_rows: CostRows<NX, NU, N>,
    pub(crate) gx: [[f64; NX]; N],
    pub(crate) gu: [[f64; NU]; N],
    pub(crate) gn: [f64; NX],
    /// Riccati recursion: Cholesky factor L_k of R̃_k = R_k + B_kᵀP_{k+1}B_k, and
    /// X_k = L_k⁻¹S̃_k (the feedback is K_k = −L_k⁻ᵀX_k).
    pub(crate) ric_l: [[[f64; NU]; NU]; N],
    /// The reciprocals of the diagonal of every L_k: the solve's substitutions multiply by
    /// them instead of dividing (a division's latency on its critical path).
    pub(crate) ric_l_inv: [[f64; NU]; N],
    pub(crate) ric_x: [[[f64; NX]; NU]; N],
    /// Xᵀ of every stage: the solve's forward pass forms X·Δx as a sum of its rows.
    pub(crate) ric_xt: [[[f64; NU]; NX]; N],
    /// Multipliers of the last solve by slot (stage, row, side), for a warm start.
    pub(crate) prev_lambda: [f64; MS],
    /// Whether the next solve starts its hard sides from `prev_lambda`.
    pub(crate) warm_duals: bool,
    /// Stages the previous solution is shifted by.
    pub(crate) warm_shift: usize,
    /// The curvature the tests weigh the dual side by, in (0, 1] ([`plan_curvature`]): set
    /// once per solve.
    pub(crate) curvature: f64,
    /// Whether the solve may still polish its answer near the end ([`Self::polished`],
    /// [`Measures::polishable`]): once per solve, where the curvature is below 1.
    pub(crate) polish_pending: bool,
    /// Whether it may still polish at an iterate that meets the residuals' tests (where the
    /// solve used to end): once more, if the first polish was not from one.
    pub(crate) polish_at_stop: bool,
    /// Whether a polish was not kept from an iterate that met the residuals' tests: if the
    /// iteration then ends in a failure or at the cap, that iterate is the answer.
    pub(crate) polish_fallback: bool,
    /// How many more times the solve may polish as soon as the residuals' tests hold, before
    /// the pairs are resolved ([`Self::polish_due`]), at any curvature: [`EARLY_POLISHES`] per
    /// solve, each at a complementarity below [`EARLY_POLISH_DECREASE`] times the last try's.
    pub(crate) polish_early: u8,
    /// The average complementarity μ at the last early polish tried (infinite before one).
    pub(crate) polish_early_mu: f64,
    /// Whether the last solve ended with an early polish kept.
    pub(crate) ended_early: bool,
    /// The iterate a polish started from ([`super::polish`]).
    pub(crate) kept: KeptIterate<NX, NU, N, MS>,
    /// Iterations used by the last solve.
    pub iterations: usize,
}

/// The average complementarity t·λ must fall below this fraction of the tolerance, unless
/// every pair is resolved (below): a row that is only weakly active (both t and λ small) makes
/// the solution's error grow like √μ, so μ is driven further than the residuals for the
/// solution to be accurate to about the tolerance.
///
/// The alternative test, every pair's min(t, λ) at most the tolerance, says the same directly:
/// the iterate is then a solution of the QP with each active side's bound moved by its slack t
/// (at most the tolerance) and each inactive side's multiplier λ (at most the tolerance) set
/// to zero, perturbations within those the residual tests accept. It ends the solve one
/// iteration earlier where the last step leaves every pair resolved but μ just above the
/// threshold (on the flagship's replayed closed loops: a mean of 7.0 QP iterations per
/// real-time step at N = 40 without it, 6.6 with it).
const COMPLEMENTARITY_FACTOR: f64 = 1e-5;

/// How many early polishes a solve may try ([`Ipm::polish_due`]): one that comes too early
/// (the active set not yet settled) is not kept, and a later one may be.
const EARLY_POLISHES: u8 = 3;

/// An early polish after one that was not kept waits for μ to fall below this fraction of
/// μ at that one.
const EARLY_POLISH_DECREASE: f64 = 0.1;

/// With the average complementarity below [`COMPLEMENTARITY_FACTOR`] times the tolerance, every
/// pair's min(t, λ) must still be at most this many times the tolerance: the average over
/// hundreds of resolved pairs can hide one weakly active row (the point mass's terminal speed
/// limit, t = 8e-7 and λ = 2e-5 at μ = 8e-14, left the inputs 8e-6 from Clarabel's). The
/// iterate then solves the QP with each bound moved, or multiplier zeroed, by at most this
/// many tolerances.
const UNRESOLVED_FACTOR: f64 = 10.0;

/// The least curvature the tests weigh the dual side by ([`plan_curvature`]): below it, a
/// dual residual scaled by the curvature would fall under the residuals' rounding.
const CURVATURE_FLOOR: f64 = 1e-4;

/// The curvature c ∈ [`CURVATURE_FLOOR`], 1] the convergence tests weigh the dual side by,
/// from a lower bound on the objective's curvature in the inputs ([`curvature_bound`]): 1 at a
/// curvature of 1 or more, and where the stage blocks bound none (an input without a weight: its
/// plan is not unique anyway).
///
/// The tests bound the plan's error, not the residuals alone. With the objective's Hessian H ⪰
/// c·I, a dual residual r_d moves the plan by up to ‖r_d‖/c, and so does a multiplier λ that a
/// solution has zero (its pair's smaller member): the tests hold r_d to c·tol of its scale, and
/// every pair (t, λ) to min(t, λ/c) within the tolerance. At c = 1 these are the tests of the
/// residuals themselves; on six inputs of weight 0.01 (c = 0.02) the residual tests left the
/// inputs 2–5e-6 from Clarabel's (`ipm_weak_inputs.yaml`), a pair with t = λ/c. The
/// curvature of the rows' sides (their barrier weights) adds to H only along the rows held,
/// which the pairs' test covers.
fn plan_curvature(bound: f64) -> f64 {
    if bound > 0.0 {
        larger(smaller(bound, 1.0), CURVATURE_FLOOR)
    } else {
        1.0
    }
}

/// A step (the longer of primal and dual) below this length, from an iterate that meets the
/// tolerance with the plain complementarity test μ ≤ tol, ends the solve there: the direction
/// is lost to rounding, as after a failed factorisation (where the same test accepts the
/// iterate). Without it, on the cart-pole's soft state boxes at μ ≈ 4e-13, one step of
/// length ~1e-4 along a wrong direction threw the residuals back to 1 and the solve ended
/// at the cap.
const STALLED_STEP: f64 = 1e-3;

/// What the tests of one iteration read off the residuals at its iterate
/// ([`Ipm::measures`]).
struct Measures {
    /// The largest primal residual.
    rp_max: f64,
    /// The largest dual residual (and soft-violation residual r_s), and the scale it is
    /// measured against.
    rd_max: f64,
    scale_d: f64,
    /// The average complementarity over `pairs` pairs.
    mu: f64,
    pairs: usize,
    /// The largest min(t, λ) over the pairs.
    unresolved: f64,
    /// The largest min(t, λ/c) over the pairs, and c ([`plan_curvature`]).
    plan_unresolved: f64,
    curvature: f64,
    /// The largest multiplier of a hard side.
    hard_lambda_max: f64,
    /// Whether the residuals, the iterate and μ are finite.
    finite: bool,
}

impl Measures {
    /// The primal and dual residuals within the tolerance.
    fn residuals_met(&self, tol: f64) -> bool {
        self.rp_max <= tol && self.rd_max <= tol * self.scale_d
    }

    /// The tolerance met with the plain complementarity test μ ≤ tol: an iterate to accept
    /// where the method cannot go on.
    fn acceptable(&self, tol: f64) -> bool {
        self.residuals_met(tol) && self.mu <= tol
    }

    /// [`QpStatus::Solved`] if the iterate is [acceptable](Self::acceptable), else a numerical
    /// failure.
    fn accepted_or_failed(&self, tol: f64) -> QpStatus {
        if self.acceptable(tol) {
            QpStatus::Solved
        } else {
            QpStatus::NumericalFailure
        }
    }

    /// The residuals met and every pair resolved ([`COMPLEMENTARITY_FACTOR`],
    /// [`UNRESOLVED_FACTOR`]), the dual side weighed by the curvature ([`plan_curvature`]):
    /// the plan is then within about the tolerance of the solution's. The solve is done if
    /// the gap is within the tolerance of the objective too ([`Ipm::verdict`]).
    fn converged(&self, tol: f64) -> bool {
        self.rd_max <= self.curvature * tol * self.scale_d
            && self.pairs_converged(tol, self.plan_unresolved)
            && self.residuals_met(tol)
    }

    /// [`Self::converged`] at unit curvature: the residuals' tests alone, after which a
    /// weakly curved problem's answer is polished ([`Ipm::polished`]), and which an iterate
    /// that cannot be tightened further (at the cap) is accepted by.
    fn residuals_converged(&self, tol: f64) -> bool {
        self.residuals_met(tol) && self.pairs_converged(tol, self.unresolved)
    }

    /// Near enough to the end to polish ([`Ipm::polished`]): the residuals met, and every pair
    /// resolved to the tolerance or μ below [`COMPLEMENTARITY_FACTOR`] of it. There only weakly
    /// active pairs are left, which the polish decides: on the two-zone thermal problem
    /// (`ipm_weakly_active_row.yaml`) one fell only as √μ (min(t, λ) 2e-7 at μ = 4e-15) and the
    /// solve ended at the cap; polished at μ below 1e-14 it is solved.
    fn polishable(&self, tol: f64) -> bool {
        self.residuals_met(tol)
            && (self.unresolved <= tol || self.mu <= COMPLEMENTARITY_FACTOR * tol)
    }

    /// Every pair resolved, `unresolved` the largest pair's measure: within the tolerance, or
    /// within [`UNRESOLVED_FACTOR`] of it once μ is below [`COMPLEMENTARITY_FACTOR`] of it.
    fn pairs_converged(&self, tol: f64, unresolved: f64) -> bool {
        unresolved <= tol
            || (self.mu <= COMPLEMENTARITY_FACTOR * tol && unresolved <= UNRESOLVED_FACTOR * tol)
    }

    /// The duality gap μ · pairs.
    fn gap(&self) -> f64 {
        self.mu * self.pairs as f64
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
    const SIZES_AGREE: () = assert!(
        NZ == N * NU && MS == 2 * NC * (N + 1),
        "NZ must equal N * NU and MS 2 * NC * (N + 1)"
    );

    /// A zero workspace built directly on the heap, every page of it written (no page faults
    /// in the first solve: [`super::workspace`]).
    pub fn boxed() -> Box<Self> {
        let () = Self::SIZES_AGREE;
        // SAFETY: every field is an array of `f64`, of `usize`, of `u16`, of `Side` (a struct of
        // `f64`, `usize` and `bool`), of `SoftPart` (of `f64`), a struct of such arrays, a `bool` or a `usize`; the
        // all-zero bit pattern is valid for each.
        unsafe { zeroed_box() }
    }

    /// Solves `qp` from the inputs in `self.u` (the caller's warm start, or zero), projected
    /// onto the hard input bounds. Whatever the status, the inputs left in `self.u` satisfy the
    /// hard simple input bounds exactly ([`Self::project_inputs`]), and when the status is
    /// `Solved` or `MaxIterations` they and the states in `self.x` are finite.
    pub fn solve(&mut self, qp: &StageQp<NX, NU, NC, N>, settings: &QpSettings) -> QpStatus {
        self.solve_with(qp, settings, EARLY_POLISHES)
    }

    /// [`Self::solve`] without the early polish: the iterations it saves, for a test.
    #[cfg(test)]
    pub(crate) fn solve_without_early_polish(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        settings: &QpSettings,
    ) -> QpStatus {
        self.solve_with(qp, settings, 0)
    }

    /// [`Self::solve`] with at most `early_polishes` early polishes ([`Self::polish_due`]).
    fn solve_with(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        settings: &QpSettings,
        early_polishes: u8,
    ) -> QpStatus {
        // `iterate` projects the start onto the hard input bounds as it collects the sides.
        let status = self.iterate(qp, settings, early_polishes);
        self.project_onto_sides();
        qp.simulate(&self.u, &mut self.x);
        let finite = all_finite(self.u.as_flattened()) && all_finite(self.x.as_flattened());
        self.remember_duals();
        self.warm_duals = false;
        match status {
            QpStatus::Solved | QpStatus::MaxIterations if !finite => QpStatus::NumericalFailure,
            s => s,
        }
    }

    /// The interior-point iteration from the inputs in `self.u`, until the tolerance, a
    /// certificate, a numerical failure or the iteration cap: at every iterate its measures,
    /// the tests that may end the solve before a step ([`Self::verdict`]), the direction, the
    /// tests on it ([`Self::verdict_on_direction`]), the step.
    fn iterate(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        settings: &QpSettings,
        early_polishes: u8,
    ) -> QpStatus {
        self.curvature = plan_curvature(curvature_bound(qp));
        self.polish_pending = self.curvature < 1.0;
        self.polish_at_stop = self.polish_pending;
        self.polish_fallback = false;
        self.polish_early = early_polishes;
        self.polish_early_mu = f64::INFINITY;
        self.ended_early = false;
        match self.iterate_steps(qp, settings) {
            QpStatus::NumericalFailure | QpStatus::MaxIterations if self.polish_fallback => {
                self.restore_iterate();
                QpStatus::Solved
            }
            status => status,
        }
    }

    /// The iteration of [`Self::iterate`], from the start to its status.
    fn iterate_steps(&mut self, qp: &StageQp<NX, NU, NC, N>, settings: &QpSettings) -> QpStatus {
        self.initialise(qp);
        self.dynamics_structure(qp);
        let gradient_scale = 1.0 + max_abs_gradient(qp);
        self.iterations = 0;
        for it in 0..settings.max_iterations {
            let m = self.measures(qp, gradient_scale);
            if self.polish_due(qp, &m, settings.tolerance)
                && self.polished(qp, &m, settings, gradient_scale)
            {
                // The polish's Newton step counts as an iteration.
                self.iterations = it + 1;
                return QpStatus::Solved;
            }
            let verdict = self.verdict(qp, settings, &m).or_else(|| {
                let (primal, dual) = self.predictor_corrector(qp, m.mu, m.pairs);
                let verdict = self.verdict_on_direction(&m, settings.tolerance, primal, dual);
                if verdict.is_none() {
                    self.take_step(primal, dual);
                }
                verdict
            });
            if let Some(status) = verdict {
                self.iterations = it;
                return status;
            }
            self.iterations = it + 1;
        }
        // The iterate of the last step allowed is measured too: converged there, the cap was
        // enough (a solve that needs exactly `max_iterations` steps is solved), and so it is
        // where it meets the residuals' tests (the plan's could not be met in time).
        let m = self.measures(qp, gradient_scale);
        if self.solved(qp, &m, settings.tolerance)
            || self.residuals_solved(qp, &m, settings.tolerance)
        {
            QpStatus::Solved
        } else {
            QpStatus::MaxIterations
        }
    }

    /// Whether the iterate measured by `m` is a solution: finite, its residuals and
    /// complementarity within `tol` with the dual side weighed by the curvature
    /// ([`Measures::converged`]), and its duality gap within `tol` of the objective's size.
    fn solved(&self, qp: &StageQp<NX, NU, NC, N>, m: &Measures, tol: f64) -> bool {
        m.finite && m.converged(tol) && self.gap_closed(qp, m, tol)
    }

    /// [`Self::solved`] by the residuals' tests alone ([`Measures::residuals_converged`]).
    fn residuals_solved(&self, qp: &StageQp<NX, NU, NC, N>, m: &Measures, tol: f64) -> bool {
        m.finite && m.residuals_converged(tol) && self.gap_closed(qp, m, tol)
    }

    /// The duality gap within `tol` of the objective's size.
    fn gap_closed(&self, qp: &StageQp<NX, NU, NC, N>, m: &Measures, tol: f64) -> bool {
        m.gap() <= tol * (1.0 + self.objective(qp).abs())
    }

    /// Whether to polish the iterate measured by `m` ([`super::polish`]): it is not solved by
    /// the plan's tests, and either near the end ([`Measures::polishable`]) with no polish
    /// tried yet, or solved by the residuals' tests with no polish tried from such an iterate
    /// (where the curvature is below 1: [`Self::polish_pending`]), or, up to
    /// [`EARLY_POLISHES`] times a solve at any curvature, as soon as its primal and dual
    /// residuals meet the tolerance ([`Self::polish_early`]). No early polish is tried once a
    /// polish not kept has left an iterate to fall back on ([`Self::polish_fallback`]): the
    /// early one would replace it with an iterate that may not meet the residuals' tests.
    ///
    /// The early polish ends a solve as soon as the active set is known, instead of after the
    /// iterations that drive the complementarity from there to [`COMPLEMENTARITY_FACTOR`]
    /// times the tolerance. On the flagship's replayed closed loops (`replay_horizontal`, all
    /// 490 steps) the QP iterations fell from 2 754 to 2 516 at N = 40 (the most per step 21
    /// to 18), 2 363 to 2 264 at N = 10; one step of `waves` from 13 to 10, another from 21
    /// to 14. Once only, and not before the duality gap closed, it saved 80 at N = 40: a
    /// polish tried too early (μ 6e-5, the active set not yet settled) is not kept, and a
    /// later one is ([`EARLY_POLISHES`]). It is kept only where it solves the QP, as every
    /// polish ([`Self::polished`]); where it is not kept, the iteration goes on with the
    /// polishes near the end still to try.
    fn polish_due(&self, qp: &StageQp<NX, NU, NC, N>, m: &Measures, tol: f64) -> bool {
        // The early polish does not wait for the duality gap: the polished iterate must close
        // it to be kept.
        let late = self.polish_late_due(m, tol) && self.gap_closed(qp, m, tol);
        let early = self.polish_early > 0
            && !self.polish_fallback
            && m.residuals_met(tol)
            && m.mu <= EARLY_POLISH_DECREASE * self.polish_early_mu;
        (late || early) && m.finite && !self.solved(qp, m, tol)
    }

    /// Whether a polish near the end is due ([`Self::polish_due`] without the early one).
    fn polish_late_due(&self, m: &Measures, tol: f64) -> bool {
        (self.polish_pending && m.polishable(tol))
            || (self.polish_at_stop && m.residuals_converged(tol))
    }

    /// Polishes the iterate measured by `m` on its active set ([`Self::polish_step`]) and keeps
    /// the result if it is solved by the plan's tests and optimal ([`Self::polish_holds`]);
    /// else restores the iterate and its residuals for the iteration to go on, the iterate
    /// kept as the answer to fall back on if it met the residuals' tests (where the solve used
    /// to end).
    fn polished(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        m: &Measures,
        settings: &QpSettings,
        gradient_scale: f64,
    ) -> bool {
        let tol = settings.tolerance;
        let start_solved = self.residuals_solved(qp, m, tol);
        self.polish_early = self.polish_early.saturating_sub(1);
        self.polish_early_mu = m.mu;
        let late = self.polish_late_due(m, tol);
        if late {
            self.polish_pending = false;
            self.polish_at_stop &= !start_solved;
        }
        let kept = self.polish_step(qp, settings) && {
            let polished = self.measures(qp, gradient_scale);
            self.solved(qp, &polished, tol) && self.polish_holds(tol)
        };
        if !kept {
            self.restore_iterate();
            let _ = self.residuals(qp);
            self.polish_fallback = start_solved;
        }
        self.ended_early = kept && !late;
        kept
    }

    /// The residuals at the iterate (whose states `initialise` and `take_step` keep) and what
    /// the iteration's tests read off them; the dual residual ∇f + Gᵀλ (and r_s in the soft
    /// violations) measured against the size of its terms, 1 + max |∇f| (`gradient_scale`)
    /// plus the largest multiplier times the largest coefficient.
    fn measures(&mut self, qp: &StageQp<NX, NU, NC, N>, gradient_scale: f64) -> Measures {
        let sides = self.residuals(qp);
        let rd_max = self
            .rd
            .iter()
            .flatten()
            .fold(sides.rs_max, |a, v| larger(a, v.abs()));
        // Sums propagate NaN, where maxima would skip it.
        let rd_sum: f64 = self.rd.iter().flatten().map(|v| v.abs()).sum();
        let x_sum: f64 = self.x.iter().flatten().chain(self.u.iter().flatten()).sum();
        Measures {
            rp_max: sides.rp_max,
            rd_max,
            scale_d: gradient_scale + sides.lambda_max * self.coefficient_scale,
            mu: sides.mu,
            pairs: sides.pairs,
            unresolved: sides.unresolved,
            plan_unresolved: sides.plan_unresolved,
            curvature: self.curvature,
            hard_lambda_max: sides.hard_lambda_max,
            finite: sides.rp_max.is_finite()
                && rd_sum.is_finite()
                && x_sum.is_finite()
                && sides.mu.is_finite(),
        }
    }

    /// The status a solve ends with at an iterate measured by `m`, before a step: a
    /// numerical failure (a residual not finite), solved, a certificate of primal or dual
    /// infeasibility, or a factorisation that failed (the iterate, untouched, is the answer if
    /// it meets the plain test, [`Measures::acceptable`]). `None` to go on, the Newton system
    /// factorised.
    fn verdict(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        settings: &QpSettings,
        m: &Measures,
    ) -> Option<QpStatus> {
        let tol = settings.tolerance;
        if !m.finite {
            Some(QpStatus::NumericalFailure)
        } else if self.solved(qp, m, tol) {
            Some(QpStatus::Solved)
        } else if self.primal_infeasible(qp, m.hard_lambda_max) {
            Some(QpStatus::PrimalInfeasible)
        } else if self.u.iter().flatten().any(|v| v.abs() > 1e12) {
            Some(QpStatus::DualInfeasible)
        } else if !self.factor(qp, settings) {
            Some(m.accepted_or_failed(tol))
        } else {
            None
        }
    }

    /// The status a solve ends with on the direction of lengths (`primal`, `dual`) from an
    /// iterate measured by `m`: one the factorisation could not resolve (not finite) keeps the
    /// iterate, accepted if it meets the plain test; a step shorter than [`STALLED_STEP`] from
    /// an iterate that meets it ends the solve there (rounding has taken over the direction:
    /// the barrier weights near 1e15 at μ ≈ 1e-13, and no further iteration can tighten the
    /// iterate). `None` to take the step.
    fn verdict_on_direction(
        &self,
        m: &Measures,
        tol: f64,
        primal: f64,
        dual: f64,
    ) -> Option<QpStatus> {
        let finite = primal.is_finite() && dual.is_finite();
        if !finite || !all_finite(self.du.as_flattened()) {
            Some(m.accepted_or_failed(tol))
        } else if primal.max(dual) < STALLED_STEP && m.acceptable(tol) {
            Some(QpStatus::Solved)
        } else {
            None
        }
    }

    /// Mehrotra's predictor–corrector on the factorised Newton system, at complementarity `mu`
    /// over `m_total` pairs: the affine direction, the centring target σμ from how far it gets
    /// (σ = (μ_aff/μ)², the square rather than Mehrotra's cube: on the flagship's replayed
    /// closed loops 2 411 → 2 381 QP iterations at N = 10, 2 314 → 2 298 at N = 20, 2 808 →
    /// 2 797 at N = 40, 2 903 → 2 881 at N = 80, the largest at N = 10 26 → 14), the
    /// corrected direction (with the affine step's second-order term), and the step lengths
    /// along it: 0.995 of the way to the boundary far from the solution, closer to 1 as μ falls,
    /// so that the last iterations converge as fast as the predictor allows.
    ///
    /// The primal step (inputs, slacks, soft violations) and the dual step (multipliers) have
    /// lengths of their own, each to its own boundary ([`super::step::StepLimits`]). With one
    /// common length the method can cycle: when both sides of a simple bound carry large
    /// multipliers (the iterate near one side, the far side's product t·λ far above μ), the
    /// step that takes the input into the interior drives the near side's small multiplier
    /// negative long before the primal step is done, the common length is cut to a few
    /// percent, and the second-order term of that truncated affine step makes the corrector
    /// throw the input across to the other side; the next iteration mirrors it. Traced on the
    /// flagship's horizontal QPs (the boat's thrust at the last stage, μ stuck near 0.06 for
    /// 90 iterations). Separate lengths are the usual practice for linear programs; for a QP
    /// the dual residual after the step is (1 − α_d)·r_d + (α_p − α_d)·H·Δu rather than
    /// (1 − α)·r_d, which is safe here because every iteration recomputes the residuals from
    /// the iterate (and the predictor's complementarity uses both lengths).
    fn predictor_corrector(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        mu: f64,
        m_total: usize,
    ) -> (f64, f64) {
        // Predictor (affine scaling).
        let (primal, dual) = self.direction(qp, false, |s| s.lambda * s.t, |p| p.lambda2 * p.t2);
        let mu_aff = if m_total > 0 {
            self.mu_after(primal.min(1.0), dual.min(1.0)) / m_total as f64
        } else {
            0.0
        };
        let sigma = if mu > 0.0 {
            (mu_aff / mu).powi(2).min(1.0)
        } else {
            0.0
        };
        let target = sigma * mu;
        // Corrector, with the second-order term of the affine step.
        let (primal, dual) = self.direction(
            qp,
            true,
            |s| s.lambda * s.t + s.dl * s.dt - target,
            |p| p.lambda2 * p.t2 + p.dl2 * p.dt2 - target,
        );
        let (primal, dual) = self.centrality_correctors(qp, target, primal, dual);
        let fraction = larger(STEP_FRACTION, (1.0 - mu).min(MAX_STEP_FRACTION));
        ((fraction * primal).min(1.0), (fraction * dual).min(1.0))
    }
}
