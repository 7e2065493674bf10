//! The flagship horizontal cooperative MPC: one real-time iteration (preparation and feedback
//! separately and together) of the generated solver along a closed-loop approach from 30 m
//! behind a boat cruising at 5 m/s, against Clarabel solving the same QP subproblem in its
//! sparse form, at N = 10, 20, 40. The feedback is timed with the Riccati recursion (the spec's
//! choice) and with the condensed normal matrix. Prints median and p99 over the closed-loop
//! steps. Before timing, every tenth step's feedback (both Newton paths) is checked against
//! Clarabel's solution of the same subproblem.
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use mpcgen_benches::{assert_agrees, distribution};

macro_rules! horizontal {
    ($c:expr, $krate:ident) => {{
        use $krate::horizontal::solver::{Input, Solver};
        use $krate::horizontal::{self as h, N, NX, online, reference, state};
        // A closed-loop approach on the prediction model: the states and guesses of each step.
        let mut x = [0.0; NX];
        x[state::X] = -30.0;
        x[state::VX_B] = 5.0;
        let mut input = Input::new(x);
        for p in input.online.iter_mut() {
            p[online::V_REF_B] = 5.0;
        }
        let mut solver = Solver::new();
        let steps = 100;
        let mut states = Vec::new();
        for _ in 0..steps {
            input.x0 = x;
            states.push(x);
            let s = *solver.solve(&input).expect("the approach solves");
            x = h::step(&x, &s.u0, &input.online[0]);
        }
        // What is timed is checked: every tenth step of the same approach, both Newton paths,
        // the feedback against Clarabel on the subproblem at the held trajectory.
        for riccati in [true, false] {
            let mut check = Solver::new();
            check.settings_mut().riccati = riccati;
            check.solve(&Input { x0: states[0], ..input }).ok();
            for (i, x0) in states.iter().enumerate().skip(1) {
                check.preparation(&input.online);
                let (xs, us) = {
                    let (x, u) = check.trajectory();
                    (*x, *u)
                };
                let s = *check.feedback(x0).expect("the approach solves");
                if i % 10 != 0 {
                    continue;
                }
                let r = reference::subproblem(&xs, &us, &input.online, x0, h::LEVENBERG_MARQUARDT);
                let what = format!("horizontal N={N}, step {i}, riccati {riccati}");
                assert!(matches!(r.status, reference::ReferenceStatus::Solved), "{what}: Clarabel {:?}", r.status);
                assert_agrees(
                    &what,
                    (s.u.as_flattened(), s.x.as_flattened(), None),
                    (r.u.as_flattened(), r.x.as_flattened(), None),
                );
            }
        }
        // Timings along the same approach, from a fresh solver.
        let mut solver = Solver::new();
        solver.solve(&Input { x0: states[0], ..input }).ok();
        let (mut prep, mut feed) = (Vec::new(), Vec::new());
        for x0 in states.iter().skip(1) {
            let t = std::time::Instant::now();
            solver.preparation(&input.online);
            let t1 = t.elapsed().as_secs_f64() * 1e6;
            let t = std::time::Instant::now();
            black_box(solver.feedback(x0).map(|s| s.u0).ok());
            prep.push(t1);
            feed.push(t.elapsed().as_secs_f64() * 1e6);
        }
        let stats = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[v.len() / 2], v[((v.len() - 1) as f64 * 0.99).round() as usize])
        };
        let mut condensed = Solver::new();
        condensed.settings_mut().riccati = false;
        condensed.solve(&Input { x0: states[0], ..input }).ok();
        let mut feed_condensed = Vec::new();
        for x0 in states.iter().skip(1) {
            condensed.preparation(&input.online);
            let t = std::time::Instant::now();
            black_box(condensed.feedback(x0).map(|s| s.u0).ok());
            feed_condensed.push(t.elapsed().as_secs_f64() * 1e6);
        }
        let (cfm, cfp) = stats(&mut feed_condensed);
        let mut total: Vec<f64> = prep.iter().zip(&feed).map(|(a, b)| a + b).collect();
        let ((pm, pp), (fm, fp), (tm, tp)) = (stats(&mut prep), stats(&mut feed), stats(&mut total));
        let (xs, us) = {
            let (xs, us) = solver.trajectory();
            (xs.to_vec(), us.to_vec())
        };
        let (cm, cp) = distribution(10, |_| {
            black_box(reference::subproblem(&xs, &us, &input.online, &states[1], h::LEVENBERG_MARQUARDT).objective);
        });
        eprintln!(
            "horizontal N={N}: preparation median {pm:.0} µs p99 {pp:.0}; feedback (Riccati) median {fm:.0} p99 {fp:.0}; RTI median {tm:.0} p99 {tp:.0}; feedback (condensed) median {cfm:.0} p99 {cfp:.0}; Clarabel sparse subproblem median {cm:.0} p99 {cp:.0}"
        );
        let mut group = $c.benchmark_group("horizontal");
        group.sample_size(20);
        let x1 = states[1];
        // Each timed call starts from the same held trajectory (no drifting shifts).
        let (gx, gu) = {
            let (x, u) = solver.trajectory();
            (*x, *u)
        };
        group.bench_function(BenchmarkId::new("preparation", N), |b| {
            b.iter(|| {
                solver.initialise(&gx, &gu);
                solver.preparation(black_box(&input.online))
            })
        });
        group.bench_function(BenchmarkId::new("rti", N), |b| {
            b.iter(|| {
                solver.initialise(&gx, &gu);
                solver.preparation(&input.online);
                black_box(solver.feedback(&x1).map(|s| s.u0).ok())
            })
        });
        group.sample_size(10);
        group.bench_function(BenchmarkId::new("clarabel_subproblem", N), |b| {
            b.iter(|| black_box(reference::subproblem(&xs, &us, &input.online, &x1, h::LEVENBERG_MARQUARDT).objective))
        });
        group.finish();
    }};
}

fn bench(c: &mut Criterion) {
    horizontal!(c, ship_landing_n10);
    horizontal!(c, ship_landing_n20);
    horizontal!(c, ship_landing);
}

criterion_group!(benches, bench);
criterion_main!(benches);
