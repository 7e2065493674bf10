//! The flagship's horizontal cooperative MPC in closed loop on its own prediction model: from
//! 30 m behind a boat cruising at 5 m/s, real-time iterations must bring the relative horizontal
//! distance below 0.1 m within 15 s, with no input, state or path constraint violated.

#![allow(clippy::needless_range_loop)]

use ship_landing::horizontal::solver::{Input, Solver, Status};
use ship_landing::horizontal::{self as h, NU, NX, online, state};

#[test]
fn closed_loop_from_thirty_metres_behind_a_cruising_boat() {
    let mut solver = Solver::new();
    let mut x = [0.0; NX];
    x[state::X] = -30.0;
    x[state::VX_B] = 5.0;
    let mut input_data = Input::new(x);
    for p in input_data.online.iter_mut() {
        p[online::V_REF_B] = 5.0;
        p[online::PSI_REF_B] = 0.0;
    }
    let p = input_data.online[0];
    let (xb, ub) = (h::state_bounds(&p), h::input_bounds(&p));
    let mut reached = None;
    for step in 0..150 {
        input_data.x0 = x;
        let s = *solver
            .solve(&input_data)
            .unwrap_or_else(|f| panic!("step {step}: {f}"));
        assert!(matches!(s.status, Status::Solved | Status::MaxIterations));
        for i in 0..NU {
            let v = s.u0[i];
            assert!(
                v >= ub[i].0 - 1e-6 && v <= ub[i].1 + 1e-6,
                "step {step}: input {} = {v} outside {:?}",
                h::INPUT_NAMES[i],
                ub[i]
            );
        }
        x = h::step(&x, &s.u0, &p);
        for i in 0..NX {
            assert!(
                x[i] >= xb[i].0 - 1e-6 && x[i] <= xb[i].1 + 1e-6,
                "step {step}: state {} = {} outside {:?}",
                h::STATE_NAMES[i],
                x[i],
                xb[i]
            );
        }
        let speed = x[state::VX].hypot(x[state::VY]);
        assert!(
            speed <= ship_landing::params::V_MAX + 1e-6,
            "step {step}: speed {speed}"
        );
        let d = (x[state::X] - x[state::X_B]).hypot(x[state::Y] - x[state::Y_B]);
        if d < 0.1 && reached.is_none() {
            reached = Some(step as f64 * h::DT);
        }
        if reached.is_some() {
            assert!(d < 0.1, "step {step}: the distance rose again to {d}");
        }
    }
    let t = reached.expect("the distance never fell below 0.1 m");
    assert!(t <= 15.0, "reached 0.1 m only after {t} s");
}
