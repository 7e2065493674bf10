//! How a solve of the interior-point method ended.

/// Why the interior-point method stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Converged to the tolerance.
    Solved,
    /// The iteration cap was reached first; the iterate is returned.
    MaxIterations,
    /// A certificate of primal infeasibility was found (hard rows cannot all hold).
    PrimalInfeasible,
    /// The objective is unbounded below along a feasible direction.
    DualInfeasible,
    /// The Newton system could not be factorised or a value was not finite.
    NumericalFailure,
}
