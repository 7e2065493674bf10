//! Infeasibility for real: the double integrator's hard rows (its bounded force and the
//! terminal constraint `at_rest`, |v_N| ≤ 0.05) cannot hold when the cart starts too fast to
//! stop within the horizon. The generated solver and Clarabel must both say so, the solver's
//! `Failure` must name the conflicting rows in the spec's names, and `mpcgen explain` must
//! name the same rows from the solver's QP dump, as an irreducible set.

use double_integrator::params::{A_MAX, H};
use double_integrator::regulator::linearise::RowName;
use double_integrator::regulator::reference::{self, ReferenceStatus};
use double_integrator::regulator::solver::{Input, Solver, Status};
use double_integrator::regulator::{N, NX};
use mpcgen::explain::{self, Explanation};

/// A start at speed `v0` with the reference at the origin.
fn start_at(v0: f64) -> Input {
    let mut x0 = [0.0; NX];
    x0[1] = v0;
    Input::new(x0)
}

/// The fastest speed the bounded force can bring to the terminal limit 0.05 within N steps.
fn stoppable_speed() -> f64 {
    0.05 + N as f64 * H * A_MAX
}

#[test]
fn too_fast_to_stop_is_infeasible_for_both_and_named() {
    let input = start_at(stoppable_speed() + 0.2);
    assert_eq!(
        reference::solve(&input).status,
        ReferenceStatus::PrimalInfeasible,
        "Clarabel"
    );
    let mut solver = Solver::new();
    let failure = solver.solve(&input).expect_err("infeasible");
    assert_eq!(failure.status, Status::PrimalInfeasible);
    let rows: Vec<_> = failure.conflicting_rows().collect();
    assert!(
        rows.iter()
            .any(|&(k, name, upper, _)| k == N && name == RowName::Terminal("at_rest") && upper),
        "the terminal constraint's upper side is in the certificate: {failure}"
    );
    assert!(
        rows.iter()
            .any(|&(_, name, upper, _)| name == RowName::InputBound("a") && !upper),
        "the force's lower bound is in the certificate: {failure}"
    );
    assert_eq!(
        failure.conflicts.total as usize,
        N + 1,
        "every stage's force bound and the terminal row: {failure}"
    );
    let text = failure.to_string();
    assert!(
        text.contains("terminal constraint at_rest (upper side) at stage 30"),
        "{text}"
    );
}

#[test]
fn a_start_that_can_stop_is_feasible_for_both() {
    let input = start_at(stoppable_speed() - 0.2);
    assert_eq!(reference::solve(&input).status, ReferenceStatus::Solved);
    let mut solver = Solver::new();
    let s = solver.solve(&input).expect("feasible");
    assert!(s.x[N][1] <= 0.05 + 1e-9);
}

#[test]
fn explain_names_the_irreducible_conflict_from_the_dump() {
    let mut solver = Solver::new();
    let failure = solver
        .solve(&start_at(stoppable_speed() + 0.2))
        .expect_err("infeasible");
    let mut dump = Vec::new();
    solver.write_qp_json(&mut dump).unwrap();
    let qp = explain::read_dump(std::str::from_utf8(&dump).unwrap()).unwrap();
    let Explanation::Infeasible(sides) = explain::explain(&qp) else {
        panic!("the dump of an infeasible solve is explained as infeasible");
    };
    let named: Vec<(usize, &str, bool)> = sides
        .iter()
        .map(|s| (qp.rows[s.row].stage, qp.rows[s.row].name.as_str(), s.upper))
        .collect();
    // Every stage's force lower bound, and the terminal constraint's upper side: nothing else
    // (dropping any one of them would let the cart stop).
    let mut expected: Vec<(usize, &str, bool)> =
        (0..N).map(|k| (k, "bound of input a", false)).collect();
    expected.push((N, "terminal constraint at_rest", true));
    assert_eq!(named, expected);
    // The solver's certificate names the same sides.
    for (k, name, upper, _) in failure.conflicting_rows() {
        assert!(
            expected.contains(&(k, name.to_string().as_str(), upper)),
            "{k} {name} {upper}"
        );
    }
    let text = explain::render(&qp, &Explanation::Infeasible(sides));
    assert!(
        text.contains("31 hard constraints cannot all hold"),
        "{text}"
    );
}
