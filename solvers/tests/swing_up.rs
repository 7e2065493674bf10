//! Full SQP on a pendulum swing-up (a nonconvex least-squares cost, the torque bounded well
//! below what lifts the pendulum, 40 stages: the plan swings it as far as it can in 2 s): from
//! rest near the bottom, Gauss–Newton steps with the line search on the ℓ1 merit converge
//! within the SQP's cap. The merit's
//! weight of the shooting gaps follows the QP's costates: with a fixed weight far above them,
//! full steps whose gaps are only second order were rejected and the line search crawled at
//! 1/8 steps through the cap.

use mpcgen_solvers::StageQp;
use mpcgen_solvers::sqp::{Shooting, Sqp, SqpOptions};
use mpcgen_solvers::{QpSettings, QpStatus};

const NX: usize = 2;
const NU: usize = 1;
const NP: usize = 0;
/// Rows per stage: the speed bound, then the torque bound.
const NC: usize = 2;
const N: usize = 40;
const NZ: usize = N * NU;
const MS: usize = 2 * NC * (N + 1);
/// Sampling time (s) and the explicit Euler substeps per interval.
const DT: f64 = 0.05;
const SUBSTEPS: usize = 2;
/// Gravity over length (1/s²), damping (1/s), torque bound (1/s²), speed bound (rad/s).
const G_L: f64 = 9.81;
const DAMPING: f64 = 0.1;
const TORQUE: f64 = 2.0;
const SPEED: f64 = 8.0;
/// Weights of the residuals cos θ + 1, sin θ, ω, τ (stage) and of the first three (terminal).
const W: [f64; 4] = [10.0, 10.0, 0.1, 0.01];
const W_N: f64 = 100.0;

/// The pendulum: angle θ (0 hanging, π upright) and speed ω, driven by the torque τ.
struct Pendulum;

impl Pendulum {
    /// The residuals (cos θ + 1, sin θ, ω) and their derivatives in θ.
    fn residuals(x: &[f64; NX]) -> ([f64; 3], [f64; 3]) {
        let (s, c) = x[0].sin_cos();
        ([c + 1.0, s, x[1]], [-s, c, 0.0])
    }

    /// The Gauss–Newton Hessian and gradient in x of ½Σ w·r² with weights `w`.
    fn state_terms(x: &[f64; NX], w: [f64; 3]) -> ([[f64; NX]; NX], [f64; NX], f64) {
        let (r, dr) = Self::residuals(x);
        let h00: f64 = (0..2).map(|i| w[i] * dr[i] * dr[i]).sum();
        let g0: f64 = (0..2).map(|i| w[i] * dr[i] * r[i]).sum();
        let f: f64 = (0..3).map(|i| 0.5 * w[i] * r[i] * r[i]).sum();
        ([[h00, 0.0], [0.0, w[2]]], [g0, w[2] * r[2]], f)
    }

    /// The speed bound as a soft row (index 0) of a stage's rows, relative to `x`.
    fn speed_row(cx: &mut [[f64; NX]; NC], x: &[f64; NX]) -> (f64, f64) {
        cx[0] = [0.0, 1.0];
        (-SPEED - x[1], SPEED - x[1])
    }
}

impl Shooting<NX, NU, NP, NC, N> for Pendulum {
    fn step(x: &[f64; NX], u: &[f64; NU], p: &[f64; NP]) -> [f64; NX] {
        Self::step_jacobian(x, u, p).0
    }

    fn step_jacobian(
        x: &[f64; NX],
        u: &[f64; NU],
        _p: &[f64; NP],
    ) -> ([f64; NX], [[f64; NX]; NX], [[f64; NU]; NX]) {
        let h = DT / SUBSTEPS as f64;
        let (mut x, mut a, mut b) = (*x, [[1.0, 0.0], [0.0, 1.0]], [[0.0], [0.0]]);
        for _ in 0..SUBSTEPS {
            let (s, c) = x[0].sin_cos();
            // One Euler substep and its Jacobian J = I + h·∂f/∂x, applied to (a, b).
            let j = [[1.0, h], [-h * G_L * c, 1.0 - h * DAMPING]];
            x = [
                x[0] + h * x[1],
                x[1] + h * (-G_L * s - DAMPING * x[1] + u[0]),
            ];
            a = core::array::from_fn(|i| {
                core::array::from_fn(|k| j[i][0] * a[0][k] + j[i][1] * a[1][k])
            });
            b = core::array::from_fn(|i| {
                [j[i][0] * b[0][0] + j[i][1] * b[1][0] + if i == 1 { h } else { 0.0 }]
            });
        }
        (x, a, b)
    }

    fn input_bounds(_p: &[f64; NP]) -> [(f64, f64); NU] {
        [(-TORQUE, TORQUE)]
    }

    fn state_bounds(_p: &[f64; NP]) -> [(f64, f64); NX] {
        [(f64::NEG_INFINITY, f64::INFINITY), (-SPEED, SPEED)]
    }

    fn stage(
        qp: &mut StageQp<NX, NU, NC, N>,
        k: usize,
        x: &[f64; NX],
        u: &[f64; NU],
        p: &[f64; NP],
        lm: f64,
    ) -> f64 {
        let (h, g, _) = Self::state_terms(x, [W[0], W[1], W[2]]);
        qp.qxx[k] = [[h[0][0] + lm, 0.0], [0.0, h[1][1] + lm]];
        qp.qux[k] = [[0.0; NX]; NU];
        qp.quu[k] = [[W[3] + lm]];
        qp.qx[k] = g;
        qp.qu[k] = [W[3] * u[0]];
        qp.cx[k] = [[0.0; NX]; NC];
        qp.cu[k] = [[0.0; NU]; NC];
        // Stage 0's state is given: its speed bound is a row from stage 1 on.
        let speed = Self::speed_row(&mut qp.cx[k], x);
        qp.bounds[k][0] = if k == 0 {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            speed
        };
        qp.soft[k] = [(10.0, 0.0), (0.0, 0.0)];
        qp.cu[k][1][0] = 1.0;
        qp.bounds[k][1] = (-TORQUE - u[0], TORQUE - u[0]);
        Self::stage_objective(x, u, p)
    }

    fn terminal(qp: &mut StageQp<NX, NU, NC, N>, x: &[f64; NX], p: &[f64; NP], lm: f64) -> f64 {
        let (h, g, _) = Self::state_terms(x, [W_N; 3]);
        qp.qnn = [[h[0][0] + lm, 0.0], [0.0, h[1][1] + lm]];
        qp.qn = g;
        qp.cxn = [[0.0; NX]; NC];
        qp.bounds_n = [(f64::NEG_INFINITY, f64::INFINITY); NC];
        qp.bounds_n[0] = Self::speed_row(&mut qp.cxn, x);
        qp.soft_n = [(10.0, 0.0), (0.0, 0.0)];
        Self::terminal_objective(x, p)
    }

    fn stage_objective(x: &[f64; NX], u: &[f64; NU], _p: &[f64; NP]) -> f64 {
        let f = Self::state_terms(x, [W[0], W[1], W[2]]).2;
        let over = (x[1].abs() - SPEED).max(0.0);
        f + 0.5 * W[3] * u[0] * u[0] + 10.0 * over
    }

    fn terminal_objective(x: &[f64; NX], _p: &[f64; NP]) -> f64 {
        let over = (x[1].abs() - SPEED).max(0.0);
        Self::state_terms(x, [W_N; 3]).2 + 10.0 * over
    }
}

type Method = Sqp<Pendulum, NX, NU, NP, NC, N, { N + 1 }, { NX + NU }, NZ, MS>;

#[test]
fn full_sqp_swings_the_pendulum_up_within_its_cap() {
    let settings = QpSettings {
        max_iterations: 100,
        tolerance: 1e-8,
        regularisation: 1e-11,
        riccati: true,
    };
    let options = SqpOptions {
        max_iterations: 50,
        tolerance: 1e-8,
        warm_start: true,
        levenberg_marquardt: 0.0,
        relax_state_rows: None,
    };
    let mut m = Method::new(settings, options, []);
    let online = [[0.0; NP]; N + 1];
    let mut failures = Vec::new();
    for case in 0..25 {
        // At rest, within ±0.3 rad of hanging.
        let x0 = [-0.3 + 0.6 * case as f64 / 24.0, 0.0];
        m.reset();
        let (status, iterations) = m
            .solve_to_convergence(&x0, &online)
            .expect("the swing-up's QPs are feasible");
        if status != QpStatus::Solved {
            failures.push(format!("θ0 = {:.3}: {status:?} after {iterations}", x0[0]));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
