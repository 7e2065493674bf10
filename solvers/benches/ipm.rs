//! The interior-point method on random stage-wise QPs (seeded) of a landing-like size: 8 states
//! in two decoupled blocks, 2 inputs, N = 40; cold solves with the Newton systems by the Riccati
//! recursion and by the condensed normal matrix. The instances are those of the tests'
//! generator, which the tests compare with Clarabel; only the ones a path solves are timed.
#![allow(clippy::needless_range_loop)]

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use common::{Rng, random_qp, rows};
use mpcgen_solvers::{Ipm, QpSettings, QpStatus};

const NX: usize = 8;
const NU: usize = 2;
const NC: usize = rows(NX, NU);
const N: usize = 40;

fn bench(c: &mut Criterion) {
    let mut rng = Rng(0xBE4C_0002);
    let qps: Vec<_> = (0..20)
        .map(|_| random_qp::<NX, NU, NC, N>(&mut rng, Some(5)))
        .collect();
    let mut ipm = Ipm::<NX, NU, NC, N, { N * NU }, { 2 * NC * (N + 1) }>::boxed();
    let mut group = c.benchmark_group("ipm");
    for riccati in [true, false] {
        let settings = QpSettings {
            max_iterations: 100,
            tolerance: 1e-8,
            regularisation: 1e-11,
            riccati,
        };
        // Timing a solve that fails would time the wrong thing: only the instances this path
        // solves are timed (see the ignored test `long_degenerate_qps_agree_with_clarabel`
        // for the others).
        let solved: Vec<_> = qps
            .iter()
            .filter(|qp| {
                ipm.u = [[0.0; NU]; N];
                ipm.solve(qp, &settings) == QpStatus::Solved
            })
            .collect();
        let name = if riccati { "riccati" } else { "condensed" };
        eprintln!(
            "ipm {name} N={N}: {} of {} instances solved, timed",
            solved.len(),
            qps.len()
        );
        assert!(solved.len() >= 5, "too few instances solved to time");
        group.bench_function(BenchmarkId::new(name, N), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % solved.len();
                ipm.u = [[0.0; NU]; N];
                black_box(ipm.solve(solved[i], &settings))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
