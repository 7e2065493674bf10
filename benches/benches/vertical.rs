//! The flagship vertical MPC: the generated interior-point solver (cold and warm-started; its
//! Newton systems by the Riccati recursion, as the spec chooses, and by the condensed normal
//! matrix with a dense Cholesky) against Clarabel on the sparse formulation, on the same
//! landing-like instances, at N = 10, 20, 40, 80. Besides criterion's figures it prints the
//! median and p99 over 200 instances of each. Before timing, a sample of the instances is solved
//! by both Newton paths and checked against Clarabel.
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use mpcgen_benches::{assert_agrees, distribution, vertical_cases};

macro_rules! vertical {
    ($c:expr, $krate:ident) => {{
        use $krate::vertical::solver::{Input, Solver};
        use $krate::vertical::{DT, N, reference};
        let cases = vertical_cases(200, N, DT, $krate::params::D_SAFE);
        let inputs: Vec<Input> = cases
            .iter()
            .map(|c| {
                let mut input = Input::new(c.x0);
                for (k, p) in c.online.iter().enumerate() {
                    input.online[k] = *p;
                }
                input
            })
            .collect();
        // What is timed is checked: every tenth instance, both Newton paths, against Clarabel.
        for riccati in [true, false] {
            let mut check = Solver::new();
            check.settings_mut().riccati = riccati;
            for (i, input) in inputs.iter().enumerate().step_by(10) {
                let what = format!("vertical N={N}, instance {i}, riccati {riccati}");
                let reference = reference::solve(input);
                match (reference.status, check.solve(input)) {
                    (reference::ReferenceStatus::Solved, Ok(s)) => assert_agrees(
                        &what,
                        (s.u.as_flattened(), s.x.as_flattened(), Some(s.objective)),
                        (
                            reference.u.as_flattened(),
                            reference.x.as_flattened(),
                            Some(reference.objective),
                        ),
                    ),
                    (r, s) => panic!("{what}: Clarabel {r:?}, generated {:?}", s.map(|s| s.status)),
                }
            }
        }
        let mut solver = Solver::new();
        let mut iterations = 0;
        let (cold_median, cold_p99) = distribution(inputs.len(), |i| {
            solver.reset();
            iterations += solver.solve(&inputs[i]).map(|s| s.iterations).unwrap_or(0);
        });
        // Warm starts only mean something along a closed loop: sequences of 10 steps, each from
        // the previous plan's x_1 with the online data shifted by a stage; cold on the same.
        let mut sequence = Vec::new();
        for start in inputs.iter().take(20) {
            let mut input = *start;
            let mut plant = Solver::new();
            for _ in 0..10 {
                sequence.push(input);
                let x1 = plant.solve(&input).map(|s| s.x[1]).unwrap_or(input.x0);
                input.x0 = x1;
                input.online.copy_within(1.., 0);
            }
        }
        let mut warm = Solver::new();
        let (warm_median, warm_p99) = distribution(sequence.len(), |i| {
            if i % 10 == 0 {
                warm.reset();
            }
            black_box(warm.solve(&sequence[i]).map(|s| s.u0).ok());
        });
        let (seq_cold_median, _) = distribution(sequence.len(), |i| {
            warm.reset();
            black_box(warm.solve(&sequence[i]).map(|s| s.u0).ok());
        });
        let mut condensed = Solver::new();
        condensed.settings_mut().riccati = false;
        let (cond_median, cond_p99) = distribution(inputs.len(), |i| {
            condensed.reset();
            black_box(condensed.solve(&inputs[i]).map(|s| s.u0).ok());
        });
        let (ref_median, ref_p99) = distribution(40, |i| {
            black_box(reference::solve(&inputs[i]).objective);
        });
        eprintln!(
            "vertical N={N}: generated (Riccati) cold median {cold_median:.1} µs p99 {cold_p99:.1} µs ({:.1} iterations); along closed-loop sequences warm median {warm_median:.1} p99 {warm_p99:.1} (cold {seq_cold_median:.1}); condensed cold median {cond_median:.1} p99 {cond_p99:.1}; Clarabel sparse median {ref_median:.1} p99 {ref_p99:.1}; ratio Clarabel/generated (median, cold) {:.1}",
            iterations as f64 / inputs.len() as f64,
            ref_median / cold_median
        );
        let mut group = $c.benchmark_group("vertical");
        group.bench_with_input(BenchmarkId::new("generated_cold", N), &inputs, |b, inputs| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % inputs.len();
                solver.reset();
                black_box(solver.solve(&inputs[i]).map(|s| s.u0).ok())
            })
        });
        group.bench_with_input(BenchmarkId::new("condensed_cold", N), &inputs, |b, inputs| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % inputs.len();
                condensed.reset();
                black_box(condensed.solve(&inputs[i]).map(|s| s.u0).ok())
            })
        });
        group.sample_size(10);
        group.bench_with_input(BenchmarkId::new("clarabel_sparse", N), &inputs, |b, inputs| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % inputs.len();
                black_box(reference::solve(&inputs[i]).objective)
            })
        });
        group.finish();
    }};
}

fn bench(c: &mut Criterion) {
    vertical!(c, ship_landing_n10);
    vertical!(c, ship_landing_n20);
    vertical!(c, ship_landing);
    vertical!(c, ship_landing_n80);
}

criterion_group!(benches, bench);
criterion_main!(benches);
