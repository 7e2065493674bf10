//! The exact (num-dual) Jacobians the compiler computes agree with central finite differences.
//!
//! For every function of the flagship spec `specs/ship_landing.yaml` — the dynamics of each model
//! (`drone`, `boat`, `drone_vertical`) and, per problem, the stacked dynamics, every cost residual
//! and reference, every path and terminal constraint, every region coordinate and the touchdown
//! expressions — the derivatives with respect to every state, input and online parameter are
//! compared at seeded random points with a Richardson-extrapolated central difference. The
//! relative error must be at most 1e-6 (entries that are zero get an absolute floor of
//! 1e-9·max(1, |f|), the rounding level of the difference quotient).

use std::path::Path;

use mpcgen::expr::eval::{Point, Wrt, derivative, eval, eval_const, gradient_xu};
use mpcgen::ir::{Expr, Located, Variable};

const REL_TOL: f64 = 1e-6;
const POINTS: usize = 25;

/// SplitMix64: a small seeded generator, so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

fn spec() -> mpcgen::Compiled {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs/ship_landing.yaml");
    mpcgen::compile_file(&path).unwrap_or_else(|d| panic!("ship_landing.yaml:\n{d}"))
}

/// A random value for a variable: inside its constant bounds when it has them, else in [-3, 3].
fn sample(rng: &mut Rng, v: &Variable) -> f64 {
    let c = |b: &Option<Located>| {
        b.as_ref()
            .filter(|l| l.expr.is_constant())
            .map(|l| eval_const(&l.expr))
    };
    let (lo, hi) = match (c(&v.lower), c(&v.upper)) {
        (Some(l), Some(h)) => (l, h),
        (Some(l), None) => (l, l + 3.0),
        (None, Some(h)) => (h - 3.0, h),
        (None, None) => (-3.0, 3.0),
    };
    rng.uniform(lo, hi)
}

/// The variables of a function: states, inputs and online parameters.
struct Vars<'a> {
    x: &'a [Variable],
    u: &'a [Variable],
    p: &'a [Variable],
}

/// A named scalar function of the spec.
struct Function<'a> {
    what: String,
    expr: &'a Expr,
}

fn f_at(e: &Expr, x: &[f64], u: &[f64], p: &[f64]) -> f64 {
    eval::<f64>(e, Point { x, u, p })
}

/// d e / d v at (x, u, p) by central differences with one Richardson step (error O(h⁴)).
fn finite_difference(e: &Expr, x: &[f64], u: &[f64], p: &[f64], wrt: Wrt) -> f64 {
    let v0 = match wrt {
        Wrt::State(i) => x[i],
        Wrt::Input(i) => u[i],
        Wrt::Online(i) => p[i],
    };
    let h = 1e-3 * (1.0 + v0.abs());
    let central = |h: f64| {
        let at = |d: f64| {
            let (mut x, mut u, mut p) = (x.to_vec(), u.to_vec(), p.to_vec());
            match wrt {
                Wrt::State(i) => x[i] = v0 + d,
                Wrt::Input(i) => u[i] = v0 + d,
                Wrt::Online(i) => p[i] = v0 + d,
            }
            f_at(e, &x, &u, &p)
        };
        (at(h) - at(-h)) / (2.0 * h)
    };
    let d1 = central(h);
    let d2 = central(h / 2.0);
    (4.0 * d2 - d1) / 3.0
}

/// Compares the exact Jacobian of every function with finite differences; returns the number of
/// entries compared, or the mismatches found.
fn compare(
    funcs: &[Function<'_>],
    vars: &Vars<'_>,
    rng: &mut Rng,
    scale: f64,
) -> Result<usize, Vec<String>> {
    let mut bad = Vec::new();
    let mut compared = 0;
    for f in funcs {
        for _ in 0..POINTS {
            let x: Vec<f64> = vars.x.iter().map(|v| sample(rng, v)).collect();
            let u: Vec<f64> = vars.u.iter().map(|v| sample(rng, v)).collect();
            let p: Vec<f64> = vars.p.iter().map(|v| sample(rng, v)).collect();
            let at = Point {
                x: &x,
                u: &u,
                p: &p,
            };
            let value = f_at(f.expr, &x, &u, &p);
            assert!(
                value.is_finite(),
                "{}: not finite at {x:?} {u:?} {p:?}",
                f.what
            );
            let grad = gradient_xu(f.expr, at);
            assert_eq!(grad.len(), x.len() + u.len(), "{}", f.what);
            let mut wrts: Vec<(Wrt, String)> = Vec::new();
            wrts.extend(
                vars.x
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (Wrt::State(i), v.name.clone())),
            );
            wrts.extend(
                vars.u
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (Wrt::Input(i), v.name.clone())),
            );
            wrts.extend(
                vars.p
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (Wrt::Online(i), v.name.clone())),
            );
            for (k, (wrt, name)) in wrts.into_iter().enumerate() {
                let (re, exact) = derivative(f.expr, at, wrt);
                // num-dual may round the value differently (tan as sin/cos): a few ulps.
                assert!(
                    (re - value).abs() <= 1e-14 * value.abs().max(1.0),
                    "{}: the dual's real part {re} is not the value {value}",
                    f.what
                );
                if k < grad.len() {
                    assert_eq!(grad[k], exact, "{}: gradient_xu vs derivative", f.what);
                }
                let exact = exact * scale;
                let fd = finite_difference(f.expr, &x, &u, &p, wrt);
                let tol = REL_TOL * exact.abs().max(fd.abs()) + 1e-9 * value.abs().max(1.0);
                compared += 1;
                // Written so that a NaN fails.
                let close = (exact - fd).abs() <= tol;
                if !close {
                    bad.push(format!(
                        "{}: ∂/∂{name} = {exact:e} (num-dual), {fd:e} (finite differences) at x = {x:?}, u = {u:?}, p = {p:?}",
                        f.what
                    ));
                }
            }
        }
    }
    if bad.is_empty() {
        Ok(compared)
    } else {
        Err(bad)
    }
}

fn check(funcs: &[Function<'_>], vars: &Vars<'_>, seed: u64) -> usize {
    assert!(!funcs.is_empty());
    match compare(funcs, vars, &mut Rng(seed), 1.0) {
        Ok(n) => n,
        Err(bad) => panic!(
            "{} Jacobian entries disagree with finite differences:\n{}",
            bad.len(),
            bad.iter().take(20).cloned().collect::<Vec<_>>().join("\n")
        ),
    }
}

#[test]
fn model_dynamics_jacobians_match_finite_differences() {
    let c = spec();
    let names: Vec<&str> = c.ir.models.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["drone", "boat", "drone_vertical"]);
    for (k, m) in c.ir.models.iter().enumerate() {
        assert_eq!(m.dynamics.len(), m.states.len(), "{}", m.name);
        let funcs: Vec<Function> = m
            .dynamics
            .iter()
            .zip(&m.states)
            .map(|(d, s)| Function {
                what: format!("model `{}`: dynamics of `{}`", m.name, s.name),
                expr: &d.expr,
            })
            .collect();
        let vars = Vars {
            x: &m.states,
            u: &m.inputs,
            p: &m.online,
        };
        let n = check(&funcs, &vars, 0xD1FF_0000 + k as u64);
        let width = m.states.len() + m.inputs.len() + m.online.len();
        assert_eq!(n, funcs.len() * POINTS * width);
    }
}

#[test]
fn problem_function_jacobians_match_finite_differences() {
    let c = spec();
    let names: Vec<&str> = c.ir.problems.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["horizontal", "vertical"]);
    for (k, p) in c.ir.problems.iter().enumerate() {
        let mut funcs: Vec<Function> = Vec::new();
        for (d, s) in p.dynamics.iter().zip(&p.states) {
            funcs.push(Function {
                what: format!("problem `{}`: dynamics of `{}`", p.name, s.name),
                expr: &d.expr,
            });
        }
        for (kind, terms) in [("stage", &p.stage_cost), ("terminal", &p.terminal_cost)] {
            for t in terms {
                for (i, (r, rf)) in t.residual.iter().zip(&t.reference).enumerate() {
                    funcs.push(Function {
                        what: format!("problem `{}`: {kind} residual `{}`[{i}]", p.name, t.name),
                        expr: &r.expr,
                    });
                    funcs.push(Function {
                        what: format!("problem `{}`: {kind} reference `{}`[{i}]", p.name, t.name),
                        expr: &rf.expr,
                    });
                }
            }
        }
        for (kind, cons) in [("path", &p.path), ("terminal", &p.terminal)] {
            for con in cons {
                funcs.push(Function {
                    what: format!("problem `{}`: {kind} constraint `{}`", p.name, con.name),
                    expr: &con.expr.expr,
                });
            }
        }
        for r in &p.regions {
            for (i, x) in r.coordinates.iter().enumerate() {
                funcs.push(Function {
                    what: format!(
                        "problem `{}`: coordinate {i} of region `{}`",
                        p.name, r.name
                    ),
                    expr: &x.expr,
                });
            }
        }
        if let Some(t) = &p.touchdown {
            funcs.push(Function {
                what: format!("problem `{}`: touchdown height", p.name),
                expr: &t.height.expr,
            });
            funcs.push(Function {
                what: format!("problem `{}`: touchdown velocity", p.name),
                expr: &t.velocity.expr,
            });
        }
        // The flagship's functions, so that none is silently dropped.
        let residuals: usize = p
            .stage_cost
            .iter()
            .chain(&p.terminal_cost)
            .map(|t| t.residual.len())
            .sum();
        match p.name.as_str() {
            "horizontal" => {
                assert_eq!((p.nx(), p.nu(), p.np()), (16, 5, 6));
                assert_eq!(residuals, 15);
                assert_eq!(p.path.len(), 1);
            }
            "vertical" => {
                assert_eq!((p.nx(), p.nu(), p.np()), (2, 1, 8));
                assert_eq!(residuals, 5);
                assert_eq!(p.regions.len(), 1);
                assert!(p.touchdown.is_some());
            }
            _ => unreachable!(),
        }
        let vars = Vars {
            x: &p.states,
            u: &p.inputs,
            p: &p.online,
        };
        let n = check(&funcs, &vars, 0x0B1E_C700 + k as u64);
        assert_eq!(n, funcs.len() * POINTS * (p.nx() + p.nu() + p.np()));
    }
}

/// The comparison is not vacuous: a Jacobian off by one part in 10⁵ is caught.
#[test]
fn a_slightly_wrong_jacobian_is_caught() {
    let c = spec();
    let m = &c.ir.models[0];
    let funcs: Vec<Function> = m
        .dynamics
        .iter()
        .map(|d| Function {
            what: "drone dynamics".into(),
            expr: &d.expr,
        })
        .collect();
    let vars = Vars {
        x: &m.states,
        u: &m.inputs,
        p: &m.online,
    };
    let r = compare(&funcs, &vars, &mut Rng(7), 1.0 + 1e-5);
    assert!(
        r.is_err(),
        "a Jacobian scaled by 1 + 1e-5 passed the comparison"
    );
}
