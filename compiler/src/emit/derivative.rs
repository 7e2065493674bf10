//! Derivative code found at generation time: the value of a set of expressions and their
//! partial derivatives at given structural non-zeros, as flat `f64` statements with shared
//! subexpressions.
//!
//! The expressions are put on a [`Tape`]: a graph in which every distinct subexpression is one
//! node (hash-consed), so `cos(ψ)` appearing in three rows is computed once. Partial
//! derivatives are taken on the tape by the chain rule, node by node, as new nodes of the same
//! tape: a derivative reuses the nodes of the value (`tan` differentiates to `1 + tan²` from
//! the `tan` already computed, `sin` to the `cos` of the same argument, which the emitted code
//! then takes from one `sin_cos`). Products with a constant zero or one are folded as the
//! nodes are made, so the derivative code of a linear row is a constant.
//!
//! The values are computed by the same operations, in the same order, as the expressions'
//! printed form ([`super::rust_expr`]), so they equal the generated `dynamics` in `f64` to the
//! last bit; the derivatives are checked against num-dual over the same expressions
//! (`compiler/tests/derivative_code.rs`) and, in every generated crate, against finite
//! differences of the integrator.

use std::collections::HashMap;
use std::fmt::Write;

use super::rust_expr::{ARGS_F64, f64_literal, rust_expr};
use crate::expr::ast::BinOp;
use crate::expr::eval::{Power, eval_const, power_of};
use crate::expr::functions::Func;
use crate::ir::Expr;

/// The index of a node on a [`Tape`].
pub type Id = usize;

/// A variable a derivative is taken with respect to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Var {
    /// State `i`.
    State(usize),
    /// Input `i`.
    Input(usize),
}

/// One operation of the tape. Constants carry their bits so that nodes hash.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Node {
    /// A literal.
    Literal(u64),
    /// A subexpression of compile-time parameters only: printed as written, with its value.
    Constant {
        code: String,
        value: u64,
    },
    State(usize),
    Input(usize),
    Online(usize),
    Neg(Id),
    Add(Id, Id),
    Sub(Id, Id),
    Mul(Id, Id),
    Div(Id, Id),
    PowI(Id, i32),
    PowF(Id, u64),
    PowD(Id, Id),
    Call(Func, Vec<Id>),
    /// `signum(a)`: the derivative of `abs`.
    Signum(Id),
    /// `if b < a { then } else { other }` (`less`), or `if b > a` (not `less`): the derivative
    /// of `min` and `max`, following the branch the value took.
    Select {
        a: Id,
        b: Id,
        less: bool,
        then: Id,
        other: Id,
    },
}

/// Expressions and their derivatives as a graph of shared operations.
#[derive(Debug, Default)]
pub struct Tape {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    derivatives: HashMap<(Id, Var), Id>,
}

impl Tape {
    /// An empty tape.
    pub fn new() -> Tape {
        Tape::default()
    }

    /// The node of `node`, added if new.
    fn node(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = self.nodes.len();
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// The literal `v`.
    fn literal(&mut self, v: f64) -> Id {
        self.node(Node::Literal(v.to_bits()))
    }

    /// Whether node `id` is the literal zero.
    fn is_zero(&self, id: Id) -> bool {
        self.nodes[id] == Node::Literal(0.0f64.to_bits())
    }

    /// Whether node `id` is the literal one.
    fn is_one(&self, id: Id) -> bool {
        self.nodes[id] == Node::Literal(1.0f64.to_bits())
    }

    /// Puts expression `e` on the tape; returns its node.
    pub fn expr(&mut self, e: &Expr) -> Id {
        if e.is_constant() {
            return match e {
                Expr::Const(c) => self.literal(*c),
                _ => self.node(Node::Constant {
                    code: rust_expr(e, ARGS_F64),
                    value: eval_const(e).to_bits(),
                }),
            };
        }
        match e {
            Expr::Const(_) | Expr::Param { .. } => unreachable!("constants handled above"),
            Expr::State(i) => self.node(Node::State(*i)),
            Expr::Input(i) => self.node(Node::Input(*i)),
            Expr::Online(i) => self.node(Node::Online(*i)),
            Expr::Neg(a) => {
                let a = self.expr(a);
                self.node(Node::Neg(a))
            }
            Expr::Binary(BinOp::Pow, a, b) => {
                let base = self.expr(a);
                match power_of(b) {
                    Power::Int(n) => self.node(Node::PowI(base, n)),
                    Power::Float(f) => self.node(Node::PowF(base, f.to_bits())),
                    Power::General => {
                        let b = self.expr(b);
                        self.node(Node::PowD(base, b))
                    }
                }
            }
            Expr::Binary(op, a, b) => {
                let (a, b) = (self.expr(a), self.expr(b));
                self.node(match op {
                    BinOp::Add => Node::Add(a, b),
                    BinOp::Sub => Node::Sub(a, b),
                    BinOp::Mul => Node::Mul(a, b),
                    BinOp::Div => Node::Div(a, b),
                    BinOp::Pow => unreachable!("handled above"),
                })
            }
            Expr::Call(f, args) => {
                let args = args.iter().map(|a| self.expr(a)).collect();
                self.node(Node::Call(*f, args))
            }
        }
    }

    /// `a + b`, zeros folded.
    fn add(&mut self, a: Id, b: Id) -> Id {
        if self.is_zero(a) {
            b
        } else if self.is_zero(b) {
            a
        } else {
            self.node(Node::Add(a, b))
        }
    }

    /// `a − b`, zeros folded.
    fn sub(&mut self, a: Id, b: Id) -> Id {
        if self.is_zero(b) {
            a
        } else if self.is_zero(a) {
            self.neg(b)
        } else {
            self.node(Node::Sub(a, b))
        }
    }

    /// `−a`, zero and double negation folded.
    fn neg(&mut self, a: Id) -> Id {
        match self.nodes[a] {
            _ if self.is_zero(a) => a,
            Node::Literal(c) => self.literal(-f64::from_bits(c)),
            Node::Neg(inner) => inner,
            _ => self.node(Node::Neg(a)),
        }
    }

    /// `a · b`, zeros and ones folded.
    fn mul(&mut self, a: Id, b: Id) -> Id {
        if self.is_zero(a) || self.is_zero(b) {
            self.literal(0.0)
        } else if self.is_one(a) {
            b
        } else if self.is_one(b) {
            a
        } else if self.nodes[a] == Node::Literal((-1.0f64).to_bits()) {
            self.neg(b)
        } else if self.nodes[b] == Node::Literal((-1.0f64).to_bits()) {
            self.neg(a)
        } else {
            self.node(Node::Mul(a, b))
        }
    }

    /// `a / b`, a zero numerator and a unit denominator folded.
    fn div(&mut self, a: Id, b: Id) -> Id {
        if self.is_zero(a) || self.is_one(b) {
            a
        } else {
            self.node(Node::Div(a, b))
        }
    }

    /// `f(a)`.
    fn call(&mut self, f: Func, args: Vec<Id>) -> Id {
        self.node(Node::Call(f, args))
    }

    /// The partial derivative of node `id` with respect to `v`, as a node of the tape.
    pub fn derivative(&mut self, id: Id, v: Var) -> Id {
        if let Some(&d) = self.derivatives.get(&(id, v)) {
            return d;
        }
        let d = self.differentiate(id, v);
        self.derivatives.insert((id, v), d);
        d
    }

    /// The chain rule at node `id`: its local derivative times its arguments' derivatives.
    fn differentiate(&mut self, id: Id, v: Var) -> Id {
        let zero = self.literal(0.0);
        match self.nodes[id].clone() {
            Node::Literal(_) | Node::Constant { .. } | Node::Online(_) => zero,
            Node::State(i) => self.literal(f64::from(u8::from(v == Var::State(i)))),
            Node::Input(i) => self.literal(f64::from(u8::from(v == Var::Input(i)))),
            Node::Neg(a) => {
                let da = self.derivative(a, v);
                self.neg(da)
            }
            Node::Add(a, b) => {
                let (da, db) = (self.derivative(a, v), self.derivative(b, v));
                self.add(da, db)
            }
            Node::Sub(a, b) => {
                let (da, db) = (self.derivative(a, v), self.derivative(b, v));
                self.sub(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (self.derivative(a, v), self.derivative(b, v));
                let (l, r) = (self.mul(da, b), self.mul(a, db));
                self.add(l, r)
            }
            Node::Div(a, b) => {
                // (a / b)' = (a' − (a / b)·b') / b.
                let (da, db) = (self.derivative(a, v), self.derivative(b, v));
                let q = self.mul(id, db);
                let n = self.sub(da, q);
                self.div(n, b)
            }
            Node::PowI(a, n) => self.differentiate_powi(a, n, zero, v),
            Node::PowF(a, f) => self.differentiate_powf(a, f64::from_bits(f), v),
            Node::PowD(a, b) => self.differentiate_powd(id, a, b, v),
            Node::Call(f, args) => self.differentiate_call(id, f, &args, v),
            Node::Signum(_) => zero,
            Node::Select {
                a,
                b,
                less,
                then,
                other,
            } => self.differentiate_select((a, b, less), then, other, v),
        }
    }

    /// (aⁿ)' = n·aⁿ⁻¹·a' for an integer power n (`zero`: the tape's literal 0).
    fn differentiate_powi(&mut self, a: Id, n: i32, zero: Id, v: Var) -> Id {
        let da = self.derivative(a, v);
        let local = match n {
            0 => zero,
            1 => self.literal(1.0),
            2 => {
                let two = self.literal(2.0);
                self.mul(two, a)
            }
            _ => {
                let (c, p) = (self.literal(f64::from(n)), self.node(Node::PowI(a, n - 1)));
                self.mul(c, p)
            }
        };
        self.mul(local, da)
    }

    /// (aᶠ)' = f·aᶠ⁻¹·a' for a constant real power f.
    fn differentiate_powf(&mut self, a: Id, f: f64, v: Var) -> Id {
        let da = self.derivative(a, v);
        let (c, p) = (
            self.literal(f),
            self.node(Node::PowF(a, (f - 1.0).to_bits())),
        );
        let local = self.mul(c, p);
        self.mul(local, da)
    }

    /// (a^b)' = a^b·(b'·ln a + b·a'/a) at node `id` = a^b.
    fn differentiate_powd(&mut self, id: Id, a: Id, b: Id, v: Var) -> Id {
        let (da, db) = (self.derivative(a, v), self.derivative(b, v));
        let ln = self.call(Func::Ln, vec![a]);
        let t1 = self.mul(db, ln);
        let ba = self.mul(b, da);
        let t2 = self.div(ba, a);
        let s = self.add(t1, t2);
        self.mul(id, s)
    }

    /// The derivative of a selection (`then` where b < a, or b > a without `less`, else
    /// `other`): the same selection of the branches' derivatives, or their one derivative if
    /// they agree.
    fn differentiate_select(&mut self, test: (Id, Id, bool), then: Id, other: Id, v: Var) -> Id {
        let (dt, d_o) = (self.derivative(then, v), self.derivative(other, v));
        if dt == d_o {
            return dt;
        }
        let (a, b, less) = test;
        self.node(Node::Select {
            a,
            b,
            less,
            then: dt,
            other: d_o,
        })
    }

    /// The chain rule at a call of `f` (node `id`) with arguments `args`.
    fn differentiate_call(&mut self, id: Id, f: Func, args: &[Id], v: Var) -> Id {
        let a = args[0];
        let da = self.derivative(a, v);
        let one = self.literal(1.0);
        let local = match f {
            Func::Sin => self.call(Func::Cos, vec![a]),
            Func::Cos => {
                let s = self.call(Func::Sin, vec![a]);
                self.neg(s)
            }
            Func::Tan => {
                // 1 + tan², from the tangent already computed.
                let t2 = self.mul(id, id);
                self.add(one, t2)
            }
            Func::Asin | Func::Acos => {
                let a2 = self.mul(a, a);
                let r = self.sub(one, a2);
                let root = self.call(Func::Sqrt, vec![r]);
                let inv = self.div(one, root);
                if f == Func::Asin { inv } else { self.neg(inv) }
            }
            Func::Atan => {
                let a2 = self.mul(a, a);
                let d = self.add(one, a2);
                self.div(one, d)
            }
            Func::Sqrt => {
                let two = self.literal(2.0);
                let d = self.mul(two, id);
                self.div(one, d)
            }
            Func::Exp => id,
            Func::Ln => self.div(one, a),
            Func::Abs => self.node(Node::Signum(a)),
            Func::Atan2 => {
                // atan2(y, x)' = (x·y' − y·x') / (x² + y²).
                let (y, x) = (a, args[1]);
                let dx = self.derivative(x, v);
                let (xdy, ydx) = (self.mul(x, da), self.mul(y, dx));
                let n = self.sub(xdy, ydx);
                let (x2, y2) = (self.mul(x, x), self.mul(y, y));
                let d = self.add(x2, y2);
                return self.div(n, d);
            }
            Func::Min | Func::Max => {
                let db = self.derivative(args[1], v);
                if da == db {
                    return da;
                }
                return self.node(Node::Select {
                    a,
                    b: args[1],
                    less: f == Func::Min,
                    then: db,
                    other: da,
                });
            }
        };
        self.mul(local, da)
    }

    /// The value of every node at `(x, u, p)`, in tape order (children before parents).
    pub fn values(&self, x: &[f64], u: &[f64], p: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let value = match node {
                Node::Literal(c) | Node::Constant { value: c, .. } => f64::from_bits(*c),
                Node::State(i) => x[*i],
                Node::Input(i) => u[*i],
                Node::Online(i) => p[*i],
                Node::Neg(a) => -v[*a],
                Node::Add(a, b) => v[*a] + v[*b],
                Node::Sub(a, b) => v[*a] - v[*b],
                Node::Mul(a, b) => v[*a] * v[*b],
                Node::Div(a, b) => v[*a] / v[*b],
                Node::PowI(a, n) => v[*a].powi(*n),
                Node::PowF(a, f) => v[*a].powf(f64::from_bits(*f)),
                Node::PowD(a, b) => v[*a].powf(v[*b]),
                Node::Call(f, args) => f.apply(v[args[0]], args.get(1).map_or(0.0, |b| v[*b])),
                Node::Signum(a) => v[*a].signum(),
                Node::Select {
                    a,
                    b,
                    less,
                    then,
                    other,
                } => {
                    let took_b = if *less { v[*b] < v[*a] } else { v[*b] > v[*a] };
                    if took_b { v[*then] } else { v[*other] }
                }
            };
            v.push(value);
        }
        v
    }
}

/// Flat `f64` statements that compute the nodes `outputs` name into their targets.
#[derive(Debug, Default)]
pub struct Code {
    /// The `let` statements and assignments, one per line.
    pub body: String,
    /// Whether the statements read the states, the inputs, the online parameters.
    pub reads: (bool, bool, bool),
}

impl Tape {
    /// Statements that assign every `(target, node)` of `outputs` (e.g. `f[3]`, a node): one
    /// `let` per operation the outputs need, in tape order, a sine and a cosine of the same
    /// argument from one `sin_cos`.
    pub fn emit(&self, outputs: &[(String, Id)]) -> Code {
        let needed = self.needed(outputs.iter().map(|(_, id)| *id));
        let mut code = Code::default();
        let mut defined = vec![false; self.nodes.len()];
        for id in (0..self.nodes.len()).filter(|&i| needed[i]) {
            if defined[id] {
                continue;
            }
            match &self.nodes[id] {
                Node::State(_) => code.reads.0 = true,
                Node::Input(_) => code.reads.1 = true,
                Node::Online(_) => code.reads.2 = true,
                _ => {}
            }
            if self.is_leaf(id) {
                continue;
            }
            if let Some((sin, cos)) = self.sin_cos_pair(id, &needed) {
                let arg = self.operand(self.call_arg(id));
                let _ = writeln!(code.body, "    let (v{sin}, v{cos}) = {arg}.sin_cos();");
                defined[sin] = true;
                defined[cos] = true;
                continue;
            }
            let _ = writeln!(code.body, "    let v{id} = {};", self.operation(id));
            defined[id] = true;
        }
        for (target, id) in outputs {
            let _ = writeln!(code.body, "    {target} = {};", self.assigned(*id));
        }
        code
    }

    /// Which nodes the outputs depend on.
    fn needed(&self, outputs: impl Iterator<Item = Id>) -> Vec<bool> {
        let mut needed = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = outputs.collect();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut needed[id], true) {
                continue;
            }
            stack.extend(self.children(id));
        }
        needed
    }

    /// The nodes node `id` reads.
    fn children(&self, id: Id) -> Vec<Id> {
        match &self.nodes[id] {
            Node::Literal(_)
            | Node::Constant { .. }
            | Node::State(_)
            | Node::Input(_)
            | Node::Online(_) => vec![],
            Node::Neg(a) | Node::PowI(a, _) | Node::PowF(a, _) | Node::Signum(a) => vec![*a],
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => {
                vec![*a, *b]
            }
            Node::PowD(a, b) => vec![*a, *b],
            Node::Call(_, args) => args.clone(),
            Node::Select {
                a, b, then, other, ..
            } => vec![*a, *b, *then, *other],
        }
    }

    /// Whether node `id` is printed in place (a constant or a variable), not bound by `let`.
    fn is_leaf(&self, id: Id) -> bool {
        matches!(
            self.nodes[id],
            Node::Literal(_)
                | Node::Constant { .. }
                | Node::State(_)
                | Node::Input(_)
                | Node::Online(_)
        )
    }

    /// The argument of a one-argument call.
    fn call_arg(&self, id: Id) -> Id {
        match &self.nodes[id] {
            Node::Call(_, args) => args[0],
            _ => unreachable!("not a call"),
        }
    }

    /// `(sin, cos)` nodes of the same argument, both needed, when `id` is one of them.
    fn sin_cos_pair(&self, id: Id, needed: &[bool]) -> Option<(Id, Id)> {
        let Node::Call(f @ (Func::Sin | Func::Cos), args) = &self.nodes[id] else {
            return None;
        };
        let other = if *f == Func::Sin {
            Func::Cos
        } else {
            Func::Sin
        };
        let &partner = self.index.get(&Node::Call(other, args.clone()))?;
        if !needed[partner] {
            return None;
        }
        Some(if *f == Func::Sin {
            (id, partner)
        } else {
            (partner, id)
        })
    }

    /// How node `id` is read: a variable, a constant, or the name of its `let`.
    fn operand(&self, id: Id) -> String {
        match &self.nodes[id] {
            Node::Literal(c) => {
                let c = f64::from_bits(*c);
                let s = f64_literal(c);
                if c < 0.0 || s.starts_with('-') {
                    format!("({s})")
                } else {
                    s
                }
            }
            Node::Constant { code, .. } => format!("({code})"),
            Node::State(i) => format!("x[{i}]"),
            Node::Input(i) => format!("u[{i}]"),
            Node::Online(i) => format!("p[{i}]"),
            _ => format!("v{id}"),
        }
    }

    /// Node `id` as the whole right-hand side of an assignment (no parentheses around a
    /// constant).
    fn assigned(&self, id: Id) -> String {
        match &self.nodes[id] {
            Node::Literal(c) => f64_literal(f64::from_bits(*c)),
            Node::Constant { code, .. } => code.clone(),
            _ => self.operand(id),
        }
    }

    /// The right-hand side of node `id`'s `let`.
    fn operation(&self, id: Id) -> String {
        let o = |i: &Id| self.operand(*i);
        match &self.nodes[id] {
            Node::Neg(a) => format!("-{}", o(a)),
            Node::Add(a, b) => format!("{} + {}", o(a), o(b)),
            Node::Sub(a, b) => format!("{} - {}", o(a), o(b)),
            Node::Mul(a, b) => format!("{} * {}", o(a), o(b)),
            Node::Div(a, b) => format!("{} / {}", o(a), o(b)),
            Node::PowI(a, n) => format!("{}.powi({n})", o(a)),
            Node::PowF(a, f) => format!("{}.powf({})", o(a), f64_literal(f64::from_bits(*f))),
            Node::PowD(a, b) => format!("{}.powf({})", o(a), o(b)),
            Node::Signum(a) => format!("{}.signum()", o(a)),
            Node::Select {
                a,
                b,
                less,
                then,
                other,
            } => format!(
                "if {} {} {} {{ {} }} else {{ {} }}",
                o(b),
                if *less { "<" } else { ">" },
                o(a),
                o(then),
                o(other)
            ),
            Node::Call(f, args) => {
                let second = args.get(1).map(o).unwrap_or_default();
                f.rust_call(&o(&args[0]), &o(&args[0]), &second)
            }
            _ => unreachable!("leaves are printed in place"),
        }
    }
}

/// The value of `rows` and their partial derivatives at the structural non-zeros `nonzeros`
/// (`(row, column)`, columns numbered the `nx` states, then the inputs): the tape, the value
/// nodes and the derivative nodes, in the order of `nonzeros`.
pub fn jacobian_tape(
    rows: &[&Expr],
    nonzeros: &[(usize, usize)],
    nx: usize,
) -> (Tape, Vec<Id>, Vec<Id>) {
    let mut tape = Tape::new();
    let values: Vec<Id> = rows.iter().map(|e| tape.expr(e)).collect();
    let partials = nonzeros
        .iter()
        .map(|&(i, j)| {
            let v = if j < nx {
                Var::State(j)
            } else {
                Var::Input(j - nx)
            };
            tape.derivative(values[i], v)
        })
        .collect();
    (tape, values, partials)
}

/// Statements that write `rows` into `{value}[i]` and their Jacobian at `nonzeros` into
/// `{jx}[i][j]` (state columns) and `{ju}[i][j − nx]` (input columns), for `targets` =
/// `[value, jx, ju]` (e.g. `["f", "jf.0", "jf.1"]`).
pub fn jacobian_code(
    rows: &[&Expr],
    nonzeros: &[(usize, usize)],
    nx: usize,
    targets: [&str; 3],
) -> Code {
    let [value, jx, ju] = targets;
    let (tape, values, partials) = jacobian_tape(rows, nonzeros, nx);
    let mut outputs: Vec<(String, Id)> = values
        .iter()
        .enumerate()
        .map(|(i, &id)| (format!("{value}[{i}]"), id))
        .collect();
    for (&(i, j), &id) in nonzeros.iter().zip(&partials) {
        let target = if j < nx {
            format!("{jx}[{i}][{j}]")
        } else {
            format!("{ju}[{i}][{}]", j - nx)
        };
        outputs.push((target, id));
    }
    tape.emit(&outputs)
}
