//! The spec file as written: one struct per YAML mapping, unknown keys rejected.
//!
//! These types only mirror the YAML; meaning is given to them by `check`, which resolves names,
//! evaluates parameters and checks shapes. See `docs/spec-format.md` for the format.

use serde::Deserialize;
use serde_saphyr::Spanned;

use super::value::{OrderedMap, Value};

/// A spanned YAML value (number, expression or list).
pub type SValue = Spanned<Value>;

/// The whole spec file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecDecl {
    /// Name of the spec; the generated crate is named after it.
    pub name: Spanned<String>,
    /// Free text shown in the generated crate's documentation.
    #[serde(default)]
    pub description: Option<String>,
    /// Named compile-time constants (Table 1 of the paper lives here).
    #[serde(default)]
    pub parameters: OrderedMap<ParameterDecl>,
    /// Dynamic models: states, inputs, online parameters and dynamics.
    pub models: OrderedMap<ModelDecl>,
    /// Optimal control problems over one or several models.
    pub problems: OrderedMap<ProblemDecl>,
}

/// A named constant: a scalar, a vector or a matrix, possibly defined by expressions of others.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterDecl {
    /// The value: a number, an expression, a list (vector) or a list of lists (matrix).
    pub value: SValue,
    /// Physical unit, for documentation.
    #[serde(default)]
    pub unit: Option<String>,
    /// What the parameter is, for documentation.
    #[serde(default)]
    pub description: Option<String>,
}

/// A state, input or online parameter of a model or problem.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableDecl {
    /// Lower bound (an expression of parameters and online parameters).
    #[serde(default)]
    pub lower: Option<SValue>,
    /// Upper bound.
    #[serde(default)]
    pub upper: Option<SValue>,
    /// Makes the bounds soft (states only).
    #[serde(default)]
    pub soft: Option<SoftDecl>,
    /// Value used when the caller gives none (online parameters only).
    #[serde(default)]
    pub default: Option<SValue>,
    /// Physical unit, for documentation.
    #[serde(default)]
    pub unit: Option<String>,
    /// What the variable is, for documentation.
    #[serde(default)]
    pub description: Option<String>,
}

/// A dynamic model.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelDecl {
    /// What the model is, for documentation.
    #[serde(default)]
    pub description: Option<String>,
    /// The states, in order.
    pub states: OrderedMap<Option<VariableDecl>>,
    /// The inputs, in order.
    #[serde(default)]
    pub inputs: OrderedMap<Option<VariableDecl>>,
    /// Values known only when the solver runs (disturbance estimates, references, …).
    #[serde(default)]
    pub online: OrderedMap<Option<VariableDecl>>,
    /// One equation per state.
    pub dynamics: Spanned<DynamicsDecl>,
}

/// The dynamics of a model: continuous (`dot(x) = f`) or discrete (`next(x) = f`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum DynamicsDecl {
    /// `dot(state) = expression` for every state.
    Continuous(OrderedMap<SValue>),
    /// `next(state) = expression` for every state.
    Discrete(OrderedMap<SValue>),
}

/// Whether a problem is a linear (QP) or a nonlinear (NLP) problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProblemKindDecl {
    /// Affine dynamics and constraints, quadratic cost: a QP.
    Linear,
    /// General nonlinear dynamics and constraints.
    Nonlinear,
}

/// How continuous-time dynamics are discretised.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum IntegratorDecl {
    /// Classical Runge–Kutta of order 4 with a number of substeps per sample.
    Rk4 {
        /// Substeps per sample interval (>= 1).
        substeps: Spanned<i64>,
    },
    /// Exact zero-order-hold discretisation (linear problems only).
    Zoh,
}

/// Condensing choice for the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CondensingDecl {
    /// States eliminated: a dense QP in the inputs.
    Full,
    /// States kept as variables: a sparse, stage-wise QP.
    None,
}

/// The QP method of a linear problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodDecl {
    /// The primal-dual interior-point method.
    Ipm,
    /// The dual active-set method.
    ActiveSet,
    /// Chosen at generation time by the cost model.
    Auto,
}

/// An optimal control problem.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemDecl {
    /// What the problem is, for documentation.
    #[serde(default)]
    pub description: Option<String>,
    /// Linear or nonlinear.
    pub kind: Spanned<ProblemKindDecl>,
    /// The models the problem couples; their states and inputs are stacked in this order.
    pub models: Spanned<Vec<Spanned<String>>>,
    /// Sample time in seconds.
    pub dt: SValue,
    /// Horizon length N (number of intervals).
    pub horizon: Spanned<i64>,
    /// Discretisation of continuous models.
    #[serde(default)]
    pub integrator: Option<Spanned<IntegratorDecl>>,
    /// Online parameters of the problem itself (references, predicted deck heave, binaries, …).
    #[serde(default)]
    pub online: OrderedMap<Option<VariableDecl>>,
    /// Least-squares cost terms.
    #[serde(default)]
    pub cost: CostDecl,
    /// Constraints beyond the models' own bounds.
    #[serde(default)]
    pub constraints: ConstraintsDecl,
    /// Solver options.
    #[serde(default)]
    pub solver: SolverDecl,
}

/// Stage and terminal least-squares cost terms.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostDecl {
    /// Terms summed over stages 0..N-1.
    #[serde(default)]
    pub stage: Vec<CostTermDecl>,
    /// Terms on the terminal state at stage N.
    #[serde(default)]
    pub terminal: Vec<CostTermDecl>,
}

/// `(r - ref)ᵀ W (r - ref)` for a residual `r` (scalar or vector).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostTermDecl {
    /// Name, for documentation and diagnostics.
    #[serde(default)]
    pub name: Option<Spanned<String>>,
    /// The residual: an expression or a list of expressions.
    pub residual: SValue,
    /// The reference (same size as the residual); zero when absent.
    #[serde(default)]
    pub reference: Option<SValue>,
    /// The weight: scalar (times identity), vector (diagonal) or matrix.
    pub weight: SValue,
}

/// Constraints of a problem.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsDecl {
    /// Extra bounds on states and inputs, by name.
    #[serde(default)]
    pub bounds: OrderedMap<BoundDecl>,
    /// `lower <= expr <= upper` at every stage 0..N-1.
    #[serde(default)]
    pub path: Vec<PathConstraintDecl>,
    /// `lower <= expr <= upper` at stage N on the terminal state.
    #[serde(default)]
    pub terminal: Vec<PathConstraintDecl>,
    /// Big-M region constraints (Eq. 10–11 of the paper).
    #[serde(default)]
    pub regions: Vec<RegionDecl>,
    /// Altitude-dependent touchdown-velocity constraint (Section III.D).
    #[serde(default)]
    pub touchdown: Option<Spanned<TouchdownDecl>>,
}

/// Extra bounds on one state or input.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundDecl {
    /// Lower bound.
    #[serde(default)]
    pub lower: Option<SValue>,
    /// Upper bound.
    #[serde(default)]
    pub upper: Option<SValue>,
    /// Makes the bound soft (states only).
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// `lower <= expr <= upper`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathConstraintDecl {
    /// Name, for documentation and diagnostics.
    #[serde(default)]
    pub name: Option<Spanned<String>>,
    /// The constrained expression.
    pub expr: SValue,
    /// Lower bound.
    #[serde(default)]
    pub lower: Option<SValue>,
    /// Upper bound.
    #[serde(default)]
    pub upper: Option<SValue>,
    /// Makes the constraint soft.
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// Slack penalties of a soft constraint: `l1·s + l2·s²` with `s >= 0`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoftDecl {
    /// Weight of the slack's L1 penalty.
    #[serde(default)]
    pub l1: Option<SValue>,
    /// Weight of the slack's L2 penalty.
    #[serde(default)]
    pub l2: Option<SValue>,
}

/// A big-M region: `A·c >= k - M·b`, with `c` the region coordinates and `b` online binaries.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionDecl {
    /// Name, for documentation and diagnostics.
    #[serde(default)]
    pub name: Option<Spanned<String>>,
    /// The coordinates `c` (for the paper: relative distance d and height above deck Δh).
    pub coordinates: SValue,
    /// The matrix A (rows = number of binaries, columns = number of coordinates).
    #[serde(rename = "A")]
    pub a: SValue,
    /// The vector k.
    pub k: SValue,
    /// The big-M constant.
    #[serde(rename = "M")]
    pub big_m: SValue,
    /// The online parameters that hold the binaries, one per row of A.
    pub binaries: Spanned<Vec<Spanned<String>>>,
    /// At most this many binaries may be 1 at one stage (Eq. 11: 1).
    #[serde(default)]
    pub max_active: Option<Spanned<i64>>,
    /// Makes the region rows soft.
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// `w_rel >= w_min` and `w_rel >= k1·Δh - w_min_land` (Section III.D).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TouchdownDecl {
    /// The height above the deck Δh.
    pub height: SValue,
    /// The vertical velocity relative to the deck w_rel.
    pub velocity: SValue,
    /// The lowest vertical velocity anywhere (w_min, negative).
    pub w_min: SValue,
    /// The slope k₁ of the altitude-dependent limit (1/s, negative).
    pub k1: SValue,
    /// The sink rate allowed at the deck (w_min,land, positive).
    pub w_min_land: SValue,
    /// Makes the touchdown rows soft.
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// Solver options.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverDecl {
    /// Cap on SQP (nonlinear) or interior-point (linear) iterations.
    #[serde(default)]
    pub max_iterations: Option<Spanned<i64>>,
    /// Cap on the iterations of the QP subproblem solver (nonlinear problems).
    #[serde(default)]
    pub qp_max_iterations: Option<Spanned<i64>>,
    /// Convergence tolerance.
    #[serde(default)]
    pub tolerance: Option<SValue>,
    /// Warm start from the previous, shifted solution.
    #[serde(default)]
    pub warm_start: Option<bool>,
    /// Condensing choice.
    #[serde(default)]
    pub condensing: Option<CondensingDecl>,
    /// Levenberg–Marquardt regularisation added to the Gauss–Newton Hessian.
    #[serde(default)]
    pub levenberg_marquardt: Option<SValue>,
    /// The QP method (linear problems).
    #[serde(default)]
    pub method: Option<serde_saphyr::Spanned<MethodDecl>>,
}
