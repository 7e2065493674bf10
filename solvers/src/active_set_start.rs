//! The start of a dual active-set solve: cold from the unconstrained minimiser, or hot from the
//! last solve's working set and saturated constraints shifted by a stage (what a solve leaves
//! for the next one is kept by `ActiveSet::finish`).

use super::active_set::ActiveSet;
use super::active_set_factor::is_dependent;
use super::active_set_hessian::Gradient;
use super::active_set_rows::State;
use super::data::StageQp;
use super::kernels::dot;

/// The size from which a carried working set is tested for another regime's
/// ([`ActiveSet::carried_set_is_foreign`]).
const FOREIGN_MIN: usize = 16;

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
    /// The starting working set and multipliers. Cold: none, z = z0. Hot (`hot`: asked for, and
    /// the last solve left a working set): each constraint holds the state `collect` carried
    /// to it (its slot's `shift` stages later in the last solve); the saturated ones price
    /// zs, the working ones join in stage order (unless linearly dependent on those before),
    /// and those whose multiplier on the face leaves its bounds are dropped one at a time
    /// until the face minimiser is dual feasible. A carried set of [`FOREIGN_MIN`] or more
    /// constraints, most of whose face multipliers are out of their bounds, is given up for
    /// a cold start ([`Self::carried_set_is_foreign`]).
    // Kept out of `solve`: inlined there (with the hot start's joins) it made every solve,
    // the trivial ones too, about 1.4 µs slower at N = 40 on fewer instructions.
    #[inline(never)]
    pub(crate) fn start(&mut self, qp: &StageQp<NX, NU, NC, N>, hot: bool) {
        if !hot {
            self.forget_states();
        }
        self.join_start(qp);
        // The test solves for the face minimiser: the drops start from it unless it starts over.
        let mut face = hot && self.nw >= FOREIGN_MIN;
        if face && self.carried_set_is_foreign() {
            self.forget_states();
            self.join_start(qp);
            face = false;
        }
        self.drop_infeasible_multipliers(qp, face);
        self.lambda = self.target;
        self.face_ready = true;
        self.stamp_started(hot);
    }

    /// Stamps the constraints the start holds with its count, but for a hot start's anchors
    /// (held at their own stage: left unstamped, as if they joined during the iteration, they
    /// stay anchors while they are held at the latest stage).
    fn stamp_started(&mut self, hot: bool) {
        self.starts = self.starts.wrapping_add(1);
        for &j in &self.work[..self.nw.min(NW)] {
            self.rows[j].started = self.starts;
        }
        if hot {
            for &j in &self.anchors[..self.anchored.min(NW)] {
                if let Some(c) = self.rows.get_mut(j) {
                    c.started = 0;
                }
            }
        }
    }

    /// Whether the carried working set has more than half of its multipliers on its face
    /// (solved for here, into `target`) out of their bounds: it is another regime's, and
    /// its drops, one at a time, would cost more than a cold start.
    fn carried_set_is_foreign(&mut self) -> bool {
        self.face_minimiser();
        let outside = (0..self.nw)
            .filter(|&i| {
                let (t, ub) = (self.target[i], self.rows[self.work[i]].ub);
                t < 0.0 || t > ub
            })
            .count();
        2 * outside > self.nw
    }

    /// Every constraint inactive, as a cold start has them (or after giving up a carried
    /// working set).
    fn forget_states(&mut self) {
        for c in &mut self.rows[..self.count] {
            c.certificate = false;
            c.state = State::Inactive;
        }
        self.marked = [0; 3];
    }

    /// The working set the marked states give: the saturated constraints price the
    /// minimiser, the violated ones are marked where nothing was carried, and the working
    /// ones join.
    fn join_start(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.nw = 0;
        self.fwd_valid = 0;
        self.saturated_minimiser(qp);
        self.mark_violated();
        self.join_working(qp);
    }

    /// With nothing carried over (a cold start, or a hot one after a solve that held nothing),
    /// the constraints the saturated minimiser violates are marked working: they join at once
    /// and the start's drops leave the dual-feasible part of them, where the iteration would
    /// otherwise add them one per iteration (after a change of regime, some thirty). Only a
    /// start: what it leaves out joins later, what it keeps wrongly the iteration drops.
    fn mark_violated(&mut self) {
        if self.marked[State::Working as usize] + self.marked[State::Saturated as usize] > 0 {
            return;
        }
        let mut marked = 0;
        for c in &mut self.rows[..self.count] {
            if c.g(&self.rvs) > c.tol {
                c.state = State::Working;
                marked += 1;
            }
        }
        if marked > NW {
            marked = self.keep_most_violated_per_stage();
        }
        self.marked[State::Working as usize] = marked;
    }

    /// Of the constraints marked working, keeps at each stage only the `NU` most violated:
    /// when more are violated than the working set holds, joining them in stage order would
    /// fill it with the first stages' (a vertex whose multipliers are mostly of the wrong
    /// sign) and leave the last ones to join one per iteration. How many it keeps.
    fn keep_most_violated_per_stage(&mut self) -> usize {
        let mut kept = 0;
        let mut first = 0;
        while first < self.count {
            let k = self.rows[first].k;
            let mut end = first;
            while end < self.count && self.rows[end].k == k {
                end += 1;
            }
            loop {
                let marked = self.rows[first..end]
                    .iter()
                    .filter(|c| c.state == State::Working)
                    .count();
                if marked <= NU {
                    kept += marked;
                    break;
                }
                // Unmark the least violated of the stage.
                let mut least = first;
                let mut by = f64::INFINITY;
                for j in first..end {
                    let c = &self.rows[j];
                    let v = c.g(&self.rvs);
                    if c.state == State::Working && v < by {
                        by = v;
                        least = j;
                    }
                }
                self.rows[least].state = State::Inactive;
            }
            first = end;
        }
        kept
    }

    /// The constraints marked working join the working set in stage order (the order of
    /// `rows`), each unless it is linearly dependent on those before it (or there is no room).
    ///
    /// M is symmetric (nᵢᵀH⁻¹nⱼ = nⱼᵀH⁻¹nᵢ), so a joining constraint's couplings with the working
    /// set are its row on the working constraints' responses at its stage, and its own response
    /// there comes from the Gramians. What is carried stage by stage along the closed loop is
    /// not the responses F but L⁻¹F (the factor's forward substitution applied to them, which
    /// commutes with the row and with the dynamics, both linear): the row on them is the
    /// border L⁻¹m itself. The same pass over the carried responses extends the face's forward
    /// substitution L⁻¹g_W(zs) by the joining entry. A response's input is the closed loop's
    /// past its own stage, so it is carried as its state and the part of its input that is not
    /// the closed loop's (nonzero at its own stage only): a stage moves the states by A_cl,
    /// and a joining row meets the states through its costate s = gx + Kᵀgu. A join costs
    /// O(nw·nx) and a stage O(nw·nx²), with no pass over the stages per constraint and no
    /// substitution through the factor.
    fn join_working(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        if self.marked[State::Working as usize] == 0 {
            return;
        }
        self.gramian(qp);
        // The stage the carried responses in `front_x`, `front_e` are at.
        let mut t = 0;
        self.fresh = 0;
        // The marked constraints not yet met: the pass ends at the last one.
        let mut unmet = self.marked[State::Working as usize];
        for j in 0..self.count {
            if unmet == 0 {
                break;
            }
            if self.rows[j].state != State::Working {
                continue;
            }
            unmet -= 1;
            self.rows[j].state = State::Inactive;
            if self.nw == NW {
                continue;
            }
            let c = self.rows[j];
            while t < c.k {
                self.advance_fronts(qp, t);
                t += 1;
            }
            let (gx, gu) = c.stage_gradient(qp);
            let (s, x, e) = self.own_response(c.k, &gx, &gu);
            // nᵀy = gxᵀx + guᵀ(Kx + e).
            let own = dot(&s, &x) + dot(&gu, &e) + c.reg;
            let p = self.nw;
            let sums = self.factor_row(&s, &gu, p);
            let pivot = own - sums.wl[0];
            if is_dependent(pivot, own) {
                continue;
            }
            // The face's forward substitution gains its entry: the kept one is L⁻¹g_W(zs).
            self.fwd[p] = c.g(&self.rvs) - sums.fwd[0];
            self.fwd_valid = p + 1;
            self.fd[p] = pivot;
            self.fdi[p] = 1.0 / pivot;
            self.work[p] = j;
            self.lambda[p] = 0.0;
            self.nw += 1;
            self.rows[j].state = State::Working;
            // Its carried response: the new row of L⁻¹ applied to the responses.
            for ((f, x), [cx]) in self.front_x.iter_mut().zip(x).zip(sums.x) {
                f[p] = x - cx;
            }
            for ((f, e), [ce]) in self.front_e.iter_mut().zip(e).zip(sums.e) {
                f[p] = e - ce;
            }
        }
    }

    /// The row `p` a joining constraint (costate `s` at its stage, input gradient `gu`,
    /// signed) adds to the factor, written into `fl[p]`, in one pass over the carried
    /// responses: its couplings w = sᵀx + guᵀe with them (the border L⁻¹m), the row l = D⁻¹w,
    /// and the sums wᵀl (what its pivot loses), lᵀ(L⁻¹g_W(zs)) (what its entry of the face's
    /// forward substitution loses) and Σ lᵢ(x, e)ᵢ by component (what its own carried
    /// response loses), by [`LANES`] responses at a time (the input parts of those that joined
    /// at this stage only: the others' are zero).
    fn factor_row(&mut self, s: &[f64; NX], gu: &[f64; NU], p: usize) -> RowSums<NX, NU, 1> {
        let fresh = self.fresh.min(p);
        let mut sums = RowSums::<NX, NU, LANES>::zero();
        let full = fresh / LANES * LANES;
        for q in (0..full).step_by(LANES) {
            self.factor_lanes::<LANES, false>(s, gu, p, q, &mut sums);
        }
        let mut tail = RowSums::<NX, NU, 1>::zero();
        for q in full..fresh {
            self.factor_lanes::<1, false>(s, gu, p, q, &mut tail);
        }
        for q in fresh..p {
            self.factor_lanes::<1, true>(s, gu, p, q, &mut tail);
        }
        sums.total().plus(&tail)
    }

    /// [`Self::factor_row`] on the `L` carried responses from `q` (with their input parts:
    /// `E`).
    #[inline(always)]
    fn factor_lanes<const L: usize, const E: bool>(
        &mut self,
        s: &[f64; NX],
        gu: &[f64; NU],
        p: usize,
        q: usize,
        sums: &mut RowSums<NX, NU, L>,
    ) {
        let fx: [[f64; L]; NX] = core::array::from_fn(|c| lanes(&self.front_x[c], q));
        let fe: [[f64; L]; NU] = if E {
            core::array::from_fn(|c| lanes(&self.front_e[c], q))
        } else {
            [[0.0; L]; NU]
        };
        let fdi: [f64; L] = lanes(&self.fdi, q);
        let fwd: [f64; L] = lanes(&self.fwd, q);
        let mut l = [0.0; L];
        for r in 0..L {
            let mut w = 0.0;
            for c in 0..NX {
                w += s[c] * fx[c][r];
            }
            if E {
                for c in 0..NU {
                    w += gu[c] * fe[c][r];
                }
            }
            l[r] = w * fdi[r];
            sums.wl[r] += w * l[r];
            sums.fwd[r] += l[r] * fwd[r];
            for c in 0..NX {
                sums.x[c][r] += l[r] * fx[c][r];
            }
            if E {
                for c in 0..NU {
                    sums.e[c][r] += l[r] * fe[c][r];
                }
            }
        }
        self.fl[p][q..q + L].copy_from_slice(&l);
    }

    /// Moves the carried responses from stage `t` to t + 1: x ← A_cl x + B e (the input part
    /// e of those that joined at t only, then zero: beyond its own stage a response follows
    /// the closed loop), by [`ADVANCE_LANES`] responses at a time.
    fn advance_fronts(&mut self, qp: &StageQp<NX, NU, NC, N>, t: usize) {
        let (acl, b) = (self.acl[t], &qp.b[t]);
        let nw = self.nw.min(NW);
        let fresh = self.fresh.min(nw);
        let full = fresh / ADVANCE_LANES * ADVANCE_LANES;
        for q in (0..full).step_by(ADVANCE_LANES) {
            self.advance_lanes::<ADVANCE_LANES, false>(&acl, b, q);
        }
        for q in full..fresh {
            self.advance_lanes::<1, false>(&acl, b, q);
        }
        for q in fresh..nw {
            self.advance_lanes::<1, true>(&acl, b, q);
        }
        self.fresh = nw;
    }

    /// [`Self::advance_fronts`] on the `L` carried responses from `q` (with their input parts,
    /// cleared: `E`).
    #[inline(always)]
    fn advance_lanes<const L: usize, const E: bool>(
        &mut self,
        acl: &[[f64; NX]; NX],
        b: &[[f64; NU]; NX],
        q: usize,
    ) {
        let x: [[f64; L]; NX] = core::array::from_fn(|c| lanes(&self.front_x[c], q));
        let e: [[f64; L]; NU] = if E {
            core::array::from_fn(|c| lanes(&self.front_e[c], q))
        } else {
            [[0.0; L]; NU]
        };
        let mut next = [[0.0; L]; NX];
        for (next, (a, b)) in next.iter_mut().zip(acl.iter().zip(b)) {
            for r in 0..L {
                let mut v = a[0] * x[0][r];
                for c in 1..NX {
                    v += a[c] * x[c][r];
                }
                if E {
                    for c in 0..NU {
                        v += b[c] * e[c][r];
                    }
                }
                next[r] = v;
            }
        }
        for (f, v) in self.front_x.iter_mut().zip(&next) {
            f[q..q + L].copy_from_slice(v);
        }
        if E {
            for f in &mut self.front_e {
                f[q..q + L].copy_from_slice(&[0.0; L]);
            }
        }
    }

    /// zs = −H⁻¹(f + Σ_S l1ⱼnⱼ) and every constraint's value there: the saturated constraints'
    /// prices added stage by stage and carried by one pass of the Riccati factorisation.
    fn saturated_minimiser(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.zs = self.z0;
        if self.marked[State::Saturated as usize] > 0 {
            let mut g = Gradient::zero();
            for c in self.rows[..self.count]
                .iter()
                .filter(|c| c.state == State::Saturated)
            {
                c.add_to(qp, c.ub, &mut g);
            }
            let y = self.respond(qp, &g, N);
            for (z, y) in self.zs.iter_mut().zip(y.u.as_flattened()) {
                *z -= y;
            }
        }
        let zs = self.zs;
        self.values(qp, &zs, true);
    }

    /// Drops, one at a time, the working constraint whose face multiplier is furthest outside
    /// its bounds (to λ = 0, or saturated above l1), until the face minimiser is inside them
    /// (`face_ready`: `target` holds it for the set as it is).
    fn drop_infeasible_multipliers(&mut self, qp: &StageQp<NX, NU, NC, N>, face_ready: bool) {
        let mut face_ready = face_ready;
        loop {
            if !face_ready {
                self.face_minimiser();
            }
            face_ready = false;
            let mut worst = None;
            let mut by = 0.0;
            for i in 0..self.nw {
                let (t, ub) = (self.target[i], self.rows[self.work[i]].ub);
                let out = if t < 0.0 { -t } else { t - ub };
                if out > by {
                    by = out;
                    worst = Some(i);
                }
            }
            let Some(p) = worst else { return };
            let j = self.work[p];
            if self.target[p] < 0.0 {
                self.rows[j].state = State::Inactive;
            } else {
                let (yj, ub) = (self.row_response(qp, j, N), self.rows[j].ub);
                self.saturate(qp, j, &yj, ub);
            }
            self.remove(p);
        }
    }
}

/// How many carried responses the start's passes over them take at a time: independent lanes
/// that the compiler packs into vector registers.
const LANES: usize = 2;

/// How many carried responses [`ActiveSet::advance_fronts`] takes at a time (its lanes hold
/// fewer sums than the factor row's, and more of them fit the registers).
const ADVANCE_LANES: usize = 4;

/// The `L` entries of a run from `s`.
#[inline(always)]
fn lanes<const L: usize, const M: usize>(run: &[f64; M], s: usize) -> [f64; L] {
    let mut out = [0.0; L];
    out.copy_from_slice(&run[s..s + L]);
    out
}

/// The sums [`ActiveSet::factor_row`] forms, lane by lane: wᵀl, lᵀ(L⁻¹g_W(zs)), and
/// Σ lᵢ(L⁻¹F)ᵢ by component (states and input parts).
struct RowSums<const NX: usize, const NU: usize, const L: usize> {
    wl: [f64; L],
    fwd: [f64; L],
    x: [[f64; L]; NX],
    e: [[f64; L]; NU],
}

/// The totals of [`RowSums`].
impl<const NX: usize, const NU: usize> RowSums<NX, NU, 1> {
    /// These totals and `other`'s added.
    fn plus(self, other: &Self) -> Self {
        RowSums {
            wl: [self.wl[0] + other.wl[0]],
            fwd: [self.fwd[0] + other.fwd[0]],
            x: core::array::from_fn(|c| [self.x[c][0] + other.x[c][0]]),
            e: core::array::from_fn(|c| [self.e[c][0] + other.e[c][0]]),
        }
    }
}

impl<const NX: usize, const NU: usize, const L: usize> RowSums<NX, NU, L> {
    fn zero() -> Self {
        Self {
            wl: [0.0; L],
            fwd: [0.0; L],
            x: [[0.0; L]; NX],
            e: [[0.0; L]; NU],
        }
    }

    /// The lanes summed.
    fn total(&self) -> RowSums<NX, NU, 1> {
        RowSums {
            wl: [self.wl.iter().sum()],
            fwd: [self.fwd.iter().sum()],
            x: core::array::from_fn(|c| [self.x[c].iter().sum()]),
            e: core::array::from_fn(|c| [self.e[c].iter().sum()]),
        }
    }
}
