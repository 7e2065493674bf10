//! The Newton system of an interior-point iteration: stage weights with the barrier terms, the
//! direction for given complementarity targets (by the Riccati recursion or the condensed normal
//! matrix), and each side's step recovered from the input step.

use super::condensed::solve_refined;
use super::data::{StageQp, adjoint};
use super::ipm::Ipm;
use super::iterate::{Side, SoftPart};
use super::kernels::{cholesky, dot};
use super::settings::QpSettings;
use super::step::StepLimits;

/// Barrier weight above which the Riccati solves are refined.
const REFINE_ABOVE_WEIGHT: f64 = 1e10;

/// Steps of iterative refinement after each solve with a factor whose pivots were raised.
const REFINEMENT_STEPS: usize = 2;

/// The weight 1/δ of a hard equality's row in the Newton system: its step solves
/// Δg − δ·Δλ = −r_p, the equality's linearisation regularised by δ, so that its free
/// multiplier takes the step Δλ = (Δg + r_p)/δ. A full step leaves r_p = δ·Δλ, which goes to
/// zero with the multiplier's steps: the residual tests hold the equality to the tolerance.
/// (As a pair of inequalities with slacks, an equality pins both slacks to zero, and their
/// barrier weights grew past 1e12 within five iterations until the factorisation failed.)
///
/// On an infeasible QP the free multiplier grows by about r_p/δ an iteration, linearly, and
/// a certificate of infeasibility made of the multipliers themselves needs it large: on 100
/// random instances of a double integrator steered to rest by hard terminal equalities, a
/// weight of 1e8 left 7 infeasible instances at the iteration cap (that test would have held
/// after about 75 iterations), 1e9 left 3 and 1e10 one (54 iterations). The certificate of the
/// multipliers' step (`primal_infeasible`) does not wait for their size: that instance is
/// infeasible after 7. Larger weights approach the pivot floor of the Riccati factorisation
/// (a weight of about 1e13 against input weights of 0.1 floored a pivot).
pub(crate) const EQUALITY_WEIGHT: f64 = 1e10;

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    /// The structure found once per solve: the nonzeros of every A_k and B_k (for the Riccati
    /// factorisation), the nonzero rows of the cost Hessians (for the dual residual), the
    /// general rows' sides by stage (for the stage weights), and Aᵀ and Bᵀ
    /// of every stage, for the contiguous row updates of the Riccati solve and the dot products
    /// of the condensed normal matrix.
    pub(crate) fn dynamics_structure(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.sparsity.find(qp);
        self.cost_rows.find(qp);
        self.group_general_sides();
        for k in 0..N {
            for i in 0..NX {
                for j in 0..NX {
                    self.at[k][j][i] = qp.a[k][i][j];
                }
                for j in 0..NU {
                    self.bt[k][j][i] = qp.b[k][i][j];
                }
            }
        }
    }

    /// Factorises the Newton system at the iterate, shared by predictor and corrector: the
    /// Riccati recursion or the condensed normal matrix and its Cholesky factor (whose raised
    /// pivots switch on iterative refinement), over the stage weights with the barrier weights
    /// that the residuals set ([`Self::residuals`]). False if the factorisation failed.
    pub(crate) fn factor(&mut self, qp: &StageQp<NX, NU, NC, N>, settings: &QpSettings) -> bool {
        self.riccati = settings.riccati;
        self.reg = settings.regularisation;
        let factored = if settings.riccati {
            self.riccati_factor(qp, settings.regularisation)
                .then_some(false)
        } else {
            self.normal_matrix(qp, settings.regularisation);
            cholesky(&mut self.h, &mut self.hdiag)
        };
        match factored {
            Some(floored) => {
                self.refine = floored;
                true
            }
            None => false,
        }
    }

    /// Computes the Newton direction for the complementarity residuals `rc` (rows) and `rc2`
    /// (soft slacks): t·λ for the affine predictor, t·λ + Δt·Δλ − σμ for the corrector.
    /// Returns the largest steps along it, primal and dual ([`StepLimits`]). `accurate` asks
    /// for the Riccati solve's refinement once the barrier weights are large (the step taken);
    /// the predictor, which only sets the centring and the corrector's second-order term, goes
    /// without it.
    pub(crate) fn direction(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        accurate: bool,
        rc: impl Fn(&Side) -> f64,
        rc2: impl Fn(&SoftPart) -> f64,
    ) -> (f64, f64) {
        let (gx, gu, gn) = self.linear_terms(qp, rc, rc2);
        if self.riccati {
            self.riccati_solve(qp, &gx, &gu, &gn);
            // (Refined unless the weights are known to be at most the threshold: a NaN too.)
            let small_weights = self.dmax <= REFINE_ABOVE_WEIGHT;
            if accurate && !small_weights {
                self.refine_riccati(qp, &gx, &gu, &gn);
            }
        } else {
            self.condensed_solve(qp, &gx, &gu, &gn);
        }
        self.recover_sides(qp)
    }

    /// The stage-wise linear terms of the Newton system for the complementarity residuals
    /// `rc`, `rc2`: the Riccati recursion solves for those whose condensed gradient is
    /// r_d + Gᵀ(σ·e), so they start from those of r_d; the condensed normal matrix takes r_d
    /// itself, and the terms of Gᵀ(σ·e) alone.
    fn linear_terms(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        rc: impl Fn(&Side) -> f64,
        rc2: impl Fn(&SoftPart) -> f64,
    ) -> ([[f64; NX]; N], [[f64; NU]; N], [f64; NX]) {
        let (mut gx, mut gu, mut gn) = if self.riccati {
            (self.gx, self.gu, self.gn)
        } else {
            ([[0.0; NX]; N], [[0.0; NU]; N], [0.0; NX])
        };
        self.simple_rhs(&rc, &mut gx, &mut gu);
        let general = self.lanes[1]..self.count;
        for (s, p) in self.sides[general.clone()]
            .iter_mut()
            .zip(&mut self.soft[general])
        {
            let (c1, c2) = (rc(s), rc2(p));
            let e = rhs_eff(s, p, c1, c2);
            let w = s.sign * e;
            Self::add_side(qp, s, w, &mut gx, &mut gu, &mut gn);
        }
        (gx, gu, gn)
    }

    /// One step of iterative refinement of the Riccati solve for the linear terms (gx, gu,
    /// gn) against the condensed system H·Δu = rhs (H applied stage by stage), once the
    /// barrier weights are so large that the recursion loses digits: the residual's solve
    /// added to the step in `self.du`, `self.dx`.
    fn refine_riccati(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        gx: &[[f64; NX]; N],
        gu: &[[f64; NU]; N],
        gn: &[f64; NX],
    ) {
        self.condensed_rhs(qp, (gx, gu, gn), false);
        let hdu = self.hessian_times(qp, &self.du, self.reg);
        let (first, first_x) = (self.du, self.dx);
        let mut res_u = [[0.0; NU]; N];
        for k in 0..N {
            for i in 0..NU {
                res_u[k][i] = -(self.rhs[k][i] - hdu[k][i]);
            }
        }
        self.riccati_solve(qp, &[[0.0; NX]; N], &res_u, &[0.0; NX]);
        for k in 0..N {
            for i in 0..NU {
                self.du[k][i] += first[k][i];
            }
            for i in 0..NX {
                self.dx[k][i] += first_x[k][i];
            }
        }
    }

    /// The right-hand side of the condensed system into `self.rhs`: minus the condensed
    /// gradient of the linear terms (gx, gu, gn) by the adjoint recursion, and minus the dual
    /// residual r_d too where `with_rd`.
    fn condensed_rhs(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        (gx, gu, gn): (&[[f64; NX]; N], &[[f64; NU]; N], &[f64; NX]),
        with_rd: bool,
    ) {
        let mut cg = [[0.0; NU]; N];
        adjoint(qp, gx, gu, gn, &mut cg);
        for k in 0..N {
            for i in 0..NU {
                self.rhs[k][i] = if with_rd {
                    -self.rd[k][i] - cg[k][i]
                } else {
                    -cg[k][i]
                };
            }
        }
    }

    /// The input steps by the condensed normal matrix's factor for the linear terms of
    /// Gᵀ(σ·e) (gx, gu, gn) and the dual residual r_d, refined where the factor's pivots were
    /// raised; the state steps from them.
    fn condensed_solve(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        gx: &[[f64; NX]; N],
        gu: &[[f64; NU]; N],
        gn: &[f64; NX],
    ) {
        self.condensed_rhs(qp, (gx, gu, gn), true);
        let steps = if self.refine { REFINEMENT_STEPS } else { 0 };
        solve_refined(
            &self.h,
            &self.hdiag,
            &self.rhs,
            &mut self.du,
            &mut self.scratch,
            steps,
        );
        self.state_steps(qp);
    }

    /// Δx by the linear part of the dynamics from `self.du` (the Riccati solve produces them
    /// itself).
    fn state_steps(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        let mut prev = [0.0; NX];
        for k in 0..N {
            let mut next = [0.0; NX];
            for i in 0..NX {
                next[i] = dot(&qp.a[k][i], &prev) + dot(&qp.b[k][i], &self.du[k]);
            }
            self.dx[k] = next;
            prev = next;
        }
    }

    /// Every side's step from the input and state steps in `self.du` and `self.dx`; returns
    /// the largest steps along them, primal and dual.
    fn recover_sides(&mut self, qp: &StageQp<NX, NU, NC, N>) -> (f64, f64) {
        let zero = [0.0; NX];
        let mut limits = StepLimits::new();
        self.simple_recover(&mut limits);
        let general = self.lanes[1]..self.count;
        for (s, p) in self.sides[general.clone()]
            .iter_mut()
            .zip(&mut self.soft[general])
        {
            let dv = Self::side_value(qp, s, &zero, &self.dx, &self.du);
            let l = s.sign * dv;
            recover(s, p, l);
            // A free multiplier and no slack: nothing to keep from crossing zero.
            if !s.equality {
                limits.add(s, p);
            }
        }
        limits.lengths()
    }
}

/// The barrier weight of side `s` at the iterate, d = λ/t, and of a soft side (with its soft
/// part `p`) with its slack eliminated the effective weight d·(2·l2 + d₂)/m, m = 2·l2 + d + d₂
/// (d₂ = λ₂/t₂): stored, and the effective one returned. A simple bound's weight is a diagonal
/// increment of its stage weight; a general row adds its rank-one term where the stages are
/// processed (`rows::BarrierWeights`), so no Hessian is copied per iteration.
#[inline(always)]
pub(crate) fn barrier_weight(s: &mut Side, p: &mut SoftPart) -> f64 {
    if s.equality {
        s.d = EQUALITY_WEIGHT;
        return s.d;
    }
    if !s.soft {
        return hard_weight(s);
    }
    s.d = s.lambda / s.t;
    p.d2 = if s.floor { p.lambda2 / p.t2 } else { 0.0 };
    p.m = 2.0 * p.l2 + s.d + p.d2;
    p.d_eff = s.d * ((2.0 * p.l2 + p.d2) / p.m);
    p.d_eff
}

/// A hard side's barrier weight d = λ/t, stored (its effective weight as well:
/// [`effective_weight`]).
#[inline(always)]
pub(crate) fn hard_weight(s: &mut Side) -> f64 {
    s.d = s.lambda / s.t;
    s.d
}

/// The effective barrier weight of side `s` with soft part `p` ([`barrier_weight`]).
#[inline(always)]
pub(crate) fn effective_weight(s: &Side, p: &SoftPart) -> f64 {
    if s.soft { p.d_eff } else { s.d }
}

/// m − d = 2·l2 + d₂ of a soft side, summed from its terms: the difference `m − d` of the
/// stored values loses every digit of 2·l2 + d₂ once the barrier weight d is large (an active
/// side: d ≈ 1e15 against 2·l2 = 20 in the double integrator's soft speed limit), which left
/// the dual residual stuck near 1e-6 while μ fell.
#[inline]
fn m_minus_d(p: &SoftPart) -> f64 {
    2.0 * p.l2 + p.d2
}

/// The right-hand side term of a side (soft part `p`) for complementarity targets rc, rc2;
/// stores e1, e2.
///
/// Written so that no term is a difference of large numbers when the barrier weight d = λ/t is
/// large (an active row): d/m ≤ 1 and (m − d) = 2·l2 + d₂ are used instead of 1 − d/m.
fn rhs_eff(s: &mut Side, p: &mut SoftPart, rc: f64, rc2: f64) -> f64 {
    if s.equality {
        // Δλ = d·(Δg + r_p): the term e₁ = d·r_p, kept in Δλ as a pair's is.
        s.dl = s.d * s.rp;
        return s.dl;
    }
    let e1 = pair_rhs(s, rc);
    if s.soft {
        // Without the bound s ≥ 0 there is no second pair (d₂ = 0, and Δλ₂ = 0 follows).
        let e2 = if s.floor {
            (p.lambda2 * p.rp2 - rc2) / p.t2
        } else {
            0.0
        };
        // Keep e2 in its step field until the recovery, as e1 is.
        p.dl2 = e2;
        (e1 * m_minus_d(p) - s.d * (e2 - p.rs)) / p.m
    } else {
        e1
    }
}

/// The term e₁ = (λ·r_p − rc)/t of side `s`'s pair (t, λ) for the complementarity target `rc`,
/// kept in Δλ until the recovery: the whole right-hand side term of a hard side.
#[inline(always)]
pub(crate) fn pair_rhs(s: &mut Side, rc: f64) -> f64 {
    let e1 = (s.lambda * s.rp - rc) / s.t;
    s.dl = e1;
    e1
}

/// Recovers the side's step (soft part `p`) from ℓΔu (the change of its row function g).
fn recover(s: &mut Side, p: &mut SoftPart, l: f64) {
    let e1 = s.dl;
    if s.equality {
        s.dt = 0.0;
        s.dl = s.d * l + e1;
        return;
    }
    if s.soft {
        let e2 = p.dl2;
        // ℓ − Δs without cancellation: ((m − d)·ℓ − e1 − e2 + r_s) / m.
        let l_minus_ds = (m_minus_d(p) * l - e1 - e2 + p.rs) / p.m;
        p.ds = l - l_minus_ds;
        s.dt = -s.rp - l_minus_ds;
        p.dt2 = -p.rp2 + p.ds;
        // The multiplier with the smaller barrier weight comes from its complementarity
        // equation, the other from stationarity in s (2·l2·Δs − Δλ − Δλ₂ = −r_s), which keeps
        // r_s exact however large the other weight grows.
        let l2x2 = 2.0 * p.l2;
        if s.d > p.d2 {
            p.dl2 = -p.d2 * p.ds + e2;
            s.dl = l2x2 * p.ds - p.dl2 + p.rs;
        } else {
            s.dl = s.d * l_minus_ds + e1;
            p.dl2 = l2x2 * p.ds - s.dl + p.rs;
        }
    } else {
        hard_recover(s, l);
    }
}

/// A hard side's step from its row's change `l`, its right-hand side term e₁ kept in Δλ until
/// then.
#[inline(always)]
pub(crate) fn hard_recover(s: &mut Side, l: f64) {
    let e1 = s.dl;
    s.dt = -s.rp - l;
    s.dl = s.d * l + e1;
}
