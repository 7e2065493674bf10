//! Checking that a problem declared linear is affine in its states and inputs.
//!
//! Each expression's gradient with respect to the states and inputs is computed exactly with
//! num-dual at several pseudo-random points (online parameters held fixed); an affine expression
//! has the same gradient everywhere. The error names the expression and the variable.

use super::Checker;
use crate::diagnostic::{ErrorCode, SpecError};
use crate::expr::eval::{Point, gradient_xu};
use crate::ir::{Expr, Located, Problem, Variable};
use crate::source::Span;

/// Number of sample points compared with the first.
const SAMPLES: usize = 5;

/// A small deterministic generator (SplitMix64), so checks give the same answer every run.
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next number, uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A number uniform in [lo, hi].
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The range a variable's sample values are drawn from: its constant bounds, within 3 of a
/// single one, or ±3.
pub(crate) fn sample_range(v: &Variable) -> (f64, f64) {
    let c = |b: &Option<Located>| {
        b.as_ref()
            .filter(|l| l.expr.is_constant())
            .map(|l| crate::expr::eval::eval_const(&l.expr))
    };
    match (c(&v.lower), c(&v.upper)) {
        (Some(l), Some(h)) => (l, h),
        (Some(l), None) => (l, l + 3.0),
        (None, Some(h)) => (h - 3.0, h),
        (None, None) => (-3.0, 3.0),
    }
}

/// A sample value for a variable: inside its constant bounds when it has them.
fn sample(rng: &mut SplitMix, v: &Variable) -> f64 {
    let (lo, hi) = sample_range(v);
    rng.uniform(lo, hi)
}

/// The sample points of the check: states and inputs at each point, and the online parameters
/// they are taken with (`online2`: a second set of online parameters, for the dynamics'
/// coefficients).
struct Samples {
    points: Vec<(Vec<f64>, Vec<f64>)>,
    online: Vec<f64>,
    online2: Vec<f64>,
}

impl Samples {
    /// The points, drawn from every variable's bounds by a generator of fixed seed.
    fn of(p: &Problem) -> Samples {
        let mut rng = SplitMix(0x5EED_1234_ABCD_0001);
        let online: Vec<f64> = p.online.iter().map(|v| sample(&mut rng, v)).collect();
        let points: Vec<(Vec<f64>, Vec<f64>)> = (0..=SAMPLES)
            .map(|_| {
                (
                    p.states.iter().map(|v| sample(&mut rng, v)).collect(),
                    p.inputs.iter().map(|v| sample(&mut rng, v)).collect(),
                )
            })
            .collect();
        let online2: Vec<f64> = p.online.iter().map(|v| sample(&mut rng, v)).collect();
        Samples {
            points,
            online,
            online2,
        }
    }

    /// The gradient of `e` in the states and inputs at point `k`, with online parameters `o`.
    fn gradient(&self, e: &Expr, k: usize, o: &[f64]) -> Vec<f64> {
        gradient_xu(
            e,
            Point {
                x: &self.points[k].0,
                u: &self.points[k].1,
                p: o,
            },
        )
    }
}

/// Records a `NotLinear` error for every expression of `p` that is not affine in states and
/// inputs, and for every coefficient of the dynamics that depends on online parameters.
pub fn check_linear(c: &mut Checker<'_>, p: &Problem) {
    let samples = Samples::of(p);
    check_fixed_coefficients(c, p, &samples);
    let names: Vec<&str> = p
        .states
        .iter()
        .chain(&p.inputs)
        .map(|v| v.name.as_str())
        .collect();
    for (e, what) in linear_expressions(p) {
        check_affine(c, p, &samples, &names, e, &what);
    }
}

/// A `NotLinear` error for every equation of the dynamics whose coefficients (A and B) change
/// with the online parameters: a linear problem's are discretised at generation time.
fn check_fixed_coefficients(c: &mut Checker<'_>, p: &Problem, samples: &Samples) {
    for (i, d) in p.dynamics.iter().enumerate() {
        let (g1, g2) = (
            samples.gradient(&d.expr, 0, &samples.online),
            samples.gradient(&d.expr, 0, &samples.online2),
        );
        if let Some(j) = (0..g1.len())
            .find(|&j| (g1[j] - g2[j]).abs() > 1e-9 * (1.0 + g1[j].abs().max(g2[j].abs())))
        {
            let var = p
                .states
                .iter()
                .chain(&p.inputs)
                .nth(j)
                .map_or("?", |v| v.name.as_str());
            c.diags.push(
                SpecError::new(
                    ErrorCode::NotLinear,
                    d.span,
                    format!(
                        "problem `{}` is linear, but the coefficient of `{var}` in the dynamics of `{}` depends on online parameters",
                        p.name, p.states[i].name
                    ),
                )
                .label("this coefficient must be fixed at generation time")
                .help("a linear problem's A and B are discretised when the crate is generated; online parameters may only enter additively, or declare the problem `kind: nonlinear`"),
            );
        }
    }
}

/// Every expression a linear problem needs affine, with what to call it in an error: the
/// dynamics, cost residuals, constraints, region coordinates and touchdown rows.
fn linear_expressions(p: &Problem) -> Vec<(&Located, String)> {
    let mut exprs: Vec<(&Located, String)> = Vec::new();
    for (i, d) in p.dynamics.iter().enumerate() {
        exprs.push((d, format!("the dynamics of `{}`", p.states[i].name)));
    }
    for t in p.stage_cost.iter().chain(&p.terminal_cost) {
        for r in &t.residual {
            exprs.push((r, format!("cost residual `{}`", t.name)));
        }
    }
    for k in p.path.iter().chain(&p.terminal) {
        exprs.push((&k.expr, format!("constraint `{}`", k.name)));
    }
    for r in &p.regions {
        for x in &r.coordinates {
            exprs.push((x, format!("a coordinate of region `{}`", r.name)));
        }
    }
    if let Some(t) = &p.touchdown {
        exprs.push((&t.height, "the touchdown height".into()));
        exprs.push((&t.velocity, "the touchdown velocity".into()));
    }
    exprs
}

/// A `NotLinear` error for `e` (called `what`) if its gradient at some sample point differs
/// from the first point's: the first such variable (`names`: states, then inputs) is named.
fn check_affine(
    c: &mut Checker<'_>,
    p: &Problem,
    samples: &Samples,
    names: &[&str],
    e: &Located,
    what: &str,
) {
    let g0 = samples.gradient(&e.expr, 0, &samples.online);
    let mut bad = None;
    'points: for k in 1..=SAMPLES {
        let g = samples.gradient(&e.expr, k, &samples.online);
        for (j, (a, b)) in g0.iter().zip(&g).enumerate() {
            let tol = 1e-7 * (1.0 + a.abs().max(b.abs()));
            if !(a - b).abs().le(&tol) {
                bad = Some((j, *a, *b));
                break 'points;
            }
        }
    }
    if let Some((j, a, b)) = bad {
        let var = names.get(j).copied().unwrap_or("?");
        c.diags.push(
            SpecError::new(
                ErrorCode::NotLinear,
                e.span,
                format!("problem `{}` is declared linear, but {what} is not linear in its states and inputs", p.name),
            )
            .label(format!("∂/∂{var} changes from {a:.4} to {b:.4} between sample points"))
            .help("make the expression affine in states and inputs (online parameters may enter nonlinearly), or declare the problem `kind: nonlinear`"),
        );
    }
}

/// A `NonFinite` error at `dt` when the discrete-time matrices of a linear problem, computed at
/// generation time (the exact zero-order hold: a matrix exponential), overflow: a fast unstable
/// mode over a long sample time (`exp(1000 · 10)`) has no finite A_d.
pub fn check_discretisation(c: &mut Checker<'_>, p: &Problem, dt_span: Span) {
    let Some(d) = crate::emit::discretise::discretise(p) else {
        return;
    };
    let finite = |m: &[Vec<f64>]| m.iter().flatten().all(|v| v.is_finite());
    if finite(&d.a) && finite(&d.b) && finite(&d.e) {
        return;
    }
    c.diags.push(
        SpecError::new(
            ErrorCode::NonFinite,
            dt_span,
            format!(
                "the discrete-time dynamics of problem `{}` are not finite: the exact zero-order hold over dt = {} overflows",
                p.name, p.dt
            ),
        )
        .label("A_d = exp(A·dt) overflows")
        .help("the dynamics have a mode too fast or too unstable for this sample time: shorten `dt`, or check the model's coefficients"),
    );
}
