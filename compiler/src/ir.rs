//! The checked, lowered form of a spec: names resolved to indices, parameters evaluated, shapes
//! known. Everything after `check` (differentiation, discretisation, emission) reads only this.

use crate::expr::ast::BinOp;
use crate::expr::functions::Func;
use crate::source::Span;

/// A resolved scalar expression over one problem's (or model's) variables.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A literal.
    Const(f64),
    /// A compile-time parameter (kept by name so emitted code reads like the spec).
    Param {
        /// The parameter's name.
        name: String,
        /// Index into a vector or matrix parameter.
        index: Vec<usize>,
        /// Its value.
        value: f64,
    },
    /// State `i` of the stacked state vector.
    State(usize),
    /// Input `i` of the stacked input vector.
    Input(usize),
    /// Online parameter `i`.
    Online(usize),
    /// Unary minus.
    Neg(Box<Expr>),
    /// A binary operation.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// A built-in function call.
    Call(Func, Vec<Expr>),
}

impl Expr {
    /// Visits every node, parents first.
    pub fn walk(&self, f: &mut impl FnMut(&Expr)) {
        f(self);
        match self {
            Expr::Neg(a) => a.walk(f),
            Expr::Binary(_, a, b) => {
                a.walk(f);
                b.walk(f);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.walk(f)),
            _ => {}
        }
    }

    /// True when the expression depends on no state, input or online parameter.
    pub fn is_constant(&self) -> bool {
        let mut c = true;
        self.walk(&mut |e| {
            if matches!(e, Expr::State(_) | Expr::Input(_) | Expr::Online(_)) {
                c = false;
            }
        });
        c
    }

    /// True when the expression depends on a state or an input.
    pub fn depends_on_decision(&self) -> bool {
        let mut c = false;
        self.walk(&mut |e| {
            if matches!(e, Expr::State(_) | Expr::Input(_)) {
                c = true;
            }
        });
        c
    }

    /// The same expression with state, input and online indices shifted (for stacking models).
    pub fn shifted(&self, dx: usize, du: usize, dp: usize) -> Expr {
        let s = |e: &Expr| e.shifted(dx, du, dp);
        match self {
            Expr::State(i) => Expr::State(i + dx),
            Expr::Input(i) => Expr::Input(i + du),
            Expr::Online(i) => Expr::Online(i + dp),
            Expr::Neg(a) => Expr::Neg(Box::new(s(a))),
            Expr::Binary(op, a, b) => Expr::Binary(*op, Box::new(s(a)), Box::new(s(b))),
            Expr::Call(f, args) => Expr::Call(*f, args.iter().map(s).collect()),
            other => other.clone(),
        }
    }
}

/// An expression together with where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Located {
    /// The resolved expression.
    pub expr: Expr,
    /// Its span in the spec file.
    pub span: Span,
}

/// The value of a compile-time parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A scalar.
    Scalar(f64),
    /// A vector.
    Vector(Vec<f64>),
    /// A matrix, row-major.
    Matrix(Vec<Vec<f64>>),
}

impl ParamValue {
    /// The shape as `(rows, cols)`: scalars are 1×1 and vectors n×1.
    pub fn shape(&self) -> (usize, usize) {
        match self {
            ParamValue::Scalar(_) => (1, 1),
            ParamValue::Vector(v) => (v.len(), 1),
            ParamValue::Matrix(m) => (m.len(), m.first().map_or(0, Vec::len)),
        }
    }

    /// Human-readable shape for messages.
    pub fn describe(&self) -> String {
        match self {
            ParamValue::Scalar(_) => "a scalar".into(),
            ParamValue::Vector(v) => format!("a vector of length {}", v.len()),
            ParamValue::Matrix(m) => {
                format!("a {}×{} matrix", m.len(), m.first().map_or(0, Vec::len))
            }
        }
    }
}

/// A named compile-time constant.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Its name.
    pub name: String,
    /// Its value.
    pub value: ParamValue,
    /// Unit, for documentation.
    pub unit: Option<String>,
    /// Description, for documentation.
    pub description: Option<String>,
}

/// Slack penalties `l1·s + l2·s²` of a soft constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Soft {
    /// L1 weight (>= 0).
    pub l1: f64,
    /// L2 weight (>= 0).
    pub l2: f64,
}

/// A state, input or online parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name within its model or problem.
    pub name: String,
    /// The model it belongs to (`None` for a problem's own online parameters).
    pub model: Option<String>,
    /// Lower bound.
    pub lower: Option<Located>,
    /// Upper bound.
    pub upper: Option<Located>,
    /// Soft bounds (states only).
    pub soft: Option<Soft>,
    /// Default value (online parameters).
    pub default: f64,
    /// Unit, for documentation.
    pub unit: Option<String>,
    /// Description, for documentation.
    pub description: Option<String>,
}

/// Continuous or discrete time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeKind {
    /// `dot(x) = f(x, u, p)`.
    Continuous,
    /// `x⁺ = f(x, u, p)`.
    Discrete,
}

/// A dynamic model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Its name.
    pub name: String,
    /// Description, for documentation.
    pub description: Option<String>,
    /// States in order.
    pub states: Vec<Variable>,
    /// Inputs in order.
    pub inputs: Vec<Variable>,
    /// Online parameters in order.
    pub online: Vec<Variable>,
    /// Continuous or discrete.
    pub time: TimeKind,
    /// One right-hand side per state, over the model's own indices.
    pub dynamics: Vec<Located>,
}

/// Linear (QP) or nonlinear (NLP).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProblemKind {
    /// A QP.
    Linear,
    /// An NLP.
    Nonlinear,
}

/// How the problem is discretised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// RK4 with substeps.
    Rk4 {
        /// Substeps per interval.
        substeps: usize,
    },
    /// Exact zero-order hold (linear problems).
    Zoh,
    /// The models are already discrete.
    Discrete,
}

/// A least-squares cost term `(r - ref)ᵀ W (r - ref)`.
#[derive(Clone, Debug, PartialEq)]
pub struct CostTerm {
    /// Name for documentation.
    pub name: String,
    /// Residual components.
    pub residual: Vec<Located>,
    /// Reference components (constant or online).
    pub reference: Vec<Located>,
    /// Symmetric positive semidefinite weight, row-major.
    pub weight: Vec<Vec<f64>>,
}

/// `lower <= expr <= upper`.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// Name for documentation.
    pub name: String,
    /// The constrained expression.
    pub expr: Located,
    /// Lower bound.
    pub lower: Option<Located>,
    /// Upper bound.
    pub upper: Option<Located>,
    /// Slack penalties if soft.
    pub soft: Option<Soft>,
}

/// A big-M region: `A·c >= k - M·b`.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Name for documentation.
    pub name: String,
    /// Coordinates `c`.
    pub coordinates: Vec<Located>,
    /// Matrix A, row-major, one row per binary.
    pub a: Vec<Vec<f64>>,
    /// Vector k.
    pub k: Vec<f64>,
    /// The big-M constant.
    pub big_m: f64,
    /// Online parameter index of each row's binary.
    pub binaries: Vec<usize>,
    /// At most this many binaries may be 1 at a stage.
    pub max_active: Option<usize>,
    /// Slack penalties if soft.
    pub soft: Option<Soft>,
}

/// The touchdown-velocity constraint of Section III.D.
#[derive(Clone, Debug, PartialEq)]
pub struct Touchdown {
    /// Height above the deck Δh.
    pub height: Located,
    /// Vertical velocity relative to the deck.
    pub velocity: Located,
    /// w_min.
    pub w_min: f64,
    /// k₁.
    pub k1: f64,
    /// w_min,land.
    pub w_min_land: f64,
    /// Slack penalties if soft.
    pub soft: Option<Soft>,
}

/// How the interior-point method solves its Newton systems.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Condensing {
    /// The condensed normal matrix in the inputs, by a dense Cholesky.
    Full,
    /// A Riccati recursion over the stages.
    None,
}

/// The condensing the spec asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CondensingRequest {
    /// `full`.
    Full,
    /// `none`.
    None,
    /// Whichever the cost model ([`crate::method::condensing`]) estimates cheaper.
    Auto,
}

/// The QP method the spec asks for (linear problems).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodRequest {
    /// The primal-dual interior-point method.
    Ipm,
    /// The dual active-set method.
    ActiveSet,
    /// Whichever the cost model ([`crate::method`]) estimates cheaper.
    Auto,
}

/// Solver options with defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverOptions {
    /// Iteration cap of the outer method.
    pub max_iterations: usize,
    /// Iteration cap of the QP subproblem solver.
    pub qp_max_iterations: usize,
    /// Convergence tolerance.
    pub tolerance: f64,
    /// Warm start from the previous solution.
    pub warm_start: bool,
    /// The condensing asked for (resolved by [`crate::method::condensing`]).
    pub condensing: CondensingRequest,
    /// Levenberg–Marquardt term.
    pub levenberg_marquardt: f64,
    /// Slack weights the hard rows on states get when a QP is infeasible with them.
    pub relax_state_rows: Option<Soft>,
    /// The QP method asked for.
    pub method: MethodRequest,
}

/// An optimal control problem over stacked models.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Its name.
    pub name: String,
    /// Description, for documentation.
    pub description: Option<String>,
    /// Linear or nonlinear.
    pub kind: ProblemKind,
    /// Model names in stacking order.
    pub models: Vec<String>,
    /// Sample time (s).
    pub dt: f64,
    /// Horizon N.
    pub horizon: usize,
    /// Discretisation.
    pub integrator: Integrator,
    /// Continuous or discrete.
    pub time: TimeKind,
    /// Stacked states (bounds merged with the problem's extra bounds).
    pub states: Vec<Variable>,
    /// Stacked inputs.
    pub inputs: Vec<Variable>,
    /// Models' online parameters, then the problem's own.
    pub online: Vec<Variable>,
    /// One right-hand side per stacked state.
    pub dynamics: Vec<Located>,
    /// Stage cost terms.
    pub stage_cost: Vec<CostTerm>,
    /// Terminal cost terms.
    pub terminal_cost: Vec<CostTerm>,
    /// Path constraints.
    pub path: Vec<Constraint>,
    /// Terminal constraints.
    pub terminal: Vec<Constraint>,
    /// Big-M regions.
    pub regions: Vec<Region>,
    /// Touchdown-velocity constraint.
    pub touchdown: Option<Touchdown>,
    /// Solver options.
    pub solver: SolverOptions,
}

/// Counts of constraint rows per stage, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ConstraintCounts {
    /// States with at least one bound.
    pub state_bounds: usize,
    /// Inputs with at least one bound.
    pub input_bounds: usize,
    /// Path constraints.
    pub path: usize,
    /// Terminal constraints.
    pub terminal: usize,
    /// Big-M region rows.
    pub region_rows: usize,
    /// Touchdown rows (0 or 2).
    pub touchdown_rows: usize,
    /// Soft constraints of any kind.
    pub soft: usize,
}

impl Problem {
    /// Number of states.
    pub fn nx(&self) -> usize {
        self.states.len()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.inputs.len()
    }

    /// Number of online parameters.
    pub fn np(&self) -> usize {
        self.online.len()
    }

    /// Constraint counts by kind.
    pub fn constraint_counts(&self) -> ConstraintCounts {
        let bounded = |v: &&Variable| v.lower.is_some() || v.upper.is_some();
        let soft_bounds = self
            .states
            .iter()
            .filter(|v| bounded(v) && v.soft.is_some())
            .count();
        ConstraintCounts {
            state_bounds: self.states.iter().filter(bounded).count(),
            input_bounds: self.inputs.iter().filter(bounded).count(),
            path: self.path.len(),
            terminal: self.terminal.len(),
            region_rows: self.regions.iter().map(|r| r.k.len()).sum(),
            touchdown_rows: if self.touchdown.is_some() { 2 } else { 0 },
            soft: soft_bounds
                + self
                    .path
                    .iter()
                    .chain(&self.terminal)
                    .filter(|c| c.soft.is_some())
                    .count()
                + self
                    .regions
                    .iter()
                    .filter(|r| r.soft.is_some())
                    .map(|r| r.k.len())
                    .sum::<usize>()
                + self
                    .touchdown
                    .as_ref()
                    .filter(|t| t.soft.is_some())
                    .map_or(0, |_| 2),
        }
    }
}

/// A checked spec.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// The spec's name (also the generated crate's name).
    pub name: String,
    /// Description, for documentation.
    pub description: Option<String>,
    /// Compile-time parameters in file order.
    pub parameters: Vec<Parameter>,
    /// Models in file order.
    pub models: Vec<Model>,
    /// Problems in file order.
    pub problems: Vec<Problem>,
}
