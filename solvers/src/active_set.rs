//! The dual active-set method on the condensed QP of a linear problem (in the manner of DAQP and
//! Goldfarb–Idnani): its workspace and its iteration.
//!
//! The QP in the inputs z (states condensed out) is ½zᵀHz + fᵀz subject to one constraint
//! nⱼᵀz ≤ eⱼ per finite side of every row. Its dual, in the multipliers λ ≥ 0, is a QP with the
//! matrix M = N H⁻¹ Nᵀ; the method is a primal active-set method on that dual: a working set W
//! of constraints held at equality (their multipliers free), the others at a bound of λ. Each
//! iteration either moves λ to the minimiser of the dual on W (or as far towards it as the
//! bounds allow, dropping the constraint that blocks), or, when λ is already that minimiser,
//! adds the most violated constraint to W. Every iterate is dual feasible, and the primal
//! z(λ) = −H⁻¹(f + Nᵀλ) is the solution once it violates nothing. H is never formed: its
//! Riccati factorisation is run once per solve (and not even that when the data that shape it
//! are unchanged), and every product with H⁻¹ is a backward and a forward pass over the stages
//! ([`super::active_set_hessian`]). The working set's M_W = N_W H⁻¹N_Wᵀ (its entries nᵢᵀH⁻¹nⱼ
//! read off the response H⁻¹nⱼ of the joining constraint at the working rows' stages) is held
//! as an LDLᵀ factor updated by appending a row and
//! by a rank-one update when one is removed ([`super::active_set_factor`]). A hot start builds
//! it for the whole shifted working set at once, without a pass over the stages per
//! constraint: the working constraints' responses (times L⁻¹) are carried along the closed
//! loop stage by stage, and a joining one's own response comes from the Gramians of the
//! factorisation ([`super::active_set_start`]).
//!
//! Soft rows are solved exactly: the penalty l1·s + l2·s² of a side's violation s = max(0, g) is
//! l1·max(0, g) (a constraint whose multiplier is bounded, 0 ≤ λ ≤ l1: at λ = l1 it is
//! *saturated*, its price fixed and its row allowed to be violated) plus l2·max(0, g)² (a
//! constraint g ≤ s with a free slack of Hessian 2·l2, which adds 1/(2·l2) to its diagonal of
//! M); see [`super::active_set_rows`].
//!
//! Primal infeasibility shows as a constraint that is linearly dependent on the working set along
//! which the dual is unbounded: its rows (the constraint and the working rows it depends on) are
//! kept ([`ActiveSet::infeasible_rows`]). Where the conflict's rows are nearly dependent only, the
//! multipliers diverge instead, and are tested as a Farkas certificate as they do, and at the cap
//! ([`super::active_set_ray`]). Ties between blocking constraints go to the first (Bland's rule on
//! ties), and the iteration count is capped: at the cap the inputs are those of the current
//! dual-feasible iterate, projected onto the hard input bounds. A hot start whose working set comes
//! back to one it held (no progress: the carried set cycles) starts again cold.

use super::active_set_ray::RAY_LOOK_EVERY;
use super::active_set_rows::{Constraint, Layout, RowSide, State};
use super::certificate::CERTIFICATE_SCALE;
use super::data::StageQp;
use super::ipm::Ipm;
use super::kernels::all_finite;
use super::settings::QpSettings;
use super::status::QpStatus;
use super::workspace::zeroed_box;

/// Workspace of the dual active-set method, allocated once. `NZ` must equal `N · NU`, `MC`
/// (the capacity for constraints: two sides per row, and two parts per soft side)
/// `4 · NC · (N + 1)`, and `NW` (the working set's capacity) at least `NZ` plus the number of
/// soft sides with an L2 price (their constraints are never linearly dependent, so all of them
/// may be held with NZ others).
#[derive(Clone)]
pub struct ActiveSet<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MC: usize,
    const NW: usize,
> {
    /// Inputs of the last solve.
    pub u: [[f64; NU]; N],
    /// States x_1 … x_N of the last solve.
    pub x: [[f64; NX]; N],
    /// Iterations of the last solve (working-set changes and face steps).
    pub iterations: usize,
    /// The constraints with a finite bound, contiguously.
    pub(crate) rows: [Constraint; MC],
    pub(crate) count: usize,
    /// The Riccati factorisation of the condensed Hessian: per stage R̃_k⁻¹ and the gain K_k
    /// ([`super::active_set_hessian`]).
    pub(crate) rinv: [[[f64; NU]; NU]; N],
    pub(crate) gain: [[[f64; NX]; NU]; N],
    /// The data H was factorised from, to reuse its factor when they are unchanged.
    pub(crate) shape: HessianData<NX, NU, N>,
    pub(crate) factored: bool,
    /// G_1 … G_N (at index k − 1): the state x_k = G_k s_k that a condensed gradient held at
    /// stage k alone gives (s_k its costate there), so that a constraint joining at a hot start
    /// has its response at its own stage in O(nx²) ([`super::active_set_hessian`]). Formed from
    /// the Hessian's factor when a hot start first needs it (`gram_ready`).
    pub(crate) gram: [[[f64; NX]; NX]; N],
    /// The closed loop A_cl = A_k + B_k K_k of every stage, formed with the Gramians.
    pub(crate) acl: [[[f64; NX]; NX]; N],
    pub(crate) gram_ready: bool,
    /// At a hot start, each working constraint's response at the stage the joins have reached:
    /// the state there, and the input's part e = u − K x that is not the closed loop's (its
    /// own input at its stage less the closed loop's; zero after). By component:
    /// `front_x[i][p]` is component i of working constraint p's state. Only the responses from
    /// position `fresh` on (those that joined at the stage reached) have a nonzero `front_e`.
    pub(crate) front_x: [[f64; NW]; NX],
    pub(crate) front_e: [[f64; NW]; NU],
    pub(crate) fresh: usize,
    /// Whether `target` holds the dual minimiser on the working set the start left (the first
    /// step need not solve for it again).
    pub(crate) face_ready: bool,
    /// Whether the last solve reused the Hessian's factor.
    pub reused_factor: bool,
    /// The unconstrained minimiser −H⁻¹f.
    pub(crate) z0: [f64; NZ],
    /// The minimiser with the saturated constraints at their fixed price: −H⁻¹(f + Σ_S lⱼnⱼ).
    pub(crate) zs: [f64; NZ],
    /// The primal z(λ) of the current multipliers.
    pub(crate) z: [f64; NZ],
    /// The working set: indices into `rows`, by position.
    pub(crate) work: [usize; NW],
    pub(crate) nw: usize,
    /// The value of every row (k, r) at z and at zs, at index k·NC + r (at the end of a solve:
    /// at its returned inputs and states).
    pub(crate) rv: [f64; MC],
    pub(crate) rvs: [f64; MC],
    /// Unit lower factor and diagonal of M_W = N_W H⁻¹N_Wᵀ + diag(reg) (LDLᵀ).
    pub(crate) fl: [[f64; NW]; NW],
    pub(crate) fd: [f64; NW],
    /// 1/D entry by entry (the factor's updates and solves multiply by it: one division per
    /// pivot instead of one per entry).
    pub(crate) fdi: [f64; NW],
    /// L⁻¹g_W(zs), the forward substitution of the face's system, valid on its first
    /// `fwd_valid` entries ([`Self::solve_working`]).
    pub(crate) fwd: [f64; NW],
    pub(crate) fwd_valid: usize,
    /// Multipliers of the working constraints, and the minimiser of the dual on W.
    pub(crate) lambda: [f64; NW],
    pub(crate) target: [f64; NW],
    /// The state of each constraint slot at the end of the last solve, for a hot start.
    pub(crate) previous: [State; MC],
    /// The anchors a hot start holds at their own stage (indices into `rows`, the first
    /// `anchored`: [`Self::keep_anchors`]).
    pub(crate) anchors: [usize; NW],
    pub(crate) anchored: usize,
    /// How many starts there have been (wrapping): a constraint's `started` is the last that
    /// held it as carried by the shift.
    pub(crate) starts: u32,
    /// Whether any slot of `previous` is not inactive (else a hot start is a cold one).
    pub(crate) remembered: bool,
    /// The soft sides' penalties l1·s + l2·s² at the last solve's returned inputs and states.
    pub(crate) penalty: f64,
    pub(crate) hot: bool,
    pub(crate) shift: usize,
    /// How many constraints the start holds in each state (by `State as usize`; the working
    /// and saturated counts are the ones read), counted as they are marked: the start's
    /// passes over the constraints are skipped where there are none of a kind.
    pub(crate) marked: [usize; 3],
    /// The largest hard multiplier at which the iteration next tests the multipliers as a
    /// certificate of infeasibility ([`super::active_set_ray`]).
    pub(crate) ray_test_at: f64,
    /// The layout `rows` was collected for (while it holds, only the bounds are renewed), and
    /// whether there is one.
    pub(crate) layout: Layout<NU, NC, N>,
    pub(crate) collected: bool,
}

/// The data that shape the condensed Hessian: dynamics and cost Hessians.
#[derive(Clone, Copy)]
pub(crate) struct HessianData<const NX: usize, const NU: usize, const N: usize> {
    pub(crate) a: [[[f64; NX]; NX]; N],
    pub(crate) b: [[[f64; NU]; NX]; N],
    pub(crate) qxx: [[[f64; NX]; NX]; N],
    pub(crate) qux: [[[f64; NX]; NU]; N],
    pub(crate) quu: [[[f64; NU]; NU]; N],
    pub(crate) qnn: [[f64; NX]; NX],
}

impl<const NX: usize, const NU: usize, const N: usize> HessianData<NX, NU, N> {
    /// Whether these are the data of `qp` (compared in place: no copy of them per solve), bit
    /// for bit: a branch-free pass that the compiler vectorises, where `==` on the arrays
    /// branched per entry (data that differ only as 0.0 and −0.0 are refactored).
    pub(crate) fn holds<const NC: usize>(&self, qp: &StageQp<NX, NU, NC, N>) -> bool {
        same_bits(
            self.a.as_flattened().as_flattened(),
            qp.a.as_flattened().as_flattened(),
        ) & same_bits(
            self.b.as_flattened().as_flattened(),
            qp.b.as_flattened().as_flattened(),
        ) & same_bits(
            self.qxx.as_flattened().as_flattened(),
            qp.qxx.as_flattened().as_flattened(),
        ) & same_bits(
            self.qux.as_flattened().as_flattened(),
            qp.qux.as_flattened().as_flattened(),
        ) & same_bits(
            self.quu.as_flattened().as_flattened(),
            qp.quu.as_flattened().as_flattened(),
        ) & same_bits(self.qnn.as_flattened(), qp.qnn.as_flattened())
    }

    /// Keeps the data of `qp`.
    pub(crate) fn keep<const NC: usize>(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        self.a = qp.a;
        self.b = qp.b;
        self.qxx = qp.qxx;
        self.qux = qp.qux;
        self.quu = qp.quu;
        self.qnn = qp.qnn;
    }
}

/// Whether two runs of values are equal bit for bit (one pass without a branch per value).
#[inline]
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .fold(0u64, |diff, (x, y)| diff | (x.to_bits() ^ y.to_bits()))
            == 0
}

/// How many times its tolerance a hard constraint may be broken at the inputs and states a
/// solve returns as `Solved`: they are the iterate's inputs projected onto the hard input
/// bounds and simulated, which adds rounding (more on an unstable model over a long horizon),
/// but not the orders of magnitude of a failed solve.
const RETURNED_SLACK: f64 = 1e4;

/// How many of its last working sets a hot-started iteration compares the current one with.
const WATCHED: usize = 8;

/// A hot-started iteration came back to a working set it had held: it makes no progress.
struct Cycling;

/// What one step of the iteration did.
pub(crate) enum Step {
    /// λ moved (a face step, or a constraint joined or left W): iterate again.
    Moved,
    /// λ is the dual minimiser on W and z(λ) violates nothing.
    Optimal,
    /// The dual is unbounded: the hard rows cannot all hold.
    Infeasible,
    /// The working set is full (more than `NW` constraints would be held at equality).
    Full,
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
    const SIZES_AGREE: () = assert!(
        NZ == N * NU && MC == 4 * NC * (N + 1) && NW >= NZ,
        "NZ must equal N * NU, MC 4 * NC * (N + 1), and NW be at least NZ"
    );

    /// A zero workspace built directly on the heap, every page of it written (no page faults
    /// in the first solve: [`super::workspace`]).
    pub fn boxed() -> Box<Self> {
        let () = Self::SIZES_AGREE;
        // SAFETY: every field is an array of `f64`, `usize`, `Constraint` (a struct of `f64`,
        // `usize` and `State`) or `State` (an enum whose discriminant 0 is `Inactive`), a `bool`,
        // a `usize` or a `Layout` or `HessianData` (structs of arrays of `f64` and `bool`); the
        // all-zero bit pattern is valid for each.
        unsafe { zeroed_box() }
    }

    /// Starts the next solve from the last solve's working set and saturated constraints,
    /// shifted by `shift` stages (1 along a closed loop); `None` for a cold start (from the
    /// unconstrained minimiser).
    pub fn warm_start(&mut self, shift: Option<usize>) {
        self.hot = shift.is_some();
        self.shift = shift.unwrap_or(0);
    }

    /// Solves `qp` (up to `settings.max_iterations` iterations; the violation tolerance is
    /// `settings.tolerance` relative to each bound). Whatever the status, the inputs left in
    /// `self.u` satisfy the hard simple input bounds exactly, and when the status is `Solved`
    /// or `MaxIterations` they and the states in `self.x` are finite.
    pub fn solve(&mut self, qp: &StageQp<NX, NU, NC, N>, settings: &QpSettings) -> QpStatus {
        self.iterations = 0;
        let status = if self.factor_hessian(qp) {
            self.unconstrained(qp);
            // A hot start's states are carried as the constraints are collected.
            self.collect(qp, settings.tolerance, self.hot && self.remembered);
            self.solve_from_start(qp, settings.max_iterations)
        } else {
            self.z = [0.0; NZ];
            QpStatus::NumericalFailure
        };
        self.finish(qp, status)
    }

    /// Starts (hot when asked for and the last solve left a working set, else cold) and
    /// iterates, `cap` iterations in all. A hot start whose working set comes back to one of
    /// its last few (joins and drops that make no progress: a carried set from a QP unlike
    /// this one can cycle) starts again cold, with the iterations left.
    fn solve_from_start(&mut self, qp: &StageQp<NX, NU, NC, N>, cap: usize) -> QpStatus {
        let hot = self.hot && self.remembered;
        self.start(qp, hot);
        if hot {
            match self.iterate(qp, cap, true) {
                Ok(status) => return status,
                Err(Cycling) => self.start(qp, false),
            }
        }
        // Unwatched, the iteration never reports cycling.
        self.iterate(qp, cap, false)
            .unwrap_or(QpStatus::MaxIterations)
    }

    /// The iteration from the started working set, until optimality, a certificate of
    /// infeasibility or `cap` iterations of the solve in all (counted in `self.iterations`);
    /// with `watch`, until its working set repeats one of its last [`WATCHED`] sets. Every
    /// [`RAY_LOOK_EVERY`] iterations, and at the cap, the multipliers are looked at as a
    /// certificate ([`super::active_set_ray`]).
    fn iterate(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        cap: usize,
        watch: bool,
    ) -> Result<QpStatus, Cycling> {
        let mut recent = [u64::MAX; WATCHED];
        self.ray_test_at = CERTIFICATE_SCALE;
        while self.iterations < cap {
            self.iterations += 1;
            match self.step(qp) {
                Step::Moved
                    if self.iterations.is_multiple_of(RAY_LOOK_EVERY)
                        && self.diverged_to_certificate(qp) =>
                {
                    return Ok(QpStatus::PrimalInfeasible);
                }
                Step::Moved => {}
                Step::Optimal => return Ok(QpStatus::Solved),
                Step::Infeasible => return Ok(QpStatus::PrimalInfeasible),
                Step::Full => return Ok(QpStatus::NumericalFailure),
            }
            if watch {
                let key = self.working_key();
                if recent.contains(&key) {
                    return Err(Cycling);
                }
                recent[self.iterations % WATCHED] = key;
            }
        }
        if self.capped_at_certificate(qp) {
            return Ok(QpStatus::PrimalInfeasible);
        }
        // λ is dual feasible but may not be the minimiser on W: its primal, not the face's.
        self.primal(qp);
        Ok(QpStatus::MaxIterations)
    }

    /// A key of the working set as a set (its size and its constraints, in any order): equal
    /// for equal sets, and for different ones only by a rare collision (which costs a cold
    /// restart, nothing more).
    fn working_key(&self) -> u64 {
        self.work[..self.nw].iter().fold(self.nw as u64, |key, &j| {
            key ^ (j as u64 + 1)
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .rotate_left(29)
        })
    }

    /// One iteration: the dual minimiser on W; a step towards it if it leaves the bounds (the
    /// blocking constraint leaves W), else the primal there and the most violated constraint
    /// added to W.
    fn step(&mut self, qp: &StageQp<NX, NU, NC, N>) -> Step {
        if !self.face_ready {
            self.face_minimiser();
        }
        self.face_ready = false;
        if let Some(p) = self.blocking() {
            self.step_to_bound(qp, p);
            return Step::Moved;
        }
        self.lambda = self.target;
        self.primal(qp);
        match self.most_violated() {
            None => Step::Optimal,
            Some(j) => self.add(qp, j),
        }
    }

    /// The inputs and states of the solve's end: z projected onto the hard input bounds, the
    /// states they give, and the state of every constraint kept for a hot start (none after a
    /// failure). A `Solved` whose returned point breaks a hard row is a `NumericalFailure`.
    fn finish(&mut self, qp: &StageQp<NX, NU, NC, N>, status: QpStatus) -> QpStatus {
        for k in 0..N {
            self.u[k].copy_from_slice(&self.z[k * NU..(k + 1) * NU]);
        }
        // The same projection as the interior-point method's (it depends on the data only).
        Ipm::<NX, NU, NC, N, NZ, MC>::project_inputs(qp, &mut self.u);
        qp.simulate(&self.u, &mut self.x);
        Self::row_values(qp, &qp.x0, &self.u, &self.x, &mut self.rv);
        let finite = all_finite(self.u.as_flattened()) && all_finite(self.x.as_flattened());
        let status = match status {
            QpStatus::Solved | QpStatus::MaxIterations if !finite => QpStatus::NumericalFailure,
            s => s,
        };
        let breaks_a_hard_row = self.look_back();
        let status = match status {
            QpStatus::Solved if breaks_a_hard_row => QpStatus::NumericalFailure,
            s => s,
        };
        if !matches!(status, QpStatus::Solved | QpStatus::MaxIterations) {
            self.forget();
        }
        status
    }

    /// One pass over the constraints at the returned inputs and states (from the row values
    /// there, `rv`): keeps each one's state by slot for the next hot start, sums the soft
    /// sides' penalties (the objective's), and says whether a hard constraint is broken by
    /// more than [`RETURNED_SLACK`] times its tolerance (a solve that ended optimal in its own
    /// arithmetic but whose multipliers diverged: a primal-infeasible QP whose dependent rows
    /// the factor did not show, has a primal that holds nothing).
    fn look_back(&mut self) -> bool {
        self.previous = [State::Inactive; MC];
        // Sums in locals: kept in the fields, each constraint stored them back.
        let (mut remembered, mut penalty, mut broken) = (false, 0.0, false);
        for c in &self.rows[..self.count] {
            self.previous[c.slot] = c.state;
            remembered |= c.state != State::Inactive;
            let g = c.g(&self.rv);
            if c.is_soft() {
                penalty += c.penalty(g.max(0.0));
            } else {
                broken |= g > RETURNED_SLACK * c.tol;
            }
        }
        self.remembered = remembered;
        self.penalty = penalty;
        self.keep_anchors();
        broken
    }

    /// Keeps the anchors for the next hot start: the working constraints of the latest stage
    /// of the working set that the start did not hold as the shift carried them (they joined
    /// during the iteration, or the start held them as anchors).
    fn keep_anchors(&mut self) {
        let (mut latest, mut anchored) = (0, 0);
        for &j in &self.work[..self.nw.min(NW)] {
            let c = &self.rows[j];
            if c.k > latest {
                latest = c.k;
                anchored = 0;
            }
            if c.k == latest && c.started != self.starts {
                self.anchors[anchored] = j;
                anchored += 1;
            }
        }
        self.anchored = anchored;
    }

    /// Keeps nothing for a hot start (after a failed solve).
    fn forget(&mut self) {
        self.previous = [State::Inactive; MC];
        self.anchored = 0;
        self.remembered = false;
    }

    /// The objective at the last solution of `qp`: the quadratic part plus l1·s + l2·s² of
    /// every soft side's violation s (summed when the solve ended, at its returned inputs).
    pub fn objective(&self, qp: &StageQp<NX, NU, NC, N>) -> f64 {
        qp.cost(&self.u, &self.x) + self.penalty
    }

    /// The violation s of each side ([lower, upper]) of soft row `r` at stage `k` (`k == N` for
    /// the terminal rows) at the last solution; zero for hard or absent sides.
    pub fn violation(&self, qp: &StageQp<NX, NU, NC, N>, k: usize, r: usize) -> [f64; 2] {
        let mut out = [0.0; 2];
        for c in self
            .active_rows()
            .iter()
            .filter(|c| c.k == k && c.r == r && c.is_soft())
        {
            out[usize::from(c.sign > 0.0)] = c.value_at(qp, &self.x, &self.u).max(0.0);
        }
        out
    }

    /// After `PrimalInfeasible`: the sides of the hard rows that cannot hold together (the
    /// constraint found dependent and the hard working rows it depends on: a soft row can
    /// always hold, at a price, so it is never part of the conflict).
    pub fn infeasible_rows(&self) -> impl Iterator<Item = RowSide> + '_ {
        self.active_rows()
            .iter()
            .filter(|c| c.certificate && !c.is_soft())
            .map(Constraint::side)
    }

    /// The constraints of the last solve.
    #[inline]
    pub(crate) fn active_rows(&self) -> &[Constraint] {
        &self.rows[..self.count]
    }
}
