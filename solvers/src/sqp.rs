//! The nonlinear MPC method, in the manner of ACADO: multiple shooting over N intervals, the
//! problem's integrator with exact sensitivities, Gauss–Newton Hessians of the least-squares
//! costs, and the stage-wise QP solved by the interior-point method of [`super::ipm`].
//!
//! Real-time iterations split the work: [`Sqp::preparation`] integrates, differentiates and
//! forms the QP before the new state is known; [`Sqp::feedback`] sets the initial-state step,
//! solves the QP and expands the solution as soon as the state arrives. The next preparation
//! starts from the solution shifted by one stage. [`Sqp::solve_to_convergence`] runs full SQP
//! for offline use and tests, globalised by an adaptive Levenberg–Marquardt term (`Damping`)
//! and a backtracking line search on an ℓ1 merit, its globalised QPs on the Hessian of the
//! Lagrangian ([`super::lagrangian`]). What the method needs of a problem — its integrator,
//! input bounds, linearisation and objective — comes through [`Shooting`].

use core::marker::PhantomData;

use super::data::StageQp;
use super::ipm::Ipm;
use super::kernels::{all_finite, dot, larger};
use super::lagrangian::{self, ACTIVE_HOLD, Multipliers, PROJECTION_FLOOR};
use super::settings::QpSettings;
use super::status::QpStatus;

/// What the shooting method needs of a problem with NX states, NU inputs, NP online
/// parameters, NC rows per stage and horizon N.
pub trait Shooting<
    const NX: usize,
    const NU: usize,
    const NP: usize,
    const NC: usize,
    const N: usize,
>
{
    /// The state after one sample interval from `x` under input `u`.
    fn step(x: &[f64; NX], u: &[f64; NU], p: &[f64; NP]) -> [f64; NX];

    /// The state after one interval and its exact Jacobians ∂x⁺/∂x, ∂x⁺/∂u.
    #[allow(clippy::type_complexity)]
    fn step_jacobian(
        x: &[f64; NX],
        u: &[f64; NU],
        p: &[f64; NP],
    ) -> ([f64; NX], [[f64; NX]; NX], [[f64; NU]; NX]);

    /// Lower and upper bound of every input.
    fn input_bounds(p: &[f64; NP]) -> [(f64, f64); NU];

    /// Lower and upper bound of every state (±∞ where unbounded).
    fn state_bounds(p: &[f64; NP]) -> [(f64, f64); NX];

    /// Fills the cost terms and rows of stage `k < N` of `qp`, linearised at `(x, u)` (`lm`: a
    /// Levenberg–Marquardt term on the Hessian's diagonal); returns the stage cost there.
    fn stage(
        qp: &mut StageQp<NX, NU, NC, N>,
        k: usize,
        x: &[f64; NX],
        u: &[f64; NU],
        p: &[f64; NP],
        lm: f64,
    ) -> f64;

    /// Fills the terminal cost and rows of `qp`, linearised at `x`; returns the terminal cost.
    fn terminal(qp: &mut StageQp<NX, NU, NC, N>, x: &[f64; NX], p: &[f64; NP], lm: f64) -> f64;

    /// The objective of stage k < N at `(x, u)`, soft rows' penalties included.
    fn stage_objective(x: &[f64; NX], u: &[f64; NU], p: &[f64; NP]) -> f64;

    /// The objective of stage N at `x`, soft rows' penalties included.
    fn terminal_objective(x: &[f64; NX], p: &[f64; NP]) -> f64;
}

/// The options of the method that come from the spec.
#[derive(Clone, Copy, Debug)]
pub struct SqpOptions {
    /// Iteration cap of full SQP.
    pub max_iterations: usize,
    /// Step tolerance of full SQP, relative to the trajectory's size.
    pub tolerance: f64,
    /// Whether a real-time iteration starts its QP's multipliers from the last ones, shifted.
    pub warm_start: bool,
    /// Levenberg–Marquardt term added to the Gauss–Newton Hessian's diagonal.
    pub levenberg_marquardt: f64,
    /// When a QP is primal infeasible: the slack weights (L1, L2) its hard rows on states get
    /// for a second solve ([`StageQp::relax_state_rows`]); `None` to fail instead.
    pub relax_state_rows: Option<(f64, f64)>,
}

/// A failed iteration: the QP's status (`None`: the input held a value that is not finite) and
/// the interior-point iterations used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SqpFailure {
    /// Why the QP failed (never `Solved` or `MaxIterations`); `None` for a non-finite input.
    pub status: Option<QpStatus>,
    /// Interior-point iterations of the failing QP.
    pub iterations: usize,
}

/// How many times the largest costate of the QP's solution the weight of the shooting gaps in
/// the line search's merit function is at least: the exact ℓ1 merit decreases along the QP's
/// step once the weight exceeds the costates, and a weight far above them rejects the full
/// steps whose gaps are only second order (a fixed 1e4 had a pendulum swing-up backtracking to
/// 1/8 steps for 50 iterations).
const MERIT_COSTATE_FACTOR: f64 = 2.0;

/// The least weight of the shooting gaps in the merit function.
const MERIT_GAP_WEIGHT_MIN: f64 = 1.0;

/// Armijo's constant of full SQP's line search: a step α is taken when it decreases the merit
/// by at least this fraction of α times the decrease the QP predicted for the full step.
const ARMIJO: f64 = 1e-4;

/// Full SQP's adaptive Levenberg–Marquardt term (the trust-region rule of Moré, on the merit):
/// after each step, the ratio ρ of the merit's actual decrease to the QP's predicted one sets
/// the damping of the next QP's Hessian. A ratio below [`RATIO_POOR`] raises it
/// ([`DAMPING_RAISE`] times, to at least [`DAMPING_MIN`] of the Hessian's scale); one above
/// [`RATIO_GOOD`] lowers it ([`DAMPING_LOWER`] times, to zero below that least value).
///
/// Gauss–Newton leaves out the residuals' curvature: where the residuals stay large at the
/// solution (a goal the horizon cannot reach) the Gauss–Newton Hessian can be far below the
/// true one, full steps overshoot (the unicycle from rest with a goal 4 m away: full steps
/// never converge, and halving them alone crawled at an objective's plateau through 2000
/// iterations); the damping stands in for the missing curvature, and at a solution any
/// damping leaves the fixed point where it is.
#[derive(Clone, Copy, Debug)]
struct Damping {
    /// The term added to the spec's Levenberg–Marquardt term.
    mu: f64,
    /// Its least value when not zero ([`DAMPING_MIN`] times the Hessian's scale).
    floor: f64,
    /// The Hessian's scale (its largest diagonal entry at the first linearisation).
    scale: f64,
}

/// The ratio of actual to predicted merit decrease below which the damping rises.
const RATIO_POOR: f64 = 0.25;

/// The ratio above which the damping falls.
const RATIO_GOOD: f64 = 0.75;

/// The factor by which a poor step raises the damping.
const DAMPING_RAISE: f64 = 4.0;

/// The factor by which a good step lowers the damping.
const DAMPING_LOWER: f64 = 1.0 / 3.0;

/// The least fraction of a QP's step the line search tries.
const LINE_SEARCH_FLOOR: f64 = 1e-3;

/// The fraction of a QP's step below which a line search that backed off judges the step
/// poor, whatever the model's ratio: on a QP of the Lagrangian's Hessian the damping then rises.
const LINE_SEARCH_POOR: f64 = 0.25;

/// The least damping (when not zero), relative to the Hessian's scale.
const DAMPING_MIN: f64 = 1e-4;

/// The largest damping, relative to the Hessian's scale.
const DAMPING_MAX: f64 = 1e8;

/// How far, relative to the merit, a step may raise the merit and still be taken whole: the
/// QP's accuracy. An interior-point solution stays about its tolerance inside the bounds it
/// meets, so at a solution on an input bound each QP step leaves the bound by some 1e-7 and
/// raises the merit by as much; within this slack such steps are taken (without it the line
/// search backed off every one to its floor, and full SQP never stopped).
const MERIT_SLACK: f64 = 1e-9;

/// A merit decrease, relative to the merit, that rounding cannot tell from zero (the merit's
/// rounding is a few 1e-15 of it; the ratio of a larger predicted decrease is known to 0.05).
const PREDICTION_NOISE: f64 = 1e-13;

impl Damping {
    /// No damping yet (the Hessian's scale unknown).
    fn undamped() -> Self {
        Self {
            mu: 0.0,
            floor: 0.0,
            scale: 0.0,
        }
    }

    /// Sets the scale from the Hessian's largest diagonal entry `h` (1 if it is not positive).
    fn scale_to(&mut self, h: f64) {
        self.scale = if h > 0.0 && h.is_finite() { h } else { 1.0 };
        self.floor = DAMPING_MIN * self.scale;
    }

    /// How much longer an undamped step would be than a damped one, at most: 1 + μ/scale.
    fn step_factor(&self) -> f64 {
        if self.scale > 0.0 {
            1.0 + self.mu / self.scale
        } else {
            1.0
        }
    }

    /// The damping after a step that decreased the merit by `actual` where the QP predicted
    /// `predicted`, from a merit of `before`. A prediction that is not above the merit's
    /// rounding ([`PREDICTION_NOISE`] of the merit) says nothing and leaves the damping alone:
    /// near a solution the actual decrease is rounding, and a QP solved to its tolerance can
    /// end slightly above its start (judged, such steps raised the damping without bound at a
    /// converged plan, to 1e166 in 400 iterations, until a QP failed).
    fn update(&mut self, actual: f64, predicted: f64, before: f64) {
        if predicted <= PREDICTION_NOISE * (1.0 + before.abs()) {
            return;
        }
        let ratio = actual / predicted;
        if ratio.is_nan() || ratio < RATIO_POOR {
            self.raise();
        } else if ratio > RATIO_GOOD {
            self.lower();
        }
    }

    /// Raises the damping by [`DAMPING_RAISE`], to at least its least value and at most
    /// [`DAMPING_MAX`] of the scale.
    fn raise(&mut self) {
        self.mu = (self.mu * DAMPING_RAISE)
            .max(self.floor)
            .min(DAMPING_MAX * self.scale);
    }

    /// Lowers the damping by [`DAMPING_LOWER`], to zero below its least value.
    fn lower(&mut self) {
        self.mu *= DAMPING_LOWER;
        if self.mu < self.floor {
            self.mu = 0.0;
        }
    }
}

/// The largest contraction rate of full SQP's steps that [`Contraction`] credits: a rate
/// closer to 1 is taken as this one.
const CONTRACTION_MAX: f64 = 0.99;

/// How far full SQP's plan is from the solution it converges to, estimated from its steps: a
/// linearly converging iteration whose steps shrink by the rate r is about s·r/(1 − r) from
/// its limit after a step s, and the plan after the step is what is returned. Gauss–Newton's
/// rate is small where the residuals are small at the solution and near 1 where they are not
/// (the unicycle from rest: steps of 1e-8 with plans still 1e-6 from the solution, stopped on
/// the step alone); the estimate makes the tolerance one on the distance there.
#[derive(Clone, Copy, Debug)]
struct Contraction {
    /// The last full step's length (as the undamped step would be), 0 before the first.
    last: f64,
    /// The damping of the QP that gave it.
    mu: f64,
}

impl Contraction {
    /// Before the first step.
    fn new() -> Self {
        Self { last: 0.0, mu: 0.0 }
    }

    /// The estimated distance to the solution after a step of length `step` (as the undamped
    /// step would be) taken as the fraction `alpha` of the QP's step, of damping `mu`;
    /// remembers the step if it was taken whole (a backed-off step says nothing of the rate).
    /// A step of another damping than the last one's says nothing of the rate either: a
    /// damping raised fourfold shortens the weakly curved directions' steps about fourfold,
    /// far more than [`Damping::step_factor`] allows for (a stiff plant's steps shrinking by
    /// 0.99 an iteration, read as a rate of 0.25 where the damping rose: full SQP stopped
    /// 1e-5 from its solution), so the estimate waits for the next step.
    fn distance(&mut self, step: f64, alpha: f64, mu: f64) -> f64 {
        if alpha != 1.0 {
            self.last = 0.0;
            return f64::INFINITY;
        }
        if mu != self.mu {
            (self.last, self.mu) = (step, mu);
            return f64::INFINITY;
        }
        let rate = if self.last > 0.0 {
            (step / self.last).min(CONTRACTION_MAX)
        } else {
            0.0
        };
        self.last = step;
        step.max(step * rate / (1.0 - rate))
    }
}

/// Full SQP's first phase: full Gauss–Newton steps, with the plan of least merit they found
/// and the progress of their lengths.
#[derive(Clone, Copy)]
struct FullSteps<const NX: usize, const NU: usize, const N1: usize, const N: usize> {
    /// The states of the plan of least merit.
    xs: [[f64; NX]; N1],
    /// Its inputs.
    us: [[f64; NU]; N],
    /// The full steps since it was found.
    since: usize,
    /// The shortest full step so far that was at most half the one before it.
    shortest: f64,
    /// The full steps since that one.
    halved: usize,
}

/// How many full steps in a row full SQP's first phase takes without finding a plan of lesser
/// merit before it returns to the best and globalises (three times as many without a step
/// half as long as the shortest before). A truck and trailer reversing, whose full steps
/// converge in 32 with the merit above its best for more than five in a row, took 299
/// iterations globalised at 5; at 12 it takes the full steps' way.
const FULL_STEP_PATIENCE: usize = 12;

/// The method's state: the QP and its solver, allocated once, and the trajectory it
/// linearises around. `N1` must equal `N + 1` (the stages 0 … N of states and parameters),
/// `NV` must equal `NX + NU` (the variables of a stage).
pub struct Sqp<
    M,
    const NX: usize,
    const NU: usize,
    const NP: usize,
    const NC: usize,
    const N: usize,
    const N1: usize,
    const NV: usize,
    const NZ: usize,
    const MS: usize,
> {
    /// The QP formed by the last preparation.
    pub qp: Box<StageQp<NX, NU, NC, N>>,
    /// The interior-point method and its iterate.
    pub ipm: Box<Ipm<NX, NU, NC, N, NZ, MS>>,
    /// The QP settings.
    pub settings: QpSettings,
    /// The spec's options.
    pub options: SqpOptions,
    /// Shooting nodes x_0 … x_N (the linearisation point before a feedback, the solution
    /// after it).
    pub xs: [[f64; NX]; N1],
    /// Inputs u_0 … u_{N−1}.
    pub us: [[f64; NU]; N],
    /// Online parameters of stages 0 … N.
    pub online: [[f64; NP]; N1],
    /// Whether the last QP had its hard rows on states relaxed (it was infeasible with them).
    pub relaxed: bool,
    /// The last QP's multipliers, read by full SQP for the Hessian of the Lagrangian.
    multipliers: Box<Multipliers<NX, NC, N1>>,
    /// Whether `xs`, `us` hold a trajectory (else the next solve starts from x0 at rest).
    has_guess: bool,
    /// Whether the guess is the last solution, to be shifted by one stage before use.
    shift_pending: bool,
    /// Whether `preparation` has run for the current guess.
    prepared: bool,
    model: PhantomData<M>,
}

impl<
    M: Shooting<NX, NU, NP, NC, N>,
    const NX: usize,
    const NU: usize,
    const NP: usize,
    const NC: usize,
    const N: usize,
    const N1: usize,
    const NV: usize,
    const NZ: usize,
    const MS: usize,
> Sqp<M, NX, NU, NP, NC, N, N1, NV, NZ, MS>
{
    const SIZES_AGREE: () = assert!(
        N1 == N + 1 && NV == NX + NU,
        "N1 must equal N + 1, NV must equal NX + NU"
    );

    /// Allocates the method with the given settings, the online parameters at `online`.
    pub fn new(settings: QpSettings, options: SqpOptions, online: [f64; NP]) -> Self {
        let () = Self::SIZES_AGREE;
        Self {
            qp: StageQp::boxed(),
            ipm: Ipm::boxed(),
            settings,
            options,
            xs: [[0.0; NX]; N1],
            us: [[0.0; NU]; N],
            online: [online; N1],
            relaxed: false,
            multipliers: Box::new(Multipliers::new()),
            has_guess: false,
            shift_pending: false,
            prepared: false,
            model: PhantomData,
        }
    }

    /// Forgets the trajectory and its QP's multipliers, so the next solve starts cold from x0
    /// at rest. (The multipliers of the last plan's QP would be no start for the QP at the cold
    /// guess: the randomised suite's solves after `reset()` from unrelated instances found 1
    /// of 35 000 capped with them, none without.)
    pub fn reset(&mut self) {
        self.forget_plan();
    }

    /// Sets the trajectory the next preparation linearises around (no shift). The last QP's
    /// multipliers are no start for the QP around an unrelated trajectory (kept, they stalled
    /// a reviewer's N = 2 pendulum's QPs at their cap that solved in 5 iterations cold), so
    /// the next QP starts cold.
    pub fn initialise(&mut self, x: &[[f64; NX]; N1], u: &[[f64; NU]; N]) {
        self.xs = *x;
        self.us = *u;
        self.has_guess = true;
        self.shift_pending = false;
        self.prepared = false;
        self.ipm.warm_start_duals(None);
    }

    /// Builds a trajectory from x0 that satisfies every bound: every input at rest
    /// ([`rest_input`]: zero, or the middle of bounds that exclude zero), and the states of the
    /// forward simulation from x0 under them, each projected into its bounds (x0 itself is
    /// given and kept). The projected states leave gaps between the shooting nodes, which the
    /// first QP closes.
    pub fn cold_guess(&mut self, x0: &[f64; NX]) {
        self.xs[0] = *x0;
        for k in 0..N {
            self.us[k] = rest_input(&M::input_bounds(&self.online[k]));
            let next = M::step(&self.xs[k], &self.us[k], &self.online[k]);
            self.xs[k + 1] = project(&next, &M::state_bounds(&self.online[k + 1]));
        }
        self.has_guess = true;
        self.shift_pending = false;
    }

    /// Shifts the last solution by one stage: x_k ← x_{k+1}, u_k ← u_{k+1}, the last input
    /// kept and the last state integrated from it.
    fn shift(&mut self) {
        for k in 0..N {
            self.xs[k] = self.xs[k + 1];
        }
        for k in 0..N - 1 {
            self.us[k] = self.us[k + 1];
        }
        self.xs[N] = M::step(&self.xs[N - 1], &self.us[N - 1], &self.online[N - 1]);
        self.shift_pending = false;
    }

    /// The first half of a real-time iteration: stores the online parameters, shifts the last
    /// solution if one is pending, integrates every interval with its sensitivities and forms
    /// the condensed QP's stage data. Runs before the new state is known.
    pub fn preparation(&mut self, online: &[[f64; NP]; N1]) {
        self.online = *online;
        if self.shift_pending {
            self.shift();
        }
        if self.has_guess {
            self.linearise();
        }
        self.prepared = self.has_guess;
    }

    /// Linearises the dynamics, costs and constraints around the held trajectory, with the
    /// spec's Levenberg–Marquardt term (a real-time iteration's QP).
    fn linearise(&mut self) {
        self.linearise_damped(0.0);
    }

    /// Linearises around the held trajectory with `mu` added to the spec's Levenberg–Marquardt
    /// term on the Hessian's diagonal (full SQP's adaptive damping, [`Damping`]).
    fn linearise_damped(&mut self, mu: f64) {
        let lm = self.options.levenberg_marquardt + mu;
        self.qp.constant = 0.0;
        for k in 0..=N {
            self.qp.constant += self.linearise_stage(k, lm);
        }
    }

    /// Linearises stage `k` (the terminal stage for `k == N`) around the held trajectory, with
    /// `lm` on the Hessian's diagonal; returns its cost there.
    fn linearise_stage(&mut self, k: usize, lm: f64) -> f64 {
        let qp = &mut *self.qp;
        if k == N {
            return M::terminal(qp, &self.xs[N], &self.online[N], lm);
        }
        let (xk, uk, pk) = (self.xs[k], self.us[k], self.online[k]);
        let (next, a, b) = M::step_jacobian(&xk, &uk, &pk);
        qp.a[k] = a;
        qp.b[k] = b;
        for i in 0..NX {
            qp.c[k][i] = next[i] - self.xs[k + 1][i];
        }
        M::stage(qp, k, &xk, &uk, &pk, lm)
    }

    /// Linearises as [`Self::linearise_damped`] does, but with every stage's Hessian that of
    /// its Lagrangian at the last QP's multipliers ([`super::lagrangian`]), each stage block
    /// projected to eigenvalues of at least [`PROJECTION_FLOOR`] of the Hessian's `scale` if
    /// `projected`. Where a Hessian cannot be formed (not finite), the QP is Gauss–Newton's.
    fn linearise_exact(&mut self, mu: f64, scale: f64, projected: bool) {
        let lm = self.options.levenberg_marquardt + mu;
        self.qp.constant = 0.0;
        let mut finite = true;
        for k in 0..=N {
            let u = if k < N { self.us[k] } else { [0.0; NU] };
            let mut h = lagrangian::stage_hessian::<M, NX, NU, NP, NC, N, N1, NV>(
                &mut self.qp,
                k,
                (&self.xs[k], &u),
                &self.online[k],
                &self.multipliers,
            );
            finite &= all_finite(h.as_flattened());
            if projected {
                finite &= lagrangian::project(&mut h, PROJECTION_FLOOR * scale);
            }
            self.qp.constant += self.linearise_stage(k, lm);
            lagrangian::write_blocks(&mut self.qp, k, &h, lm);
        }
        if !finite {
            self.linearise_damped(mu);
        }
    }

    /// Whether the QP just formed is strictly convex where the last QP's active rows leave it
    /// free ([`lagrangian::convex_where_free`], its floor and hold relative to `scale`).
    fn convex_where_free(&self, scale: f64) -> bool {
        let (floor, hold) = (PROJECTION_FLOOR * scale, ACTIVE_HOLD * scale);
        lagrangian::convex_where_free(&self.qp, &self.multipliers.active, floor, hold)
    }

    /// The second half of a real-time iteration: the QP with the initial-state step
    /// x0 − x̄_0, solved and expanded into the new trajectory. The solution is shifted at the
    /// next preparation. Returns the QP's status (`Solved` or `MaxIterations`).
    pub fn feedback(&mut self, x0: &[f64; NX]) -> Result<QpStatus, SqpFailure> {
        if !all_finite(x0) {
            return Err(SqpFailure {
                status: None,
                iterations: 0,
            });
        }
        if self.prepared && far_from_plan(x0, &self.xs, 0) {
            self.forget_plan();
        }
        if !self.prepared {
            self.cold_guess(x0);
            self.linearise();
            self.prepared = true;
        }
        let status = self.qp_step(x0);
        self.prepared = false;
        let status = status?;
        self.shift_pending = self.has_guess;
        Ok(status)
    }

    /// One real-time iteration: preparation with `online`, then feedback with `x0`.
    pub fn solve(
        &mut self,
        x0: &[f64; NX],
        online: &[[f64; NP]; N1],
    ) -> Result<QpStatus, SqpFailure> {
        if !Self::finite(x0, online) {
            return Err(SqpFailure {
                status: None,
                iterations: 0,
            });
        }
        if !self.has_guess {
            self.online = *online;
            self.cold_guess(x0);
        }
        self.preparation(online);
        self.feedback(x0)
    }

    /// On a primal-infeasible QP, when the spec asks for it: relaxes the hard rows on states
    /// and solves again from a cold start (see [`super::relax`]); `relaxed` says whether it did.
    fn relax_if_infeasible(&mut self, status: QpStatus) -> QpStatus {
        self.relaxed = false;
        match self.options.relax_state_rows {
            Some(w) if status == QpStatus::PrimalInfeasible && self.qp.relax_state_rows(w) > 0 => {
                self.relaxed = true;
                self.ipm.u = [[0.0; NU]; N];
                self.ipm.warm_start_duals(None);
                self.ipm.solve(&self.qp, &self.settings)
            }
            _ => status,
        }
    }

    /// Solves the QP at the prepared linearisation and takes the full step.
    fn qp_step(&mut self, x0: &[f64; NX]) -> Result<QpStatus, SqpFailure> {
        for i in 0..NX {
            self.qp.x0[i] = x0[i] - self.xs[0][i];
        }
        self.ipm.u = [[0.0; NU]; N];
        let status = self.ipm.solve(&self.qp, &self.settings);
        let status = self.relax_if_infeasible(status);
        // The next real-time iteration's QP is this one shifted by a stage, if it converged.
        self.ipm
            .warm_start_duals(if self.options.warm_start && status == QpStatus::Solved {
                Some(1)
            } else {
                None
            });
        if !matches!(status, QpStatus::Solved | QpStatus::MaxIterations) {
            self.forget_plan();
            return Err(SqpFailure {
                status: Some(status),
                iterations: self.ipm.iterations,
            });
        }
        Self::add_qp_step(
            x0,
            (&self.ipm.x, &self.ipm.u),
            &self.online,
            (&mut self.xs, &mut self.us),
        );
        if status == QpStatus::MaxIterations {
            // Handed out (inside the input bounds) but not linearised around again: an
            // unconverged step can leave the plan far from any optimum (the randomised suite
            // finds warm starts from such plans capped again in about half of the solves).
            self.forget_plan();
        }
        Ok(status)
    }

    /// Adds a QP's step (states `dx` = Δx_1 … Δx_N, inputs `du`) to the plan (`xs`, `us`) it
    /// was linearised around, x_0 set to `x0`, and clips every input into its bounds (the
    /// QP's iterate satisfies the linearised bounds; this removes the rounding of ū + Δu).
    #[allow(clippy::type_complexity)]
    fn add_qp_step(
        x0: &[f64; NX],
        (dx, du): (&[[f64; NX]; N], &[[f64; NU]; N]),
        online: &[[f64; NP]; N1],
        (xs, us): (&mut [[f64; NX]; N1], &mut [[f64; NU]; N]),
    ) {
        xs[0] = *x0;
        for k in 0..N {
            for i in 0..NU {
                us[k][i] += du[k][i];
            }
            for i in 0..NX {
                xs[k + 1][i] += dx[k][i];
            }
            us[k] = project(&us[k], &M::input_bounds(&online[k]));
        }
    }

    /// Forgets the plan and its QP's multipliers as a start, so that the next solve starts
    /// cold from its x0: after a QP that failed or stopped at its cap, for a plan far from the
    /// measured state ([`far_from_plan`]), and on `reset()`.
    fn forget_plan(&mut self) {
        self.has_guess = false;
        self.shift_pending = false;
        self.prepared = false;
        self.ipm.warm_start_duals(None);
    }

    /// Clips every input of the trajectory into its bounds. The QP's iterate already satisfies
    /// the linearised bounds; this removes the rounding of ū + Δu (and of a line search's
    /// interpolation), so that the inputs a solution holds satisfy the bounds exactly.
    fn clamp_inputs(&mut self) {
        for k in 0..N {
            self.us[k] = project(&self.us[k], &M::input_bounds(&self.online[k]));
        }
    }

    /// Full SQP from the held trajectory (or from x0 at rest). It starts with full
    /// Gauss–Newton steps (`FullSteps`), undamped and taken whole, for as long as they keep
    /// finding plans of lesser merit (one in every [`FULL_STEP_PATIENCE`] + 1 steps) and
    /// halving their length (once in every 3·[`FULL_STEP_PATIENCE`] + 1 steps): where they
    /// converge they are the fastest way there, and the merit may rise on the way (an
    /// obstacle's clearance: full steps that converge in 31 iterations raised the merit at
    /// every other step, and the globalised method, taking only steps that lower it, needed
    /// 172); where they only crawl (a unicycle's goal out of reach: steps shrinking by 0.97
    /// each, 900 steps not enough) the damping does better. When they stop making progress
    /// so, or a QP fails, it returns to the best plan
    /// they found, with the merit's weight reset (costates of a far-off plan had raised it),
    /// and goes on globalised. From its second iteration on, every QP's Hessian is that of the
    /// Lagrangian at the last QP's multipliers ([`super::lagrangian`]; where the interior
    /// point fails on it, again with each stage block projected, then Gauss–Newton's), and
    /// the step is judged in two ways (see `Damping`): the QP's Hessian carries an adaptive
    /// Levenberg–Marquardt term, raised when the Lagrangian (objective plus the costates times
    /// the shooting gaps) falls short of what the QP predicted and lowered when it follows the
    /// prediction (on a Gauss–Newton QP: the ℓ1 merit, objective plus a weighted sum of the
    /// gaps); and a backtracking line search (Armijo's condition on the ℓ1 merit) takes the
    /// part of each step that decreases it, after a second-order correction of a rejected
    /// full step on the Lagrangian's QP (`second_order_correction`). Stops when, after a full step, the plan's distance to the solution (as
    /// `Contraction` estimates it from the undamped step's length) is below the tolerance,
    /// or at the iteration cap. Returns the status (`Solved`, or `MaxIterations` if the
    /// cap or a QP's cap was reached: the plan held is then the last iterate, or the best plan
    /// of the full steps if the cap came first) and the SQP iterations.
    pub fn solve_to_convergence(
        &mut self,
        x0: &[f64; NX],
        online: &[[f64; NP]; N1],
    ) -> Result<(QpStatus, usize), SqpFailure> {
        if !Self::finite(x0, online) {
            return Err(SqpFailure {
                status: None,
                iterations: 0,
            });
        }
        self.online = *online;
        if self.shift_pending {
            self.shift();
        }
        if self.has_guess && far_from_plan(x0, &self.xs, 0) {
            self.forget_plan();
        }
        if !self.has_guess {
            self.cold_guess(x0);
        }
        let mut status = QpStatus::MaxIterations;
        let mut iterations = 0;
        let mut qp_status = QpStatus::Solved;
        let mut weight = MERIT_GAP_WEIGHT_MIN;
        let mut damping = Damping::undamped();
        let mut contraction = Contraction::new();
        let mut trial = Some(FullSteps {
            xs: self.xs,
            us: self.us,
            since: 0,
            shortest: f64::INFINITY,
            halved: 0,
        });
        // Whether the multipliers held are the last globalised QP's, at the plan it stepped
        // from: then the next QP's Hessian is the Lagrangian's.
        let mut exact = false;
        for it in 0..self.options.max_iterations {
            let mu = damping.mu;
            let lagrangian_hessian = exact;
            let (xs, us) = (self.xs, self.us);
            iterations = it + 1;
            let step = if lagrangian_hessian {
                self.lagrangian_qp_step(x0, mu, damping.scale)
            } else {
                self.linearise_damped(mu);
                if it == 0 {
                    damping.scale_to(self.hessian_scale());
                }
                self.qp_step(x0)
            };
            qp_status = match (step, &mut trial) {
                (Ok(status), _) => status,
                (Err(_), Some(t)) => {
                    // Full steps led to a QP that fails: back to the best plan they found.
                    (self.xs, self.us) = (t.xs, t.us);
                    self.has_guess = true;
                    trial = None;
                    weight = MERIT_GAP_WEIGHT_MIN;
                    continue;
                }
                (Err(e), None) => return Err(e),
            };
            let largest_costate = self.multipliers.read(&self.qp, &self.ipm);
            exact = trial.is_none();
            weight = weight.max(MERIT_COSTATE_FACTOR * largest_costate);
            let before = Self::merit(&xs, &us, x0, &self.online, weight);
            let predicted = before - self.ipm.objective(&self.qp) - self.fixed_penalty();
            let step_norm = Self::step_norm((&xs, &us), (&self.xs, &self.us));
            let undamped = step_norm * damping.step_factor();
            let alpha = if let Some(t) = &mut trial {
                // Full Gauss–Newton steps while they keep finding a plan of lesser merit.
                let best = Self::merit(&t.xs, &t.us, x0, &self.online, weight);
                if before < best || it == 0 {
                    (t.xs, t.us, t.since) = (xs, us, 0);
                } else {
                    t.since += 1;
                }
                if step_norm < 0.5 * t.shortest || it == 0 {
                    (t.shortest, t.halved) = (step_norm, 0);
                } else {
                    t.halved += 1;
                }
                if t.since > FULL_STEP_PATIENCE
                    || t.halved > 3 * FULL_STEP_PATIENCE
                    || !before.is_finite()
                {
                    (self.xs, self.us) = (t.xs, t.us);
                    trial = None;
                    contraction = Contraction::new();
                    weight = MERIT_GAP_WEIGHT_MIN;
                    continue;
                }
                self.clamp_inputs();
                1.0
            } else if lagrangian_hessian {
                self.lagrangian_line_search(
                    x0,
                    (&xs, &us),
                    (before, predicted),
                    weight,
                    &mut damping,
                )
            } else {
                // The full step is in (self.xs, self.us); back off along it while the merit
                // does not decrease enough.
                let (alpha, full) = self.back_off(x0, (&xs, &us), (before, predicted), weight);
                self.clamp_inputs();
                damping.update(before - full, predicted, before);
                alpha
            };
            let distance = contraction.distance(undamped, alpha, mu);
            if alpha == 1.0 && distance <= self.options.tolerance * self.plan_scale() {
                status = QpStatus::Solved;
                break;
            }
        }
        if let (QpStatus::MaxIterations, Some(t)) = (status, trial) {
            // At the cap still in the first phase: the plan of least merit its steps found.
            (self.xs, self.us) = (t.xs, t.us);
        }
        if qp_status == QpStatus::MaxIterations {
            status = QpStatus::MaxIterations;
        } else {
            // A capped QP on the way does not taint a plan the later iterations converged.
            self.has_guess = true;
        }
        self.shift_pending = false;
        self.prepared = false;
        Ok((status, iterations))
    }

    /// The penalties of the soft rows of stage 0 that do not involve u_0, at the QP's initial
    /// state: the QP leaves such rows out (x_0 fixes them), so its objective lacks this part of
    /// the merit after its step, which no step can change. Left in the prediction, it was a
    /// decrease no step could give (a big-M region's row violated at x0: a predicted 191 of a
    /// merit of 1066 at every step down to 1e-11, the damping raised to its cap).
    fn fixed_penalty(&self) -> f64 {
        let qp = &*self.qp;
        let mut f = 0.0;
        for (((cx, cu), &(lo, hi)), &(l1, l2)) in qp.cx[0]
            .iter()
            .zip(&qp.cu[0])
            .zip(&qp.bounds[0])
            .zip(&qp.soft[0])
        {
            if cu.iter().all(|c| *c == 0.0) && (l1 > 0.0 || l2 > 0.0) {
                let v = dot(cx, &qp.x0);
                let s = (lo - v).max(v - hi).max(0.0);
                f += l1 * s + l2 * s * s;
            }
        }
        f
    }

    /// The size of the held plan, 1 + its largest state or input (in magnitude): the scale of
    /// full SQP's step tolerance.
    fn plan_scale(&self) -> f64 {
        1.0 + self
            .xs
            .iter()
            .flatten()
            .chain(self.us.iter().flatten())
            .fold(0.0f64, |a, v| a.max(v.abs()))
    }

    /// The largest diagonal entry of the QP's Hessian (states of stages 1 … N, inputs): the
    /// scale of the adaptive damping.
    fn hessian_scale(&self) -> f64 {
        let qp = &*self.qp;
        let mut h = 0.0f64;
        for k in 0..N {
            for i in 0..NU {
                h = larger(h, qp.quu[k][i][i]);
            }
            if k > 0 {
                for i in 0..NX {
                    h = larger(h, qp.qxx[k][i][i]);
                }
            }
        }
        for i in 0..NX {
            h = larger(h, qp.qnn[i][i]);
        }
        h
    }

    /// The largest change of a state or an input from the plan `from` to the plan `to`.
    #[allow(clippy::type_complexity)]
    fn step_norm(
        (xs, us): (&[[f64; NX]; N1], &[[f64; NU]; N]),
        (full_x, full_u): (&[[f64; NX]; N1], &[[f64; NU]; N]),
    ) -> f64 {
        let mut step_norm = 0.0f64;
        for k in 0..N {
            for i in 0..NU {
                step_norm = step_norm.max((full_u[k][i] - us[k][i]).abs());
            }
        }
        for k in 0..=N {
            for i in 0..NX {
                step_norm = step_norm.max((full_x[k][i] - xs[k][i]).abs());
            }
        }
        step_norm
    }

    /// The squared Euclidean distance between two plans, every state and input.
    #[allow(clippy::type_complexity)]
    fn squared_distance(
        (xs, us): (&[[f64; NX]; N1], &[[f64; NU]; N]),
        (ys, vs): (&[[f64; NX]; N1], &[[f64; NU]; N]),
    ) -> f64 {
        let states = xs.iter().flatten().zip(ys.iter().flatten());
        let inputs = us.iter().flatten().zip(vs.iter().flatten());
        states.chain(inputs).map(|(a, b)| (a - b) * (a - b)).sum()
    }

    /// Backs off from the full step in (`self.xs`, `self.us`) towards the plan it started
    /// from, (`xs`, `us`), halving the step α while the merit (of `weight`) is above
    /// Armijo's bound `before − ARMIJO·α·predicted` (`predicted`: the QP's decrease of the
    /// merit over the full step), down to a step of 1e-3; leaves the plan there and returns
    /// α and the merit of the full step.
    #[allow(clippy::type_complexity)]
    fn back_off(
        &mut self,
        x0: &[f64; NX],
        (xs, us): (&[[f64; NX]; N1], &[[f64; NU]; N]),
        (before, predicted): (f64, f64),
        weight: f64,
    ) -> (f64, f64) {
        let (full_x, full_u) = (self.xs, self.us);
        let predicted = predicted.max(0.0);
        let mut alpha = 1.0;
        let full = Self::merit(&self.xs, &self.us, x0, &self.online, weight);
        let mut after = full;
        loop {
            let bound = before - ARMIJO * alpha * predicted + MERIT_SLACK * before.abs();
            if after <= bound || alpha < LINE_SEARCH_FLOOR {
                return (alpha, full);
            }
            alpha *= 0.5;
            for k in 0..=N {
                for i in 0..NX {
                    self.xs[k][i] = xs[k][i] + alpha * (full_x[k][i] - xs[k][i]);
                }
            }
            for k in 0..N {
                for i in 0..NU {
                    self.us[k][i] = us[k][i] + alpha * (full_u[k][i] - us[k][i]);
                }
            }
            after = Self::merit(&self.xs, &self.us, x0, &self.online, weight);
        }
    }

    /// Linearises with the Hessian of the Lagrangian (damped by `mu`, its floors relative to the
    /// Hessian's `scale`) and takes the QP's step: on the QP as it is where it is convex where
    /// the last QP's active rows leave it free, else with every stage block projected. Where
    /// the interior point fails on it, the QP is not convex enough for it: again with every
    /// stage block projected, then with Gauss–Newton's.
    fn lagrangian_qp_step(
        &mut self,
        x0: &[f64; NX],
        mu: f64,
        scale: f64,
    ) -> Result<QpStatus, SqpFailure> {
        self.linearise_exact(mu, scale, false);
        let convex = self.convex_where_free(scale);
        if !convex {
            self.linearise_exact(mu, scale, true);
        }
        let mut step = self.qp_step(x0);
        if step.is_err() && convex {
            self.linearise_exact(mu, scale, true);
            self.has_guess = true;
            step = self.qp_step(x0);
        }
        if step.is_err() {
            self.linearise_damped(mu);
            self.has_guess = true;
            step = self.qp_step(x0);
        }
        step
    }

    /// The globalised step on a QP of the Lagrangian's Hessian: the full step in (`self.xs`,
    /// `self.us`) from the plan (`xs`, `us`), second-order corrected where the ℓ1 merit (of
    /// `weight`, from `before`, the QP predicting `predicted`) rejects it, then backed off
    /// along while Armijo's condition fails; the damping judged by the Lagrangian. Returns the
    /// fraction of the step taken (below [`LINE_SEARCH_FLOOR`] and still above `before`: none,
    /// the plan left where it was).
    #[allow(clippy::type_complexity)]
    fn lagrangian_line_search(
        &mut self,
        x0: &[f64; NX],
        (xs, us): (&[[f64; NX]; N1], &[[f64; NU]; N]),
        (before, predicted): (f64, f64),
        weight: f64,
        damping: &mut Damping,
    ) -> f64 {
        let (full_x, full_u) = (self.xs, self.us);
        // The objective the QP predicts without its damping (read before a second-order
        // correction solves another QP): the damping is a trust region, not part of the model
        // (with it, a step the damping dominates reads as twice as good as predicted).
        let lm = self.options.levenberg_marquardt + damping.mu;
        let squared = Self::squared_distance((xs, us), (&full_x, &full_u));
        let model = self.ipm.objective(&self.qp) + self.fixed_penalty() - 0.5 * lm * squared;
        let corrected = self.second_order_correction(x0, (xs, us), (before, predicted), weight);
        let (alpha, _) = self.back_off(x0, (xs, us), (before, predicted), weight);
        self.clamp_inputs();
        if alpha < LINE_SEARCH_FLOOR
            && Self::merit(&self.xs, &self.us, x0, &self.online, weight) > before
        {
            // Backed off to the floor and still above the merit it started from: stay (taken,
            // such steps alternated with the good ones that undid them, a Furuta pendulum
            // cycling between two plans to the cap).
            (self.xs, self.us) = (*xs, *us);
        }
        if alpha < LINE_SEARCH_POOR && !corrected {
            // The model may be right about the Lagrangian and the step still too long for the
            // merit: an indefinite QP the interior point solved to a saddle (a Furuta pendulum:
            // steps of 10 backed off to 1e-3 for a thousand iterations, the Lagrangian's ratio
            // above 1 throughout).
            damping.raise();
        } else {
            // The QP's model holds the constraints' curvature times the multipliers: judged by
            // the ℓ1 merit, the full step's second-order gaps (weighted by more than the
            // multipliers) read as a model error, and the damping never falls (a 12-state
            // quadrotor: ratios of 0.5 at every step, the damping held at 1 of the Hessian's
            // scale, steps shrinking by 0.996). Judged by the Lagrangian, the model is exact to
            // second order.
            let lag = self.lagrangian_value(xs, us, x0, weight);
            let lag_full = self.lagrangian_value(&full_x, &full_u, x0, weight);
            damping.update(lag - lag_full, lag - model, lag);
        }
        alpha
    }

    /// Tries a second-order correction of the full step in (`self.xs`, `self.us`) from the
    /// plan (`xs`, `us`) where the ℓ1 merit (of `weight`) rejects it (Armijo's bound from
    /// `before` and the QP's `predicted` decrease): the same QP again, each dynamics offset
    /// c_k raised by the full step's shooting gap F(x_k, u_k) − x_{k+1}, so that its step
    /// closes the gaps to second order (Nocedal and Wright, §18.3). On the QP of the
    /// Lagrangian's Hessian, full steps near a solution are right and yet rejected, their
    /// gaps second order and weighted by twice the costates (the Maratos effect: a Furuta
    /// pendulum backing off to 1/16 of its steps for a thousand iterations). Keeps the
    /// corrected plan, and returns true, where its merit meets the bound; else leaves the
    /// full step.
    #[allow(clippy::type_complexity)]
    fn second_order_correction(
        &mut self,
        x0: &[f64; NX],
        (xs, us): (&[[f64; NX]; N1], &[[f64; NU]; N]),
        (before, predicted): (f64, f64),
        weight: f64,
    ) -> bool {
        let bound = before - ARMIJO * predicted.max(0.0) + MERIT_SLACK * before.abs();
        if Self::merit(&self.xs, &self.us, x0, &self.online, weight) <= bound {
            return false;
        }
        let offsets = self.qp.c;
        for k in 0..N {
            let next = M::step(&self.xs[k], &self.us[k], &self.online[k]);
            for i in 0..NX {
                self.qp.c[k][i] += next[i] - self.xs[k + 1][i];
            }
        }
        self.ipm.u = [[0.0; NU]; N];
        self.ipm.warm_start_duals(None);
        let status = self.ipm.solve(&self.qp, &self.settings);
        self.qp.c = offsets;
        if status != QpStatus::Solved {
            return false;
        }
        let (mut cx, mut cu) = (*xs, *us);
        Self::add_qp_step(
            x0,
            (&self.ipm.x, &self.ipm.u),
            &self.online,
            (&mut cx, &mut cu),
        );
        if Self::merit(&cx, &cu, x0, &self.online, weight) <= bound {
            (self.xs, self.us) = (cx, cu);
            true
        } else {
            false
        }
    }

    /// The Lagrangian of a trajectory at the held multipliers: the objective plus πᵀ times
    /// each shooting gap, F(x_k, u_k) − x_{k+1}, and `weight` times the ℓ1 norm of the
    /// initial-state mismatch (which the QP's step closes exactly).
    fn lagrangian_value(
        &self,
        x: &[[f64; NX]; N1],
        u: &[[f64; NU]; N],
        x0: &[f64; NX],
        weight: f64,
    ) -> f64 {
        let mut v = Self::objective(x, u, &self.online);
        for i in 0..NX {
            v += weight * (x[0][i] - x0[i]).abs();
        }
        for k in 0..N {
            let next = M::step(&x[k], &u[k], &self.online[k]);
            let pi = &self.multipliers.costates[k + 1];
            for i in 0..NX {
                v += pi[i] * (next[i] - x[k + 1][i]);
            }
        }
        v
    }

    /// Whether the initial state and every online parameter are finite.
    fn finite(x0: &[f64; NX], online: &[[f64; NP]; N1]) -> bool {
        all_finite(x0) && all_finite(online.as_flattened())
    }

    /// The objective of a trajectory: the stage and terminal objectives summed.
    pub fn objective(x: &[[f64; NX]; N1], u: &[[f64; NU]; N], online: &[[f64; NP]; N1]) -> f64 {
        let mut f = 0.0;
        for k in 0..N {
            f += M::stage_objective(&x[k], &u[k], &online[k]);
        }
        f + M::terminal_objective(&x[N], &online[N])
    }

    /// The largest shooting gap of a trajectory, |x_{k+1} − F(x_k, u_k)|∞.
    pub fn max_gap(x: &[[f64; NX]; N1], u: &[[f64; NU]; N], online: &[[f64; NP]; N1]) -> f64 {
        let mut g = 0.0f64;
        for k in 0..N {
            let next = M::step(&x[k], &u[k], &online[k]);
            for i in 0..NX {
                g = g.max((next[i] - x[k + 1][i]).abs());
            }
        }
        g
    }

    /// The line search's merit: objective plus `weight` times the ℓ1 norm of the shooting gaps
    /// and of the initial-state mismatch.
    fn merit(
        x: &[[f64; NX]; N1],
        u: &[[f64; NU]; N],
        x0: &[f64; NX],
        online: &[[f64; NP]; N1],
        weight: f64,
    ) -> f64 {
        let mut gaps = 0.0;
        for i in 0..NX {
            gaps += (x[0][i] - x0[i]).abs();
        }
        for k in 0..N {
            let next = M::step(&x[k], &u[k], &online[k]);
            for i in 0..NX {
                gaps += (next[i] - x[k + 1][i]).abs();
            }
        }
        Self::objective(x, u, online) + weight * gaps
    }
}

/// How far, in each state's own unit, a measured state may lie beyond a plan's own excursion
/// before the plan is no warm start for it (see [`far_from_plan`]).
pub const PLAN_MARGIN: f64 = 1.0;

/// Whether the measured state `x0` is too far from `plan` (states x_0 … x_N of a previous
/// solution, `plan[first]` its prediction of `x0`) to warm-start from it: whether for some state
/// the distance |x0 − plan[first]| exceeds the plan's own excursion in that state over the
/// horizon, max_k |plan[k] − plan[first]|, plus [`PLAN_MARGIN`]. In a closed loop the measured
/// state is the plan's prediction up to model error and disturbances, far inside that (no
/// shipped scenario ever trips it); a state from elsewhere — an estimator reset, a solver
/// handed another instance — trips it. Linearised around such a plan, a real-time iteration's
/// QP can take its whole iteration cap where a cold start converges (the randomised suite's
/// warm starts from unrelated plans: 1.1 % capped before this test, none after).
pub fn far_from_plan<const NX: usize>(x0: &[f64; NX], plan: &[[f64; NX]], first: usize) -> bool {
    let Some(predicted) = plan.get(first) else {
        return true;
    };
    (0..NX).any(|i| {
        let excursion = plan
            .iter()
            .fold(0.0f64, |a, x| larger(a, (x[i] - predicted[i]).abs()));
        let distance = (x0[i] - predicted[i]).abs();
        distance.is_nan() || distance > excursion + PLAN_MARGIN
    })
}

/// The inputs at rest within `bounds`, from which a cold guess starts: zero where zero is
/// inside an input's bounds (or a bound is NaN); the middle of the bounds where zero is outside
/// them and both are finite; else the bound nearer zero. An input whose zero is no operating
/// point (a coolant's temperature in K) clipped to a bound started the plan at a saturated
/// actuator: the CSTR of `tests/known_failures/cstr_runaway.yaml` at Tc = 250 K, an
/// extinguished reactor, whose first real-time iteration ordered full heating and ran the plan
/// away (a QP at its cap at the next step, then a failed factorisation); from the middle,
/// 300 K, every step solves in 5 QP iterations. Inputs whose bounds hold zero are unchanged.
pub fn rest_input<const M: usize>(bounds: &[(f64, f64); M]) -> [f64; M] {
    let mut rest = project(&[0.0; M], bounds);
    for (r, &(lo, hi)) in rest.iter_mut().zip(bounds) {
        let zero_outside = lo > 0.0 || hi < 0.0;
        if zero_outside && lo.is_finite() && hi.is_finite() {
            *r = 0.5 * (lo + hi);
        }
    }
    rest
}

/// `v` projected into `bounds`, entry by entry. Not `clamp`, which panics on lo > hi; a NaN
/// bound leaves its side alone.
fn project<const M: usize>(v: &[f64; M], bounds: &[(f64, f64); M]) -> [f64; M] {
    let mut out = *v;
    for (o, &(lo, hi)) in out.iter_mut().zip(bounds) {
        if *o > hi {
            *o = hi;
        }
        if *o < lo {
            *o = lo;
        }
    }
    out
}
