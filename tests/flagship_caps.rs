//! The flagship's solvers on measured states of every plausible kind, each solve cold (as
//! after a `reset()`), and the vertical one also warm-started from the unrelated solve before:
//! how often the iteration cap ends a solve.
//!
//! Vertical: heights 0–30 m, vertical velocities ±5 m/s, every online parameter inside its
//! declared range (binaries 0/1, a fifth of the instances fractional), by the spec's method and
//! by the interior point. Horizontal: the plausible states (positions ±30 m, drone
//! velocity ±15 m/s, boat ±8 m/s, angles and rates ±0.5). Asserted: the cap on fewer than
//! 0.1 % of the solves, no `PrimalInfeasible`, and every command inside the hard input bounds.
//!
//! And after a solve stopped at its cap, or from a plan whose prediction of x0 is far off, the
//! next solve starts cold (it is not warm-started from).

use ship_landing::{horizontal, vertical};

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Counts of a campaign.
#[derive(Default, Debug)]
struct Counts {
    solves: usize,
    capped: usize,
    infeasible: usize,
    failed: usize,
}

impl Counts {
    /// Asserts the cap rate below 0.1 % and no primal infeasibility.
    fn check(&self, what: &str) {
        eprintln!("{what}: {self:?}");
        assert_eq!(self.infeasible, 0, "{what}: primal infeasible solves");
        assert!(
            self.capped * 1000 < self.solves,
            "{what}: the cap on {} of {} solves",
            self.capped,
            self.solves
        );
    }
}

/// Panics unless every input of `u` lies inside `bounds`.
fn assert_inside<const NU: usize>(u: &[[f64; NU]], bounds: &[(f64, f64); NU], what: &str) {
    for (k, uk) in u.iter().enumerate() {
        for (i, v) in uk.iter().enumerate() {
            let (lo, hi) = bounds[i];
            assert!(
                *v >= lo && *v <= hi,
                "{what}: u[{k}][{i}] = {v} outside [{lo}, {hi}]"
            );
        }
    }
}

/// Vertical solves by `method` (`None`: the spec's), each cold, or (`cold` false) each warm-started
/// from the solve of an unrelated instance drawn outside the ranges (states three times as far,
/// parameters a range beyond either end; that solve itself not counted).
fn vertical_campaign(method: Option<vertical::solver::Method>, cold: bool) -> Counts {
    use vertical::solver::{Input, Solver, Status};
    use vertical::{N, NP, ONLINE_LOWER, ONLINE_UPPER, online, state};
    let mut rng = Rng(0xCA95_0001);
    let mut solver = Solver::new();
    if let Some(m) = method {
        solver.set_method(m);
    }
    let mut counts = Counts::default();
    for _ in 0..2000 {
        let mut x0 = [0.0; 2];
        x0[state::Z] = rng.uniform(0.0, 30.0);
        x0[state::W] = rng.uniform(-5.0, 5.0);
        let mut input = Input::new(x0);
        let fractional = rng.next() < 0.2;
        for k in 0..=N {
            for j in 0..NP {
                let (lo, hi) = (ONLINE_LOWER[j], ONLINE_UPPER[j]);
                input.online[k][j] = rng.uniform(lo, hi);
                // Warm: a fifth of the parameters at an end of their range (ties, degenerate
                // faces: where a carried working set can cycle).
                if !cold && rng.next() < 0.2 {
                    input.online[k][j] = if rng.next() < 0.5 { lo } else { hi };
                }
            }
            if !fractional {
                let inside = rng.next() < 0.5;
                input.online[k][online::B1] = f64::from(u8::from(inside));
                input.online[k][online::B2] = f64::from(u8::from(!inside));
            }
        }
        if cold {
            solver.reset();
        } else {
            let mut far = Input::new([rng.uniform(-30.0, 60.0), rng.uniform(-15.0, 15.0)]);
            for k in 0..=N {
                for j in 0..NP {
                    let (lo, hi) = (ONLINE_LOWER[j], ONLINE_UPPER[j]);
                    far.online[k][j] = rng.uniform(2.0 * lo - hi, 2.0 * hi - lo);
                }
            }
            // Whatever it gives: the next solve is warm-started from it if it converged.
            let _ = solver.solve(&far);
        }
        counts.solves += 1;
        match solver.solve(&input) {
            Ok(s) => {
                assert_inside(&s.u, &vertical::input_bounds(&input.online[0]), "vertical");
                counts.capped += usize::from(s.status == Status::MaxIterations);
            }
            Err(f) if f.status == Status::PrimalInfeasible => counts.infeasible += 1,
            Err(_) => counts.failed += 1,
        }
    }
    counts
}

#[test]
fn vertical_cold_solves_rarely_hit_the_cap() {
    vertical_campaign(None, true).check("vertical");
}

/// A hot start from the working set of an unrelated QP (the worst a warm start can be given)
/// is held to the cold starts' cap rate: a carried working set that cycles is dropped, not
/// iterated to the cap.
#[test]
fn vertical_warm_solves_after_unrelated_ones_rarely_hit_the_cap() {
    vertical_campaign(None, false).check("vertical, warm after unrelated");
}

/// The vertical problem solves by the active set (`method: auto`); its interior point, which
/// a spec may ask for, is held to the same cap rate.
#[test]
fn vertical_cold_interior_point_solves_rarely_hit_the_cap() {
    vertical_campaign(Some(vertical::solver::Method::InteriorPoint), true)
        .check("vertical, interior point");
}

/// Cold horizontal solves from `solves` states with the drone's velocity up to ±`v_drone`.
fn horizontal_campaign(seed: u64, solves: usize, v_drone: f64) -> Counts {
    use horizontal::solver::{Input, Solver, Status};
    use horizontal::{N, NP, ONLINE_LOWER, ONLINE_UPPER, state};
    let mut rng = Rng(seed);
    let mut solver = Solver::new();
    let mut counts = Counts::default();
    for _ in 0..solves {
        let mut x0 = [0.0; horizontal::NX];
        for v in &mut x0 {
            *v = rng.uniform(-0.5, 0.5);
        }
        for i in [state::X, state::Y, state::X_B, state::Y_B] {
            x0[i] = rng.uniform(-30.0, 30.0);
        }
        for i in [state::VX, state::VY] {
            x0[i] = rng.uniform(-v_drone, v_drone);
        }
        for i in [state::VX_B, state::VY_B] {
            x0[i] = rng.uniform(-8.0, 8.0);
        }
        let mut input = Input::new(x0);
        let mut p = [0.0; NP];
        for (j, v) in p.iter_mut().enumerate() {
            *v = rng.uniform(ONLINE_LOWER[j], ONLINE_UPPER[j]);
        }
        input.online = [p; N + 1];
        solver.reset();
        counts.solves += 1;
        match solver.solve(&input) {
            Ok(s) => {
                assert_inside(&s.u, &horizontal::input_bounds(&p), "horizontal");
                counts.capped += usize::from(s.status == Status::MaxIterations);
            }
            Err(f) if f.status == Status::PrimalInfeasible => counts.infeasible += 1,
            Err(_) => counts.failed += 1,
        }
    }
    counts
}

#[test]
fn horizontal_cold_solves_rarely_hit_the_cap() {
    horizontal_campaign(0xCA95_0002, 1000, 15.0).check("horizontal, plausible states");
}

/// A plausible horizontal instance: the drone 20 m behind the boat, both under way.
fn horizontal_instance(x_offset: f64) -> horizontal::solver::Input {
    use horizontal::state;
    let mut x0 = [0.0; horizontal::NX];
    x0[state::X] = -20.0 + x_offset;
    x0[state::VX] = 4.0;
    x0[state::VX_B] = 3.0;
    horizontal::solver::Input::new(x0)
}

/// After a solve stopped at its QP cap, the next solve starts cold: it gives exactly what a
/// fresh solver gives (and not a warm start from the unconverged plan).
#[test]
fn a_capped_horizontal_solve_is_not_warm_started_from() {
    use horizontal::solver::{Solver, Status};
    let mut solver = Solver::new();
    solver.settings_mut().max_iterations = 2;
    let capped = solver.solve(&horizontal_instance(0.0)).expect("a command");
    assert_eq!(capped.status, Status::MaxIterations);
    solver.settings_mut().max_iterations = horizontal::QP_MAX_ITERATIONS;
    let next = solver
        .solve(&horizontal_instance(0.3))
        .expect("a command")
        .u;
    let mut fresh = Solver::new();
    let cold = fresh.solve(&horizontal_instance(0.3)).expect("a command").u;
    assert_eq!(next, cold);
    // A converged solve is warm-started from: the next solve differs from a cold one.
    let warm = solver
        .solve(&horizontal_instance(0.6))
        .expect("a command")
        .u;
    let cold = Solver::new()
        .solve(&horizontal_instance(0.6))
        .expect("a command")
        .u;
    assert_ne!(warm, cold);
}

/// After `reset()` the next solve starts cold, its QP's multipliers included: it gives exactly
/// what a fresh solver gives (the multipliers of the plan before the reset are no start for
/// the QP at the cold guess).
#[test]
fn a_reset_horizontal_solver_starts_cold() {
    use horizontal::solver::{Solver, Status};
    let mut solver = Solver::new();
    let first = solver.solve(&horizontal_instance(0.0)).expect("a command");
    assert_eq!(first.status, Status::Solved);
    solver.reset();
    let next = solver
        .solve(&horizontal_instance(0.3))
        .expect("a command")
        .u;
    let cold = Solver::new()
        .solve(&horizontal_instance(0.3))
        .expect("a command")
        .u;
    assert_eq!(next, cold);
}

/// The same for the vertical problem, by each of its methods.
#[test]
fn a_capped_vertical_solve_is_not_warm_started_from() {
    use vertical::solver::{Input, Method, Solver, Status};
    use vertical::{N, online, state};
    let instance = |z: f64| {
        let mut x0 = [0.0; 2];
        x0[state::Z] = z;
        x0[state::W] = -1.0;
        let mut input = Input::new(x0);
        for p in input.online.iter_mut().take(N + 1) {
            p[online::B1] = 1.0;
        }
        input
    };
    for method in [Method::InteriorPoint, Method::ActiveSet] {
        let mut solver = Solver::new();
        solver.set_method(method);
        let cap = |s: &mut Solver, n: usize| {
            s.settings_mut().max_iterations = n;
            s.active_set_settings_mut().max_iterations = n;
        };
        cap(&mut solver, 1);
        let capped = solver.solve(&instance(12.0)).expect("a command");
        assert_eq!(capped.status, Status::MaxIterations, "{method:?}");
        cap(&mut solver, vertical::MAX_ITERATIONS.max(100));
        let next = solver.solve(&instance(11.5)).expect("a command").u;
        let mut fresh = Solver::new();
        fresh.set_method(method);
        cap(&mut fresh, vertical::MAX_ITERATIONS.max(100));
        let cold = fresh.solve(&instance(11.5)).expect("a command").u;
        assert_eq!(next, cold, "{method:?}");
    }
}

/// A converged plan whose prediction of x0 is far off (another instance's plan) is no warm
/// start: the solve equals a fresh solver's. Horizontal: the drone suddenly 60 m to the side.
#[test]
fn a_plan_far_from_x0_is_not_warm_started_from() {
    use horizontal::solver::{Solver, Status};
    let mut solver = Solver::new();
    let first = solver.solve(&horizontal_instance(0.0)).expect("a command");
    assert_eq!(first.status, Status::Solved);
    let mut far = horizontal_instance(0.0);
    far.x0[horizontal::state::Y] = 60.0;
    let next = solver.solve(&far).expect("a command").u;
    let cold = Solver::new().solve(&far).expect("a command").u;
    assert_eq!(next, cold);
}

/// The same for the vertical problem: a plan from 12 m, then a measured height of 40 m.
#[test]
fn a_vertical_plan_far_from_x0_is_not_warm_started_from() {
    use vertical::solver::{Input, Method, Solver, Status};
    use vertical::state;
    let instance = |z: f64| {
        let mut x0 = [0.0; 2];
        x0[state::Z] = z;
        Input::new(x0)
    };
    for method in [Method::InteriorPoint, Method::ActiveSet] {
        let mut solver = Solver::new();
        solver.set_method(method);
        let first = solver.solve(&instance(12.0)).expect("a command");
        assert_eq!(first.status, Status::Solved, "{method:?}");
        let next = solver.solve(&instance(40.0)).expect("a command").u;
        let mut fresh = Solver::new();
        fresh.set_method(method);
        let cold = fresh.solve(&instance(40.0)).expect("a command").u;
        assert_eq!(next, cold, "{method:?}");
    }
}
