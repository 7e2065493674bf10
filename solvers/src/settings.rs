//! The settings of the interior-point method: tolerances, caps, and which Newton solver.

/// Tolerances and caps of the interior-point method.
#[derive(Clone, Copy, Debug)]
pub struct QpSettings {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Tolerance on the scaled primal and dual residuals and on the complementarity gap.
    pub tolerance: f64,
    /// Regularisation added to the diagonal of the normal matrix.
    pub regularisation: f64,
    /// Solve the Newton systems by a Riccati recursion over the stages (O(N·(nx+nu)³)) instead
    /// of the condensed normal matrix and its dense Cholesky factorisation (O(N²·nx²·nu +
    /// (N·nu)³)). Both solve the same system; the Riccati recursion wins at long horizons and
    /// with many states.
    pub riccati: bool,
}
