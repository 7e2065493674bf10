//! Structural sparsity of the Jacobians a nonlinear problem's preparation needs, the flat
//! derivative code over it ([`super::derivative`]), and the colouring that compresses the
//! sensitivities RK4 propagates.
//!
//! A column of a Jacobian is a state or an input (states first, then inputs); row `i` has a
//! structural non-zero in column `j` when the expression of row `i` names that variable. The
//! pattern of the integrator's step follows from the dynamics' pattern: every evaluation of the
//! dynamics inside RK4 (four per substep) can carry a dependency one edge further, so the step's
//! pattern is the fill of `P ← P ∪ F·P ∪ F_u` from the identity, once per evaluation (a discrete
//! model's step is its map, whose pattern is the dynamics' own). The pattern is a superset of the
//! true non-zeros (a term that cancels numerically still counts), so derivatives taken over it
//! are exact.
//!
//! Columns that share no row are structurally orthogonal: the step's sensitivity can carry them
//! in the same slot (Curtis, Powell and Reid) and still give every non-zero unmixed. The
//! colouring is greedy in column order, so the same spec always gives the same colours;
//! decoupled models (the flagship's drone and boat) share slots.

use super::derivative::jacobian_code;
use crate::expr::ast::BinOp;
use crate::ir::{Expr, Integrator, Problem};

/// A boolean sparsity pattern: `rows[i][j]` says whether row `i` may depend on column `j`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pattern {
    /// One entry per row, each with one flag per column.
    pub rows: Vec<Vec<bool>>,
    /// Number of columns (states, then inputs).
    pub cols: usize,
}

impl Pattern {
    /// The pattern of one row per expression over `nx` states and `nu` inputs (online
    /// parameters and constants are not columns).
    pub fn of_expressions<'a>(
        exprs: impl IntoIterator<Item = &'a Expr>,
        nx: usize,
        nu: usize,
    ) -> Pattern {
        let rows = exprs
            .into_iter()
            .map(|e| {
                let mut row = vec![false; nx + nu];
                e.walk(&mut |n| match n {
                    Expr::State(i) if *i < nx => row[*i] = true,
                    Expr::Input(i) if *i < nu => row[nx + i] = true,
                    _ => {}
                });
                row
            })
            .collect();
        Pattern {
            rows,
            cols: nx + nu,
        }
    }

    /// The same rows with the input columns (from `nx` on) cleared: for the terminal stage,
    /// whose rows are linearised in the states only.
    pub fn states_only(mut self, nx: usize) -> Pattern {
        for row in &mut self.rows {
            for v in row.iter_mut().skip(nx) {
                *v = false;
            }
        }
        self
    }

    /// The rows of `self` followed by the rows of `other` (same columns).
    pub fn stacked(mut self, other: Pattern) -> Pattern {
        debug_assert_eq!(self.cols, other.cols);
        self.rows.extend(other.rows);
        self
    }

    /// The `(row, column)` pairs of the structural non-zeros, row by row.
    pub fn nonzeros(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for (i, row) in self.rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if v {
                    out.push((i, j));
                }
            }
        }
        out
    }
}

/// The pattern of the step's Jacobian `[∂x⁺/∂x ∂x⁺/∂u]` of dynamics with pattern `f` (one row
/// per state) after `evaluations` evaluations of the dynamics inside an explicit integrator (4
/// per RK4 substep); `None`: the model is discrete and the step is `f` itself.
pub fn step_pattern(f: &Pattern, nx: usize, evaluations: Option<usize>) -> Pattern {
    let Some(evaluations) = evaluations else {
        return f.clone();
    };
    let cols = f.cols;
    let mut p: Vec<Vec<bool>> = (0..nx)
        .map(|i| (0..cols).map(|j| j == i).collect())
        .collect();
    for _ in 0..evaluations {
        let mut next = p.clone();
        for (i, row) in f.rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if !v {
                    continue;
                }
                if j < nx {
                    // Row i of f depends on state j, which depends on whatever row j of P has.
                    for (c, &w) in p[j].iter().enumerate() {
                        next[i][c] |= w;
                    }
                } else {
                    next[i][j] = true;
                }
            }
        }
        if next == p {
            break;
        }
        p = next;
    }
    Pattern { rows: p, cols }
}

/// A colouring of a pattern's columns: structurally orthogonal columns share a colour.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Colouring {
    /// The colour of each column; a column no row depends on gets none.
    pub colour: Vec<Option<usize>>,
    /// Number of colours.
    pub colours: usize,
}

/// Colours the columns of `p` greedily in column order: each column takes the smallest colour
/// that no column sharing a row with it has taken.
pub fn colour_columns(p: &Pattern) -> Colouring {
    let mut colour: Vec<Option<usize>> = vec![None; p.cols];
    // For each row, the colours of the columns already coloured in it.
    let mut taken: Vec<Vec<usize>> = vec![Vec::new(); p.rows.len()];
    let mut colours = 0;
    for (j, colour_j) in colour.iter_mut().enumerate() {
        let rows: Vec<usize> = (0..p.rows.len()).filter(|&i| p.rows[i][j]).collect();
        if rows.is_empty() {
            continue;
        }
        let c = (0..)
            .find(|c| rows.iter().all(|&i| !taken[i].contains(c)))
            .unwrap_or(0);
        for &i in &rows {
            taken[i].push(c);
        }
        *colour_j = Some(c);
        colours = colours.max(c + 1);
    }
    Colouring { colour, colours }
}

/// Whether no two columns of one colour share a row of `p` (what a colouring must satisfy).
pub fn is_valid(p: &Pattern, c: &Colouring) -> bool {
    p.rows.iter().all(|row| {
        let mut seen = vec![false; c.colours];
        row.iter().zip(&c.colour).all(|(&v, col)| match (v, col) {
            (true, Some(k)) => !std::mem::replace(&mut seen[*k], true),
            (true, None) => false,
            _ => true,
        })
    })
}

/// The declaration of a pattern's structural non-zeros in a generated crate, the constant
/// `{name}_NONZEROS`, as Rust source.
pub fn nonzeros_declaration(name: &str, what: &str, p: &Pattern) -> String {
    let nz = p.nonzeros();
    let list: Vec<String> = nz.iter().map(|(i, j)| format!("({i}, {j})")).collect();
    format!(
        "/// The structural non-zeros (row, column) of {what}, columns numbered states then inputs.\n\
         pub const {name}_NONZEROS: [(usize, usize); {count}] = [{nonzeros}];\n",
        count = nz.len(),
        nonzeros = list.join(", "),
    )
}

/// The declarations of one Jacobian's structure with its colouring in a generated crate: its
/// non-zeros ([`nonzeros_declaration`]) and its `Colouring` constant `name`, as Rust source.
pub fn colouring_declaration(name: &str, what: &str, p: &Pattern, nx: usize) -> String {
    let c = colour_columns(p);
    debug_assert!(is_valid(p, &c));
    let colour = |j: usize| match c.colour[j] {
        Some(k) => k.to_string(),
        None => "crate::solvers::sensitivity::UNCOLOURED".to_string(),
    };
    let list = |v: Vec<String>| format!("[{}]", v.join(", "));
    format!(
        "{nonzeros}\
         /// The colouring of {what}: columns that share no row share a slot.\n\
         pub const {name}: Colouring<'static, NX, NU> = Colouring {{ x: {x}, u: {u}, colours: {colours}, nonzeros: &{name}_NONZEROS }};\n",
        nonzeros = nonzeros_declaration(name, what, p),
        x = list((0..nx).map(colour).collect()),
        u = list((nx..p.cols).map(colour).collect()),
        colours = c.colours,
    )
}

/// The generated flat code of `dk = F_x·σ + F_u·E` for dynamics of pattern `f` and the step's
/// colouring `step` (`E`: the inputs' seeds): one statement per structural non-zero of `f`,
/// rows of `σ` (compressed by the step's colours) scaled and added, constant indices only.
pub fn propagation(f: &Pattern, step: &Colouring, nx: usize) -> String {
    let mut body = String::new();
    for (i, row) in f.rows.iter().enumerate() {
        let mut first = true;
        for j in (0..nx).filter(|&j| row[j]) {
            if first {
                body += &format!(
                    "    dk[{i}] = crate::solvers::sensitivity::scaled(jf.0[{i}][{j}], &sigma[{j}]);\n"
                );
                first = false;
            } else {
                body += &format!(
                    "    crate::solvers::sensitivity::add_scaled(&mut dk[{i}], jf.0[{i}][{j}], &sigma[{j}]);\n"
                );
            }
        }
        if first {
            body += &format!("    dk[{i}] = [0.0; STEP_COLOURS];\n");
        }
        for j in (nx..f.cols).filter(|&j| row[j]) {
            if let Some(l) = step.colour[j] {
                body += &format!("    dk[{i}][{l}] += jf.1[{i}][{}];\n", j - nx);
            }
        }
    }
    format!(
        "/// The width of the compressed sensitivities: the colours of the step's Jacobian ({colours}),\n\
         /// rounded up to whole vector registers of four (the slots past the colours stay zero).\n\
         pub const STEP_COLOURS: usize = {width};\n\n\
         /// `dk = F_x·σ + F_u·E` for the dynamics' Jacobian `jf` and a state's sensitivity `σ`\n\
         /// compressed by the colours of [`STEP`] (`E`: the inputs' seeds): flat code over the\n\
         /// structural non-zeros of [`DYNAMICS_NONZEROS`], the zeros never touched.\n\
         #[inline]\n\
         fn propagate(jf: &DynamicsJacobian<NX, NU>, sigma: &Compressed<NX, STEP_COLOURS>, dk: &mut Compressed<NX, STEP_COLOURS>) {{\n{body}}}\n",
        colours = step.colours,
        width = compressed_width(step.colours),
    )
}

/// The width of the compressed sensitivities for `colours` colours: a whole number of vector
/// registers of four `f64`, so that every pass over a row of them (the propagation, the RK4
/// stages' sums) is whole vector instructions; on the flagship's 11 colours, 12.
pub fn compressed_width(colours: usize) -> usize {
    colours.div_ceil(4) * 4
}

/// The parameter name `n`, or `_n` when the code does not read it.
fn parameter(read: bool, n: &str) -> String {
    if read { n.to_string() } else { format!("_{n}") }
}

/// The generated function `dynamics_jacobian(x, u, p, f, jf)`: the dynamics into `f` and
/// their Jacobian at the structural non-zeros of `f_pattern` into `jf` (the other entries
/// untouched), by flat code the compiler derived ([`super::derivative`]).
fn dynamics_jacobian(p: &Problem, f_pattern: &Pattern) -> String {
    let rows: Vec<&Expr> = p.dynamics.iter().map(|l| &l.expr).collect();
    let code = jacobian_code(&rows, &f_pattern.nonzeros(), p.nx(), ["f", "jf.0", "jf.1"]);
    format!(
        "/// The dynamics at `(x, u)` into `f` and their Jacobian at the structural non-zeros of\n\
         /// the dynamics' pattern into `jf` (the other entries untouched): flat code the compiler\n\
         /// derived at generation time, every shared subexpression computed once (one `sin_cos`\n\
         /// per angle) and the structural zeros never touched.\n\
         #[inline]\n\
         fn dynamics_jacobian({x}: &[f64; NX], {u}: &[f64; NU], {o}: &[f64; NP], f: &mut [f64; NX], jf: &mut DynamicsJacobian<NX, NU>) {{\n{body}}}\n",
        x = parameter(code.reads.0, "x"),
        u = parameter(code.reads.1, "u"),
        o = parameter(code.reads.2, "p"),
        body = code.body,
    )
}

/// The generated function `{name}(x, u, p, value, jx, ju)`: the stacked `rows` (`rows_len`,
/// the name of their count) into `value` and their Jacobian at the structural non-zeros of
/// `pattern` into `jx` and `ju` (the other entries untouched), by flat code the compiler
/// derived ([`super::derivative`]).
fn rows_jacobian(
    name: &str,
    what: &str,
    rows: &[&Expr],
    pattern: &Pattern,
    nx: usize,
    rows_len: &str,
) -> String {
    let code = jacobian_code(rows, &pattern.nonzeros(), nx, ["value", "jx", "ju"]);
    format!(
        "/// {what} at `(x, u)` into `value` and their Jacobian at the structural non-zeros into\n\
         /// `jx` and `ju` (the other entries untouched): flat code the compiler derived at\n\
         /// generation time, every shared subexpression computed once.\n\
         #[inline]\n\
         fn {name}({x}: &[f64; NX], {u}: &[f64; NU], {o}: &[f64; NP], {value}: &mut [f64; {rows_len}], {jx}: &mut [[f64; NX]; {rows_len}], {ju}: &mut [[f64; NU]; {rows_len}]) {{\n{body}}}\n",
        x = parameter(code.reads.0, "x"),
        u = parameter(code.reads.1, "u"),
        o = parameter(code.reads.2, "p"),
        value = parameter(!rows.is_empty(), "value"),
        jx = parameter(pattern.nonzeros().iter().any(|&(_, j)| j < nx), "jx"),
        ju = parameter(pattern.nonzeros().iter().any(|&(_, j)| j >= nx), "ju"),
        body = code.body,
    )
}

/// The structure declarations a problem's generated code needs, as Rust source.
pub struct SparsityView {
    /// The dynamics' Jacobian's non-zeros (`DYNAMICS_NONZEROS`).
    pub dynamics: String,
    /// The step's Jacobian's non-zeros after the integrator's fill, and for RK4 their
    /// colouring (`STEP`), which compresses the propagated sensitivities.
    pub step: String,
    /// The flat propagation of a sensitivity through one evaluation of the dynamics
    /// (`propagate`, `STEP_COLOURS`).
    pub propagation: String,
    /// The dynamics' value and Jacobian at its structural non-zeros as flat `f64` code
    /// derived at generation time (`dynamics_jacobian`, see [`super::derivative`]).
    pub dynamics_jacobian: String,
    /// The non-zeros of a stage's stacked rows (`STAGE_ROWS_NONZEROS`): cost residuals, path
    /// constraints, region coordinates, touchdown rows.
    pub stage: String,
    /// The non-zeros of the terminal stacked rows (`TERMINAL_ROWS_NONZEROS`), states only.
    pub terminal: String,
    /// A stage's stacked rows and their Jacobian as flat code (`stage_rows_jacobian`).
    pub stage_jacobian: String,
    /// The terminal stage's stacked rows and their Jacobian in the states as flat code
    /// (`terminal_rows_jacobian`).
    pub terminal_jacobian: String,
}

/// The touchdown rows `w_rel` and `w_rel − k₁·Δh` (none without a touchdown).
fn touchdown_rows(p: &Problem) -> Vec<Expr> {
    let Some(t) = &p.touchdown else {
        return vec![];
    };
    let height = Expr::Binary(
        BinOp::Mul,
        Box::new(Expr::Const(t.k1)),
        Box::new(t.height.expr.clone()),
    );
    vec![
        t.velocity.expr.clone(),
        Expr::Binary(
            BinOp::Sub,
            Box::new(t.velocity.expr.clone()),
            Box::new(height),
        ),
    ]
}

/// The stacked rows of a stage's linearisation (`terminal`: of the terminal stage's): cost
/// residuals, path (terminal) constraints, region coordinates, touchdown rows.
fn stacked_rows(p: &Problem, terminal: bool) -> Vec<Expr> {
    let (cost, constraints) = if terminal {
        (&p.terminal_cost, &p.terminal)
    } else {
        (&p.stage_cost, &p.path)
    };
    cost.iter()
        .flat_map(|t| &t.residual)
        .map(|l| l.expr.clone())
        .chain(constraints.iter().map(|k| k.expr.expr.clone()))
        .chain(
            p.regions
                .iter()
                .flat_map(|r| &r.coordinates)
                .map(|l| l.expr.clone()),
        )
        .chain(touchdown_rows(p))
        .collect()
}

/// The sparsity of every Jacobian of problem `p`'s preparation, and the flat code of the
/// dynamics' and the stage rows' Jacobians over it.
pub fn sparsity_view(p: &Problem) -> SparsityView {
    let (nx, nu) = (p.nx(), p.nu());
    let f = Pattern::of_expressions(p.dynamics.iter().map(|l| &l.expr), nx, nu);
    let evaluations = match p.integrator {
        Integrator::Rk4 { substeps } => Some(4 * substeps),
        Integrator::Zoh | Integrator::Discrete => None,
    };
    let step = step_pattern(&f, nx, evaluations);
    let (stage_rows, terminal_rows) = (stacked_rows(p, false), stacked_rows(p, true));
    let stage = Pattern::of_expressions(&stage_rows, nx, nu);
    let terminal = Pattern::of_expressions(&terminal_rows, nx, nu).states_only(nx);
    SparsityView {
        dynamics: nonzeros_declaration("DYNAMICS", "the dynamics' Jacobian", &f),
        step: if evaluations.is_some() {
            colouring_declaration("STEP", "the step's Jacobian", &step, nx)
        } else {
            nonzeros_declaration("STEP", "the step's Jacobian", &step)
        },
        propagation: propagation(&f, &colour_columns(&step), nx),
        dynamics_jacobian: dynamics_jacobian(p, &f),
        stage: nonzeros_declaration("STAGE_ROWS", "a stage's stacked rows", &stage),
        terminal: nonzeros_declaration(
            "TERMINAL_ROWS",
            "the terminal stage's stacked rows",
            &terminal,
        ),
        stage_jacobian: rows_jacobian(
            "stage_rows_jacobian",
            "A stage's stacked rows",
            &stage_rows.iter().collect::<Vec<_>>(),
            &stage,
            nx,
            "NSTAGE_ROWS",
        ),
        terminal_jacobian: rows_jacobian(
            "terminal_rows_jacobian",
            "The terminal stage's stacked rows (inputs zero)",
            &terminal_rows.iter().collect::<Vec<_>>(),
            &terminal,
            nx,
            "NTERMINAL_ROWS",
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::ast::BinOp;
    use crate::expr::functions::Func;

    fn mul(a: Expr, b: Expr) -> Expr {
        Expr::Binary(BinOp::Mul, Box::new(a), Box::new(b))
    }

    /// Two decoupled carts, each `ẋ = v, v̇ = u·cos(θ), θ̇ = ω` with inputs (u, ω): the carts'
    /// columns may share colours, the positions' columns too.
    fn two_carts() -> Vec<Expr> {
        let cart = |x0: usize, u0: usize| {
            vec![
                Expr::State(x0 + 1),
                mul(
                    Expr::Input(u0),
                    Expr::Call(Func::Cos, vec![Expr::State(x0 + 2)]),
                ),
                Expr::Input(u0 + 1),
            ]
        };
        let mut f = cart(0, 0);
        f.extend(cart(3, 2));
        f
    }

    #[test]
    fn the_dynamics_pattern_names_what_each_row_reads() {
        let f = Pattern::of_expressions(&two_carts(), 6, 4);
        assert_eq!(
            f.nonzeros(),
            vec![
                (0, 1),
                (1, 2),
                (1, 6),
                (2, 7),
                (3, 4),
                (4, 5),
                (4, 8),
                (5, 9)
            ]
        );
    }

    #[test]
    fn rk4_fills_the_pattern_transitively_and_keeps_the_models_apart() {
        let f = Pattern::of_expressions(&two_carts(), 6, 4);
        // One evaluation: identity plus f.
        let one = step_pattern(&f, 6, Some(1));
        assert_eq!(
            one.rows[0],
            [
                true, true, false, false, false, false, false, false, false, false
            ]
        );
        // Enough evaluations: position ← speed ← heading ← turn rate, and the thrust.
        let full = step_pattern(&f, 6, Some(8));
        assert_eq!(
            full.rows[0],
            [
                true, true, true, false, false, false, true, true, false, false
            ]
        );
        assert_eq!(
            full.rows[2],
            [
                false, false, true, false, false, false, false, true, false, false
            ]
        );
        assert!(
            full.rows[..3]
                .iter()
                .all(|r| r[3..6].iter().chain(&r[8..]).all(|v| !v))
        );
        // A discrete map's step is the map.
        assert_eq!(step_pattern(&f, 6, None), f);
    }

    #[test]
    fn decoupled_models_share_colours_and_the_colouring_is_valid() {
        let f = Pattern::of_expressions(&two_carts(), 6, 4);
        let step = step_pattern(&f, 6, Some(8));
        let c = colour_columns(&step);
        assert!(is_valid(&step, &c));
        // One cart needs 5 directions (x, v, θ, u, ω all reach x); the other cart reuses them.
        assert_eq!(c.colours, 5);
        assert_eq!(c.colour[0..3], c.colour[3..6]);
        assert_eq!(c.colour[6..8], c.colour[8..10]);
        // A column nothing reads gets no colour.
        let lone = Pattern::of_expressions(&[Expr::State(0)], 2, 1);
        let c = colour_columns(&lone);
        assert_eq!(c.colour, vec![Some(0), None, None]);
        // A wrong colouring is caught.
        let bad = Colouring {
            colour: vec![Some(0); 10],
            colours: 1,
        };
        assert!(!is_valid(&step, &bad));
    }
}
