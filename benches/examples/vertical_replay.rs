//! Replays the recorded vertical closed loops (`benches/recordings/`) through one method of the
//! generated solver at one horizon, one solve per call of [`solve_one`], for load-independent
//! instruction counts per solve under callgrind:
//!
//! ```text
//! cargo build --release --manifest-path benches/Cargo.toml --example vertical_replay
//! valgrind --tool=callgrind --collect-atstart=no \
//!     --toggle-collect='vertical_replay::main::solve_one' \
//!     --dump-after='vertical_replay::main::solve_one' --callgrind-out-file=/tmp/cg/out \
//!     benches/target/release/examples/vertical_replay 40 active_set hot
//! benches/peers/instructions.py /tmp/cg    # median / p99 / max instructions per solve
//! ```
//!
//! (The function's full name: valgrind 3.19 dumps nothing per call for a `*solve_one*` pattern.)
//!
//! Arguments: the horizon (10, 20, 40, 80), the method (`active_set`, `ipm`), and `hot` (along
//! the sequence, reset where the flight loop reset) or `cold` (reset before every solve). It
//! prints one line per solve: index, iterations, status, so the counts can be matched to them.
//! With a fourth argument, a number of passes, it times every solve instead (wall clock, on a
//! quiet machine) and prints the median, p99 and maximum over the passes, with the slowest
//! solves by index: a quick look between two criterion runs of `benches/vertical.rs`.
use std::hint::black_box;

use mpcgen_benches::Recording;

macro_rules! replay {
    ($krate:ident, $method:expr, $hot:expr, $passes:expr) => {{
        use $krate::vertical::N;
        use $krate::vertical::solver::{Input, Method, Solver};
        let mut replay: Vec<(bool, Input)> = Vec::new();
        for recording in Recording::shipped("vertical") {
            for (i, solve) in recording.solves.iter().enumerate() {
                if solve.x0.iter().any(|v| !v.is_finite()) {
                    continue;
                }
                let mut input = Input::new([solve.x0[0], solve.x0[1]]);
                for k in 0..=N {
                    input.online[k].copy_from_slice(solve.stage(k));
                }
                replay.push((i == 0 || solve.reset, input));
            }
        }
        let mut solver = Solver::new();
        solver.set_method(if $method == "ipm" {
            Method::InteriorPoint
        } else {
            Method::ActiveSet
        });
        /// One solve: what callgrind counts.
        #[inline(never)]
        fn solve_one(solver: &mut Solver, input: &Input) -> (usize, bool) {
            match black_box(solver.solve(black_box(input))) {
                Ok(s) => (s.iterations, true),
                Err(f) => (f.iterations, false),
            }
        }
        if $passes == 0 {
            for (i, (reset, input)) in replay.iter().enumerate() {
                if *reset || !$hot {
                    solver.reset();
                }
                let (iterations, ok) = solve_one(&mut solver, input);
                println!("{i} {iterations} {}", if ok { "ok" } else { "failed" });
            }
        } else {
            let mut times = Vec::with_capacity($passes * replay.len());
            for _ in 0..$passes {
                for (i, (reset, input)) in replay.iter().enumerate() {
                    if *reset || !$hot {
                        solver.reset();
                    }
                    let t = std::time::Instant::now();
                    solve_one(&mut solver, input);
                    times.push((t.elapsed().as_secs_f64() * 1e6, i));
                }
            }
            times.sort_by(|a, b| a.0.total_cmp(&b.0));
            let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize].0;
            println!(
                "{} solves × {}: median {:.1} µs p99 {:.1} max {:.1}",
                replay.len(),
                $passes,
                at(0.5),
                at(0.99),
                at(1.0)
            );
            let slowest: Vec<String> = times
                .iter()
                .rev()
                .take(8)
                .map(|(t, i)| format!("{i}: {t:.1}"))
                .collect();
            println!("slowest: {}", slowest.join(", "));
        }
    }};
}

/// The command line's shape, printed with a non-zero exit on anything else.
const USAGE: &str = "usage: vertical_replay N active_set|ipm hot|cold [PASSES]";

/// Prints `USAGE` and exits with status 2.
fn usage() -> ! {
    eprintln!("{USAGE}");
    std::process::exit(2)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (n, method, hot, passes) = match args.as_slice() {
        [_, n, m, h] => (n.as_str(), m.as_str(), h == "hot", 0),
        [_, n, m, h, p] => (
            n.as_str(),
            m.as_str(),
            h == "hot",
            p.parse::<usize>().unwrap_or_else(|_| usage()),
        ),
        _ => usage(),
    };
    let start_given = hot || args.get(3).is_some_and(|h| h == "cold");
    if !matches!(method, "active_set" | "ipm") || !start_given {
        usage();
    }
    match n {
        "10" => replay!(ship_landing_n10, method, hot, passes),
        "20" => replay!(ship_landing_n20, method, hot, passes),
        "40" => replay!(ship_landing, method, hot, passes),
        "80" => replay!(ship_landing_n80, method, hot, passes),
        _ => usage(),
    }
}
