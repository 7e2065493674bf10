//! Replays the shipped horizontal recordings (`benches/recordings/`) through the real-time
//! iteration of one horizon, untimed, and prints the steps and QP iterations it made: a small
//! binary for load-independent profiles. Under `valgrind --tool=callgrind` the instruction
//! counts of `Ipm::solve` (the feedback's QP) and of the preparation, divided by the printed
//! QP iterations and steps, give the cost per QP iteration and per real-time iteration.
//!
//! ```text
//! cargo build --release --manifest-path benches/Cargo.toml --example replay_horizontal
//! valgrind --tool=callgrind target/release/examples/replay_horizontal 40 [passes] [list]
//! ```
//!
//! It also prints the median, p99 and maximum of the QP iterations per step and of the wall
//! clock per step (over the passes after the first, a warm-up, where there are several: a
//! quick figure, the criterion bench `horizontal` is the measurement), and a digest of the
//! bits of every plan's inputs (equal digests: a change left every answer as it was); a third argument
//! `list` prints every step's scenario, index and QP iterations (to find the costly ones).
use std::hint::black_box;

use mpcgen_benches::Recording;

macro_rules! replay {
    ($krate:ident, $recordings:expr, $passes:expr, $list:expr) => {{
        use $krate::horizontal::solver::{Input, Solver};
        use $krate::horizontal::{self as h, NP};
        let mut solver = Solver::new();
        let (mut steps, mut iterations, mut failures) = (0usize, 0usize, 0usize);
        let mut per_step = Vec::new();
        // Wall clock of every step (µs), after the first pass (a warm-up) where there are two.
        let mut micros = Vec::new();
        // FNV-1a over the bits of every plan's inputs: equal digests, equal answers.
        let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
        for pass in 0..$passes {
            for r in $recordings {
                let xi: Vec<usize> = h::STATE_NAMES
                    .iter()
                    .map(|n| r.states.iter().position(|s| s == n).expect("state"))
                    .collect();
                let pi: Vec<usize> = h::ONLINE_NAMES
                    .iter()
                    .map(|n| r.online.iter().position(|s| s == n).expect("parameter"))
                    .collect();
                for (index, s) in r.solves.iter().enumerate() {
                    let mut input = Input::new(core::array::from_fn(|i| s.x0[xi[i]]));
                    for (k, p) in input.online.iter_mut().enumerate() {
                        let stage = s.stage(k);
                        *p = core::array::from_fn::<f64, NP, _>(|i| stage[pi[i]]);
                    }
                    if s.reset {
                        solver.reset();
                    }
                    steps += 1;
                    let started = std::time::Instant::now();
                    let result = if s.converge {
                        solver.solve_to_convergence(&input)
                    } else {
                        solver.preparation(&input.online);
                        solver.feedback(&input.x0)
                    }
                    .map(|sol| {
                        digest = sol.u.iter().flatten().fold(digest, |d, v| {
                            (d ^ v.to_bits()).wrapping_mul(0x0000_0100_0000_01b3)
                        });
                        sol.iterations
                    });
                    if pass > 0 || $passes == 1 {
                        micros.push(started.elapsed().as_secs_f64() * 1e6);
                    }
                    match result {
                        Ok(it) => {
                            iterations += black_box(it);
                            per_step.push(it);
                            if $list {
                                println!("{} {index} {it}", r.scenario);
                            }
                        }
                        Err(_) => failures += 1,
                    }
                }
            }
        }
        println!(
            "N={}: {steps} steps, {iterations} QP iterations, {failures} failures",
            h::N
        );
        println!("digest of the plans' inputs: {digest:016x}");
        per_step.sort_unstable();
        let at = |q: f64| per_step[((per_step.len() - 1) as f64 * q).round() as usize];
        if !per_step.is_empty() {
            println!(
                "QP iterations per step: median {}, p99 {}, max {}",
                at(0.5),
                at(0.99),
                at(1.0)
            );
        }
        micros.sort_unstable_by(f64::total_cmp);
        let time = |q: f64| micros[((micros.len() - 1) as f64 * q).round() as usize];
        if !micros.is_empty() {
            println!(
                "wall clock per step (µs): median {:.0}, p99 {:.0}, max {:.0}",
                time(0.5),
                time(0.99),
                time(1.0)
            );
        }
    }};
}

/// The command line's shape, printed with a non-zero exit on anything else.
const USAGE: &str = "usage: replay_horizontal [N = 10|20|40|80] [PASSES] [list]";

/// Prints `USAGE` and exits with status 2.
fn usage() -> ! {
    eprintln!("{USAGE}");
    std::process::exit(2)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args
        .next()
        .map_or(40, |a| a.parse().unwrap_or_else(|_| usage()));
    let passes: usize = args
        .next()
        .map_or(1, |a| a.parse().unwrap_or_else(|_| usage()));
    let list = args.next().is_some_and(|a| a == "list");
    let recordings = Recording::shipped("horizontal");
    match n {
        10 => replay!(ship_landing_n10, &recordings, passes, list),
        20 => replay!(ship_landing_n20, &recordings, passes, list),
        40 => replay!(ship_landing, &recordings, passes, list),
        80 => replay!(ship_landing_n80, &recordings, passes, list),
        _ => usage(),
    }
}
