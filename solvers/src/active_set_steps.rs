//! The steps of the dual active-set iteration: the dual minimiser on the working set, the step
//! towards it that a bound blocks, the primal of the multipliers, the most violated constraint,
//! and a constraint joining the working set (or, linearly dependent on it, the dual ray that
//! either frees a blocking constraint or proves the hard rows infeasible).

use super::active_set::{ActiveSet, Step};
use super::active_set_hessian::{Gradient, Response};
use super::active_set_rows::State;
use super::data::StageQp;

/// A multiplier step coefficient below this magnitude does not move a multiplier (the ray of a
/// dependent constraint, the certificate's rows).
const TINY: f64 = 1e-12;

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
    /// The minimiser of the dual on the working set, into `self.target`: the working
    /// constraints held at equality, (N_W H⁻¹N_Wᵀ + diag(reg))λ = g_W(zs).
    pub(crate) fn face_minimiser(&mut self) {
        self.solve_working();
    }

    /// The working constraint whose bound first blocks the step from λ to the face minimiser,
    /// with the step's length; `None` if the minimiser is inside the bounds. Ties go to the
    /// first position.
    pub(crate) fn blocking(&self) -> Option<(usize, f64)> {
        let mut block = None;
        let mut t_min = f64::INFINITY;
        for i in 0..self.nw {
            let (lam, target) = (self.lambda[i], self.target[i]);
            let ub = self.rows[self.work[i]].ub;
            let t = if target < 0.0 {
                lam / (lam - target)
            } else if target > ub {
                (ub - lam) / (target - lam)
            } else {
                continue;
            };
            if t < t_min {
                t_min = t;
                block = Some((i, t));
            }
        }
        block
    }

    /// Moves λ the fraction `t` towards the face minimiser and takes the blocking constraint at
    /// position `p` out of the working set, to λ = 0 (inactive) or λ = l1 (saturated).
    pub(crate) fn step_to_bound(&mut self, qp: &StageQp<NX, NU, NC, N>, (p, t): (usize, f64)) {
        for i in 0..self.nw {
            let ub = self.rows[self.work[i]].ub;
            let lam = self.lambda[i] + t * (self.target[i] - self.lambda[i]);
            self.lambda[i] = lam.max(0.0).min(ub);
        }
        let j = self.work[p];
        if self.target[p] < 0.0 {
            self.rows[j].state = State::Inactive;
        } else {
            let (yj, ub) = (self.row_response(qp, j, N), self.rows[j].ub);
            self.saturate(qp, j, &yj, ub);
        }
        self.remove(p);
    }

    /// Constraint `j` (response `yj`) to its upper bound λ = l1: its price moves into zs
    /// (zs −= l1·H⁻¹nⱼ).
    pub(crate) fn saturate(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        j: usize,
        yj: &Response<NX, NU, N>,
        ub: f64,
    ) {
        self.rows[j].state = State::Saturated;
        self.shift_zs(qp, j, yj, -ub);
    }

    /// zs += `w`·yⱼ (yⱼ = H⁻¹nⱼ, constraint j's response; computed in full here if `yj` stops
    /// short), and the row values at the new zs.
    pub(crate) fn shift_zs(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        j: usize,
        yj: &Response<NX, NU, N>,
        w: f64,
    ) {
        let full;
        let yj = if yj.last < N {
            full = self.row_response(qp, j, N);
            &full
        } else {
            yj
        };
        for (z, y) in self.zs.iter_mut().zip(yj.u.as_flattened()) {
            *z += w * y;
        }
        let zs = self.zs;
        self.values(qp, &zs, true);
    }

    /// The primal of the current multipliers, z = zs − y with y = H⁻¹N_Wᵀλ (one pass of the
    /// Riccati factorisation), and the row values there (those at zs less those along y). With
    /// no working constraint, y = 0: z is zs and its row values are those at zs.
    pub(crate) fn primal(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        if self.nw == 0 {
            self.z = self.zs;
            let rows = NC * (N + 1);
            self.rv[..rows].copy_from_slice(&self.rvs[..rows]);
            return;
        }
        let mut g = Gradient::zero();
        for i in 0..self.nw {
            self.rows[self.work[i]].add_to(qp, self.lambda[i], &mut g);
        }
        let y = self.respond(qp, &g, N);
        for (z, (zs, y)) in self
            .z
            .iter_mut()
            .zip(self.zs.iter().zip(y.u.as_flattened()))
        {
            *z = zs - y;
        }
        Self::row_values_less(qp, &y, &self.rvs, &mut self.rv);
    }

    /// The constraint outside the working set that z(λ) violates most (by more than its
    /// tolerance, relative to its bound): an inactive one above its bound, or a saturated one
    /// strictly inside it (its price is then too high); `None` if there is none.
    pub(crate) fn most_violated(&self) -> Option<usize> {
        // The direction that counts by state (Inactive, Working, Saturated): a working
        // constraint's violation is 0, never above its (positive) tolerance. Without a branch
        // on the state, the scan over every constraint is a run of selects.
        const DIRECTION: [f64; 3] = [1.0, 0.0, -1.0];
        let mut best = usize::MAX;
        let mut worst = 0.0;
        for (j, c) in self.active_rows().iter().enumerate() {
            let violation = DIRECTION[c.state as usize] * c.g(&self.rv);
            let more = violation > c.tol && violation > worst;
            worst = if more { violation } else { worst };
            best = if more { j } else { best };
        }
        (best != usize::MAX).then_some(best)
    }

    /// Constraint `j` joins the working set at its current multiplier (0, or l1 if it was
    /// saturated). If it is linearly dependent on the working set, λ moves along the dual ray
    /// that keeps z: until a multiplier reaches a bound (that constraint leaves, and `j` tries
    /// again), or without end (the hard rows are infeasible: certificate kept).
    pub(crate) fn add(&mut self, qp: &StageQp<NX, NU, NC, N>, j: usize) -> Step {
        let saturated = self.rows[j].state == State::Saturated;
        let upto = if saturated { N } else { self.working_last(j) };
        let yj = self.row_response(qp, j, upto);
        let mut lam_j = 0.0;
        if saturated {
            lam_j = self.rows[j].ub;
            self.shift_zs(qp, j, &yj, lam_j);
            self.rows[j].state = State::Inactive;
        }
        loop {
            let border = self.border(qp, j, &yj);
            if !border.dependent {
                if self.nw == NW {
                    return Step::Full;
                }
                self.append(j, &border, lam_j);
                self.rows[j].state = State::Working;
                return Step::Moved;
            }
            let c = self.dependence(&border);
            // The direction is j's violation's, which the ray keeps (it keeps z): up from
            // λⱼ = 0 for a violated constraint, down from l1 for a saturated one priced too
            // high, on every pass (after a pass that freed a working constraint, λⱼ is between
            // its bounds, and its sign says nothing of the direction).
            let d = if saturated { -1.0 } else { 1.0 };
            match self.dual_ray(qp, j, &yj, (&mut lam_j, d), &c) {
                Some(true) => continue,
                Some(false) => return Step::Moved,
                None => {
                    self.mark_certificate(j, &c);
                    return Step::Infeasible;
                }
            }
        }
    }

    /// Along the ray λⱼ += d·t, λ_W −= d·t·c (d = +1 for a violated constraint, from λⱼ = 0 or
    /// where the last pass left it, −1 for a saturated one, from λⱼ = l1 or where the last pass
    /// left it), which keeps z and improves the dual at rate |gⱼ|: to the first bound.
    /// Some(true) if a working constraint left (j may now join), Some(false) if j itself
    /// reached its other bound (it stays out of the working set), None if no bound blocks.
    fn dual_ray(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        j: usize,
        yj: &Response<NX, NU, N>,
        (lam_j, d): (&mut f64, f64),
        c: &[f64; NW],
    ) -> Option<bool> {
        let ub_j = self.rows[j].ub;
        // j's own bound first.
        let mut t_min = if d > 0.0 { ub_j - *lam_j } else { *lam_j };
        let mut block = None;
        for i in 0..self.nw {
            let dl = -d * c[i];
            let (lam, ub) = (self.lambda[i], self.rows[self.work[i]].ub);
            let (t, to_upper) = if dl < -TINY {
                (lam / -dl, false)
            } else if dl > TINY && ub.is_finite() {
                ((ub - lam) / dl, true)
            } else {
                continue;
            };
            if t < t_min {
                t_min = t;
                block = Some((i, to_upper));
            }
        }
        if !t_min.is_finite() {
            return None;
        }
        for i in 0..self.nw {
            let ub = self.rows[self.work[i]].ub;
            self.lambda[i] = (self.lambda[i] - d * t_min * c[i]).max(0.0).min(ub);
        }
        *lam_j += d * t_min;
        let Some((p, to_upper)) = block else {
            // j reached its other bound.
            if d > 0.0 {
                self.saturate(qp, j, yj, ub_j);
            }
            return Some(false);
        };
        let leaving = self.work[p];
        if !to_upper {
            self.rows[leaving].state = State::Inactive;
        } else {
            let (yp, ub) = (self.row_response(qp, leaving, N), self.rows[leaving].ub);
            self.saturate(qp, leaving, &yp, ub);
        }
        self.remove(p);
        Some(true)
    }

    /// Marks constraint `j` and the working constraints it depends on as the certificate of
    /// primal infeasibility.
    fn mark_certificate(&mut self, j: usize, c: &[f64; NW]) {
        for row in &mut self.rows[..self.count] {
            row.certificate = false;
        }
        self.rows[j].certificate = true;
        for i in 0..self.nw {
            if c[i].abs() > TINY {
                self.rows[self.work[i]].certificate = true;
            }
        }
    }
}
