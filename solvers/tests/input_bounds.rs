//! The guarantee on the inputs a solve returns: whatever the status, and however few
//! iterations the cap allows, every input satisfies the hard simple input bounds exactly, and
//! the iterate of a `Solved` or `MaxIterations` solve is finite.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Rng, random_qp, rows};
use mpcgen_solvers::{Ipm, QpSettings, QpStatus, StageQp};

/// Whether `u` satisfies every hard row of `qp` that bounds one input with coefficient 1.
fn inside_hard_input_bounds<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    u: &[[f64; NU]; N],
) -> Result<(), String> {
    for k in 0..N {
        for r in 0..NC {
            let nonzero: Vec<usize> = (0..NU).filter(|&i| qp.cu[k][r][i] != 0.0).collect();
            let simple = qp.cx[k][r].iter().all(|c| *c == 0.0)
                && nonzero.len() == 1
                && qp.cu[k][r][nonzero[0]] == 1.0;
            if !simple || qp.soft[k][r] != (0.0, 0.0) {
                continue;
            }
            let (lo, hi) = qp.bounds[k][r];
            let v = u[k][nonzero[0]];
            if !(v >= lo && v <= hi) {
                return Err(format!("u[{k}][{}] = {v} outside [{lo}, {hi}]", nonzero[0]));
            }
        }
    }
    Ok(())
}

#[test]
fn returned_inputs_satisfy_the_hard_input_bounds_at_any_cap() {
    const NX: usize = 3;
    const NU: usize = 2;
    const NC: usize = rows(NX, NU);
    const N: usize = 8;
    let mut ipm = Ipm::<NX, NU, NC, N, { N * NU }, { 2 * NC * (N + 1) }>::boxed();
    let mut rng = Rng(0x1B0_0D5);
    let (mut capped, mut outside_guesses) = (0, 0);
    for case in 0..200 {
        let qp = random_qp::<NX, NU, NC, N>(&mut rng, None);
        let settings = QpSettings {
            max_iterations: 1 + case % 8,
            tolerance: 1e-8,
            regularisation: 1e-11,
            riccati: case % 2 == 0,
        };
        // Guesses far outside the bounds (up to ±50) half of the time, zero otherwise.
        for k in 0..N {
            for i in 0..NU {
                ipm.u[k][i] = if case % 4 < 2 {
                    rng.uniform(-50.0, 50.0)
                } else {
                    0.0
                };
            }
        }
        if inside_hard_input_bounds(&*qp, &ipm.u).is_err() {
            outside_guesses += 1;
        }
        let status = ipm.solve(&qp, &settings);
        capped += usize::from(status == QpStatus::MaxIterations);
        if let Err(e) = inside_hard_input_bounds(&*qp, &ipm.u) {
            panic!(
                "case {case} ({status:?} after {} iterations): {e}",
                ipm.iterations
            );
        }
        if matches!(status, QpStatus::Solved | QpStatus::MaxIterations) {
            assert!(
                ipm.u
                    .iter()
                    .flatten()
                    .chain(ipm.x.iter().flatten())
                    .all(|v| v.is_finite()),
                "case {case}: non-finite iterate with status {status:?}"
            );
        }
    }
    // The cases exercise the guarantee: capped solves and guesses outside the bounds.
    assert!(capped >= 100, "only {capped} capped solves");
    assert!(
        outside_guesses >= 50,
        "only {outside_guesses} guesses outside the bounds"
    );
}
