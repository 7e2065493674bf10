//! The RK4 stability warning of `check`: classical RK4 is stable for a linear mode of rate λ
//! only while |λ|·h stays within about 2.8 (h the substep), so where the model's Jacobian has a
//! faster mode inside the bounds, the integrated step and its sensitivities grow without bound
//! (a Monod chemostat at an exhausted substrate: |λ|·h = 25, sensitivities of 3·10⁷ a stage,
//! the first QP non-finite). The spectral radius of the state Jacobian of the continuous
//! dynamics is estimated at sample points inside the constant bounds.

use crate::check::linearity::{SplitMix, sample_range};
use crate::expr::eval::{Point, gradient_xu};
use crate::ir::{Integrator, Problem, Variable};

/// Sample points of states and inputs (online parameters drawn with them).
const SAMPLES: usize = 200;

/// |λ|·h beyond which RK4 is unstable for a real or imaginary mode (the stability region
/// reaches 2.79 on the negative real axis and 2.83 on the imaginary one).
pub const RK4_LIMIT: f64 = 2.78;

/// A value for `v` in its sample range ([`sample_range`]), on one end of it for half the draws
/// (the fastest modes are often at a bound: a substrate exhausted).
fn sample(rng: &mut SplitMix, v: &Variable) -> f64 {
    let (lo, hi) = sample_range(v);
    match rng.next_f64() {
        r if r < 0.25 => lo,
        r if r < 0.5 => hi,
        _ => rng.uniform(lo, hi),
    }
}

/// The largest magnitude of the entries of `j`.
fn max_abs(j: &[Vec<f64>]) -> f64 {
    j.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The spectral radius of the square matrix `j`, as ‖J^(2^m)‖^(1/2^m) by repeated squaring
/// (each square normalised, its scale kept as a logarithm).
fn spectral_radius(mut j: Vec<Vec<f64>>) -> f64 {
    let n = j.len();
    let mut log_scale = 0.0;
    let mut power = 1.0;
    for _ in 0..8 {
        let norm = max_abs(&j);
        if norm == 0.0 || !norm.is_finite() {
            return if norm == 0.0 { 0.0 } else { f64::INFINITY };
        }
        // J = norm · Ĵ: keep Ĵ, and log ‖J^power‖ = power·… accumulated in log_scale.
        log_scale += norm.ln() / power;
        for row in &mut j {
            for v in row.iter_mut() {
                *v /= norm;
            }
        }
        let sq: Vec<Vec<f64>> = (0..n)
            .map(|r| {
                (0..n)
                    .map(|c| (0..n).map(|k| j[r][k] * j[k][c]).sum())
                    .collect()
            })
            .collect();
        j = sq;
        power *= 2.0;
    }
    let norm = max_abs(&j);
    if norm == 0.0 {
        return 0.0;
    }
    (log_scale + norm.ln() / power).exp()
}

/// A warning when the RK4 substep of `p` is unstable for the fastest mode of its dynamics at
/// some sample point inside the bounds, with the point and the substeps that would do.
pub fn rk4_unstable(p: &Problem) -> Vec<String> {
    let Integrator::Rk4 { substeps } = p.integrator else {
        return Vec::new();
    };
    let h = p.dt / substeps.max(1) as f64;
    let mut rng = SplitMix(0x57AB_1E00_0000_0001);
    let mut worst: Option<(f64, Vec<f64>)> = None;
    for _ in 0..SAMPLES {
        let x: Vec<f64> = p.states.iter().map(|v| sample(&mut rng, v)).collect();
        let u: Vec<f64> = p.inputs.iter().map(|v| sample(&mut rng, v)).collect();
        let o: Vec<f64> = p.online.iter().map(|v| sample(&mut rng, v)).collect();
        let at = Point {
            x: &x,
            u: &u,
            p: &o,
        };
        let j: Vec<Vec<f64>> = p
            .dynamics
            .iter()
            .map(|d| gradient_xu(&d.expr, at)[..x.len()].to_vec())
            .collect();
        let rho = spectral_radius(j);
        if rho.is_finite() && worst.as_ref().is_none_or(|(w, _)| rho > *w) {
            worst = Some((rho, x));
        }
    }
    match worst {
        Some((rho, x)) if rho * h > RK4_LIMIT => {
            let at = p
                .states
                .iter()
                .zip(&x)
                .map(|(v, x)| format!("{} = {x:.3}", v.name))
                .collect::<Vec<_>>()
                .join(", ");
            let needed = (rho * p.dt / (0.9 * RK4_LIMIT)).ceil();
            let unbounded = p
                .states
                .iter()
                .any(|v| v.lower.is_none() || v.upper.is_none());
            let drawn = if unbounded {
                " (states without two constant bounds drawn within 3 of their bound, or of 0)"
            } else {
                ""
            };
            vec![format!(
                "the RK4 substep h = dt/substeps = {h} s is unstable for the dynamics' fastest mode \
                 at some states inside the bounds{drawn}: |λ|·h = {:.1} (above {RK4_LIMIT}) \
                 at {at}; \
                 the step and its sensitivities then grow without bound (the QP can become \
                 non-finite); use `integrator: {{ rk4: {{ substeps: {needed} }} }}` or more, \
                 or bounds that keep the states away from that region",
                rho * h
            )]
        }
        _ => Vec::new(),
    }
}
