//! A cold start of the real-time iteration begins inside every bound (issue 10, item 4): on a
//! braking cart whose input bounds exclude 0 (the brake is always on, between 0.5 and 3 m/s²)
//! and whose start speed is above its bound, the first guess holds the inputs at the middle of
//! their bounds and projects the simulated states into theirs, and the first QP converges well
//! inside its cap.
//! The guess's check fails on a guess that only projects the inputs.

use mpcgen_solvers::StageQp;
use mpcgen_solvers::sqp::{Shooting, Sqp, SqpOptions, rest_input};
use mpcgen_solvers::{QpSettings, QpStatus};

const NX: usize = 2;
const NU: usize = 1;
const NP: usize = 0;
/// Rows per stage: the state bounds, then the input bound.
const NC: usize = NX + NU;
const N: usize = 20;
const NZ: usize = N * NU;
const MS: usize = 2 * NC * (N + 1);
const DT: f64 = 0.1;
/// Speed bound (m/s); the start is above it.
const V_MAX: f64 = 1.0;
/// Brake bounds (m/s²): 0 is outside them.
const BRAKE: (f64, f64) = (-3.0, -0.5);
/// Weights of the position and speed errors and of the input.
const W: [f64; 3] = [1.0, 1.0, 0.1];

/// The cart: position and speed, braked by the input (exact discretisation).
struct Cart;

impl Cart {
    fn rows(qp: &mut StageQp<NX, NU, NC, N>, k: usize, x: &[f64; NX], u: &[f64; NU]) {
        let bounds = Self::state_bounds(&[]);
        qp.cx[k] = [[0.0; NX]; NC];
        qp.cu[k] = [[0.0; NU]; NC];
        qp.soft[k] = [(0.0, 0.0); NC];
        // Stage 0's state is given: its bounds are rows from stage 1 on.
        for i in 0..NX {
            qp.cx[k][i][i] = 1.0;
            qp.bounds[k][i] = if k == 0 {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (bounds[i].0 - x[i], bounds[i].1 - x[i])
            };
        }
        qp.cu[k][NX][0] = 1.0;
        qp.bounds[k][NX] = (BRAKE.0 - u[0], BRAKE.1 - u[0]);
    }
}

impl Shooting<NX, NU, NP, NC, N> for Cart {
    fn step(x: &[f64; NX], u: &[f64; NU], _p: &[f64; NP]) -> [f64; NX] {
        [x[0] + DT * x[1] + 0.5 * DT * DT * u[0], x[1] + DT * u[0]]
    }

    fn step_jacobian(
        x: &[f64; NX],
        u: &[f64; NU],
        p: &[f64; NP],
    ) -> ([f64; NX], [[f64; NX]; NX], [[f64; NU]; NX]) {
        let a = [[1.0, DT], [0.0, 1.0]];
        let b = [[0.5 * DT * DT], [DT]];
        (Self::step(x, u, p), a, b)
    }

    fn input_bounds(_p: &[f64; NP]) -> [(f64, f64); NU] {
        [BRAKE]
    }

    fn state_bounds(_p: &[f64; NP]) -> [(f64, f64); NX] {
        [(f64::NEG_INFINITY, f64::INFINITY), (-V_MAX, V_MAX)]
    }

    fn stage(
        qp: &mut StageQp<NX, NU, NC, N>,
        k: usize,
        x: &[f64; NX],
        u: &[f64; NU],
        p: &[f64; NP],
        lm: f64,
    ) -> f64 {
        qp.qxx[k] = [[W[0] + lm, 0.0], [0.0, W[1] + lm]];
        qp.qux[k] = [[0.0; NX]; NU];
        qp.quu[k] = [[W[2] + lm]];
        qp.qx[k] = [W[0] * x[0], W[1] * x[1]];
        qp.qu[k] = [W[2] * u[0]];
        Self::rows(qp, k, x, u);
        Self::stage_objective(x, u, p)
    }

    fn terminal(qp: &mut StageQp<NX, NU, NC, N>, x: &[f64; NX], p: &[f64; NP], lm: f64) -> f64 {
        let bounds = Self::state_bounds(p);
        qp.qnn = [[W[0] + lm, 0.0], [0.0, W[1] + lm]];
        qp.qn = [W[0] * x[0], W[1] * x[1]];
        qp.cxn = [[0.0; NX]; NC];
        qp.bounds_n = [(f64::NEG_INFINITY, f64::INFINITY); NC];
        qp.soft_n = [(0.0, 0.0); NC];
        for i in 0..NX {
            qp.cxn[i][i] = 1.0;
            qp.bounds_n[i] = (bounds[i].0 - x[i], bounds[i].1 - x[i]);
        }
        Self::terminal_objective(x, p)
    }

    fn stage_objective(x: &[f64; NX], u: &[f64; NU], p: &[f64; NP]) -> f64 {
        Self::terminal_objective(x, p) + 0.5 * W[2] * u[0] * u[0]
    }

    fn terminal_objective(x: &[f64; NX], _p: &[f64; NP]) -> f64 {
        0.5 * (W[0] * x[0] * x[0] + W[1] * x[1] * x[1])
    }
}

type Method = Sqp<Cart, NX, NU, NP, NC, N, { N + 1 }, { NX + NU }, NZ, MS>;

fn method() -> Method {
    let settings = QpSettings {
        max_iterations: 100,
        tolerance: 1e-8,
        regularisation: 1e-11,
        riccati: true,
    };
    let options = SqpOptions {
        max_iterations: 20,
        tolerance: 1e-8,
        warm_start: true,
        levenberg_marquardt: 0.0,
        relax_state_rows: None,
    };
    Method::new(settings, options, [])
}

/// Whether every input and every state after x0 of the held trajectory is inside its bounds,
/// the states to `slack`.
fn inside_bounds(m: &Method, slack: f64) -> bool {
    let (ub, xb) = (Cart::input_bounds(&[]), Cart::state_bounds(&[]));
    let inputs = m.us.iter().all(|u| (ub[0].0..=ub[0].1).contains(&u[0]));
    let states = m.xs[1..]
        .iter()
        .all(|x| (0..NX).all(|i| (xb[i].0 - slack..=xb[i].1 + slack).contains(&x[i])));
    inputs && states
}

/// The start: 1.2 m/s, above the bound of 1 m/s but able to brake below it within a step.
const X0: [f64; NX] = [0.0, 1.2];

#[test]
fn the_cold_guess_satisfies_every_bound() {
    let mut m = method();
    m.cold_guess(&X0);
    assert_eq!(m.xs[0], X0, "x0 is given and kept");
    assert!(inside_bounds(&m, 0.0), "guess: x {:?}, u {:?}", m.xs, m.us);
    // The guess's brake is the middle of its bounds (0 is outside them).
    assert!(
        m.us.iter().all(|u| u[0] == 0.5 * (BRAKE.0 + BRAKE.1)),
        "guess: u {:?}",
        m.us
    );
    // The simulation under the guess's brake alone leaves the speed bound (above it at first,
    // below it once the cart reverses): the projection of the states is what brings the guess
    // inside.
    let mut x = X0;
    let mut outside = 0;
    for u in &m.us {
        x = Cart::step(&x, u, &[]);
        outside += usize::from(x[1].abs() > V_MAX);
    }
    assert!(
        outside > 0,
        "the test would not need the states' projection"
    );
}

#[test]
fn inputs_at_rest_are_zero_unless_their_bounds_exclude_it() {
    let inf = f64::INFINITY;
    let bounds = [
        (-1.0, 2.0),
        (0.0, 5.0),
        (250.0, 350.0),
        (-3.0, -0.5),
        (4.0, inf),
        (-inf, -2.0),
        (-inf, inf),
    ];
    let rest = rest_input(&bounds);
    assert_eq!(rest, [0.0, 0.0, 300.0, -1.75, 4.0, -2.0, 0.0]);
}

#[test]
fn a_cold_start_outside_a_state_bound_does_not_hit_the_qp_cap() {
    let mut m = method();
    let online = [[0.0; NP]; N + 1];
    for step in 0..5 {
        let x0 = if step == 0 { X0 } else { m.xs[1] };
        let status = m.solve(&x0, &online).expect("the cart's QP is feasible");
        assert_eq!(
            status,
            QpStatus::Solved,
            "step {step}: {} QP iterations",
            m.ipm.iterations
        );
        assert!(
            m.ipm.iterations < 50,
            "step {step}: {} QP iterations",
            m.ipm.iterations
        );
        assert!(
            inside_bounds(&m, 1e-6),
            "step {step}: {:?} {:?}",
            m.xs,
            m.us
        );
    }
}
