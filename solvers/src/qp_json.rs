//! A dump of a condensed QP as JSON, to inspect it or hand it to another solver.
//!
//! Format `mpcgen-qp-1` (one JSON object):
//!
//! | key | meaning |
//! |---|---|
//! | `format` | `"mpcgen-qp-1"` |
//! | `problem` | the problem's name |
//! | `n`, `m` | number of variables z (the inputs u_0 … u_{N−1}, stacked) and of rows |
//! | `P`, `q`, `constant` | the objective ½ zᵀPz + qᵀz + constant (P dense, row-major) |
//! | `A`, `l`, `u` | rows l ≤ A z ≤ u (A dense, row-major; ±1e308 stands for an infinite bound) |
//! | `soft` | per row [L1, L2]: a soft row may be violated by s ≥ 0 at cost L1·s + L2·s² per side |
//! | `stage`, `row` | per row, the stage (N for terminal) and the row index within the stage |
//! | `names` | per row, what it is in the spec (e.g. `bound of input a`); only from [`write_named`] |
//!
//! Rows of stage 0 that do not depend on the inputs are left out (they cannot be changed).
use super::data::StageQp;

/// The condensed QP: variables z (the inputs, stacked), objective ½ zᵀPz + qᵀz + constant,
/// and the rows that depend on z.
struct Condensed {
    p: Vec<Vec<f64>>,
    q: Vec<f64>,
    constant: f64,
    rows: Vec<Row>,
}

/// One row `l ≤ a·z ≤ u` with its stage, index within the stage and soft weights (L1, L2).
struct Row {
    stage: usize,
    index: usize,
    a: Vec<f64>,
    l: f64,
    u: f64,
    soft: (f64, f64),
}

/// Every stage's (x_k, u_k) as `offset[k] + map[k] z`.
struct StageMaps {
    offset: Vec<Vec<f64>>,
    map: Vec<Vec<Vec<f64>>>,
}

/// Writes `qp`, condensed, as `mpcgen-qp-1` JSON, without row names.
pub fn write<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    problem: &str,
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    write_named(qp, problem, |_, _| None, out)
}

/// Writes `qp`, condensed, as `mpcgen-qp-1` JSON, with the key `names`: per row, what
/// `row_name(stage, row)` says it is (the generated crates pass their spec's names).
pub fn write_named<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    problem: &str,
    row_name: impl Fn(usize, usize) -> Option<String>,
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let maps = stage_maps(qp);
    let (p, q, constant) = objective(qp, &maps);
    let rows = rows(qp, &maps);
    let names: Vec<Option<String>> = rows.iter().map(|r| row_name(r.stage, r.index)).collect();
    print(
        &Condensed {
            p,
            q,
            constant,
            rows,
        },
        problem,
        N * NU,
        &names,
        out,
    )
}

/// Every stage's (x_k, u_k) as offset + M_k z: x from the free response and the unit
/// responses.
fn stage_maps<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
) -> StageMaps {
    let nz = N * NU;
    let nv = NX + NU;
    let mut offset = vec![vec![0.0; nv]; N + 1];
    let mut map = vec![vec![vec![0.0; nz]; nv]; N + 1];
    let mut free = [[0.0; NX]; N];
    qp.simulate(&[[0.0; NU]; N], &mut free);
    for k in 0..=N {
        let xk = if k == 0 { qp.x0 } else { free[k - 1] };
        offset[k][..NX].copy_from_slice(&xk);
    }
    for j in 0..nz {
        let (stage, input) = (j / NU, j % NU);
        let mut x = [0.0; NX];
        for k in stage..N {
            if k == stage {
                map[k][NX + input][j] = 1.0;
            }
            let mut next = [0.0; NX];
            for i in 0..NX {
                let mut v = 0.0;
                for l in 0..NX {
                    v += qp.a[k][i][l] * x[l];
                }
                if k == stage {
                    v += qp.b[k][i][input];
                }
                next[i] = v;
            }
            x = next;
            for i in 0..NX {
                map[k + 1][i][j] = x[i];
            }
        }
    }
    StageMaps { offset, map }
}

/// The Hessian and gradient of stage k's cost in its (x_k, u_k) (the terminal stage's in x_N,
/// its input part zero).
fn stage_objective<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    k: usize,
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let nv = NX + NU;
    let mut hess = vec![vec![0.0; nv]; nv];
    let mut grad = vec![0.0; nv];
    if k < N {
        for i in 0..NX {
            for l in 0..NX {
                hess[i][l] = qp.qxx[k][i][l];
            }
            grad[i] = qp.qx[k][i];
        }
        for i in 0..NU {
            for l in 0..NX {
                hess[NX + i][l] = qp.qux[k][i][l];
                hess[l][NX + i] = qp.qux[k][i][l];
            }
            for l in 0..NU {
                hess[NX + i][NX + l] = qp.quu[k][i][l];
            }
            grad[NX + i] = qp.qu[k][i];
        }
    } else {
        for i in 0..NX {
            for l in 0..NX {
                hess[i][l] = qp.qnn[i][l];
            }
            grad[i] = qp.qn[i];
        }
    }
    (hess, grad)
}

/// The objective in z: P, q and the constant.
fn objective<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    maps: &StageMaps,
) -> (Vec<Vec<f64>>, Vec<f64>, f64) {
    let nz = N * NU;
    let nv = NX + NU;
    let (offset, map) = (&maps.offset, &maps.map);
    let mut p = vec![vec![0.0; nz]; nz];
    let mut q = vec![0.0; nz];
    let mut constant = qp.constant;
    for k in 0..=N {
        let (hess, grad) = stage_objective(qp, k);
        let o = &offset[k];
        let m = &map[k];
        // g = H o + grad; constant += ½ oᵀHo + gradᵀo
        let mut g = grad.clone();
        for i in 0..nv {
            for l in 0..nv {
                g[i] += hess[i][l] * o[l];
                constant += 0.5 * o[i] * hess[i][l] * o[l];
            }
            constant += grad[i] * o[i];
        }
        for a in 0..nz {
            for i in 0..nv {
                q[a] += m[i][a] * g[i];
            }
        }
        for i in 0..nv {
            for l in 0..nv {
                if hess[i][l] == 0.0 {
                    continue;
                }
                for a in 0..nz {
                    if m[i][a] == 0.0 {
                        continue;
                    }
                    for b in 0..nz {
                        p[a][b] += m[i][a] * hess[i][l] * m[l][b];
                    }
                }
            }
        }
    }
    (p, q, constant)
}

/// The rows in z, without the stage-0 rows that do not depend on it.
fn rows<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    qp: &StageQp<NX, NU, NC, N>,
    maps: &StageMaps,
) -> Vec<Row> {
    let nz = N * NU;
    let nv = NX + NU;
    let (offset, map) = (&maps.offset, &maps.map);
    let mut rows = Vec::new();
    for k in 0..=N {
        for r in 0..NC {
            let (coef, (lo, hi), soft): (Vec<f64>, _, _) = if k < N {
                let mut c = qp.cx[k][r].to_vec();
                c.extend_from_slice(&qp.cu[k][r]);
                (c, qp.bounds[k][r], qp.soft[k][r])
            } else {
                let mut c = qp.cxn[r].to_vec();
                c.extend_from_slice(&[0.0; NU]);
                (c, qp.bounds_n[r], qp.soft_n[r])
            };
            if !lo.is_finite() && !hi.is_finite() {
                continue;
            }
            let mut a = vec![0.0; nz];
            let mut v0 = 0.0;
            for i in 0..nv {
                v0 += coef[i] * offset[k][i];
                for (b, ab) in a.iter_mut().enumerate() {
                    *ab += coef[i] * map[k][i][b];
                }
            }
            if k == 0 && a.iter().all(|v| *v == 0.0) {
                continue;
            }
            rows.push(Row {
                stage: k,
                index: r,
                a,
                l: lo - v0,
                u: hi - v0,
                soft,
            });
        }
    }
    rows
}

/// Prints the condensed QP with `nz` variables as `mpcgen-qp-1` JSON.
fn print(
    c: &Condensed,
    problem: &str,
    nz: usize,
    names: &[Option<String>],
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let (p, q, constant, rows) = (&c.p, &c.q, c.constant, &c.rows);
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v:e}")
        } else if v > 0.0 {
            "1e308".to_string()
        } else {
            "-1e308".to_string()
        }
    };
    let vec_json = |v: &[f64]| {
        format!(
            "[{}]",
            v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(",")
        )
    };
    let mat_json = |m: &[Vec<f64>]| {
        format!(
            "[{}]",
            m.iter()
                .map(|r| vec_json(r))
                .collect::<Vec<_>>()
                .join(",\n  ")
        )
    };
    writeln!(out, "{{")?;
    writeln!(out, " \"format\": \"mpcgen-qp-1\",")?;
    writeln!(out, " \"problem\": \"{problem}\",")?;
    writeln!(out, " \"n\": {nz},")?;
    writeln!(out, " \"m\": {},", rows.len())?;
    writeln!(out, " \"P\": {},", mat_json(p))?;
    writeln!(out, " \"q\": {},", vec_json(q))?;
    writeln!(out, " \"constant\": {},", num(constant))?;
    let a: Vec<Vec<f64>> = rows.iter().map(|r| r.a.clone()).collect();
    writeln!(out, " \"A\": {},", mat_json(&a))?;
    let l: Vec<f64> = rows.iter().map(|r| r.l).collect();
    let u: Vec<f64> = rows.iter().map(|r| r.u).collect();
    writeln!(out, " \"l\": {},", vec_json(&l))?;
    writeln!(out, " \"u\": {},", vec_json(&u))?;
    let soft: Vec<String> = rows
        .iter()
        .map(|r| format!("[{},{}]", num(r.soft.0), num(r.soft.1)))
        .collect();
    writeln!(out, " \"soft\": [{}],", soft.join(","))?;
    let stage: Vec<String> = rows.iter().map(|r| r.stage.to_string()).collect();
    writeln!(out, " \"stage\": [{}],", stage.join(","))?;
    let row: Vec<String> = rows.iter().map(|r| r.index.to_string()).collect();
    if names.iter().any(Option::is_some) {
        writeln!(out, " \"row\": [{}],", row.join(","))?;
        let names: Vec<String> = names
            .iter()
            .map(|n| format!("{:?}", n.as_deref().unwrap_or("")))
            .collect();
        writeln!(out, " \"names\": [{}]", names.join(","))?;
    } else {
        writeln!(out, " \"row\": [{}]", row.join(","))?;
    }
    writeln!(out, "}}")
}
