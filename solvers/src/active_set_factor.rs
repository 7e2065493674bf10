//! The working set's factor in the dual active-set method: M_W = N_W H⁻¹N_Wᵀ + diag(reg) as a unit
//! lower-triangular L and a diagonal D (LDLᵀ), grown by one row when a constraint joins (with
//! the test of its linear independence), shrunk by a rank-one update when one leaves, and the
//! solve with it.

use super::active_set::ActiveSet;
use super::active_set_hessian::Response;
use super::data::StageQp;

/// Relative pivot below which a joining constraint counts as linearly dependent on the working
/// set: its new pivot of D, against its own diagonal entry nⱼᵀH⁻¹nⱼ + regⱼ.
const DEPENDENT_PIVOT: f64 = 1e-10;

/// The row a joining constraint would add to the factor.
pub(crate) struct Border<const NW: usize> {
    /// L_W⁻¹m with m = N_W H⁻¹nⱼ (its couplings with the working constraints).
    pub(crate) w: [f64; NW],
    /// The new pivot of D.
    pub(crate) pivot: f64,
    /// Whether the constraint is linearly dependent on the working set.
    pub(crate) dependent: bool,
}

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
    /// The border of the factor for constraint `j` with response `yj` = H⁻¹nⱼ: its couplings
    /// nᵢᵀyⱼ are the working rows' values along the response.
    pub(crate) fn border(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        j: usize,
        yj: &Response<NX, NU, N>,
    ) -> Border<NW> {
        let mut m = [0.0; NW];
        for (m, &i) in m.iter_mut().zip(&self.work[..self.nw]) {
            *m = self.rows[i].linear(qp, yj);
        }
        let own = self.rows[j].linear(qp, yj) + self.rows[j].reg;
        // Forward substitution with the unit lower factor: w ← L⁻¹m.
        let mut w = m;
        for i in 0..self.nw {
            w[i] -= dot_prefix(&self.fl[i][..i], &w[..i]);
        }
        self.border_of(w, own)
    }

    /// The border for a constraint from `w` = L⁻¹N_W H⁻¹nⱼ (its couplings with the working
    /// set, substituted) and its diagonal entry `own` = nⱼᵀH⁻¹nⱼ + regⱼ.
    pub(crate) fn border_of(&self, w: [f64; NW], own: f64) -> Border<NW> {
        let nw = self.nw;
        let mut pivot = own;
        for i in 0..nw {
            pivot -= w[i] * w[i] * self.fdi[i];
        }
        Border {
            w,
            pivot,
            dependent: is_dependent(pivot, own),
        }
    }

    /// Appends constraint `j` (its border, its multiplier) to the working set.
    pub(crate) fn append(&mut self, j: usize, border: &Border<NW>, lambda: f64) {
        let p = self.nw;
        for k in 0..p {
            self.fl[p][k] = border.w[k] * self.fdi[k];
        }
        self.fd[p] = border.pivot;
        self.fdi[p] = 1.0 / border.pivot;
        self.work[p] = j;
        self.lambda[p] = lambda;
        self.nw += 1;
    }

    /// The coefficients c of a dependent constraint on the working set (nⱼ = N_Wᵀc), from its
    /// border: c = L⁻ᵀD⁻¹w.
    pub(crate) fn dependence(&self, border: &Border<NW>) -> [f64; NW] {
        let mut c = [0.0; NW];
        for i in 0..self.nw {
            c[i] = border.w[i] * self.fdi[i];
        }
        self.back_unit(&mut c);
        c
    }

    /// Removes the working constraint at position `p`: the rows below it move up, and the
    /// trailing block absorbs the removed pivot by a rank-one update
    /// (L₃₃D₃L₃₃ᵀ + d_p·l₃₂l₃₂ᵀ, Gill, Golub, Murray and Saunders' method C1).
    ///
    /// Row by row, each row moved up and updated in one pass: the method's column-by-column
    /// order, rearranged (every entry of a row takes its update from the columns before it,
    /// whose multipliers its earlier rows completed), does the same operations on every entry
    /// in the same order, with no second pass over the trailing block and its running
    /// quantity held in a register.
    ///
    /// The face's kept forward substitution f = L⁻¹b is updated with it as far as it was
    /// valid: r = D⁻¹f is the row below the last in the factor of M_W bordered by b, which the
    /// update carries as it carries every row ([`Self::carry_forward`]), in O(nw) (the face
    /// solve after a removal substituted the tail from p again, in O(nw²)).
    pub(crate) fn remove(&mut self, p: usize) {
        let nw = self.nw.min(NW);
        if p >= nw {
            return;
        }
        // Whether there is a tail after p to carry (at the last position there is none).
        let valid = self.fwd_valid.min(nw);
        let carry = valid > p + 1;
        if carry {
            self.forward_as_row(p, valid);
        }
        let mut alpha = self.fd[p];
        // By column of the trailing block (from p): the update's multiplier and coefficient.
        let mut mult = [0.0; NW];
        let mut beta = [0.0; NW];
        for i in p + 1..nw {
            let (above, below) = self.fl.split_at_mut(i);
            let (from, to) = (&below[0], &mut above[i - 1]);
            // (A call of memcpy per row, even for nothing: the first position, the start's
            // most frequent removal, has no prefix.)
            if p > 0 {
                to[..p].copy_from_slice(&from[..p]);
            }
            let mut y = from[p];
            let done = i - 1 - p;
            for (((to, from), m), b) in to[p..i - 1]
                .iter_mut()
                .zip(&from[p + 1..i])
                .zip(&mult[..done])
                .zip(&beta[..done])
            {
                y -= m * from;
                *to = from + b * y;
            }
            // The row's running quantity is complete: its column's turn.
            let dj = self.fd[i] + alpha * y * y;
            beta[done] = y * alpha / dj;
            mult[done] = y;
            alpha *= self.fd[i] / dj;
            self.fd[i - 1] = dj;
            self.fdi[i - 1] = 1.0 / dj;
            self.work[i - 1] = self.work[i];
            self.lambda[i - 1] = self.lambda[i];
            self.target[i - 1] = self.target[i];
        }
        self.nw = nw - 1;
        // Before p the kept forward substitution holds as it was; from p, as carried.
        if carry {
            self.carry_forward(p, valid, (&mult, &beta));
            self.fwd_valid = valid - 1;
        } else {
            self.fwd_valid = valid.min(p);
        }
    }

    /// r = D⁻¹f in place of the kept forward substitution f on `p..valid`, with the pivots
    /// before a removal's update ([`Self::carry_forward`] takes it from there).
    #[inline(always)]
    fn forward_as_row(&mut self, p: usize, valid: usize) {
        for (f, di) in self.fwd[p..valid].iter_mut().zip(&self.fdi[p..]) {
            *f *= di;
        }
    }

    /// The kept forward substitution after the removal at position `p`, from r = D⁻¹f of
    /// its valid entries before (up to `valid`, in place of f from p:
    /// [`Self::forward_as_row`]) and the update's multipliers and coefficients by column: r
    /// moved up and updated as a row of the factor, and f = D r with the new D (in place:
    /// entry c + 1 is read before entry c is written).
    fn carry_forward(&mut self, p: usize, valid: usize, (mult, beta): (&[f64; NW], &[f64; NW])) {
        let r = &mut self.fwd[p..valid];
        let done = r.len() - 1;
        let (d, mult, beta) = (&self.fd[p..p + done], &mult[..done], &beta[..done]);
        let mut y = r[0];
        for c in 0..done {
            let from = r[c + 1];
            y -= mult[c] * from;
            r[c] = (from + beta[c] * y) * d[c];
        }
    }

    /// Solves M_W λ = b for b = g_W(zs) (the working constraints at the saturated minimiser),
    /// into `self.target`. The forward substitution L⁻¹b is kept (`fwd`, valid on its first
    /// `fwd_valid` entries) and only its invalid tail is formed: a join adds one entry (O(nw)
    /// instead of O(nw²)), a removal carries it with the factor ([`Self::remove`]), and a new
    /// zs (new row values) invalidates it all.
    pub(crate) fn solve_working(&mut self) {
        let nw = self.nw.min(NW);
        for i in self.fwd_valid.min(nw)..nw {
            let b = self.rows[self.work[i]].g(&self.rvs);
            self.fwd[i] = b - dot_prefix(&self.fl[i][..i], &self.fwd[..i]);
        }
        self.fwd_valid = nw;
        let mut t = [0.0; NW];
        for i in 0..nw {
            t[i] = self.fwd[i] * self.fdi[i];
        }
        self.back_unit(&mut t);
        self.target = t;
    }

    /// y ← L⁻ᵀy for the unit lower factor (first nw entries).
    fn back_unit(&self, y: &mut [f64; NW]) {
        for i in (0..self.nw).rev() {
            let yi = y[i];
            for (yk, l) in y[..i].iter_mut().zip(&self.fl[i][..i]) {
                *yk -= l * yi;
            }
        }
    }
}

/// Whether a joining constraint whose diagonal entry is `own` (nⱼᵀH⁻¹nⱼ + regⱼ) and whose new
/// pivot would be `pivot` is linearly dependent on the working set.
#[inline]
pub(crate) fn is_dependent(pivot: f64, own: f64) -> bool {
    pivot <= DEPENDENT_PIVOT * own
}

/// aᵀb over two slices of one length, by eight partial sums (the rows of the unit factor):
/// chunks of eight that the compiler keeps in four vector registers (on chunks of four it
/// vectorised across chunks, shuffling each one into place).
#[inline]
pub(crate) fn dot_prefix(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 8];
    let ((ca, ra), (cb, rb)) = (a.as_chunks::<8>(), b.as_chunks::<8>());
    for (x, y) in ca.iter().zip(cb) {
        for q in 0..8 {
            acc[q] += x[q] * y[q];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}
