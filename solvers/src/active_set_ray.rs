//! The certificate of primal infeasibility that the dual active-set method reads off its
//! multipliers as they diverge.
//!
//! On a QP whose hard rows cannot all hold, the dual is unbounded above, and every step of the
//! iteration climbs it: the multipliers of the rows in conflict grow without bound along a ray
//! y ≥ 0 with Nᵀy = 0 and eᵀy < 0 (a Farkas certificate: Σ yᵢgᵢ(z) = −eᵀy > 0 at every z).
//! Exactly, the iteration meets that ray as a constraint linearly dependent on the working set
//! whose dual ray no bound blocks ([`super::active_set_steps`]). But the conflict's rows can
//! be nearly dependent only, by a graded amount (an input's effect on a state a few stages
//! later is of the order dtᵐ): then each join passes the dependence test with a small pivot,
//! the face minimisers run out along the ray by orders of magnitude, and once the multipliers
//! are so large that rounding moves z(λ) by more than the tolerances, the joins and drops
//! chase that noise until the iteration cap (the cycle of zero-length steps seen on the spring
//! chain of `tests/fixtures/pass/as_infeasible_cap.yaml`).
//!
//! So the hard multipliers themselves are tested as a certificate, with the interior point's
//! test (y scaled by its largest entry, ‖Nᵀy‖∞ ≤ 10⁻⁶·(−eᵀy): no input sequence within 10⁶ of
//! zero holds the rows): whenever the largest hard multiplier has grown tenfold since the last
//! test, from 10⁶ on (looked at every few iterations; a test costs a simulation and an adjoint
//! pass, about one primal; on a feasible QP the multipliers stay bounded and are tested a few
//! times at most), and once more at the cap.

use super::active_set::ActiveSet;
use super::active_set_hessian::Gradient;
use super::certificate::{WEIGHT_FLOOR, farkas_holds};
use super::data::{StageQp, adjoint};

/// Every how many iterations the multipliers are looked at (a pass over them: after every
/// step, it and its test cost the flagship's longest solves a few tenths of a percent; a
/// divergence takes orders of magnitude, over several iterations).
pub(crate) const RAY_LOOK_EVERY: usize = 8;

/// How many times larger the largest hard multiplier must have grown before the next test.
const RAY_TEST_GROWTH: f64 = 10.0;

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MC: usize,
    const NW: usize,
> ActiveSet<NX, NU, NC, N, NZ, MC, NW>
{
    /// Every [`RAY_LOOK_EVERY`] iterations: whether the hard multipliers, grown past the next
    /// test's threshold (`ray_test_at`, raised tenfold by each test), are a certificate of
    /// infeasibility (its rows marked).
    // Out of line: inlined, the iteration's loop around it ran a few instructions slower.
    #[inline(never)]
    pub(crate) fn diverged_to_certificate(&mut self, qp: &StageQp<NX, NU, NC, N>) -> bool {
        // First the largest multiplier of all, a bound on the hard ones' (one pass over the
        // multipliers alone, without reading the constraints).
        let lmax = self.lambda[..self.nw.min(NW)]
            .iter()
            .fold(0.0, |max, &lam| if lam > max { lam } else { max });
        // (Neither maximum is ever a NaN: the folds skip them.)
        if lmax < self.ray_test_at {
            return false;
        }
        let ymax = self.hard_multiplier_max();
        if ymax < self.ray_test_at {
            return false;
        }
        self.ray_test_at = ymax * RAY_TEST_GROWTH;
        self.ray_certifies(qp, ymax)
    }

    /// At the cap: whether the hard multipliers as they are certify infeasibility (its rows
    /// marked).
    pub(crate) fn capped_at_certificate(&mut self, qp: &StageQp<NX, NU, NC, N>) -> bool {
        let ymax = self.hard_multiplier_max();
        self.ray_certifies(qp, ymax)
    }

    /// The largest multiplier of a hard working constraint (0 with none).
    fn hard_multiplier_max(&self) -> f64 {
        self.work[..self.nw.min(NW)]
            .iter()
            .zip(&self.lambda)
            .filter(|&(&j, _)| !self.rows[j].is_soft())
            .fold(0.0, |max, (_, &lam)| if lam > max { lam } else { max })
    }

    /// The Farkas test of y = λ/`ymax` on the hard working constraints: ‖Nᵀy‖∞ (the condensed
    /// gradient of Σ yᵢgᵢ, by the adjoint of the rows alone) against −eᵀy = Σ yᵢgᵢ(0) (the
    /// combination's value at z = 0, from the free response of x_0). If it holds, the hard
    /// working constraints weighted above [`WEIGHT_FLOOR`] are marked as the certificate.
    fn ray_certifies(&mut self, qp: &StageQp<NX, NU, NC, N>, ymax: f64) -> bool {
        if !(ymax > 0.0 && ymax.is_finite()) {
            return false;
        }
        let zero_u = [[0.0; NU]; N];
        let mut free = [[0.0; NX]; N];
        qp.simulate(&zero_u, &mut free);
        let mut g = Gradient::zero();
        let mut violation = 0.0;
        for (&j, &lam) in self.work[..self.nw.min(NW)].iter().zip(&self.lambda) {
            let c = &self.rows[j];
            if c.is_soft() {
                continue;
            }
            let y = lam / ymax;
            violation += y * c.value_at(qp, &free, &zero_u);
            c.add_to(qp, y, &mut g);
        }
        let mut gy = [[0.0; NU]; N];
        adjoint(qp, &g.gx, &g.gu, &g.gn, &mut gy);
        let certified = farkas_holds(violation, gy.as_flattened());
        if certified {
            self.mark_ray(ymax);
        }
        certified
    }

    /// Marks the hard working constraints weighted above [`WEIGHT_FLOOR`] of the largest as the
    /// certificate, and no other.
    fn mark_ray(&mut self, ymax: f64) {
        for row in &mut self.rows[..self.count] {
            row.certificate = false;
        }
        for (&j, &lam) in self.work[..self.nw.min(NW)].iter().zip(&self.lambda) {
            let c = &mut self.rows[j];
            c.certificate = !c.is_soft() && lam >= WEIGHT_FLOOR * ymax;
        }
    }
}
