//! The starting point of a solve: the sides with a finite bound collected, their slacks and
//! multipliers set cold or from the last solve's multipliers (warm start).

use super::data::StageQp;
use super::ipm::Ipm;
use super::iterate::{Side, SoftPart};
use super::kernels::larger;
use super::rows::GENERAL;
use super::simple_bounds::Lane;

/// `Ipm::row_unit` of a row without sides to collect.
pub(crate) const NO_SIDES: usize = usize::MAX - 1;

/// Slot of side (stage k, row r, lower/upper) in per-slot arrays of length 2·NC·(N + 1).
#[inline(always)]
fn slot<const NC: usize>(k: usize, r: usize, sign: f64) -> usize {
    (k * NC + r) * 2 + usize::from(sign > 0.0)
}

/// Floor of the warm-started multipliers of hard sides: small, so that a side the last solve
/// found inactive starts nearly so (its multiplier is what a warm start knows better than a
/// cold one), yet positive, so that it can still grow into an active side.
///
/// Measured on the replayed closed loops of the flagship horizontal problem, QP iterations per
/// real-time step at N = 40 (mean / p99 / max): multiplier and slack floors both 1e-1 (the
/// former start) 8.3 / 30 / 43; multiplier floor 1e-3 with slack floor 1e-1: 7.1 / 31 / 33,
/// with slack floor 1: 6.6 / 20 / 34; multiplier floor 1e-2, slack floor 1: 6.7 / 21 / 30.
/// Multiplier floors of 1e-4 and 1e-5 bring no more.
const WARM_MULTIPLIER_FLOOR: f64 = 1e-3;

/// Floor of the slacks of hard sides, cold or warm: 1, so that the first steps are not blocked
/// by slacks near zero. A warm start knows the slacks of the new QP no better than its rows'
/// values say (the QP is in the step from the shifted plan, whose rows give the previous
/// slacks), and sides started near their bound made the first iterations crawl wherever the
/// new QP's active set differs: both floors at 1e-3 gave 8.8 / 44 / 64 at N = 40 (see
/// [`WARM_MULTIPLIER_FLOOR`]), a slack floor of 1e-3 with a multiplier floor of 1e-1 8.8 / 42 /
/// 55.
const SLACK_FLOOR: f64 = 1.0;

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MS: usize,
> Ipm<NX, NU, NC, N, NZ, MS>
{
    /// Starts the next solve's hard sides from the multipliers of the last solve, shifted by
    /// `shift` stages (1 for a real-time iteration on a shifted trajectory); `None` for a cold
    /// start.
    pub fn warm_start_duals(&mut self, shift: Option<usize>) {
        self.warm_duals = shift.is_some();
        self.warm_shift = shift.unwrap_or(0);
    }

    /// Keeps the multipliers of the solve just finished for a warm start.
    pub(crate) fn remember_duals(&mut self) {
        self.prev_lambda = [0.0; MS];
        for i in 0..self.count {
            let s = self.sides[i];
            self.prev_lambda[slot::<NC>(s.k, s.r, s.sign)] = s.lambda;
        }
    }

    /// Collects the sides with a finite bound (leaving out rows of stage 0 that do not involve
    /// u_0), projects the inputs in `u` (the warm start, or zero) onto the hard simple input
    /// bounds among them ([`Self::project_onto_sides`]), and initialises slacks and
    /// multipliers there.
    pub(crate) fn initialise(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.collect_sides(qp);
        self.project_onto_sides();
        qp.simulate(&self.u, &mut self.x);
        self.start_sides(qp);
    }

    /// The sides with a finite bound, their data only (stage, row, variable of a simple
    /// bound, lane and the variable's index, sign, bound, slack weights), lane by lane
    /// ([`Lane::ORDER`]): a row's two sides next to each other, rows in stage order within
    /// a lane.
    fn collect_sides(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.find_row_units(qp);
        self.count = 0;
        for (i, lane) in Lane::ORDER.into_iter().enumerate() {
            for k in 0..=N {
                for r in 0..NC {
                    let unit = self.row_unit.get(k * NC + r).copied().unwrap_or(NO_SIDES);
                    if unit == NO_SIDES {
                        continue;
                    }
                    let (in_lane, at) = Self::lane_of(qp, k, r, unit);
                    if in_lane == lane {
                        self.push_sides(qp, k, r, unit, at);
                    }
                }
            }
            if let Some(end) = self.lanes.get_mut(i) {
                *end = self.count;
            }
        }
    }

    /// The variable of every row ([`Self::unit_of`]) into `row_unit`, or [`NO_SIDES`] for
    /// a row without a finite bound and for a row of stage 0 that does not involve u_0; the
    /// largest coefficient of the rows with sides into `coefficient_scale`, from the same scan
    /// ([`Self::row_shape`]).
    fn find_row_units(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.coefficient_scale = 0.0;
        for k in 0..=N {
            for r in 0..NC {
                let (lo, hi) = if k < N {
                    qp.bounds[k][r]
                } else {
                    qp.bounds_n[r]
                };
                let unit = if (k == 0 && qp.cu[0][r].iter().all(|c| *c == 0.0))
                    || (!lo.is_finite() && !hi.is_finite())
                {
                    NO_SIDES
                } else {
                    let (unit, scale) = Self::row_shape(qp, k, r);
                    self.coefficient_scale = larger(self.coefficient_scale, scale);
                    unit
                };
                if let Some(slot) = self.row_unit.get_mut(k * NC + r) {
                    *slot = unit;
                }
            }
        }
    }

    /// Appends the sides of row (k, r) with a finite bound (while there is room).
    fn push_sides(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        r: usize,
        unit: usize,
        at: usize,
    ) {
        let ((lo, hi), (l1, l2)) = if k < N {
            (qp.bounds[k][r], qp.soft[k][r])
        } else {
            (qp.bounds_n[r], qp.soft_n[r])
        };
        // A hard equality is one side (the upper), without a slack.
        let equality = Self::row_is_equality(qp, k, r);
        let lower = if equality { f64::INFINITY } else { lo };
        for (sign, bound) in [(-1.0, lower), (1.0, hi)] {
            if !bound.is_finite() || self.count == MS {
                continue;
            }
            self.sides[self.count] = Side {
                k,
                r,
                unit,
                at,
                sign,
                bound,
                soft: l1 > 0.0 || l2 > 0.0,
                floor: l1 > 0.0,
                equality,
                ..Side::default()
            };
            self.soft[self.count] = SoftPart {
                l1,
                l2,
                ..SoftPart::default()
            };
            self.count += 1;
        }
    }

    /// Slacks and multipliers of every side at the inputs in `self.u` and their states: cold
    /// (slack from the row's value, at least [`SLACK_FLOOR`], multiplier 1; a soft side's
    /// violation and multipliers balanced), or for hard sides from the last solve's
    /// multipliers (warm start); then centred on the soft sides' products
    /// ([`Self::centre_hard_sides`]).
    fn start_sides(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        for i in 0..self.count {
            let v = Self::side_value(qp, &self.sides[i], &qp.x0, &self.x, &self.u);
            let (s, p) = (&mut self.sides[i], &mut self.soft[i]);
            let g = s.sign * (v - s.bound);
            s.lambda = 1.0;
            if s.soft {
                // Multipliers that balance the slack's price, λ + λ₂ = l1 + 2·l2·s (so r_s =
                // 0): split so that both complementarity products are equal, or all of it in
                // λ without the bound s ≥ 0 (l2 alone: no pair t₂, λ₂).
                p.s = g.max(0.0) + 1.0;
                s.t = p.s - g;
                let price = (p.l1 + 2.0 * p.l2 * p.s).max(2.0);
                if s.floor {
                    p.t2 = p.s;
                    s.lambda = price * p.t2 / (s.t + p.t2);
                    p.lambda2 = price * s.t / (s.t + p.t2);
                } else {
                    p.t2 = 1.0;
                    s.lambda = price;
                    p.lambda2 = 0.0;
                }
            } else if s.equality {
                // No slack; the multiplier (free) from the last solve's, shifted, or zero.
                let from = s.k + self.warm_shift;
                s.t = 0.0;
                s.lambda = if self.warm_duals && from <= N {
                    self.prev_lambda[slot::<NC>(from, s.r, s.sign)]
                } else {
                    0.0
                };
            } else if self.warm_duals {
                // The previous QP's multiplier (shifted by `warm_shift` stages), kept away
                // from zero; the slack as cold.
                let from = s.k + self.warm_shift;
                let prev = if from <= N {
                    self.prev_lambda[slot::<NC>(from, s.r, s.sign)]
                } else {
                    0.0
                };
                s.lambda = larger(prev, WARM_MULTIPLIER_FLOOR);
                s.t = larger(-g, SLACK_FLOOR);
            } else {
                s.t = (-g).max(SLACK_FLOOR);
            }
        }
        self.centre_hard_sides(self.warm_duals);
    }

    /// Raises the cold multipliers of the hard sides to λ = μ_soft/t, μ_soft the mean
    /// complementarity product of the soft sides' pairs (set by their slack prices, the l1
    /// and l2 weights), where that is above 1: the start is then centred, every pair's product
    /// about the same. With multipliers of 1 against soft products in the hundreds (l1 = 1000),
    /// the centring target, set by the soft pairs, held the hard sides far from their bounds
    /// while their multipliers grew from 1 to ~1e5: steps of 0.2–0.4 for 20 iterations on the
    /// cart-pole with bang-bang inputs.
    ///
    /// On a warm start (`warm`) only the hard sides whose carried multiplier is at the floor
    /// [`WARM_MULTIPLIER_FLOOR`] are raised (those the last solve found inactive, or knew
    /// nothing of): the carried ones keep what the last solve learned. Without it, a warm
    /// start from a QP unlike this one (the cart-pole's golden test, hot from the previous
    /// random instance) left hard multipliers at 1e-3 against soft products ~3e3, and the
    /// solve ended at its cap of 30 where Clarabel solved it; raising every warm multiplier
    /// instead fixed that instance and broke another. A problem without soft rows (the
    /// flagship's horizontal) starts as before.
    fn centre_hard_sides(&mut self, warm: bool) {
        let (mut gap, mut pairs) = (0.0, 0usize);
        for (s, p) in self.sides[..self.count]
            .iter()
            .zip(&self.soft)
            .filter(|(s, _)| s.soft)
        {
            gap += s.t * s.lambda;
            pairs += 1;
            if s.floor {
                gap += p.t2 * p.lambda2;
                pairs += 1;
            }
        }
        if pairs == 0 {
            return;
        }
        let mu = gap / pairs as f64;
        for s in self.sides[..self.count]
            .iter_mut()
            .filter(|s| !s.soft && !s.equality)
        {
            if !warm || s.lambda <= WARM_MULTIPLIER_FLOOR {
                s.lambda = larger(s.lambda, mu / s.t);
            }
        }
    }

    /// Projects `self.u` onto the hard simple input bounds among the collected sides: what
    /// [`Self::project_inputs`] does, from the sides instead of every row's coefficients
    /// (each row's upper bound first, then its lower one, as there).
    pub(crate) fn project_onto_sides(&mut self) {
        let mut i = 0;
        while i < self.count {
            let s = &self.sides[i];
            if s.soft || s.unit == GENERAL || s.unit < NX {
                i += 1;
                continue;
            }
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            if s.equality {
                (lo, hi) = (s.bound, s.bound);
            } else if s.sign > 0.0 {
                hi = s.bound;
            } else {
                lo = s.bound;
                // The row's upper side, if it has one, follows its lower side.
                if let Some(next) = self.sides[..self.count].get(i + 1)
                    && next.k == s.k
                    && next.r == s.r
                {
                    hi = next.bound;
                    i += 1;
                }
            }
            let v = &mut self.u[s.k][s.unit - NX];
            // Not `clamp`: it panics on lo > hi (infeasible bounds), and a NaN stays NaN.
            if *v > hi {
                *v = hi;
            }
            if *v < lo {
                *v = lo;
            }
            i += 1;
        }
    }
}
