//! The flagship's vertical MPC (paper Section V.B) against Clarabel on 500 landing-like
//! instances: random initial heights and vertical velocities, heave amplitudes, periods and
//! phases, distance sequences d(i) of an approach, and the binaries Algorithm 1 derives from
//! them (b₁ = 1 inside the landing set d < 0.8·d_safe, else b₂ = 1), a vertical disturbance
//! estimate a_z and the back-offs from the limits. Clarabel solves the sparse,
//! uncondensed formulation built from the model (`ship_landing::vertical::reference`); the
//! generated solver the condensed one, by both its QP methods (the interior point, and the dual
//! active set cold and hot-started from the previous instance's working set). Agreement: inputs
//! and states to 1e-6 of the problem's scale, objective to 1e-8 relative, same status.

use ship_landing::params::D_SAFE;
use ship_landing::vertical::reference::{self, ReferenceStatus};
use ship_landing::vertical::solver::{Input, Method, Solver, Status};
use ship_landing::vertical::{DT, N, online, state};

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// One landing-like instance.
fn instance(rng: &mut Rng) -> Input {
    let amplitude = rng.uniform(0.0, 0.8);
    let omega = 2.0 * std::f64::consts::PI / rng.uniform(5.0, 12.0);
    let phase = rng.uniform(0.0, 2.0 * std::f64::consts::PI);
    let d0 = rng.uniform(0.0, 8.0);
    let closing = rng.uniform(0.0, 2.5);
    // offset-free and backed-off, as the landing controller flies it: a vertical disturbance
    // estimate and the back-offs from the region and the touchdown limit
    let a_z = rng.uniform(-0.6, 0.6);
    let (h_margin, w_margin) = (rng.uniform(0.0, 0.4), rng.uniform(0.0, 0.4));
    let mut x0 = [0.0; 2];
    x0[state::Z] = rng.uniform(0.3, 8.0);
    x0[state::W] = rng.uniform(-2.5, 1.0);
    let mut input = Input::new(x0);
    for (k, p) in input.online.iter_mut().enumerate() {
        let t = k as f64 * DT;
        p[online::H_DECK] = amplitude * (omega * t + phase).sin();
        p[online::W_DECK] = amplitude * omega * (omega * t + phase).cos();
        let d = (d0 - closing * t).max(0.0);
        p[online::D] = d;
        let inside = d < 0.8 * D_SAFE;
        p[online::B1] = if inside { 1.0 } else { 0.0 };
        p[online::B2] = if inside { 0.0 } else { 1.0 };
        p[online::A_Z] = a_z;
        p[online::H_MARGIN] = h_margin;
        p[online::W_MARGIN] = w_margin;
    }
    input
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn five_hundred_landing_instances_agree_with_clarabel() {
    let mut rng = Rng(0xF1A6_5819);
    let mut ipm = Solver::new();
    ipm.set_method(Method::InteriorPoint);
    let mut active_cold = Solver::new();
    active_cold.set_method(Method::ActiveSet);
    let mut active_hot = Solver::new();
    active_hot.set_method(Method::ActiveSet);
    let mut failures = Vec::new();
    let mut iterations = [0; 3];
    let count = 500;
    for i in 0..count {
        let input = instance(&mut rng);
        let reference = reference::solve(&input);
        for (m, (what, solver)) in [
            ("interior point", &mut ipm),
            ("active set, cold", &mut active_cold),
            ("active set, hot", &mut active_hot),
        ]
        .into_iter()
        .enumerate()
        {
            if m < 2 {
                solver.reset();
            }
            if let Err(e) = compare(
                &reference,
                solver.solve(&input).copied(),
                &mut iterations[m],
            ) {
                failures.push(format!("instance {i} ({what}): {e}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} disagree:\n{}",
        failures.len(),
        3 * count,
        failures.join("\n")
    );
    let mean = iterations.map(|i| i as f64 / count as f64);
    assert!(mean[0] < 30.0, "mean interior-point iterations {}", mean[0]);
    eprintln!(
        "mean iterations: interior point {:.1}, active set cold {:.1}, hot {:.1}",
        mean[0], mean[1], mean[2]
    );
}

/// The generated solution against Clarabel's: a description of the disagreement, if any.
fn compare(
    reference: &reference::Reference,
    ours: Result<ship_landing::vertical::solver::Solution, ship_landing::vertical::solver::Failure>,
    iterations: &mut usize,
) -> Result<(), String> {
    match (reference.status, ours) {
        (ReferenceStatus::Solved, Ok(s)) if s.status == Status::Solved => {
            *iterations += s.iterations;
            let su = 1.0 + max_abs(reference.u.iter().flatten().copied());
            let du = max_abs(
                s.u.iter()
                    .flatten()
                    .zip(reference.u.iter().flatten())
                    .map(|(a, b)| a - b),
            );
            let sx = 1.0 + max_abs(reference.x.iter().flatten().copied());
            let dx = max_abs(
                s.x.iter()
                    .flatten()
                    .zip(reference.x.iter().flatten())
                    .map(|(a, b)| a - b),
            );
            let dobj = (s.objective - reference.objective).abs();
            if du > 1e-6 * su || dx > 1e-6 * sx {
                Err(format!(
                    "inputs differ by {du:e}, states by {dx:e} (objective {} vs Clarabel {}, {} iterations)",
                    s.objective, reference.objective, s.iterations
                ))
            } else if dobj > 1e-8 * (1.0 + reference.objective.abs()) {
                Err(format!(
                    "objective {} vs {}",
                    s.objective, reference.objective
                ))
            } else {
                Ok(())
            }
        }
        (r, o) => Err(format!(
            "Clarabel {r:?}, generated {:?}",
            o.map(|s| s.status).map_err(|f| f.status)
        )),
    }
}

#[test]
fn horizon_matches_the_paper() {
    assert_eq!(N, 40);
    assert!((DT - 0.1).abs() < 1e-12);
}
