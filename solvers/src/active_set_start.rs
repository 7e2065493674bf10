//! The start of a dual active-set solve: cold from the unconstrained minimiser, or hot from the
//! last solve's working set and saturated constraints shifted by a stage (what a solve leaves
//! for the next one is kept by `ActiveSet::finish`).

use super::active_set::ActiveSet;
use super::active_set_factor::dot_prefix;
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
    /// border L⁻¹m itself. A join costs O(nw·(nx + nu)) and a stage O(nw·nx·(nx + nu)), with no
    /// pass over the stages per constraint and no substitution through the factor.
    fn join_working(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        if self.marked[State::Working as usize] == 0 {
            return;
        }
        self.gramian(qp);
        // The stage the carried responses in `front_x`, `front_u` are at.
        let mut t = 0;
        for j in 0..self.count {
            if self.rows[j].state != State::Working {
                continue;
            }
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
            let w = self.couplings(&gx, &gu);
            let (mut x, mut u) = self.own_response(c.k, &gx, &gu);
            let border = self.border_of(w, c.linear_at(qp, &x, &u) + c.reg);
            if border.dependent {
                continue;
            }
            let p = self.nw;
            self.append(j, &border, 0.0);
            self.rows[j].state = State::Working;
            // Its carried response: the new row of L⁻¹ (just appended) applied to the responses.
            let l = &self.fl[p][..p];
            for (x, f) in x.iter_mut().zip(&self.front_x) {
                *x -= dot_prefix(l, &f[..p]);
            }
            for (u, f) in u.iter_mut().zip(&self.front_u) {
                *u -= dot_prefix(l, &f[..p]);
            }
            for (f, x) in self.front_x.iter_mut().zip(x) {
                f[p] = x;
            }
            for (f, u) in self.front_u.iter_mut().zip(u) {
                f[p] = u;
            }
        }
    }

    /// The joining constraint's couplings with the working set, n_jᵀ(L⁻¹F)_p for every carried
    /// response p, from its stage gradient (`gx`, `gu`, signed): by components, each a run
    /// over the working set.
    fn couplings(&self, gx: &[f64; NX], gu: &[f64; NU]) -> [f64; NW] {
        let nw = self.nw.min(NW);
        let mut w = [0.0; NW];
        for (&g, f) in gx
            .iter()
            .zip(&self.front_x)
            .chain(gu.iter().zip(&self.front_u))
        {
            if g != 0.0 {
                accumulate(&mut w[..nw], g, &f[..nw]);
            }
        }
        w
    }

    /// Moves the carried responses from stage `t` to t + 1: x ← A_t x + B_t u, then
    /// u ← K_{t+1}x (beyond its own stage a response follows the closed loop; no input at the
    /// terminal stage).
    fn advance_fronts(&mut self, qp: &StageQp<NX, NU, NC, N>, t: usize) {
        let (a, b) = (&qp.a[t], &qp.b[t]);
        let closed = t + 1 < N;
        let gain = &self.gain[(t + 1).min(N - 1)];
        for p in 0..self.nw.min(NW) {
            let x: [f64; NX] = core::array::from_fn(|j| self.front_x[j][p]);
            let u: [f64; NU] = core::array::from_fn(|j| self.front_u[j][p]);
            let next: [f64; NX] = core::array::from_fn(|i| dot(&a[i], &x) + dot(&b[i], &u));
            for (f, v) in self.front_x.iter_mut().zip(next) {
                f[p] = v;
            }
            for (f, g) in self.front_u.iter_mut().zip(gain) {
                f[p] = if closed { dot(g, &next) } else { 0.0 };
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

/// y ← y + c·x on runs of equal length (over the working set).
#[inline(always)]
fn accumulate(y: &mut [f64], c: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += c * x;
    }
}
