//! Printing IR expressions as Rust code generic over the number type `D`.
//!
//! The printed code mirrors `expr::eval::eval` operation by operation, so emitted functions and the
//! compiler's own evaluation agree to the last bit for `f64`.

use crate::expr::ast::BinOp;
use crate::expr::eval::{Power, power_of};
use crate::ir::Expr;

/// Names used for the variable arrays in emitted functions.
#[derive(Clone, Copy, Debug)]
pub struct ArgNames {
    /// The state array.
    pub x: &'static str,
    /// The input array.
    pub u: &'static str,
    /// The online parameter array.
    pub p: &'static str,
    /// Generic over `D` (constants wrapped in `D::from`) or plain `f64`.
    pub generic: bool,
}

/// The default argument names `x`, `u`, `p`, generic over `D`.
pub const ARGS: ArgNames = ArgNames {
    x: "x",
    u: "u",
    p: "p",
    generic: true,
};

/// The argument names `x`, `u`, `p` for plain `f64` code.
pub const ARGS_F64: ArgNames = ArgNames {
    x: "x",
    u: "u",
    p: "p",
    generic: false,
};

/// Precedence levels of printed Rust expressions.
const ADD: u8 = 1;
const MUL: u8 = 2;
const NEG: u8 = 3;
const ATOM: u8 = 4;

/// A Rust `f64` literal for `v` (always with a decimal point or exponent).
pub fn f64_literal(v: f64) -> String {
    if v == std::f64::consts::PI {
        return "core::f64::consts::PI".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            "f64::INFINITY".into()
        } else {
            "f64::NEG_INFINITY".into()
        };
    }
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// The Rust name of a parameter constant (`k_phi` → `K_PHI`).
pub fn const_name(name: &str) -> String {
    name.to_uppercase()
}

/// Prints `e` as a Rust expression of type `D`.
pub fn rust_expr(e: &Expr, args: ArgNames) -> String {
    print(e, args).0
}

fn paren(s: (String, u8), min: u8) -> String {
    if s.1 < min { format!("({})", s.0) } else { s.0 }
}

fn constant_d(s: String, a: ArgNames) -> (String, u8) {
    if a.generic {
        (format!("D::from({s})"), ATOM)
    } else if s.starts_with('-') {
        (format!("({s}_f64)"), ATOM)
    } else if s.starts_with(|c: char| c.is_ascii_digit()) {
        (format!("{s}_f64"), ATOM)
    } else {
        (s, ATOM)
    }
}

fn print(e: &Expr, a: ArgNames) -> (String, u8) {
    // Constant subtrees are computed in f64 and lifted once, not carried through dual arithmetic.
    if a.generic && e.is_constant() && !matches!(e, Expr::Const(_) | Expr::Param { .. }) {
        return (
            format!(
                "D::from({})",
                print(
                    e,
                    ArgNames {
                        generic: false,
                        ..a
                    }
                )
                .0
            ),
            ATOM,
        );
    }
    match e {
        Expr::Const(c) => constant_d(f64_literal(*c), a),
        Expr::Param { name, index, .. } => {
            let idx: String = index.iter().map(|i| format!("[{i}]")).collect();
            constant_d(format!("crate::params::{}{idx}", const_name(name)), a)
        }
        Expr::State(i) => (format!("{}[{i}]", a.x), ATOM),
        Expr::Input(i) => (format!("{}[{i}]", a.u), ATOM),
        Expr::Online(i) => (format!("{}[{i}]", a.p), ATOM),
        Expr::Neg(x) => (format!("-{}", paren(print(x, a), NEG)), NEG),
        Expr::Binary(BinOp::Pow, b, x) => {
            let base = paren(print(b, a), ATOM);
            let s = match power_of(x) {
                Power::Int(n) => format!("{base}.powi({n})"),
                Power::Float(f) => format!("{base}.powf({})", f64_literal(f)),
                Power::General => format!("{base}.powd({})", print(x, a).0),
            };
            (s, ATOM)
        }
        Expr::Binary(op, l, r) => {
            let (prec, sym) = match op {
                BinOp::Add => (ADD, "+"),
                BinOp::Sub => (ADD, "-"),
                BinOp::Mul => (MUL, "*"),
                BinOp::Div => (MUL, "/"),
                BinOp::Pow => unreachable!("handled above"),
            };
            let lhs = paren(print(l, a), prec);
            // Constants on the right use D's arithmetic with f64 directly.
            let rhs = match &**r {
                Expr::Const(c) if *c >= 0.0 && a.generic => f64_literal(*c),
                other if a.generic && other.is_constant() => paren(
                    print(
                        other,
                        ArgNames {
                            generic: false,
                            ..a
                        },
                    ),
                    prec + 1,
                ),
                other => paren(print(other, a), prec + 1),
            };
            (format!("{lhs} {sym} {rhs}"), prec)
        }
        Expr::Call(f, args) => {
            let x = paren(print(&args[0], a), ATOM);
            let first = print(&args[0], a).0;
            let second = args.get(1).map(|b| print(b, a).0).unwrap_or_default();
            (f.rust_call(&x, &first, &second), ATOM)
        }
    }
}

/// Which of the variable arrays an expression reads.
#[derive(Clone, Copy, Debug, Default)]
pub struct Uses {
    /// Reads states.
    pub x: bool,
    /// Reads inputs.
    pub u: bool,
    /// Reads online parameters.
    pub p: bool,
}

impl Uses {
    /// What `exprs` read together.
    pub fn of<'a>(exprs: impl IntoIterator<Item = &'a Expr>) -> Uses {
        let mut u = Uses::default();
        for e in exprs {
            e.walk(&mut |n| match n {
                Expr::State(_) => u.x = true,
                Expr::Input(_) => u.u = true,
                Expr::Online(_) => u.p = true,
                _ => {}
            });
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimal_parentheses() {
        let x = |i| Box::new(Expr::State(i));
        let e = Expr::Binary(
            BinOp::Sub,
            x(0),
            Box::new(Expr::Binary(BinOp::Sub, x(1), x(2))),
        );
        assert_eq!(rust_expr(&e, ARGS), "x[0] - (x[1] - x[2])");
        let e = Expr::Binary(
            BinOp::Mul,
            Box::new(Expr::Binary(BinOp::Add, x(0), x(1))),
            Box::new(Expr::Const(2.0)),
        );
        assert_eq!(rust_expr(&e, ARGS), "(x[0] + x[1]) * 2.0");
        let e = Expr::Neg(Box::new(Expr::Binary(
            BinOp::Pow,
            x(0),
            Box::new(Expr::Const(2.0)),
        )));
        assert_eq!(rust_expr(&e, ARGS), "-x[0].powi(2)");
    }
}
