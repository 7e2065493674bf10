//! The dual active-set method against Clarabel on random stage-wise QPs (seeded; soft rows with
//! L1 and L2 prices among them): cold, and hot-started from the previous QP's working set
//! shifted by a stage; inputs and states must agree to 1e-6 of their scale and the objective to
//! 1e-8 relative. Also: contradictory hard rows are primal infeasible for both, with the rows
//! named; the iteration cap returns inputs inside the hard input bounds; an unstable model's
//! infeasible QPs are never `Solved` with their hard rows broken.
#![allow(clippy::needless_range_loop)]

mod common;

use clarabel::solver::SolverStatus;
use common::reference::{Reference, clarabel, max_abs, max_difference};
use common::{Rng, random_qp, rows};
use mpcgen_solvers::{ActiveSet, QpSettings, QpStatus, StageQp};

/// The method boxed for the sizes `NX, NU, NC, N` in scope, with the sizes they imply (the
/// inputs N·NU, the constraint slots 4·NC·(N + 1), the working-set bound N·NU + 2·NC·(N + 1)).
macro_rules! boxed_active_set {
    ($nx:ident, $nu:ident, $nc:ident, $n:ident) => {
        ActiveSet::<
            $nx,
            $nu,
            $nc,
            $n,
            { $n * $nu },
            { 4 * $nc * ($n + 1) },
            { $n * $nu + 2 * $nc * ($n + 1) },
        >::boxed()
    };
}

/// Random QPs per size.
const INSTANCES: usize = 16;

/// Settings of the tests: the generated crates' tolerance, a generous cap.
fn settings(max_iterations: usize) -> QpSettings {
    QpSettings {
        max_iterations,
        tolerance: 1e-9,
        regularisation: 0.0,
        riccati: false,
    }
}

/// The differences of the active-set solution from Clarabel's, described if too large.
fn disagreement<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MC: usize,
    const NW: usize,
>(
    qp: &StageQp<NX, NU, NC, N>,
    solver: &ActiveSet<NX, NU, NC, N, NZ, MC, NW>,
    reference: &Reference,
) -> Option<String> {
    let uscale = 1.0 + max_abs(reference.u.iter());
    let du = max_difference(solver.u.as_flattened(), &reference.u);
    let xscale = 1.0 + max_abs(reference.x.iter());
    let dx = max_difference(solver.x.as_flattened(), &reference.x);
    let objective = solver.objective(qp);
    let dobj = (objective - reference.objective).abs();
    (du > 1e-6 * uscale || dx > 1e-6 * xscale || dobj > 1e-8 * (1.0 + objective.abs())).then(|| {
        format!(
            "inputs differ by {du:e}, states by {dx:e}, objective {objective} vs {}",
            reference.objective
        )
    })
}

/// Solves a seeded sequence of random QPs cold and hot (from the previous QP's working set,
/// shifted by a stage) and compares both with Clarabel.
fn agree_with_clarabel<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MC: usize,
    const NW: usize,
>(
    seed: u64,
    split: Option<usize>,
) {
    let mut solver = ActiveSet::<NX, NU, NC, N, NZ, MC, NW>::boxed();
    let mut rng = Rng(seed);
    let mut failures = Vec::new();
    let mut working = 0;
    for case in 0..INSTANCES {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, split);
        let reference = clarabel(&*qp);
        assert_eq!(
            reference.status,
            SolverStatus::Solved,
            "case {case}: Clarabel"
        );
        for hot in [true, false] {
            solver.warm_start(hot.then_some(1));
            let status = solver.solve(&qp, &settings(1000));
            let what = format!("case {case} (hot: {hot}, {} iterations)", solver.iterations);
            if status != QpStatus::Solved {
                failures.push(format!("{what}: {status:?}"));
            } else if let Some(d) = disagreement(&qp, &solver, &reference) {
                failures.push(format!("{what}: {d}"));
            }
            working += solver.iterations;
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The instances exercise the working set (many constraints join over the solves).
    assert!(working >= INSTANCES * 4, "only {working} iterations in all");
}

#[test]
fn small_coupled_qps_agree_with_clarabel() {
    const NX: usize = 3;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 8;
    agree_with_clarabel::<
        NX,
        NU,
        NC,
        N,
        { N * NU },
        { 4 * NC * (N + 1) },
        { N * NU + 2 * NC * (N + 1) },
    >(0x5EED_0001, None);
}

#[test]
fn decoupled_qps_agree_with_clarabel() {
    const NX: usize = 8;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 6;
    agree_with_clarabel::<
        NX,
        NU,
        NC,
        N,
        { N * NU },
        { 4 * NC * (N + 1) },
        { N * NU + 2 * NC * (N + 1) },
    >(0x5EED_0002, Some(5));
}

#[test]
fn long_degenerate_qps_agree_with_clarabel() {
    const NX: usize = 8;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 40;
    agree_with_clarabel::<
        NX,
        NU,
        NC,
        N,
        { N * NU },
        { 4 * NC * (N + 1) },
        { N * NU + 2 * NC * (N + 1) },
    >(0xBE4C_0002, Some(5));
}

/// Hard rows that cannot all hold (2·u_0[0] ≥ 5 against u_0[0] ≤ 1): Clarabel and the method
/// report primal infeasibility, and the rows the method names are infeasible by themselves.
#[test]
fn contradictory_rows_are_primal_infeasible() {
    const NX: usize = 3;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 4;
    let mut solver = boxed_active_set!(NX, NU, NC, N);
    let mut rng = Rng(0x5EED_0003);
    let mut qp = random_qp::<NX, NU, NC, N>(&mut rng, None);
    let general = NX + NU;
    qp.bounds[0][NX] = (-1.0, 1.0);
    qp.cx[0][general] = [0.0; NX];
    qp.cu[0][general] = [2.0, 0.0];
    qp.bounds[0][general] = (5.0, f64::INFINITY);
    let reference = clarabel(&*qp);
    assert!(
        matches!(
            reference.status,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        ),
        "Clarabel: {:?}",
        reference.status
    );
    for hot in [false, true] {
        solver.warm_start(hot.then_some(0));
        let status = solver.solve(&qp, &settings(1000));
        assert_eq!(status, QpStatus::PrimalInfeasible, "hot: {hot}");
        // The named rows alone (every other row dropped) are infeasible for Clarabel too.
        let mut named = qp.clone();
        named.bounds = [[(f64::NEG_INFINITY, f64::INFINITY); NC]; N];
        named.bounds_n = [(f64::NEG_INFINITY, f64::INFINITY); NC];
        let mut count = 0;
        for s in solver.infeasible_rows() {
            count += 1;
            let (from, to) = if s.stage == N {
                (qp.bounds_n[s.row], &mut named.bounds_n[s.row])
            } else {
                (qp.bounds[s.stage][s.row], &mut named.bounds[s.stage][s.row])
            };
            if s.upper {
                to.1 = from.1;
            } else {
                to.0 = from.0;
            }
        }
        assert!(count >= 2, "hot: {hot}: {count} rows named");
        let reduced = clarabel(&*named);
        assert!(
            matches!(
                reduced.status,
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
            ),
            "hot: {hot}: the named rows alone: Clarabel {:?}",
            reduced.status
        );
    }
}

/// At the iteration cap the status says so and every input is inside its hard bounds.
#[test]
fn capped_solves_keep_inputs_inside_hard_bounds() {
    const NX: usize = 8;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 40;
    let mut solver = boxed_active_set!(NX, NU, NC, N);
    let mut rng = Rng(0xCA9_0001);
    let mut capped = 0;
    for _ in 0..4 {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, Some(5));
        for cap in [1, 2, 5] {
            solver.warm_start(None);
            let status = solver.solve(&qp, &settings(cap));
            capped += usize::from(status == QpStatus::MaxIterations);
            assert!(matches!(status, QpStatus::Solved | QpStatus::MaxIterations));
            for k in 0..N {
                for i in 0..NU {
                    let (lo, hi) = qp.bounds[k][NX + i];
                    let v = solver.u[k][i];
                    assert!(v.is_finite() && lo <= v && v <= hi, "u[{k}][{i}] = {v}");
                }
            }
        }
    }
    assert!(capped >= 8, "only {capped} solves reached the cap");
}

/// A hot start with no shift on the QP just solved starts on its optimal working set: the
/// factor the start builds for it (the joins' couplings carried along the closed loop, their
/// own responses from the Gramians) must give the solution in the first iteration, and the
/// same one as Clarabel's.
#[test]
fn unshifted_hot_start_on_the_solution_finishes_at_once() {
    const NX: usize = 8;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 40;
    let mut solver = boxed_active_set!(NX, NU, NC, N);
    let mut rng = Rng(0x5EED_0004);
    let mut held = 0;
    for case in 0..INSTANCES {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, Some(5));
        let reference = clarabel(&*qp);
        solver.warm_start(None);
        assert_eq!(solver.solve(&qp, &settings(1000)), QpStatus::Solved);
        held += solver.iterations;
        solver.warm_start(Some(0));
        let status = solver.solve(&qp, &settings(1000));
        assert_eq!(status, QpStatus::Solved, "case {case}");
        assert_eq!(
            solver.iterations, 1,
            "case {case}: iterations of the hot start"
        );
        if let Some(d) = disagreement(&qp, &solver, &reference) {
            panic!("case {case}: {d}");
        }
    }
    // The cold solves held constraints: the hot starts had a working set to rebuild.
    assert!(held >= INSTANCES * 4, "only {held} cold iterations in all");
}

/// A linearised inverted pendulum on a cart (unstable: its pole at 4.6 /s amplifies a thousand
/// times over the 1.5 s horizon), with hard input bounds, soft state boxes (L1, L2 and both)
/// and a hard bound on the final angle, from states that the bounded force cannot bring back
/// upright in time. However the dual iteration ends, a `Solved` must hold the hard rows at the
/// inputs and states it returns, and on the QPs Clarabel finds infeasible it must not be
/// `Solved` at all (a diverging dual had once come back `Solved` with a final angle of 150).
#[test]
fn an_unstable_model_is_never_solved_with_its_hard_rows_broken() {
    const NX: usize = 4;
    const NU: usize = 1;
    const NC: usize = 5;
    const N: usize = 30;
    let (mc, mp, l, g, dt) = (1.0, 0.1, 0.5, 9.81, 0.05);
    let mut qp = StageQp::<NX, NU, NC, N>::boxed();
    let ac = [
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, -mp * g / mc, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, (mc + mp) * g / (mc * l), 0.0],
    ];
    let bc = [0.0, 1.0 / mc, 0.0, -1.0 / (mc * l)];
    let free = (f64::NEG_INFINITY, f64::INFINITY);
    let boxes = [(-1.0, 1.0), (-2.0, 2.0), (-0.3, 0.3), free];
    let prices = [(1000.0, 0.0), (0.0, 100.0), (500.0, 50.0), (0.0, 0.0)];
    for k in 0..N {
        for i in 0..NX {
            qp.a[k][i] = core::array::from_fn(|j| f64::from(u8::from(i == j)) + dt * ac[i][j]);
            qp.b[k][i] = [dt * bc[i]];
            qp.qxx[k][i][i] = 2.0 * [10.0, 1.0, 100.0, 1.0][i];
            qp.cx[k][i][i] = 1.0;
            // x_0 is given: its rows stay free.
            qp.bounds[k][i] = if k == 0 { free } else { boxes[i] };
            qp.soft[k][i] = prices[i];
        }
        qp.quu[k][0][0] = 0.02;
        qp.cu[k][NX][0] = 1.0;
        qp.bounds[k][NX] = (-10.0, 10.0);
    }
    for i in 0..NX {
        qp.qnn[i][i] = 2.0 * [100.0, 10.0, 1000.0, 10.0][i];
        qp.cxn[i][i] = 1.0;
        qp.bounds_n[i] = boxes[i];
        qp.soft_n[i] = prices[i];
    }
    qp.cxn[NX][2] = 1.0;
    qp.bounds_n[NX] = (-0.05, 0.05);
    let mut solver = boxed_active_set!(NX, NU, NC, N);
    let mut rng = Rng(0xCA27_901E);
    let (mut infeasible, mut solved) = (0, 0);
    for case in 0..40 {
        qp.x0 = [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-5.0, 5.0),
            rng.uniform(-0.8, 0.8),
            rng.uniform(-4.0, 4.0),
        ];
        let reference = clarabel(&*qp);
        solver.warm_start(None);
        let status = solver.solve(&qp, &settings(1000));
        if reference.status == SolverStatus::PrimalInfeasible {
            infeasible += 1;
            assert_ne!(status, QpStatus::Solved, "case {case}: Clarabel infeasible");
        }
        if status == QpStatus::Solved {
            solved += 1;
            let theta = solver.x[N - 1][2];
            assert!(theta.abs() <= 0.05 + 1e-6, "case {case}: θ_N = {theta}");
            assert!(solver.u.iter().all(|u| u[0].abs() <= 10.0), "case {case}");
        }
    }
    // Both kinds are among the instances.
    assert!(
        infeasible >= 5 && solved >= 5,
        "{infeasible} infeasible, {solved} solved"
    );
}
