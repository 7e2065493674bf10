//! The linearisation helpers on functions whose derivatives are known: the dual-number Jacobian
//! of a nonlinear function against its analytic Jacobian, and the Gauss–Newton terms of a
//! linear residual against 2JᵀWJ, 2JᵀW·e and eᵀW·e formed directly.
#![allow(clippy::needless_range_loop)]

use mpcgen_solvers::least_squares::{jacobian, least_squares, penalty, quadratic};
use num_dual::{Dual64, DualNum};

#[test]
fn jacobian_matches_the_analytic_one() {
    // f(x, u) = [x0·sin(u0), x1² + u0·x0]
    let f = |x: &[Dual64; 2], u: &[Dual64; 1]| [x[0] * u[0].sin(), x[1] * x[1] + u[0] * x[0]];
    let (x, u) = ([0.7, -1.3], [0.4]);
    let (value, jx, ju) = jacobian(f, &x, &u);
    let want_value = [x[0] * u[0].sin(), x[1] * x[1] + u[0] * x[0]];
    let want_jx = [[u[0].sin(), 0.0], [u[0], 2.0 * x[1]]];
    let want_ju = [[x[0] * u[0].cos()], [x[0]]];
    for i in 0..2 {
        assert!((value[i] - want_value[i]).abs() < 1e-15, "value {i}");
        for j in 0..2 {
            assert!((jx[i][j] - want_jx[i][j]).abs() < 1e-15, "∂f{i}/∂x{j}");
        }
        assert!((ju[i][0] - want_ju[i][0]).abs() < 1e-15, "∂f{i}/∂u");
    }
}

#[test]
fn gauss_newton_terms_of_a_linear_residual() {
    // e = J·(x, u) + c at (x, u) = 0, so e = c; W symmetric positive definite.
    let jx = [[1.0, 2.0], [0.0, -1.0], [3.0, 0.5]];
    let ju = [[0.5], [1.0], [0.0]];
    let e = [0.3, -0.2, 1.1];
    let w = [[2.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 0.5]];
    let (mut qxx, mut qux, mut quu) = ([[0.0; 2]; 2], [[0.0; 2]; 1], [[0.0; 1]; 1]);
    let (mut qx, mut qu) = ([0.0; 2], [0.0; 1]);
    let cost = least_squares(
        &e, &jx, &ju, &w, &mut qxx, &mut qux, &mut quu, &mut qx, &mut qu,
    );
    // The stacked Jacobian J = [jx ju] (3 × 3) and the direct formulas.
    let j = |l: usize, a: usize| if a < 2 { jx[l][a] } else { ju[l][a - 2] };
    let mut h = [[0.0; 3]; 3];
    let mut g = [0.0; 3];
    for a in 0..3 {
        for b in 0..3 {
            for l in 0..3 {
                for m in 0..3 {
                    h[a][b] += 2.0 * j(l, a) * w[l][m] * j(m, b);
                }
            }
        }
        for l in 0..3 {
            for m in 0..3 {
                g[a] += 2.0 * j(l, a) * w[l][m] * e[m];
            }
        }
    }
    let close = |a: f64, b: f64| (a - b).abs() < 1e-14;
    for a in 0..2 {
        for b in 0..2 {
            assert!(close(qxx[a][b], h[a][b]), "qxx[{a}][{b}]");
        }
        assert!(close(qux[0][a], h[2][a]), "qux[0][{a}]");
        assert!(close(qx[a], g[a]), "qx[{a}]");
    }
    assert!(close(quu[0][0], h[2][2]) && close(qu[0], g[2]));
    assert!(close(cost, quadratic(&e, &[0.0; 3], &w)));
    let direct: f64 = (0..3)
        .flat_map(|l| (0..3).map(move |m| (l, m)))
        .map(|(l, m)| e[l] * w[l][m] * e[m])
        .sum();
    assert!(close(cost, direct));
}

#[test]
fn penalty_prices_the_violation_only() {
    let soft = (2.0, 3.0);
    assert_eq!(penalty(0.5, (0.0, 1.0), soft), 0.0);
    assert!((penalty(1.5, (0.0, 1.0), soft) - (2.0 * 0.5 + 3.0 * 0.25)).abs() < 1e-15);
    assert!((penalty(-2.0, (0.0, 1.0), soft) - (2.0 * 2.0 + 3.0 * 4.0)).abs() < 1e-15);
    assert_eq!(penalty(-2.0, (0.0, 1.0), (0.0, 0.0)), 0.0);
}
