//! Discretisation of linear problems at generation time.
//!
//! A linear problem's dynamics are `ẋ = A x + B u + f₀(p)` (continuous) or
//! `x⁺ = A x + B u + f₀(p)` (discrete), with A and B constant (the checker makes sure they do not
//! depend on online parameters) and the offset `f₀(p)`, the dynamics at x = 0, u = 0, evaluated at
//! each solve. A and B come from num-dual derivatives of the spec's expressions. For exact
//! zero-order hold the augmented matrix exponential gives
//!
//! ```text
//! exp(dt · [A B I; 0 0 0; 0 0 0]) = [A_d B_d E_d; 0 I 0; 0 0 I]
//! ```
//!
//! so that `x_{k+1} = A_d x_k + B_d u_k + E_d f₀(p_k)` exactly for inputs and offsets held over
//! the interval.

use nalgebra::DMatrix;

use crate::expr::eval::{Point, gradient_xu};
use crate::ir::{Integrator, Problem};

/// The discrete-time matrices of a linear problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Discrete {
    /// A_d (nx × nx).
    pub a: Vec<Vec<f64>>,
    /// B_d (nx × nu).
    pub b: Vec<Vec<f64>>,
    /// E_d (nx × nx): maps the dynamics offset f₀(p) into the step.
    pub e: Vec<Vec<f64>>,
}

/// The continuous (or discrete) A and B of a linear problem, at online parameters `p`.
pub fn jacobians(problem: &Problem, p: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let (nx, nu) = (problem.nx(), problem.nu());
    let x = vec![0.0; nx];
    let u = vec![0.0; nu];
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, nu);
    for (i, d) in problem.dynamics.iter().enumerate() {
        let g = gradient_xu(&d.expr, Point { x: &x, u: &u, p });
        for j in 0..nx {
            a[(i, j)] = g[j];
        }
        for j in 0..nu {
            b[(i, j)] = g[nx + j];
        }
    }
    (a, b)
}

/// Discretises a linear problem (None for nonlinear problems).
pub fn discretise(problem: &Problem) -> Option<Discrete> {
    if problem.kind != crate::ir::ProblemKind::Linear {
        return None;
    }
    let (nx, nu) = (problem.nx(), problem.nu());
    let p: Vec<f64> = problem.online.iter().map(|v| v.default).collect();
    let (a, b) = jacobians(problem, &p);
    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    match problem.integrator {
        Integrator::Discrete => Some(Discrete {
            a: rows(&a),
            b: rows(&b),
            e: rows(&DMatrix::identity(nx, nx)),
        }),
        Integrator::Zoh | Integrator::Rk4 { .. } => {
            let n = nx + nu + nx;
            let mut m = DMatrix::zeros(n, n);
            for i in 0..nx {
                for j in 0..nx {
                    m[(i, j)] = a[(i, j)] * problem.dt;
                }
                for j in 0..nu {
                    m[(i, nx + j)] = b[(i, j)] * problem.dt;
                }
                m[(i, nx + nu + i)] = problem.dt;
            }
            let e = m.exp();
            Some(Discrete {
                a: rows(&e.view((0, 0), (nx, nx)).into_owned()),
                b: rows(&e.view((0, nx), (nx, nu)).into_owned()),
                e: rows(&e.view((0, nx + nu), (nx, nx)).into_owned()),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ZOH of the flagship's vertical model against a fine RK4 integration of its dynamics.
    #[test]
    fn zoh_matches_fine_rk4_of_the_continuous_model() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let c = crate::compile_file(&root.join("specs/ship_landing.yaml")).unwrap();
        let p = c.ir.problems.iter().find(|p| p.name == "vertical").unwrap();
        let d = discretise(p).unwrap();
        let (nx, nu) = (p.nx(), p.nu());
        let online: Vec<f64> = vec![0.3, -0.2, 4.0, 1.0, 0.0];
        let f = |x: &[f64], u: &[f64]| -> Vec<f64> {
            p.dynamics
                .iter()
                .map(|e| crate::expr::eval::eval(&e.expr, Point { x, u, p: &online }))
                .collect()
        };
        let x0 = vec![3.0, -1.2];
        let u = vec![0.7];
        let steps = 10_000;
        let h = p.dt / steps as f64;
        let mut x = x0.clone();
        let add = |x: &[f64], k: &[f64], a: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(x, k)| x + a * k).collect()
        };
        for _ in 0..steps {
            let k1 = f(&x, &u);
            let k2 = f(&add(&x, &k1, h / 2.0), &u);
            let k3 = f(&add(&x, &k2, h / 2.0), &u);
            let k4 = f(&add(&x, &k3, h), &u);
            for i in 0..nx {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let f0 = f(&vec![0.0; nx], &vec![0.0; nu]);
        for (i, xi) in x.iter().enumerate() {
            let free: f64 = (0..nx).map(|j| d.a[i][j] * x0[j] + d.e[i][j] * f0[j]).sum();
            let forced: f64 = d.b[i].iter().zip(&u).map(|(b, u)| b * u).sum();
            let v = free + forced;
            assert!((v - xi).abs() < 1e-12, "state {i}: zoh {v} vs rk4 {xi}");
        }
    }
}
