//! The residuals at the iterate (primal, complementarity, dual by the adjoint recursion) and
//! the certificate of primal infeasibility.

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

    /// Whether the hard rows' multipliers form a Farkas certificate: y ≥ 0 with Gᵀy = 0 in the
    /// inputs and hᵀy < 0.
    /// `ymax` is the largest multiplier of a hard side ([`SideResiduals::hard_lambda_max`]).
    pub(crate) fn primal_infeasible(&mut self, qp: &StageQp<NX, NU, NC, N>, ymax: f64) -> bool {
        if ymax < 1e6 {
            return false;
        }
        // Gᵀy by the adjoint of the rows alone, and hᵀy with the rows' values at u = 0.
        let mut gx = [[0.0; NX]; N];
        let mut gu = [[0.0; NU]; N];
        let mut gn = [0.0; NX];
        let mut free = [[0.0; NX]; N];
        let zero_u = [[0.0; NU]; N];
        qp.simulate(&zero_u, &mut free);
        let mut hy = 0.0;
        for s in self.active().iter().filter(|s| !s.soft) {
            let y = s.lambda / ymax;
            let v0 = Self::side_value(qp, s, &qp.x0, &free, &zero_u);
            hy += y * (-s.sign * (v0 - s.bound));
            Self::add_side(qp, s, s.sign * y, &mut gx, &mut gu, &mut gn);
        }
        let mut gy = [[0.0; NU]; N];
        adjoint(qp, &gx, &gu, &gn, &mut gy);
        let gmax = gy.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        hy < -1e-6 && gmax <= 1e-6 * (-hy)
    }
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
    let (mut products, mut least) = (s.t * s.lambda, smaller(s.t, s.lambda));
    if s.floor {
        products += p.t2 * p.lambda2;
        least = larger(least, smaller(p.t2, p.lambda2));
    }
    *gap += products;
    r.unresolved = larger(r.unresolved, least);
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
    r.unresolved = larger(r.unresolved, smaller(s.t, s.lambda));
    r.hard_lambda_max = larger(r.hard_lambda_max, s.lambda);
    r.pairs += 1;
}
