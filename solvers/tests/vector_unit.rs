//! The AVX2 clones of the hot recursions (`vector_unit`) solve the QPs the baseline clones
//! solve: random stage-wise QPs solved by the interior point (Riccati recursion and condensed
//! normal matrix) on both reach the same statuses, and the same solutions to well within the
//! tolerance the golden tests hold against Clarabel. The clones are not the same to the bit:
//! the AVX2 clones fuse their multiply–adds (`kernels::fused_in`), which rounds once where the
//! baseline rounds twice.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Rng, random_qp, rows};
use mpcgen_solvers::vector_unit::{avx2_available, use_baseline_only};
use mpcgen_solvers::{Ipm, QpSettings, QpStatus};

const NX: usize = 4;
const NU: usize = 2;
const NC: usize = rows(NX, NU);
const N: usize = 12;

/// The status, iterations, and the inputs and states of one solve of every case, on the
/// clones `use_baseline_only(baseline)` selects.
fn solve_all(baseline: bool) -> Vec<(QpStatus, usize, Vec<f64>)> {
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
        let values = ipm
            .u
            .iter()
            .flatten()
            .chain(ipm.x.iter().flatten())
            .copied()
            .collect();
        out.push((status, ipm.iterations, values));
    }
    use_baseline_only(false);
    out
}

#[test]
fn the_avx2_clones_solve_what_the_baseline_clones_solve() {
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
    let mut differ = 0;
    for (case, (b, a)) in baseline.iter().zip(&avx2).enumerate() {
        assert_eq!(b.0, a.0, "case {case}: status");
        assert!(
            b.1.abs_diff(a.1) <= 1,
            "case {case}: {} against {} iterations",
            b.1,
            a.1
        );
        if b.0 != QpStatus::Solved {
            continue;
        }
        let scale = 1.0 + b.2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let gap =
            b.2.iter()
                .zip(&a.2)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        // The golden tests hold the solutions to 1e-6 of scale against Clarabel's: the
        // clones' roundings must stay far inside that.
        assert!(
            gap <= 1e-8 * scale,
            "case {case}: the solutions differ by {gap:e}"
        );
        differ += usize::from(b.2 != a.2);
    }
    // The clones do differ (they fuse their multiply–adds): a test that compared one clone
    // with itself would pass without this.
    assert!(
        differ > 0,
        "no solution differs: the AVX2 clones were not taken"
    );
}
