//! Evaluation of resolved expressions over any number type of num-dual (and plain `f64`).
//!
//! The compiler uses it with `f64` to evaluate parameters and with dual numbers to get exact
//! derivatives of the dynamics, costs and constraints; emitted code mirrors it operation by
//! operation (see `emit::rust_expr`).

use num_dual::{Dual64, DualNum};

use super::ast::BinOp;
use crate::ir::Expr;

/// Values of a problem's variables at one point.
#[derive(Clone, Copy, Debug)]
pub struct Point<'a, D> {
    /// States.
    pub x: &'a [D],
    /// Inputs.
    pub u: &'a [D],
    /// Online parameters.
    pub p: &'a [D],
}

/// Evaluates `e` at `at`. Indices out of range of `at` evaluate to zero.
pub fn eval<D: DualNum<Primitive = f64> + Copy>(e: &Expr, at: Point<'_, D>) -> D {
    let zero = D::from(0.0);
    match e {
        Expr::Const(c) => D::from(*c),
        Expr::Param { value, .. } => D::from(*value),
        Expr::State(i) => at.x.get(*i).copied().unwrap_or(zero),
        Expr::Input(i) => at.u.get(*i).copied().unwrap_or(zero),
        Expr::Online(i) => at.p.get(*i).copied().unwrap_or(zero),
        Expr::Neg(a) => -eval(a, at),
        Expr::Binary(op, a, b) => {
            let x = eval(a, at);
            match op {
                BinOp::Add => x + eval(b, at),
                BinOp::Sub => x - eval(b, at),
                BinOp::Mul => x * eval(b, at),
                BinOp::Div => x / eval(b, at),
                BinOp::Pow => match power_of(b) {
                    Power::Int(n) => x.powi(n),
                    Power::Float(f) => x.powf(f),
                    Power::General => x.powd(eval(b, at)),
                },
            }
        }
        Expr::Call(f, args) => {
            let a = eval(&args[0], at);
            let b = if f.arity() == 2 {
                eval(&args[1], at)
            } else {
                zero
            };
            f.apply(a, b)
        }
    }
}

/// How an exponent is applied: `powi` for constant integers, `powf` for other constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Power {
    /// A constant integer exponent.
    Int(i32),
    /// A constant non-integer exponent.
    Float(f64),
    /// An exponent that depends on variables.
    General,
}

/// Classifies the exponent expression `b` of `a ^ b`.
pub fn power_of(b: &Expr) -> Power {
    if b.is_constant() {
        let v = eval::<f64>(
            b,
            Point {
                x: &[],
                u: &[],
                p: &[],
            },
        );
        if v.fract() == 0.0 && v.abs() <= 64.0 {
            Power::Int(v as i32)
        } else {
            Power::Float(v)
        }
    } else {
        Power::General
    }
}

/// Evaluates an expression that depends on parameters only.
pub fn eval_const(e: &Expr) -> f64 {
    eval::<f64>(
        e,
        Point {
            x: &[],
            u: &[],
            p: &[],
        },
    )
}

/// Which block of variables a derivative is taken with respect to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrt {
    /// A state.
    State(usize),
    /// An input.
    Input(usize),
    /// An online parameter.
    Online(usize),
}

/// The value of `e` at `at` and its exact derivative with respect to `wrt` (forward mode).
pub fn derivative(e: &Expr, at: Point<'_, f64>, wrt: Wrt) -> (f64, f64) {
    let lift = |v: &[f64], which: Option<usize>| -> Vec<Dual64> {
        v.iter()
            .enumerate()
            .map(|(i, &a)| Dual64::new(a, if Some(i) == which { 1.0 } else { 0.0 }))
            .collect()
    };
    let (sx, su, sp) = match wrt {
        Wrt::State(i) => (Some(i), None, None),
        Wrt::Input(i) => (None, Some(i), None),
        Wrt::Online(i) => (None, None, Some(i)),
    };
    let (x, u, p) = (lift(at.x, sx), lift(at.u, su), lift(at.p, sp));
    let r = eval(
        e,
        Point {
            x: &x,
            u: &u,
            p: &p,
        },
    );
    (r.re, r.eps)
}

/// The Jacobian row of `e` with respect to all states followed by all inputs.
pub fn gradient_xu(e: &Expr, at: Point<'_, f64>) -> Vec<f64> {
    let mut g = Vec::with_capacity(at.x.len() + at.u.len());
    for i in 0..at.x.len() {
        g.push(derivative(e, at, Wrt::State(i)).1);
    }
    for i in 0..at.u.len() {
        g.push(derivative(e, at, Wrt::Input(i)).1);
    }
    g
}
