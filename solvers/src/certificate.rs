//! What a certificate of primal infeasibility says: the hard rows that cannot all hold.
//!
//! When the interior-point method stops with `PrimalInfeasible`, the multipliers of the hard
//! sides, scaled by the largest, are a Farkas certificate y ≥ 0 with Gᵀy ≈ 0 and hᵀy < 0: a
//! combination of rows that no input sequence can satisfy. The sides with a weight that is not
//! negligible are the rows in conflict; [`Conflicts`] keeps the heaviest of them, by stage and
//! row, so that a generated crate can name them with its spec's names, and without a heap.

use super::ipm::Ipm;

/// How many conflicting sides a [`Conflicts`] keeps (the heaviest); `total` counts them all.
pub const MAX_CONFLICTS: usize = 8;

/// A side's weight in the certificate, relative to the heaviest, below which it is not counted
/// as part of the conflict (the other multipliers stay bounded while those of the conflicting
/// rows grow without bound). Both QP methods' certificates use it.
pub(crate) const WEIGHT_FLOOR: f64 = 1e-3;

/// The largest hard multiplier below which no certificate of infeasibility is tried, by
/// either QP method: on a feasible QP the multipliers stay bounded, and a test costs a
/// simulation and an adjoint pass.
pub(crate) const CERTIFICATE_SCALE: f64 = 1e6;

/// How nearly a certificate's weights y (scaled to at most 1) must meet Gᵀy = 0, relative to
/// −hᵀy, and how large −hᵀy must be ([`farkas_holds`]).
pub(crate) const CERTIFICATE_TOLERANCE: f64 = 1e-6;

/// The Farkas test of both QP methods on weights y (scaled to at most 1): the combination's
/// violation at u = 0, `violation` = −hᵀy, above [`CERTIFICATE_TOLERANCE`], and its condensed
/// gradient `gy` = Gᵀy finite and within `CERTIFICATE_TOLERANCE`·(−hᵀy) of zero. Then no input
/// sequence within 1/`CERTIFICATE_TOLERANCE` = 1e6 of zero (in ‖u‖₁) holds the rows.
pub(crate) fn farkas_holds(violation: f64, gy: &[f64]) -> bool {
    let gmax = gy.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    violation > CERTIFICATE_TOLERANCE
        && gmax <= CERTIFICATE_TOLERANCE * violation
        && super::kernels::all_finite(gy)
}

/// One side of a hard row in a certificate of infeasibility. Small types keep a failure that
/// carries eight of them cheap to return by value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Conflict {
    /// The stage (N for the terminal rows).
    pub stage: u16,
    /// The row within the stage (the generated crate's `row_name` names it).
    pub row: u16,
    /// The upper side of the row (else the lower).
    pub upper: bool,
    /// Its weight in the certificate, relative to the heaviest (1 for the heaviest).
    pub weight: f32,
}

impl Conflict {
    /// The stage, as an index.
    pub fn stage(&self) -> usize {
        self.stage as usize
    }

    /// The row within the stage, as an index.
    pub fn row(&self) -> usize {
        self.row as usize
    }
}

/// The heaviest sides of a certificate of infeasibility, heaviest first; empty unless a solve
/// ended `PrimalInfeasible`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Conflicts {
    kept: [Conflict; MAX_CONFLICTS],
    len: u8,
    /// Every side in the certificate, kept or not.
    pub total: u32,
}

impl Conflicts {
    /// The kept sides, heaviest first.
    pub fn as_slice(&self) -> &[Conflict] {
        &self.kept[..self.len as usize]
    }

    /// The sides of a certificate without weights (the active set's: every side counts the
    /// same), by stage, row and side: the first `MAX_CONFLICTS` kept, all counted.
    pub fn from_sides(sides: impl Iterator<Item = (usize, usize, bool)>) -> Self {
        let mut out = Self::default();
        for (stage, row, upper) in sides {
            out.offer(Conflict {
                stage: stage as u16,
                row: row as u16,
                upper,
                weight: 1.0,
            });
        }
        out
    }

    /// Keeps `c` if it is among the heaviest so far (insertion into the sorted list).
    fn offer(&mut self, c: Conflict) {
        self.total = self.total.saturating_add(1);
        let len = self.len as usize;
        let mut at = len;
        while at > 0 && self.kept[at - 1].weight < c.weight {
            at -= 1;
        }
        if at >= MAX_CONFLICTS {
            return;
        }
        let end = if len < MAX_CONFLICTS {
            self.len += 1;
            len
        } else {
            MAX_CONFLICTS - 1
        };
        let mut i = end;
        while i > at {
            self.kept[i] = self.kept[i - 1];
            i -= 1;
        }
        self.kept[at] = c;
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
    /// The hard sides of the certificate at the iterate: meaningful after a solve that ended
    /// `PrimalInfeasible` (after any other, the multipliers are no certificate and the list
    /// says little).
    pub fn conflicts(&self) -> Conflicts {
        let mut out = Conflicts::default();
        let hard = || self.active().iter().filter(|s| !s.soft);
        let ymax = hard().fold(0.0f64, |a, s| a.max(s.lambda));
        if !(ymax > 0.0 && ymax.is_finite()) {
            return out;
        }
        for s in hard() {
            let weight = s.lambda / ymax;
            if weight >= WEIGHT_FLOOR {
                out.offer(Conflict {
                    stage: s.k as u16,
                    row: s.r as u16,
                    upper: s.sign > 0.0,
                    weight: weight as f32,
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heaviest_sides_are_kept_in_order() {
        let mut c = Conflicts::default();
        for (i, w) in [0.1, 0.5, 1.0, 0.01, 0.7, 0.2, 0.3, 0.05, 0.9, 0.002, 0.6]
            .into_iter()
            .enumerate()
        {
            c.offer(Conflict {
                stage: i as u16,
                row: 0,
                upper: false,
                weight: w,
            });
        }
        let w: Vec<f32> = c.as_slice().iter().map(|c| c.weight).collect();
        assert_eq!(w, [1.0, 0.9, 0.7, 0.6, 0.5, 0.3, 0.2, 0.1]);
        assert_eq!(c.total, 11);
    }
}
