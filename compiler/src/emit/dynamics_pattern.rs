//! The Riccati recursion's products with the step's Jacobians A_k = ∂x⁺/∂x and B_k = ∂x⁺/∂u
//! as flat code over their structural non-zeros: the generated `StepPattern`, the
//! `DynamicsPattern` of a nonlinear crate (`solvers/src/riccati.rs`).
//!
//! The recursion's products with A_k and B_k are sums of rows of a dense matrix, one row per
//! non-zero of a column of A_k or B_k, each weighted by that non-zero. Without the structure the
//! solver finds the non-zeros in every solve and reads them from lists (an index load, a bounds
//! check and a loop step per term); with it every term is one scaled row added, its row and
//! column constants of the code, and a column's terms one straight run of them.

use super::sparsity::Pattern;

/// The non-zero rows of every column of the step's Jacobian `step` (columns: `nx` states, then
/// the inputs), in increasing order: the order the solver's lists would hold them in.
fn columns(step: &Pattern) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); step.cols];
    for (i, j) in step.nonzeros() {
        out[j].push(i);
    }
    out
}

/// One `match` arm per column that has non-zeros: the column's index, then its terms, each
/// written by `term(row, column)` (the column numbered within A or B).
fn arms(columns: &[Vec<usize>], term: impl Fn(usize, usize) -> String) -> String {
    let mut out = String::new();
    for (j, rows) in columns.iter().enumerate() {
        if rows.is_empty() {
            continue;
        }
        out.push_str(&format!("            {j} => {{\n"));
        for &l in rows {
            out.push_str(&format!("                {}\n", term(l, j)));
        }
        out.push_str("            }\n");
    }
    out
}

/// The generated `StepPattern` and its `DynamicsPattern` implementation for the step's
/// Jacobian `step` of a problem with `nx` states, as Rust source.
pub fn step_pattern_code(step: &Pattern, nx: usize) -> String {
    let all = columns(step);
    let (a, b) = all.split_at(nx);
    let a_arms = arms(a, |l, j| {
        format!("column_term::<FMA, NX, W>(acc, a[{l}][{j}], &v[{l}]);")
    });
    let b_arms = arms(b, |l, c| {
        format!("column_term::<FMA, NX, NX>(acc, b[{l}][{c}], &v[{l}]);")
    });
    let dot_arms = arms(b, |l, d| {
        format!("s = dot_term::<FMA>(s, row[{l}], b[{l}][{d}]);")
    });
    format!(
        "/// The QP's A_k = ∂x⁺/∂x and B_k = ∂x⁺/∂u have the structural non-zeros of\n\
         /// [`STEP_NONZEROS`]: the Riccati recursion's products with them\n\
         /// (`crate::solvers::riccati::DynamicsPattern`) as flat code, a term per non-zero and\n\
         /// the zeros never visited, instead of lists found in every solve.\n\
         pub struct StepPattern;\n\
         \n\
         // SAFETY: a type without fields, whose one value is the empty (all-zero) bit pattern.\n\
         #[allow(clippy::single_match, clippy::match_single_binding)]\n\
         unsafe impl DynamicsPattern<NX, NU, N> for StepPattern {{\n\
         \x20   #[inline(always)]\n\
         \x20   fn find<const ROWS: usize>(&mut self, _qp: &StageQp<NX, NU, ROWS, N>) {{}}\n\
         \n\
         \x20   #[inline(always)]\n\
         \x20   fn a_column_times<const FMA: bool, const W: usize>(&self, _k: usize, j: usize, a: &[[f64; NX]; NX], v: &[[f64; NX]; NX], acc: &mut [f64; W]) {{\n\
         \x20       match j {{\n{a_arms}            _ => {{}}\n        }}\n    }}\n\
         \n\
         \x20   #[inline(always)]\n\
         \x20   fn b_column_times<const FMA: bool>(&self, _k: usize, c: usize, b: &[[f64; NU]; NX], v: &[[f64; NX]; NX], acc: &mut [f64; NX]) {{\n\
         \x20       match c {{\n{b_arms}            _ => {{}}\n        }}\n    }}\n\
         \n\
         \x20   #[inline(always)]\n\
         \x20   fn b_column_dot<const FMA: bool>(&self, _k: usize, d: usize, b: &[[f64; NU]; NX], row: &[f64; NX], init: f64) -> f64 {{\n\
         \x20       let mut s = init;\n\
         \x20       match d {{\n{dot_arms}            _ => {{}}\n        }}\n\
         \x20       s\n    }}\n\
         }}\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-state, 1-input step: x⁺₀ depends on x₀ and u, x⁺₁ on x₁.
    fn small() -> Pattern {
        Pattern {
            rows: vec![vec![true, false, true], vec![false, true, false]],
            cols: 3,
        }
    }

    #[test]
    fn the_columns_list_their_rows_in_order() {
        assert_eq!(columns(&small()), vec![vec![0], vec![1], vec![0]]);
    }

    #[test]
    fn every_nonzero_is_one_term_and_an_empty_column_has_no_arm() {
        let code = step_pattern_code(&small(), 2);
        assert!(code.contains("column_term::<FMA, NX, W>(acc, a[0][0], &v[0]);"));
        assert!(code.contains("column_term::<FMA, NX, W>(acc, a[1][1], &v[1]);"));
        assert!(code.contains("column_term::<FMA, NX, NX>(acc, b[0][0], &v[0]);"));
        assert!(code.contains("s = dot_term::<FMA>(s, row[0], b[0][0]);"));
        assert_eq!(code.matches("column_term::<").count(), 3);
        let empty = Pattern {
            rows: vec![vec![true, false, false], vec![false, false, false]],
            cols: 3,
        };
        let code = step_pattern_code(&empty, 2);
        assert!(!code.contains("b[0][0]"));
        assert!(!code.contains("1 => {"));
    }
}
