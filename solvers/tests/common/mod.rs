//! Random stage-wise QPs (seeded, so every run sees the same ones), shared by the tests and the
//! bench.
#![allow(dead_code, clippy::needless_range_loop)]

pub mod reference;

use mpcgen_solvers::StageQp;

/// A small deterministic generator (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    /// The next number, uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A number uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// Row layout of the random QPs: state bounds, input bounds, then these two general rows.
pub const fn rows(nx: usize, nu: usize) -> usize {
    nx + nu + 2
}

/// Whether state `i` and input `j` belong to the same decoupled block: with `split = Some(s)`,
/// states 0 … s−1 and input 0 form one subsystem, the rest the other (`None`: one system).
fn coupled(split: Option<usize>, i: usize, j: usize) -> bool {
    split.is_none_or(|s| (i < s) == (j < s))
}

/// A random stage-wise QP that is feasible by construction: stable-ish dynamics (block-diagonal
/// when `split` is given), positive definite stage costs with cross terms, and rows placed
/// around the trajectory of random inputs: simple state and input bounds (some one-sided, some
/// soft and violated there), a general hard row and a general soft row per stage, and state
/// bounds and a general hard row at the end. Stage 0 keeps its state bounds hard (x_0 is fixed).
pub fn random_qp<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    rng: &mut Rng,
    split: Option<usize>,
) -> Box<StageQp<NX, NU, NC, N>> {
    assert_eq!(NC, rows(NX, NU));
    let mut qp = StageQp::<NX, NU, NC, N>::boxed();
    // Input j of a split system drives the block of state j·s (0 or s).
    let input_block = |j: usize| split.map_or(0, |s| if j == 0 { 0 } else { s });
    for k in 0..N {
        for i in 0..NX {
            for j in 0..NX {
                if coupled(split, i, j) {
                    qp.a[k][i][j] = (if i == j { 1.0 } else { 0.0 }) + rng.uniform(-0.15, 0.15);
                }
            }
            for j in 0..NU {
                if coupled(split, i, input_block(j)) {
                    qp.b[k][i][j] = rng.uniform(-1.0, 1.0);
                }
            }
            qp.c[k][i] = rng.uniform(-0.1, 0.1);
        }
    }
    for i in 0..NX {
        qp.x0[i] = rng.uniform(-1.0, 1.0);
    }
    for k in 0..N {
        let h = spd::<NX, NU>(rng);
        for i in 0..NX {
            for j in 0..NX {
                qp.qxx[k][i][j] = h[i][j];
            }
            qp.qx[k][i] = rng.uniform(-1.0, 1.0);
        }
        for i in 0..NU {
            for j in 0..NX {
                qp.qux[k][i][j] = h[NX + i][j];
            }
            for j in 0..NU {
                qp.quu[k][i][j] = h[NX + i][NX + j];
            }
            qp.qu[k][i] = rng.uniform(-1.0, 1.0);
        }
    }
    let hn = spd::<NX, 0>(rng);
    for i in 0..NX {
        qp.qnn[i] = core::array::from_fn(|j| hn[i][j]);
        qp.qn[i] = rng.uniform(-1.0, 1.0);
    }
    qp.constant = rng.uniform(-1.0, 1.0);
    place_rows(&mut qp, rng);
    qp
}

/// The rows of [`random_qp`], around the trajectory of random inputs.
fn place_rows<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &mut StageQp<NX, NU, NC, N>,
    rng: &mut Rng,
) {
    let mut u = [[0.0; NU]; N];
    for uk in &mut u {
        for v in uk.iter_mut() {
            *v = rng.uniform(-1.0, 1.0);
        }
    }
    let mut x = [[0.0; NX]; N];
    qp.simulate(&u, &mut x);
    let around = |v: f64, rng: &mut Rng| {
        let lo = v - rng.uniform(0.05, 0.5);
        let hi = v + rng.uniform(0.05, 0.5);
        match rng.next_f64() {
            p if p < 0.15 => (f64::NEG_INFINITY, hi),
            p if p < 0.3 => (lo, f64::INFINITY),
            _ => (lo, hi),
        }
    };
    for k in 0..=N {
        let xk = if k == 0 { qp.x0 } else { x[k - 1] };
        for i in 0..NX {
            let (mut bounds, mut soft) = (around(xk[i], rng), (0.0, 0.0));
            if k > 0 && rng.next_f64() < 0.3 {
                // A soft bound the trajectory violates.
                let v = xk[i] + rng.uniform(0.05, 0.3);
                bounds = (v, v + 1.0);
                soft = (rng.uniform(0.1, 2.0), rng.uniform(0.0, 2.0));
            }
            if k < N {
                qp.cx[k][i][i] = 1.0;
                qp.bounds[k][i] = bounds;
                qp.soft[k][i] = soft;
            } else {
                qp.cxn[i][i] = 1.0;
                qp.bounds_n[i] = bounds;
                qp.soft_n[i] = soft;
            }
        }
        let general = NX + NU;
        if k == N {
            let mut v = 0.0;
            for i in 0..NX {
                qp.cxn[general][i] = rng.uniform(-1.0, 1.0);
                v += qp.cxn[general][i] * xk[i];
            }
            qp.bounds_n[general] = around(v, rng);
            continue;
        }
        for i in 0..NU {
            qp.cu[k][NX + i][i] = 1.0;
            qp.bounds[k][NX + i] = around(u[k][i], rng);
        }
        for r in [general, general + 1] {
            let mut v = 0.0;
            for i in 0..NX {
                qp.cx[k][r][i] = rng.uniform(-1.0, 1.0);
                v += qp.cx[k][r][i] * xk[i];
            }
            for i in 0..NU {
                qp.cu[k][r][i] = rng.uniform(-1.0, 1.0);
                v += qp.cu[k][r][i] * u[k][i];
            }
            if r == general {
                qp.bounds[k][r] = around(v, rng);
            } else {
                qp.bounds[k][r] = (v + rng.uniform(0.05, 0.5), f64::INFINITY);
                qp.soft[k][r] = (rng.uniform(0.1, 2.0), rng.uniform(0.0, 2.0));
            }
        }
    }
}

/// A random symmetric positive definite matrix of size NX + NU, MᵀM/n + 0.1·I, as nested rows.
fn spd<const NX: usize, const NU: usize>(rng: &mut Rng) -> Vec<Vec<f64>> {
    let n = NX + NU;
    let m: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let v: f64 = (0..n).map(|l| m[l][i] * m[l][j]).sum();
                    v / n as f64 + if i == j { 0.1 } else { 0.0 }
                })
                .collect()
        })
        .collect()
}
