//! `mpcgen explain QP.json`: why a dumped QP (format `mpcgen-qp-1`, written by a generated
//! solver's `write_qp_json`) is infeasible, in the spec's names.
//!
//! Only the hard rows can make a QP infeasible (a soft row may always be violated, at a
//! price), so the explanation is about them alone. Clarabel decides whether the hard rows
//! `l ≤ A z ≤ u` can hold together; when they cannot, its certificate of infeasibility (the
//! multipliers y with Aᵀy = 0 and a negative bound combination) picks the rows involved, and a
//! deletion filter shrinks them to an irreducible set: rows that cannot all hold, while any
//! of them dropped leaves the others feasible. That set is what the user has to change.

use std::fmt::Write as _;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

/// A dumped QP's hard rows: what an explanation needs of the dump.
#[derive(Debug)]
pub struct HardRows {
    /// The problem's name.
    pub problem: String,
    /// Number of variables z.
    pub n: usize,
    /// The hard rows, in the dump's order.
    pub rows: Vec<Row>,
}

/// One hard row `l ≤ a·z ≤ u` of a dump, with where it comes from.
#[derive(Debug, Clone)]
pub struct Row {
    /// Stage (N for the terminal rows) and the row within it.
    pub stage: usize,
    /// Index within the stage.
    pub index: usize,
    /// What the row is in the spec (the dump's `names`), or empty.
    pub name: String,
    /// Coefficients.
    pub a: Vec<f64>,
    /// Lower bound (−∞ allowed).
    pub l: f64,
    /// Upper bound (+∞ allowed).
    pub u: f64,
}

/// One side of a hard row in the explanation.
#[derive(Debug, Clone, PartialEq)]
pub struct Side {
    /// Index into [`HardRows::rows`].
    pub row: usize,
    /// The upper side (`a·z ≤ u`), else the lower (`a·z ≥ l`).
    pub upper: bool,
}

/// What `explain` found.
#[derive(Debug)]
pub enum Explanation {
    /// The hard rows can all hold.
    Feasible,
    /// These sides cannot all hold, and any one of them dropped leaves the others feasible.
    Infeasible(Vec<Side>),
    /// Clarabel could not decide (numerical trouble); its status.
    Undecided(String),
}

/// Reads the hard rows of an `mpcgen-qp-1` dump.
pub fn read_dump(text: &str) -> Result<HardRows, String> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    if v["format"] != "mpcgen-qp-1" {
        return Err("not an mpcgen-qp-1 dump (no \"format\": \"mpcgen-qp-1\")".into());
    }
    let n = v["n"].as_u64().ok_or("no \"n\"")? as usize;
    let dump = DumpRows::of(&v)?;
    let mut rows = Vec::new();
    for i in 0..dump.l.len() {
        if let Some(row) = dump.hard_row(i, n)? {
            rows.push(row);
        }
    }
    Ok(HardRows {
        problem: v["problem"].as_str().unwrap_or("").to_string(),
        n,
        rows,
    })
}

/// The per-row arrays of a dump, of one length: bounds, coefficients, slack weights, stage,
/// row index and (optional) names.
struct DumpRows<'a> {
    l: Vec<f64>,
    u: Vec<f64>,
    a: &'a [serde_json::Value],
    soft: &'a [serde_json::Value],
    stage: &'a [serde_json::Value],
    index: &'a [serde_json::Value],
    names: Option<&'a Vec<serde_json::Value>>,
}

impl<'a> DumpRows<'a> {
    /// The arrays of dump `v`, checked to have one length.
    fn of(v: &'a serde_json::Value) -> Result<DumpRows<'a>, String> {
        let numbers = |key: &str| -> Result<Vec<f64>, String> {
            v[key]
                .as_array()
                .ok_or(format!("no \"{key}\" array"))?
                .iter()
                .map(|x| x.as_f64().ok_or(format!("\"{key}\": not a number")))
                .collect()
        };
        let (l, u) = (numbers("l")?, numbers("u")?);
        let array = |key: &str| -> Result<&'a [serde_json::Value], String> {
            v[key]
                .as_array()
                .map(Vec::as_slice)
                .ok_or(format!("no \"{key}\" array"))
        };
        let dump = DumpRows {
            l,
            u,
            a: array("A")?,
            soft: array("soft")?,
            stage: array("stage")?,
            index: array("row")?,
            names: v["names"].as_array(),
        };
        let m = dump.l.len();
        let lengths = [
            dump.u.len(),
            dump.a.len(),
            dump.soft.len(),
            dump.stage.len(),
            dump.index.len(),
        ];
        if lengths.iter().any(|&k| k != m) {
            return Err("the per-row arrays (A, l, u, soft, stage, row) differ in length".into());
        }
        Ok(dump)
    }

    /// Row `i` over `n` variables, or `None` if it is soft (it cannot make a QP infeasible).
    fn hard_row(&self, i: usize, n: usize) -> Result<Option<Row>, String> {
        let coefficients: Vec<f64> = self.a[i]
            .as_array()
            .ok_or("\"A\": a row is not an array")?
            .iter()
            .map(|x| x.as_f64().ok_or("\"A\": not a number"))
            .collect::<Result<_, _>>()?;
        if coefficients.len() != n {
            return Err(format!(
                "\"A\" row {i} has {} entries, n is {n}",
                coefficients.len()
            ));
        }
        let weights = self.soft[i]
            .as_array()
            .ok_or("\"soft\": a row is not a pair")?;
        if weights.iter().any(|w| w.as_f64().is_some_and(|w| w != 0.0)) {
            return Ok(None);
        }
        // The dump writes an infinite bound as ±1e308 (JSON has no infinity).
        let bound = |b: f64| {
            if b.abs() >= 1e307 {
                b.signum() * f64::INFINITY
            } else {
                b
            }
        };
        Ok(Some(Row {
            stage: self.stage[i].as_u64().ok_or("\"stage\": not an index")? as usize,
            index: self.index[i].as_u64().ok_or("\"row\": not an index")? as usize,
            name: self
                .names
                .and_then(|n| n.get(i))
                .and_then(|n| n.as_str())
                .unwrap_or("")
                .to_string(),
            a: coefficients,
            l: bound(self.l[i]),
            u: bound(self.u[i]),
        }))
    }
}

/// Whether the given sides can all hold: Clarabel on `min 0` subject to them. `Some(y)` with
/// the certificate's weight of each side when they cannot, `None` when they can, `Err` when
/// Clarabel does not decide.
fn infeasibility(qp: &HardRows, sides: &[Side]) -> Result<Option<Vec<f64>>, String> {
    let n = qp.n;
    let m = sides.len();
    // Each side as one row of A z + s = b, s ≥ 0: a·z ≤ u, or −a·z ≤ −l.
    let sign = |s: &Side| if s.upper { 1.0 } else { -1.0 };
    let dense: Vec<Vec<f64>> = sides
        .iter()
        .map(|s| qp.rows[s.row].a.iter().map(|v| sign(s) * v).collect())
        .collect();
    let b: Vec<f64> = sides
        .iter()
        .map(|s| {
            let r = &qp.rows[s.row];
            if s.upper { r.u } else { -r.l }
        })
        .collect();
    let a = CscMatrix::from(&dense);
    let p = CscMatrix::zeros((n, n));
    let q = vec![0.0; n];
    let cones = [NonnegativeConeT(m)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| format!("Clarabel settings: {e:?}"))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| format!("Clarabel: {e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(None),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Ok(Some(solver.solution.z.clone()))
        }
        s => Err(format!("{s:?}")),
    }
}

/// Every finite side of the hard rows.
fn finite_sides(qp: &HardRows) -> Vec<Side> {
    let mut sides = Vec::new();
    for (i, r) in qp.rows.iter().enumerate() {
        if r.l.is_finite() {
            sides.push(Side {
                row: i,
                upper: false,
            });
        }
        if r.u.is_finite() {
            sides.push(Side {
                row: i,
                upper: true,
            });
        }
    }
    sides
}

/// Explains the hard rows of `qp`: feasible, or an irreducible set of sides that cannot all
/// hold (the certificate's support, then a deletion filter, lightest side first).
pub fn explain(qp: &HardRows) -> Explanation {
    let all = finite_sides(qp);
    let y = match infeasibility(qp, &all) {
        Ok(None) => return Explanation::Feasible,
        Ok(Some(y)) => y,
        Err(s) => return Explanation::Undecided(s),
    };
    let ymax = y.iter().fold(0.0f64, |a, v| a.max(*v));
    let mut support: Vec<(f64, Side)> = all
        .iter()
        .zip(&y)
        .filter(|(_, w)| **w > 1e-7 * ymax)
        .map(|(s, w)| (*w, s.clone()))
        .collect();
    // The support should be infeasible on its own; if the certificate was too coarse for that,
    // filter from every side instead.
    let mut set: Vec<Side> = support.iter().map(|(_, s)| s.clone()).collect();
    if !matches!(infeasibility(qp, &set), Ok(Some(_))) {
        support = all.iter().map(|s| (0.0, s.clone())).collect();
        set = all.clone();
    }
    // Deletion filter, lightest first: drop a side for good if the rest stay infeasible.
    support.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, side) in &support {
        let rest: Vec<Side> = set.iter().filter(|s| *s != side).cloned().collect();
        if matches!(infeasibility(qp, &rest), Ok(Some(_))) {
            set = rest;
        }
    }
    set.sort_by_key(|s| (qp.rows[s.row].stage, qp.rows[s.row].index, s.upper));
    Explanation::Infeasible(set)
}

/// The explanation as the `explain` command prints it.
pub fn render(qp: &HardRows, e: &Explanation) -> String {
    let mut out = String::new();
    let problem = if qp.problem.is_empty() {
        "the QP"
    } else {
        &qp.problem
    };
    match e {
        Explanation::Feasible => {
            let _ = writeln!(
                out,
                "{problem}: feasible: its {} hard rows can all hold together",
                qp.rows.len()
            );
        }
        Explanation::Undecided(s) => {
            let _ = writeln!(out, "{problem}: undecided: Clarabel ended {s}");
        }
        Explanation::Infeasible(sides) => {
            let _ = writeln!(
                out,
                "{problem}: primal infeasible: these {} hard constraints cannot all hold \
                 (dropping any one of them leaves the others feasible):",
                sides.len()
            );
            for s in sides {
                let r = &qp.rows[s.row];
                let name = if r.name.is_empty() {
                    format!("row {}", r.index)
                } else {
                    r.name.clone()
                };
                let (side, bound) = if s.upper { ("<=", r.u) } else { (">=", r.l) };
                let _ = writeln!(out, "  stage {:>3}: {name}, {side} {bound}", r.stage);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(stage: usize, a: Vec<f64>, l: f64, u: f64, name: &str) -> Row {
        Row {
            stage,
            index: 0,
            name: name.into(),
            a,
            l,
            u,
        }
    }

    #[test]
    fn the_irreducible_conflict_is_found() {
        // z0 ≤ 1, z1 ≤ 1, z0 + z1 ≥ 3 conflict; z0 ≥ −5 and z1 ≥ −5 do not take part.
        let qp = HardRows {
            problem: "p".into(),
            n: 2,
            rows: vec![
                row(0, vec![1.0, 0.0], -5.0, 1.0, "a"),
                row(1, vec![0.0, 1.0], -5.0, 1.0, "b"),
                row(2, vec![1.0, 1.0], 3.0, f64::INFINITY, "sum"),
            ],
        };
        let Explanation::Infeasible(sides) = explain(&qp) else {
            panic!("infeasible");
        };
        assert_eq!(
            sides,
            [
                Side {
                    row: 0,
                    upper: true
                },
                Side {
                    row: 1,
                    upper: true
                },
                Side {
                    row: 2,
                    upper: false
                }
            ]
        );
        let text = render(&qp, &explain(&qp));
        assert!(text.contains("stage   2: sum, >= 3"), "{text}");
    }

    #[test]
    fn feasible_rows_are_said_to_be() {
        let qp = HardRows {
            problem: "p".into(),
            n: 1,
            rows: vec![row(0, vec![1.0], 0.0, 1.0, "a")],
        };
        assert!(matches!(explain(&qp), Explanation::Feasible));
    }
}
