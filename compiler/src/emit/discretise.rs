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
//! the interval. With `integrator: rk4` the matrices are those of the spec's RK4 steps instead
//! (the problem's `step`, which integrates the dynamics the same way): RK4 of linear dynamics is
//! linear, and its matrices are polynomials in A·h.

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
        Integrator::Zoh => {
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
        Integrator::Rk4 { substeps } => {
            let (ad, ed) = rk4(&a, problem.dt, substeps);
            Some(Discrete {
                a: rows(&ad),
                b: rows(&(&ed * &b)),
                e: rows(&ed),
            })
        }
    }
}

/// The spec's RK4 (`substeps` steps of h = dt / substeps, inputs and offset held) of the affine
/// dynamics `ẋ = A x + c`, which is linear: one step is `x⁺ = Φ x + Γ c` with
/// Φ = I + hA + (hA)²/2 + (hA)³/6 + (hA)⁴/24 and Γ = h (I + hA/2 + (hA)²/6 + (hA)³/24), so
/// `substeps` of them give A_d = Φ^S and E_d = (I + Φ + … + Φ^(S−1)) Γ (then B_d = E_d B).
fn rk4(a: &DMatrix<f64>, dt: f64, substeps: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let nx = a.nrows();
    let h = dt / substeps as f64;
    let id = DMatrix::<f64>::identity(nx, nx);
    let ha = a * h;
    let ha2 = &ha * &ha;
    let ha3 = &ha2 * &ha;
    let ha4 = &ha3 * &ha;
    let phi = &id + &ha + &ha2 / 2.0 + &ha3 / 6.0 + &ha4 / 24.0;
    let gamma = (&id + &ha / 2.0 + &ha2 / 6.0 + &ha3 / 24.0) * h;
    let mut ad = id.clone();
    let mut sum = DMatrix::<f64>::zeros(nx, nx);
    for _ in 0..substeps {
        sum += &ad;
        ad = &phi * &ad;
    }
    (ad, sum * gamma)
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

    /// A linear problem with `integrator: rk4` is discretised as its `step` integrates: the
    /// matrices of `substeps` RK4 steps, which differ from the exact zero-order hold by RK4's
    /// error (visible here at ω·dt = 1), and agree with RK4 of the dynamics to rounding.
    #[test]
    fn rk4_of_a_linear_problem_is_its_step() {
        let spec = |integrator: &str| {
            format!(
                "name: l\nmodels:\n  m:\n    states: {{ x: {{}}, v: {{}} }}\n    inputs: {{ u: {{ lower: -1, upper: 1 }} }}\n    online: {{ q: {{ default: 0.7 }} }}\n    dynamics: {{ continuous: {{ x: v, v: \"u - 0.5 * v - 4 * x + q\" }} }}\nproblems:\n  p:\n    kind: linear\n    models: [m]\n    dt: 0.5\n    horizon: 3\n{integrator}    cost: {{ stage: [{{ residual: [x, v, u], weight: 1 }}] }}\n"
            )
        };
        let compile = |text: String| {
            let src = crate::source::SourceFile::new("l.yaml", text);
            crate::compile_source(src).unwrap()
        };
        let c = compile(spec("    integrator: { rk4: { substeps: 3 } }\n"));
        let p = &c.ir.problems[0];
        let d = discretise(p).unwrap();
        let online = [0.7];
        let f = |x: &[f64], u: &[f64]| -> Vec<f64> {
            p.dynamics
                .iter()
                .map(|e| crate::expr::eval::eval(&e.expr, Point { x, u, p: &online }))
                .collect()
        };
        let (x0, u) = (vec![0.8, -0.3], vec![0.4]);
        let h = p.dt / 3.0;
        let mut x = x0.clone();
        let add = |x: &[f64], k: &[f64], a: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(x, k)| x + a * k).collect()
        };
        for _ in 0..3 {
            let k1 = f(&x, &u);
            let k2 = f(&add(&x, &k1, h / 2.0), &u);
            let k3 = f(&add(&x, &k2, h / 2.0), &u);
            let k4 = f(&add(&x, &k3, h), &u);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let f0 = f(&[0.0, 0.0], &[0.0]);
        let zoh = discretise(&compile(spec("")).ir.problems[0]).unwrap();
        let next = |d: &Discrete, i: usize| -> f64 {
            (0..2)
                .map(|j| d.a[i][j] * x0[j] + d.e[i][j] * f0[j])
                .sum::<f64>()
                + d.b[i][0] * u[0]
        };
        for (i, xi) in x.iter().enumerate() {
            assert!(
                (next(&d, i) - xi).abs() < 1e-14,
                "state {i}: matrices {} vs rk4 {xi}",
                next(&d, i)
            );
            assert!(
                (next(&zoh, i) - xi).abs() > 1e-6,
                "state {i}: zoh {} too close to rk4 {xi}",
                next(&zoh, i)
            );
        }
    }

    /// A linear rk4 problem's reference integrates with the spec's substeps by replacing the
    /// template's line of substeps; were the line changed, that reference would silently
    /// integrate finely again (and the golden tests of such a crate fail by RK4's error).
    #[test]
    fn the_linear_reference_template_has_its_substeps_line() {
        assert_eq!(
            super::super::LINEAR_DYNAMICS_MAP
                .matches(super::super::LINEAR_FINE_SUBSTEPS)
                .count(),
            1
        );
    }
}
