//! The spec file as written: one struct per YAML mapping, unknown keys rejected.
//!
//! These types only mirror the YAML; meaning is given to them by `check`, which resolves names,
//! evaluates parameters and checks shapes. See `docs/spec-format.md` for the format.
//!
//! They also derive the JSON Schema of the format (`mpcgen schema`, `docs/spec.schema.json`):
//! doc comments become the descriptions editors show. `Spanned<T>` is serde-saphyr's, so a
//! spanned field names its schema with `#[schemars(with = "T")]`. After changing these types,
//! run `cargo run -p mpcgen -- schema > docs/spec.schema.json`.

use schemars::JsonSchema;
use serde::Deserialize;
use serde_saphyr::Spanned;

use super::value::{OrderedMap, Value};

/// A spanned YAML value (number, expression or list).
pub type SValue = Spanned<Value>;

/// The whole spec file.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpecDecl {
    /// Name of the spec; the generated crate is named after it.
    #[schemars(with = "String")]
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
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParameterDecl {
    /// The value: a number, an expression, a list (vector) or a list of lists (matrix).
    #[schemars(with = "Value")]
    pub value: SValue,
    /// Physical unit, for documentation.
    #[serde(default)]
    pub unit: Option<String>,
    /// What the parameter is, for documentation.
    #[serde(default)]
    pub description: Option<String>,
}

/// A state, input or online parameter of a model or problem.
#[derive(Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VariableDecl {
    /// Lower bound (an expression of parameters and online parameters).
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub lower: Option<SValue>,
    /// Upper bound.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub upper: Option<SValue>,
    /// Makes the bounds soft (states only).
    #[serde(default)]
    pub soft: Option<SoftDecl>,
    /// Value used when the caller gives none (online parameters only).
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub default: Option<SValue>,
    /// Physical unit, for documentation.
    #[serde(default)]
    pub unit: Option<String>,
    /// What the variable is, for documentation.
    #[serde(default)]
    pub description: Option<String>,
}

/// A dynamic model.
#[derive(Debug, Deserialize, JsonSchema)]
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
    #[schemars(with = "DynamicsDecl")]
    pub dynamics: Spanned<DynamicsDecl>,
}

/// The dynamics of a model: continuous (`dot(x) = f`) or discrete (`next(x) = f`).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum DynamicsDecl {
    /// `dot(state) = expression` for every state.
    Continuous(#[schemars(with = "OrderedMap<Value>")] OrderedMap<SValue>),
    /// `next(state) = expression` for every state.
    Discrete(#[schemars(with = "OrderedMap<Value>")] OrderedMap<SValue>),
}

/// Whether a problem is a linear (QP) or a nonlinear (NLP) problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProblemKindDecl {
    /// Affine dynamics and constraints, quadratic cost: a QP.
    Linear,
    /// General nonlinear dynamics and constraints.
    Nonlinear,
}

/// How continuous-time dynamics are discretised.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum IntegratorDecl {
    /// Classical Runge–Kutta of order 4 with a number of substeps per sample.
    Rk4 {
        /// Substeps per sample interval (>= 1).
        #[schemars(with = "i64")]
        substeps: Spanned<i64>,
    },
    /// Exact zero-order-hold discretisation (linear problems only).
    Zoh,
}

/// How the interior-point method solves its Newton systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CondensingDecl {
    /// The condensed normal matrix in the inputs, factorised by a dense Cholesky.
    Full,
    /// A Riccati recursion over the stages.
    None,
    /// Whichever the cost model estimates cheaper, from the sizes (the default).
    Auto,
}

/// The QP method of a linear problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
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
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProblemDecl {
    /// What the problem is, for documentation.
    #[serde(default)]
    pub description: Option<String>,
    /// Linear or nonlinear.
    #[schemars(with = "ProblemKindDecl")]
    pub kind: Spanned<ProblemKindDecl>,
    /// The models the problem couples; their states and inputs are stacked in this order.
    #[schemars(with = "Vec<String>")]
    pub models: Spanned<Vec<Spanned<String>>>,
    /// Sample time in seconds.
    #[schemars(with = "Value")]
    pub dt: SValue,
    /// Horizon length N (number of intervals).
    #[schemars(with = "i64")]
    pub horizon: Spanned<i64>,
    /// Discretisation of continuous models.
    #[serde(default)]
    #[schemars(with = "Option<IntegratorDecl>")]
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
#[derive(Debug, Default, Deserialize, JsonSchema)]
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
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CostTermDecl {
    /// Name, for documentation and diagnostics.
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub name: Option<Spanned<String>>,
    /// The residual: an expression or a list of expressions.
    #[schemars(with = "Value")]
    pub residual: SValue,
    /// The reference (same size as the residual); zero when absent.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub reference: Option<SValue>,
    /// The weight: scalar (times identity), vector (diagonal) or matrix.
    #[schemars(with = "Value")]
    pub weight: SValue,
}

/// Constraints of a problem.
#[derive(Debug, Default, Deserialize, JsonSchema)]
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
    #[schemars(with = "Option<TouchdownDecl>")]
    pub touchdown: Option<Spanned<TouchdownDecl>>,
}

/// Extra bounds on one state or input.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoundDecl {
    /// Lower bound.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub lower: Option<SValue>,
    /// Upper bound.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub upper: Option<SValue>,
    /// Makes the bound soft (states only).
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// `lower <= expr <= upper`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PathConstraintDecl {
    /// Name, for documentation and diagnostics.
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub name: Option<Spanned<String>>,
    /// The constrained expression.
    #[schemars(with = "Value")]
    pub expr: SValue,
    /// Lower bound.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub lower: Option<SValue>,
    /// Upper bound.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub upper: Option<SValue>,
    /// Makes the constraint soft.
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// Slack penalties of a soft constraint: `l1·s + l2·s²` with `s >= 0`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SoftDecl {
    /// Weight of the slack's L1 penalty.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub l1: Option<SValue>,
    /// Weight of the slack's L2 penalty.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub l2: Option<SValue>,
}

/// A big-M region: `A·c >= k - M·b`, with `c` the region coordinates and `b` online binaries.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RegionDecl {
    /// Name, for documentation and diagnostics.
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub name: Option<Spanned<String>>,
    /// The coordinates `c` (for the paper: relative distance d and height above deck Δh).
    #[schemars(with = "Value")]
    pub coordinates: SValue,
    /// The matrix A (rows = number of binaries, columns = number of coordinates).
    #[serde(rename = "A")]
    #[schemars(with = "Value")]
    pub a: SValue,
    /// The vector k.
    #[schemars(with = "Value")]
    pub k: SValue,
    /// The big-M constant.
    #[serde(rename = "M")]
    #[schemars(with = "Value")]
    pub big_m: SValue,
    /// The online parameters that hold the binaries, one per row of A.
    #[schemars(with = "Vec<String>")]
    pub binaries: Spanned<Vec<Spanned<String>>>,
    /// At most this many binaries may be 1 at one stage (Eq. 11: 1).
    #[serde(default)]
    #[schemars(with = "Option<i64>")]
    pub max_active: Option<Spanned<i64>>,
    /// Makes the region rows soft.
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// `w_rel >= w_min` and `w_rel >= k1·Δh - w_min_land` (Section III.D).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TouchdownDecl {
    /// The height above the deck Δh.
    #[schemars(with = "Value")]
    pub height: SValue,
    /// The vertical velocity relative to the deck w_rel.
    #[schemars(with = "Value")]
    pub velocity: SValue,
    /// The lowest vertical velocity anywhere (w_min, negative).
    #[schemars(with = "Value")]
    pub w_min: SValue,
    /// The slope k₁ of the altitude-dependent limit (1/s, negative).
    #[schemars(with = "Value")]
    pub k1: SValue,
    /// The sink rate allowed at the deck (w_min,land, positive).
    #[schemars(with = "Value")]
    pub w_min_land: SValue,
    /// Makes the touchdown rows soft.
    #[serde(default)]
    pub soft: Option<SoftDecl>,
}

/// Solver options.
#[derive(Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverDecl {
    /// Cap on SQP (nonlinear) or interior-point (linear) iterations.
    #[serde(default)]
    #[schemars(with = "Option<i64>")]
    pub max_iterations: Option<Spanned<i64>>,
    /// Cap on the iterations of the QP subproblem solver (nonlinear problems).
    #[serde(default)]
    #[schemars(with = "Option<i64>")]
    pub qp_max_iterations: Option<Spanned<i64>>,
    /// Convergence tolerance.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub tolerance: Option<SValue>,
    /// Warm start from the previous, shifted solution.
    #[serde(default)]
    pub warm_start: Option<bool>,
    /// How the interior-point method solves its Newton systems: `full`, `none` or `auto`
    /// (the default).
    #[serde(default)]
    pub condensing: Option<CondensingDecl>,
    /// Levenberg–Marquardt regularisation added to the Gauss–Newton Hessian.
    #[serde(default)]
    #[schemars(with = "Option<Value>")]
    pub levenberg_marquardt: Option<SValue>,
    /// When the hard rows on states cannot all hold: solve again with them soft, at these
    /// slack weights.
    #[serde(default)]
    #[schemars(with = "Option<SoftDecl>")]
    pub relax_state_rows: Option<Spanned<SoftDecl>>,
    /// The QP method (linear problems).
    #[serde(default)]
    #[schemars(with = "Option<MethodDecl>")]
    pub method: Option<serde_saphyr::Spanned<MethodDecl>>,
}
