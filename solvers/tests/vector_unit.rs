//! The AVX2 clones of the hot recursions (`vector_unit`) compute what the baseline clones
//! compute, to the bit: random stage-wise QPs solved by the interior point (Riccati recursion
//! and condensed normal matrix) on both give the same iterates, statuses and iteration counts.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Rng, random_qp, rows};
use mpcgen_solvers::vector_unit::{avx2_available, use_baseline_only};
use mpcgen_solvers::{Ipm, QpSettings, QpStatus};

const NX: usize = 4;
const NU: usize = 2;
const NC: usize = rows(NX, NU);
const N: usize = 12;

/// The status, iterations and the bits of the inputs and states of one solve of every case,
/// on the clones `use_baseline_only(baseline)` selects.
fn solve_all(baseline: bool) -> Vec<(QpStatus, usize, Vec<u64>)> {
    use_baseline_only(baseline);
    let mut ipm = Ipm::<NX, NU, NC, N, { N * NU }, { 2 * NC * (N + 1) }>::boxed();
    let mut rng = Rng(0x5EC_7012);
    let mut out = Vec::new();
    for case in 0..40 {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, (case % 3 == 0).then_some(2));
        let settings = QpSettings {
            max_iterations: 50,
            tolerance: 1e-8,
            regularisation: 1e-11,
            riccati: case % 4 != 3,
        };
        ipm.u = [[0.0; NU]; N];
        let status = ipm.solve(&qp, &settings);
        let bits = ipm
            .u
            .iter()
            .flatten()
            .chain(ipm.x.iter().flatten())
            .map(|v| v.to_bits())
            .collect();
        out.push((status, ipm.iterations, bits));
    }
    use_baseline_only(false);
    out
}

#[test]
fn the_avx2_clones_give_the_baseline_answers_to_the_bit() {
    if !avx2_available() {
        eprintln!("this CPU (or build) has one clone only: nothing to compare");
        return;
    }
    let baseline = solve_all(true);
    let avx2 = solve_all(false);
    let solved = baseline
        .iter()
        .filter(|(s, _, _)| *s == QpStatus::Solved)
        .count();
    assert!(solved >= 30, "only {solved} of 40 random QPs solved");
    for (case, (b, a)) in baseline.iter().zip(&avx2).enumerate() {
        assert_eq!((b.0, b.1), (a.0, a.1), "case {case}: status and iterations");
        assert!(b.2 == a.2, "case {case}: the iterates differ");
    }
}
