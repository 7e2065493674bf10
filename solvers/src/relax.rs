//! Relaxing the hard rows on states when they cannot all hold: the recovery a spec asks for
//! with `solver: { relax_state_rows: { l1, l2 } }`.
//!
//! The measured initial state is data, not a decision: a gust or an estimate can put it where
//! the bounded inputs cannot bring the states back inside their hard bounds and path
//! constraints in time, and every QP is then primal infeasible. Rather than leave the
//! controller without a command, the solver gives those rows the recovery weights and solves
//! again: the least-violation plan, with the input bounds still hard. Feasible QPs are never
//! relaxed, so their solutions are those of the hard problem.

use super::data::StageQp;

impl<const NX: usize, const NU: usize, const NC: usize, const N: usize> StageQp<NX, NU, NC, N> {
    /// Gives every hard row that involves the states (a non-zero coefficient on x, any stage,
    /// the terminal rows included) the slack weights `(l1, l2)`; rows on the inputs alone stay
    /// hard. Returns how many rows were relaxed.
    pub fn relax_state_rows(&mut self, weights: (f64, f64)) -> usize {
        let mut relaxed = 0;
        let on_states = |cx: &[f64; NX]| cx.iter().any(|v| *v != 0.0);
        let bounded = |(lo, hi): (f64, f64)| lo.is_finite() || hi.is_finite();
        for k in 0..N {
            for r in 0..NC {
                if self.soft[k][r] == (0.0, 0.0)
                    && bounded(self.bounds[k][r])
                    && on_states(&self.cx[k][r])
                {
                    self.soft[k][r] = weights;
                    relaxed += 1;
                }
            }
        }
        for r in 0..NC {
            if self.soft_n[r] == (0.0, 0.0) && bounded(self.bounds_n[r]) && on_states(&self.cxn[r])
            {
                self.soft_n[r] = weights;
                relaxed += 1;
            }
        }
        relaxed
    }
}
