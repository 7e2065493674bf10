//! The derivative code the compiler derives at generation time (`emit::derivative`) agrees with
//! num-dual: for the dynamics of every problem of every shipped spec, and for a spec written
//! here that uses every function of the expression language, the tape's values equal the
//! expressions' own evaluation bit for bit (the emitted code computes them by the same
//! operations) and its partial derivatives equal num-dual's at seeded random points, for every
//! state and input column: those outside the structural pattern are exactly zero, as the
//! generated code assumes when it never writes them.

use std::path::Path;

use mpcgen::emit::derivative::jacobian_tape;
use mpcgen::expr::eval::{Point, eval};
use mpcgen::ir::{Expr, Problem};
use mpcgen::source::SourceFile;
use num_dual::Dual64;

/// Relative agreement of two exact derivatives computed by different operations.
const REL_TOL: f64 = 1e-12;

/// SplitMix64, so failures reproduce.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The derivative of `e` along column `j` (states, then inputs) at a point, by num-dual.
fn num_dual_partial(e: &Expr, x: &[f64], u: &[f64], o: &[f64], j: usize) -> f64 {
    let lift = |v: &[f64], first: usize| -> Vec<Dual64> {
        v.iter()
            .enumerate()
            .map(|(i, &a)| Dual64::new(a, if first + i == j { 1.0 } else { 0.0 }))
            .collect()
    };
    let (xd, ud) = (lift(x, 0), lift(u, x.len()));
    let od: Vec<Dual64> = o.iter().map(|&v| Dual64::from(v)).collect();
    eval(
        e,
        Point {
            x: &xd,
            u: &ud,
            p: &od,
        },
    )
    .eps
}

/// Checks the tape of `p`'s dynamics and of its stage rows (cost residuals, path and terminal
/// constraints, region coordinates), over every column, at `points` random points drawn in
/// `[lo, hi]`.
fn check_dynamics(p: &Problem, lo: f64, hi: f64, points: usize) {
    let dynamics: Vec<&Expr> = p.dynamics.iter().map(|l| &l.expr).collect();
    check_rows(p, "dynamics", &dynamics, lo, hi, points);
    let rows: Vec<&Expr> = p
        .stage_cost
        .iter()
        .chain(&p.terminal_cost)
        .flat_map(|t| &t.residual)
        .map(|l| &l.expr)
        .chain(p.path.iter().chain(&p.terminal).map(|k| &k.expr.expr))
        .chain(
            p.regions
                .iter()
                .flat_map(|r| &r.coordinates)
                .map(|l| &l.expr),
        )
        .collect();
    check_rows(p, "stage rows", &rows, lo, hi, points);
}

/// Checks the tape of `rows`, over every column, at `points` random points in `[lo, hi]`.
fn check_rows(p: &Problem, what: &str, rows: &[&Expr], lo: f64, hi: f64, points: usize) {
    let (nx, nu, np) = (p.nx(), p.nu(), p.np());
    let all: Vec<(usize, usize)> = (0..rows.len())
        .flat_map(|i| (0..nx + nu).map(move |j| (i, j)))
        .collect();
    let (tape, values, partials) = jacobian_tape(rows, &all, nx);
    let mut rng = Rng(0xD1FF_C0DE);
    for _ in 0..points {
        let x: Vec<f64> = (0..nx).map(|_| rng.uniform(lo, hi)).collect();
        let u: Vec<f64> = (0..nu).map(|_| rng.uniform(lo, hi)).collect();
        let o: Vec<f64> = (0..np).map(|_| rng.uniform(lo, hi)).collect();
        let v = tape.values(&x, &u, &o);
        for (i, e) in rows.iter().enumerate() {
            let want = eval::<f64>(
                e,
                Point {
                    x: &x,
                    u: &u,
                    p: &o,
                },
            );
            assert_eq!(
                v[values[i]].to_bits(),
                want.to_bits(),
                "{}: {what}: value of row {i}: {} against {want}",
                p.name,
                v[values[i]]
            );
        }
        for (&(i, j), &d) in all.iter().zip(&partials) {
            let want = num_dual_partial(rows[i], &x, &u, &o, j);
            let got = v[d];
            let scale = want.abs().max(1.0);
            assert!(
                (got - want).abs() <= REL_TOL * scale,
                "{}: {what}: ∂r{i}/∂z{j} = {got}, num-dual {want}",
                p.name
            );
        }
    }
}

#[test]
fn the_shipped_dynamics_derivative_code_equals_num_dual() {
    let specs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs");
    for name in [
        "ship_landing.yaml",
        "kinematic_car.yaml",
        "double_integrator.yaml",
    ] {
        let c = mpcgen::compile_file(&specs.join(name)).unwrap_or_else(|d| panic!("{name}:\n{d}"));
        for p in &c.ir.problems {
            check_dynamics(p, -1.0, 1.0, 20);
        }
    }
}

/// A nonlinear model whose dynamics use every function and operator of the expression
/// language (arguments kept inside their domains for states and inputs in [0.1, 0.9]).
const EVERY_FUNCTION: &str = r#"
name: every_function
parameters:
  c: { value: 1.5, description: a constant }
models:
  m:
    states:
      a: { description: first state }
      b: { description: second state }
      e: { description: third state }
    inputs:
      w: { lower: -1, upper: 1, description: the input }
    online:
      q: { lower: -1, upper: 1, description: an online parameter }
    dynamics:
      continuous:
        a: "sin(a) * cos(b) + tan(a * w) / (1 + b^2) - c * e^3 + q * a"
        b: "asin(0.5 * a) + acos(0.5 * b) + atan(a * w) + atan2(a, b + 2)"
        e: "sqrt(b + 1) * exp(-a * w) + ln(e + 1) + abs(a - 0.5) + min(a, w) + max(b, e) + (e + 1)^2.5 + (a + 1)^(b + w) - (-c) * a"
problems:
  p:
    kind: nonlinear
    models: [m]
    dt: 0.1
    horizon: 5
    integrator: { rk4: { substeps: 1 } }
    cost:
      stage:
        - { name: all, residual: [a, "cos(b) * e", "exp(e) - w^2", w], weight: 1 }
    constraints:
      path:
        - { name: mixed, expr: "sin(a) * w^2 + atan2(b, e + 1) / sqrt(e + 2)", upper: 10 }
"#;

#[test]
fn every_function_differentiates_as_num_dual_does() {
    let source = SourceFile::new("every_function.yaml", EVERY_FUNCTION);
    let c = mpcgen::compile_source(source).unwrap_or_else(|d| panic!("every_function:\n{d}"));
    for p in &c.ir.problems {
        check_dynamics(p, 0.1, 0.9, 50);
    }
}
