//! The residuals at the iterate (primal, complementarity, dual by the adjoint recursion) and
//! the certificate of primal infeasibility.

use super::certificate::{CERTIFICATE_SCALE, farkas_holds};
use super::data::{StageQp, adjoint};
use super::ipm::Ipm;
use super::iterate::{Side, SoftPart};
use super::kernels::{axpy_in, dot_in, larger, smaller};
use super::newton::barrier_weight;
use super::vector_unit::dispatch;

/// The nonzero rows of every stage's cost Hessian blocks Q_k and S_k, found once per solve:
/// the dual residual's products with them (and the refinement's, [`Ipm::weight_times`]) skip
/// the rows that are zero (states without a cost, inputs without cross terms). A row with a
/// NaN counts as nonzero, so the NaN reaches the residual.
#[derive(Clone)]
pub(crate) struct CostRows<const NX: usize, const NU: usize, const N: usize> {
    /// Rows i with Q_k[i] ≠ 0: the first `q_count[k]` entries.
    q: [[u16; NX]; N],
    q_count: [u16; N],
    /// Rows c with S_k[c] ≠ 0 (S_k = `qux[k]`, NU × NX).
    s: [[u16; NU]; N],
    s_count: [u16; N],
}

impl<const NX: usize, const NU: usize, const N: usize> CostRows<NX, NU, N> {
    const ROWS_FIT: () = assert!(NX <= u16::MAX as usize, "NX must fit a u16");

    /// Finds the nonzero rows of the cost Hessians of `qp`.
    pub(crate) fn find<const NC: usize>(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        let () = Self::ROWS_FIT;
        for k in 0..N {
            self.q_count[k] = nonzero_rows(&qp.qxx[k], &mut self.q[k]);
            self.s_count[k] = nonzero_rows(&qp.qux[k], &mut self.s[k]);
        }
    }

    /// The nonzero rows of Q_k.
    #[inline(always)]
    pub(crate) fn q_rows(&self, k: usize) -> &[u16] {
        &self.q[k][..usize::from(self.q_count[k])]
    }

    /// The nonzero rows of S_k.
    #[inline(always)]
    pub(crate) fn s_rows(&self, k: usize) -> &[u16] {
        &self.s[k][..usize::from(self.s_count[k])]
    }

    /// The cost Hessian blocks of stage k < N times (x, u) over their nonzero rows:
    /// `gx` + Q_k·x + S_kᵀu (Q by rows, Sᵀu as updates along the rows of S) and S_k·x, the
    /// multiply–adds fused where `FMA` says ([`super::kernels::fused_in`]).
    #[inline(always)]
    pub(crate) fn hessian_times<const FMA: bool, const NC: usize>(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        mut gx: [f64; NX],
        x: &[f64; NX],
        u: &[f64; NU],
    ) -> ([f64; NX], [f64; NU]) {
        for &i in self.q_rows(k) {
            let i = usize::from(i);
            gx[i] += dot_in::<FMA, NX>(&qp.qxx[k][i], x);
        }
        let mut sx = [0.0; NU];
        for &c in self.s_rows(k) {
            let c = usize::from(c);
            axpy_in::<FMA, NX>(&mut gx, u[c], &qp.qux[k][c]);
            sx[c] = dot_in::<FMA, NX>(&qp.qux[k][c], x);
        }
        (gx, sx)
    }
}

/// The indices of the rows of `m` with an entry other than zero into `rows`; returns how many.
fn nonzero_rows<const R: usize, const C: usize>(m: &[[f64; C]; R], rows: &mut [u16; R]) -> u16 {
    let mut n = 0;
    for (i, row) in m.iter().enumerate() {
        if row.iter().any(|v| *v != 0.0) {
            rows[n] = i as u16;
            n += 1;
        }
    }
    n as u16
}

/// What the residuals of the sides say at an iterate.
pub(crate) struct SideResiduals {
    /// The largest primal residual |r_p| (of a soft side also |r_p2|).
    pub(crate) rp_max: f64,
    /// The largest |r_s| = |2·l2·s + l1 − λ − λ₂| of a soft side: the dual residual in its
    /// violation s, measured against the dual residual's scale (its terms are of the size of
    /// the multipliers, rounded to their precision: on the point mass at velocities of 3e7
    /// with the bounds at ±1e6, |r_s| stuck at 6e-8 against an absolute 1e-8, at λ ≈ 5e8).
    pub(crate) rs_max: f64,
    /// The average complementarity μ = Σ t·λ / pairs.
    pub(crate) mu: f64,
    /// The number of complementarity pairs (t, λ).
    pub(crate) pairs: usize,
    /// The largest multiplier λ.
    pub(crate) lambda_max: f64,
    /// The largest multiplier λ of a hard side (the scale of a certificate of infeasibility).
    pub(crate) hard_lambda_max: f64,
    /// The largest min(t, λ) over the pairs: how far the least resolved pair is from having
    /// one member zero.
    pub(crate) unresolved: f64,
    /// The largest min(t, λ/c) over the pairs, c the curvature of [`Ipm::curvature`]: how far
    /// the plan may be from that of the QP with each pair's smaller member set to zero (a
    /// multiplier λ dropped moves the plan by up to λ/c, a slack t closed by about t).
    pub(crate) plan_unresolved: f64,
    /// 1/c, by which the multipliers are weighed in `plan_unresolved` (an input of the pass).
    pub(crate) dual_weight: f64,
}

impl SideResiduals {
    /// Takes in how far one complementarity pair (t, λ) is from having a member zero: its
    /// smaller member into `unresolved`, and into `plan_unresolved` with λ weighed.
    #[inline(always)]
    fn resolution(&mut self, t: f64, lambda: f64) {
        self.unresolved = larger(self.unresolved, smaller(t, lambda));
        self.plan_unresolved = larger(self.plan_unresolved, smaller(t, lambda * self.dual_weight));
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
    /// The residuals at the iterate: the cost's part of the stage gradients, then one pass
    /// over the sides (their residuals, their multipliers' part Gᵀλ of the gradients and their
    /// barrier weights for the Newton system), then the dual residual ∇f + Gᵀλ in the inputs
    /// by the adjoint recursion, into `self.rd`. Returns what the sides' residuals say.
    pub(crate) fn residuals(&mut self, qp: &StageQp<NX, NU, NC, N>) -> SideResiduals {
        self.cost_gradient(qp);
        let sides = self.side_pass(qp);
        adjoint(qp, &self.gx, &self.gu, &self.gn, &mut self.rd);
        sides
    }

    dispatch! {
        /// The stage gradients of the cost at the iterate into `gx`, `gu`, `gn`; on AVX2 in
        /// its clone for it ([`super::vector_unit`]: the products with the cost Hessians are
        /// dot products of whole rows).
        fn cost_gradient / cost_gradient_avx2 => stage_gradients
            (&mut self, qp: &StageQp<NX, NU, NC, N>)
    }

    /// The body of [`Self::cost_gradient`], inlined into each of its clones.
    #[inline(always)]
    fn stage_gradients<const FMA: bool>(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        for k in 0..N {
            let xk = if k == 0 { qp.x0 } else { self.x[k - 1] };
            let uk = self.u[k];
            // q + Q·x + Sᵀu and r + S·x + R·u, the zero rows of Q and S skipped.
            let (gx, sx) = self
                .cost_rows
                .hessian_times::<FMA, NC>(qp, k, qp.qx[k], &xk, &uk);
            self.gx[k] = gx;
            for i in 0..NU {
                self.gu[k][i] = qp.qu[k][i] + sx[i] + dot_in::<FMA, NU>(&qp.quu[k][i], &uk);
            }
        }
        let xn = self.x[N - 1];
        for i in 0..NX {
            self.gn[i] = qp.qn[i] + dot_in::<FMA, NX>(&qp.qnn[i], &xn);
        }
    }

    /// One pass over the sides: each side's residuals, its term σλ·c of Gᵀλ added to the
    /// stage gradients, and its barrier weight ([`barrier_weight`]), added to the diagonal
    /// increments of the stage weights for a simple bound.
    fn side_pass(&mut self, qp: &StageQp<NX, NU, NC, N>) -> SideResiduals {
        self.barrier.dx = [[0.0; NX]; N];
        self.barrier.du = [[0.0; NU]; N];
        self.barrier.dn = [0.0; NX];
        let mut r = SideResiduals {
            rp_max: 0.0,
            rs_max: 0.0,
            mu: 0.0,
            pairs: 0,
            lambda_max: 0.0,
            hard_lambda_max: 0.0,
            unresolved: 0.0,
            plan_unresolved: 0.0,
            dual_weight: 1.0 / self.curvature,
        };
        let mut gap = 0.0;
        let mut dmax = self.simple_side_pass(&mut r, &mut gap);
        let Self {
            sides,
            soft,
            count,
            x,
            u,
            gx,
            gu,
            gn,
            barrier,
            lanes,
            ..
        } = self;
        let general = lanes[1]..*count;
        for (s, p) in sides[general.clone()].iter_mut().zip(&mut soft[general]) {
            let v = Self::side_value(qp, s, &qp.x0, x, u);
            side_residual(s, p, v, &mut r, &mut gap);
            let d = barrier_weight(s, p);
            dmax = larger(dmax, d);
            Self::add_side_and_weight(qp, s, s.sign * s.lambda, d, gx, gu, gn, barrier);
        }
        self.dmax = dmax;
        r.mu = if r.pairs > 0 {
            gap / r.pairs as f64
        } else {
            0.0
        };
        r
    }

    /// Whether the hard sides' multipliers, or their last step, form a Farkas certificate of
    /// primal infeasibility ([`Self::farkas`]). `ymax` is the largest multiplier of a hard side
    /// ([`SideResiduals::hard_lambda_max`]): below [`CERTIFICATE_SCALE`] neither is tried.
    ///
    /// The multipliers y = λ are a certificate once their ray dominates them: on an
    /// infeasible QP they grow without bound along a ray y* (Gᵀy* = 0, hᵀy* < 0) while the
    /// cost's part stays bounded, Gᵀλ ≈ −∇f, so ‖Gᵀλ‖/‖λ‖ falls as 1/‖λ‖. Where λ grows only
    /// linearly (a hard equality's free multiplier, by about r_p/δ an iteration:
    /// [`super::newton::EQUALITY_WEIGHT`]) that takes too many iterations. Their change
    /// between iterates, δy = λ_k − λ_{k−1} = α_d·Δλ, points along the ray with the cost's
    /// part differenced away (OSQP and Clarabel test the change of their iterates in the same
    /// way): GᵀΔλ = −r_d − HΔu, which falls as the inputs settle on the least violation. The
    /// last step Δλ (its direction is δy's) is kept in the sides until the next direction is
    /// found; at the first iterate it is zero and no certificate.
    pub(crate) fn primal_infeasible(&mut self, qp: &StageQp<NX, NU, NC, N>, ymax: f64) -> bool {
        if ymax < CERTIFICATE_SCALE {
            return false;
        }
        // The rows' values at u = 0, for hᵀy.
        let mut free = [[0.0; NX]; N];
        qp.simulate(&[[0.0; NU]; N], &mut free);
        let hard = || self.active().iter().filter(|s| !s.soft);
        let step_max = hard().fold(0.0f64, |a, s| a.max(ray_weight(s).abs()));
        self.farkas(qp, &free, |s| s.lambda / ymax)
            || (step_max > 0.0 && self.farkas(qp, &free, |s| ray_weight(s) / step_max))
    }

    /// Whether the weights `y` of the hard sides (at most 1 in size, at least 0 on an
    /// inequality's side, free on an equality's) are a Farkas certificate: Gᵀy = 0 in the
    /// inputs and hᵀy < 0, to [`CERTIFICATE_TOLERANCE`](super::certificate::CERTIFICATE_TOLERANCE) (`free` holds the states at u = 0).
    ///
    /// The test is sound whatever the weights' origin: at a feasible u, Σ y·σ(row(u) − bound)
    /// ≤ 0, and that sum is −hᵀy + (Gᵀy)·u, so |hᵀy| ≤ ‖Gᵀy‖∞·‖u‖₁; a false certificate would
    /// need every feasible input sequence to have ‖u‖₁ ≥ 1/[`CERTIFICATE_TOLERANCE`](super::certificate::CERTIFICATE_TOLERANCE) = 1e6.
    fn farkas(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        free: &[[f64; NX]; N],
        y: impl Fn(&Side) -> f64,
    ) -> bool {
        // Gᵀy by the adjoint of the rows alone, and hᵀy with the rows' values at u = 0.
        let mut gx = [[0.0; NX]; N];
        let mut gu = [[0.0; NU]; N];
        let mut gn = [0.0; NX];
        let zero_u = [[0.0; NU]; N];
        let mut hy = 0.0;
        for s in self.active().iter().filter(|s| !s.soft) {
            let y = y(s);
            let v0 = Self::side_value(qp, s, &qp.x0, free, &zero_u);
            hy += y * (-s.sign * (v0 - s.bound));
            Self::add_side(qp, s, s.sign * y, &mut gx, &mut gu, &mut gn);
        }
        let mut gy = [[0.0; NU]; N];
        adjoint(qp, &gx, &gu, &gn, &mut gy);
        farkas_holds(-hy, gy.as_flattened())
    }
}

/// A hard side's weight in the ray certificate: its multiplier's last step Δλ, free on an
/// equality's side, its positive part on an inequality's (a certificate's weights there are at
/// least 0; a falling multiplier, of a side leaving the conflict, counts for nothing).
#[inline(always)]
fn ray_weight(s: &Side) -> f64 {
    if s.equality { s.dl } else { s.dl.max(0.0) }
}

/// The residuals of side `s` (soft part `p`) whose row has value `v`, into the side (r_p; of
/// a soft side also r_p2 and r_s), and what they say into `r`; adds its complementarity to
/// `gap`.
#[inline(always)]
fn side_residual(s: &mut Side, p: &mut SoftPart, v: f64, r: &mut SideResiduals, gap: &mut f64) {
    if s.equality {
        equality_residual(s, v, r);
        return;
    }
    if !s.soft {
        hard_residual(s, v, r, gap);
        return;
    }
    let g = s.sign * (v - s.bound);
    r.lambda_max = larger(r.lambda_max, s.lambda);
    s.rp = g - p.s + s.t;
    // λ₂ is 0 without the bound s ≥ 0 (`Side::floor`): its pair only counts with it.
    p.rs = 2.0 * p.l2 * p.s + p.l1 - s.lambda - p.lambda2;
    p.rp2 = if s.floor { -p.s + p.t2 } else { 0.0 };
    r.rp_max = larger(larger(r.rp_max, s.rp.abs()), p.rp2.abs());
    r.rs_max = larger(r.rs_max, p.rs.abs());
    let mut products = s.t * s.lambda;
    r.resolution(s.t, s.lambda);
    if s.floor {
        products += p.t2 * p.lambda2;
        r.resolution(p.t2, p.lambda2);
    }
    *gap += products;
    r.pairs += 1 + usize::from(s.floor);
}

/// The residual r_p = row − bound of a hard equality `s` whose row has value `v`, and what it
/// says into `r`: no slack and no complementarity pair; its free multiplier counts by its
/// size.
#[inline(always)]
fn equality_residual(s: &mut Side, v: f64, r: &mut SideResiduals) {
    s.rp = s.sign * (v - s.bound);
    r.rp_max = larger(r.rp_max, s.rp.abs());
    r.lambda_max = larger(r.lambda_max, s.lambda.abs());
    r.hard_lambda_max = larger(r.hard_lambda_max, s.lambda.abs());
}

/// The residual of hard side `s` whose row has value `v` into the side (r_p), and what it
/// says into `r`; adds its complementarity to `gap`. Also the simple lanes' pass
/// ([`super::simple_bounds`]).
#[inline(always)]
pub(crate) fn hard_residual(s: &mut Side, v: f64, r: &mut SideResiduals, gap: &mut f64) {
    s.rp = s.sign * (v - s.bound) + s.t;
    r.lambda_max = larger(r.lambda_max, s.lambda);
    r.rp_max = larger(r.rp_max, s.rp.abs());
    *gap += s.t * s.lambda;
    r.resolution(s.t, s.lambda);
    r.hard_lambda_max = larger(r.hard_lambda_max, s.lambda);
    r.pairs += 1;
}

#[cfg(test)]
mod tests {
    use super::super::data::StageQp;
    use super::super::ipm::Ipm;
    use super::super::settings::QpSettings;
    use super::super::status::QpStatus;

    const N: usize = 30;

    /// A double integrator (p, v) with |a| ≤ 1 and a soft speed limit |v| ≤ 2 over 30 steps
    /// of 0.1 s, from `x0`, brought to rest at the origin by hard terminal equalities (each
    /// one side without a slack, its multiplier free).
    fn to_rest(x0: [f64; 2]) -> Box<StageQp<2, 1, 2, N>> {
        let mut qp = StageQp::<2, 1, 2, N>::boxed();
        for k in 0..N {
            qp.a[k] = [[1.0, 0.1], [0.0, 1.0]];
            qp.b[k] = [[0.005], [0.1]];
            qp.qxx[k] = [[2.0, 0.0], [0.0, 0.2]];
            qp.quu[k] = [[0.2]];
            qp.cu[k][0] = [1.0];
            qp.bounds[k][0] = (-1.0, 1.0);
            qp.cx[k][1] = [0.0, 1.0];
            qp.bounds[k][1] = (-2.0, 2.0);
            qp.soft[k][1] = (100.0, 0.0);
        }
        qp.cxn = [[1.0, 0.0], [0.0, 1.0]];
        qp.bounds_n = [(0.0, 0.0), (0.0, 0.0)];
        qp.x0 = x0;
        qp
    }

    /// The status of both Newton paths on `qp`, from zero inputs, at most 30 iterations.
    fn statuses(qp: &StageQp<2, 1, 2, N>) -> [QpStatus; 2] {
        let mut ipm = Ipm::<2, 1, 2, N, N, { 2 * 2 * (N + 1) }>::boxed();
        [true, false].map(|riccati| {
            let settings = QpSettings {
                max_iterations: 30,
                tolerance: 1e-8,
                regularisation: 1e-11,
                riccati,
            };
            ipm.u = [[0.0; 1]; N];
            ipm.solve(qp, &settings)
        })
    }

    /// From p = 4.16 at v = −1.78 (instance 72 of the golden test of
    /// `tests/fixtures/pass/terminal_equality.yaml`, problem `to_rest_ipm`) the origin is just
    /// out of reach. The equalities' free multipliers grow by about r_p/δ an iteration: the
    /// certificate of the multipliers themselves holds after 54 iterations (cap 200), that of their step
    /// after 7.
    #[test]
    fn an_unreachable_terminal_equality_is_primal_infeasible() {
        let x0 = [4.159617838043051, -1.7823417192820181];
        assert_eq!(statuses(&to_rest(x0)), [QpStatus::PrimalInfeasible; 2]);
    }

    /// From p = 4 at the same speed the origin is just in reach: no certificate, the QP
    /// solves.
    #[test]
    fn a_reachable_terminal_equality_solves() {
        assert_eq!(statuses(&to_rest([4.0, -1.78])), [QpStatus::Solved; 2]);
    }
}
