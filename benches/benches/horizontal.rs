//! The flagship horizontal cooperative MPC as it flies: the closed-loop sequences of solver
//! inputs that `landing-sim --record-inputs` recorded (`benches/recordings/`, read by
//! [`Recording::shipped`]) replayed through the generated solver's real-time iterations, at
//! N = 10, 20, 40 and 80 (the recordings are at N = 40; another horizon takes the recorded
//! stages and repeats the last one). A replay keeps the solver's warm starts from solve to
//! solve and resets it where the flight loop did, so it times the sequence a landing makes,
//! not a held trajectory. Printed per horizon and recording: the real-time iteration's
//! median, p99 and maximum (µs, wall clock and the thread's CPU time), the preparation's
//! median, and the QP iterations per step (median, p99, maximum). Criterion then times one whole replay (per solve: divide by the
//! printed number of steps), the preparation at a held trajectory, and Clarabel on the same
//! QP subproblem.
//!
//! The same replays are printed with the condensed normal matrix in place of the Riccati
//! recursion, and on the baseline clones of the recursions (`vector_unit::use_baseline_only`:
//! what a CPU without AVX2 runs, same answers), for the gain of the AVX2 clones in the same
//! run. Before anything is timed, every fifth step of every replay is checked: the
//! feedback of the generated solver (both Newton paths) against Clarabel's solution of the same
//! QP subproblem, at the trajectory the solver held.
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Instant;

use mpcgen_benches::{Recording, assert_agrees, quantiles, relative_error};

macro_rules! horizontal {
    ($c:expr, $krate:ident, $recordings:expr) => {{
        use $krate::horizontal::solver::{Input, Solver, Status};
        use $krate::horizontal::{self as h, N, NP, reference};
        /// The recorded solves as this crate's inputs: (reset, converge, input).
        fn inputs(r: &Recording) -> Vec<(bool, bool, Input)> {
            let xi: Vec<usize> = h::STATE_NAMES
                .iter()
                .map(|n| {
                    r.states
                        .iter()
                        .position(|s| s == n)
                        .expect("recorded state")
                })
                .collect();
            let pi: Vec<usize> = h::ONLINE_NAMES
                .iter()
                .map(|n| {
                    r.online
                        .iter()
                        .position(|s| s == n)
                        .expect("recorded parameter")
                })
                .collect();
            r.solves
                .iter()
                .map(|s| {
                    let mut input = Input::new(core::array::from_fn(|i| s.x0[xi[i]]));
                    for (k, p) in input.online.iter_mut().enumerate() {
                        let stage = s.stage(k);
                        *p = core::array::from_fn::<f64, NP, _>(|i| stage[pi[i]]);
                    }
                    (s.reset, s.converge, input)
                })
                .collect()
        }
        /// One replay: every solve as the flight loop made it; per step the RTI's time,
        /// the preparation's time, the RTI's CPU time (µs) and the QP iterations.
        fn replay(
            solver: &mut Solver,
            steps: &[(bool, bool, Input)],
        ) -> Vec<(f64, f64, f64, usize)> {
            steps
                .iter()
                .map(|(reset, converge, input)| {
                    if *reset {
                        solver.reset();
                    }
                    let (t, c) = (Instant::now(), thread_cpu_us());
                    if *converge {
                        let s = solver.solve_to_convergence(input).map(|s| s.iterations);
                        let total = t.elapsed().as_secs_f64() * 1e6;
                        return (total, 0.0, thread_cpu_us() - c, black_box(s).unwrap_or(0));
                    }
                    solver.preparation(&input.online);
                    let prep = t.elapsed().as_secs_f64() * 1e6;
                    let s = solver.feedback(&input.x0).map(|s| (s.iterations, s.u0));
                    let total = t.elapsed().as_secs_f64() * 1e6;
                    (
                        total,
                        prep,
                        thread_cpu_us() - c,
                        black_box(s).map_or(0, |s| s.0),
                    )
                })
                .collect()
        }
        let replays: Vec<(String, Vec<(bool, bool, Input)>)> = $recordings
            .iter()
            .map(|r| (r.scenario.clone(), inputs(r)))
            .collect();
        // What is timed is checked: every fifth step of each replay, the feedback against
        // Clarabel on the subproblem at the trajectory the solver held.
        for ((scenario, steps), riccati) in replays.iter().flat_map(|r| [(r, true), (r, false)]) {
            let mut check = Solver::new();
            check.settings_mut().riccati = riccati;
            for (i, (reset, converge, input)) in steps.iter().enumerate() {
                if *reset {
                    check.reset();
                }
                if *converge {
                    check.solve_to_convergence(input).ok();
                    continue;
                }
                check.preparation(&input.online);
                let (xs, us) = {
                    let (x, u) = check.trajectory();
                    (*x, *u)
                };
                let Ok(s) = check.feedback(&input.x0).copied() else {
                    continue;
                };
                // A cold step linearises at a guess made inside the feedback: not checked.
                if i % 5 != 0 || *reset {
                    continue;
                }
                // A QP stopped at its cap is the best iterate so far, not a solution: counted
                // and said, not compared.
                if s.status != Status::Solved {
                    eprintln!(
                        "horizontal N={N}, {scenario}, step {i}, riccati {riccati}: {:?} after {} QP iterations, not compared",
                        s.status, s.iterations
                    );
                    continue;
                }
                let r = reference::subproblem(
                    &xs,
                    &us,
                    &input.online,
                    &input.x0,
                    h::LEVENBERG_MARQUARDT,
                );
                let what = format!("horizontal N={N}, {scenario}, step {i}, riccati {riccati}");
                assert!(
                    matches!(r.status, reference::ReferenceStatus::Solved),
                    "{what}: Clarabel {:?}",
                    r.status
                );
                let ours = (s.u.as_flattened(), s.x.as_flattened(), None);
                let theirs = (r.u.as_flattened(), r.x.as_flattened(), None);
                if riccati == !h::CONDENSED {
                    // The Newton path the spec chose, the one timed below: it must agree.
                    assert_agrees(&what, ours, theirs);
                } else {
                    // The other path is timed for comparison only: a disagreement is said.
                    let (eu, ex) = (
                        relative_error(ours.0, theirs.0),
                        relative_error(ours.1, theirs.1),
                    );
                    if eu > 1e-6 || ex > 1e-6 {
                        eprintln!(
                            "{what}: the other Newton path differs from Clarabel by {eu:e} (inputs), {ex:e} (states), beyond 1e-6"
                        );
                    }
                }
            }
        }
        // The distributions over every replayed step.
        let mut solver = Solver::new();
        replay(&mut solver, &replays[0].1);
        let mut all = Vec::new();
        for (scenario, steps) in &replays {
            let r = replay(&mut solver, steps);
            print_line(&format!("N={N} {scenario}"), &r);
            all.extend(r);
        }
        print_line(&format!("N={N} all"), &all);
        // The same replays with the condensed normal matrix instead of the Riccati recursion.
        let mut condensed = Solver::new();
        condensed.settings_mut().riccati = false;
        let all: Vec<_> = replays
            .iter()
            .flat_map(|(_, steps)| replay(&mut condensed, steps))
            .collect();
        print_line(&format!("N={N} all, condensed"), &all);
        // The same replays on the baseline clones of the recursions (SSE2 on x86-64: what a
        // CPU without AVX2 runs; the answers agree to rounding: the AVX2 clones fuse multiply–adds).
        $krate::solvers::vector_unit::use_baseline_only(true);
        let mut baseline = Solver::new();
        let all: Vec<_> = replays
            .iter()
            .flat_map(|(_, steps)| replay(&mut baseline, steps))
            .collect();
        $krate::solvers::vector_unit::use_baseline_only(false);
        print_line(&format!("N={N} all, baseline clones"), &all);
        let mut group = $c.benchmark_group("horizontal");
        group.sample_size(10);
        let (scenario, steps) = &replays[0];
        group.bench_function(
            BenchmarkId::new(format!("replay_{scenario}_{}_steps", steps.len()), N),
            |b| b.iter(|| black_box(replay(&mut solver, steps))),
        );
        // A held trajectory: the last replayed step's.
        let (_, _, last) = &steps[steps.len() - 1];
        let (gx, gu) = {
            let (x, u) = solver.trajectory();
            (*x, *u)
        };
        group.sample_size(20);
        group.bench_function(BenchmarkId::new("preparation", N), |b| {
            b.iter(|| {
                solver.initialise(&gx, &gu);
                solver.preparation(black_box(&last.online))
            })
        });
        group.sample_size(10);
        group.bench_function(BenchmarkId::new("clarabel_subproblem", N), |b| {
            b.iter(|| {
                black_box(
                    reference::subproblem(&gx, &gu, &last.online, &last.x0, h::LEVENBERG_MARQUARDT)
                        .objective,
                )
            })
        });
        group.finish();
    }};
}

/// Prints one line of the replay table from its steps (RTI wall time, preparation, RTI CPU
/// time, QP iterations): the RTI's median, p99 and maximum in wall-clock time and in the
/// thread's CPU time (on a shared machine the wall-clock tail holds other processes' time
/// slices), the preparation's median and the QP iterations.
fn print_line(what: &str, steps: &[(f64, f64, f64, usize)]) {
    let column = |f: fn(&(f64, f64, f64, usize)) -> f64| {
        quantiles(&mut steps.iter().map(f).collect::<Vec<_>>())
    };
    let (tm, tp, tx) = column(|s| s.0);
    let (pm, _, _) = column(|s| s.1);
    let (cm, cp, cx) = column(|s| s.2);
    let (im, ip, ix) = column(|s| s.3 as f64);
    eprintln!(
        "horizontal replay {what}: {} steps; RTI median {tm:.0} µs p99 {tp:.0} max {tx:.0} (CPU time median {cm:.0} p99 {cp:.0} max {cx:.0}); preparation median {pm:.0}; QP iterations median {im:.0} p99 {ip:.0} max {ix:.0}",
        steps.len()
    );
}

/// The calling thread's CPU time (µs), by `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`; NaN where
/// that clock is not available.
fn thread_cpu_us() -> f64 {
    #[cfg(target_os = "linux")]
    {
        #[repr(C)]
        struct Timespec {
            sec: i64,
            nsec: i64,
        }
        unsafe extern "C" {
            fn clock_gettime(clock: i32, time: *mut Timespec) -> i32;
        }
        const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
        let mut t = Timespec { sec: 0, nsec: 0 };
        // SAFETY: `t` is a valid, writable timespec for the duration of the call.
        if unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) } == 0 {
            return t.sec as f64 * 1e6 + t.nsec as f64 * 1e-3;
        }
    }
    f64::NAN
}

fn bench(c: &mut Criterion) {
    let recordings = Recording::shipped("horizontal");
    assert!(
        !recordings.is_empty(),
        "no horizontal recordings in benches/recordings"
    );
    horizontal!(c, ship_landing_n10, recordings);
    horizontal!(c, ship_landing_n20, recordings);
    horizontal!(c, ship_landing, recordings);
    horizontal!(c, ship_landing_n80, recordings);
}

criterion_group!(benches, bench);
criterion_main!(benches);
