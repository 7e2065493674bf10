//! Lowering expression syntax trees to resolved IR expressions.

use crate::diagnostic::{ErrorCode, SpecError};
use crate::expr::ast::{self, BinOp, ExprKind};
use crate::expr::eval::eval_const;
use crate::expr::functions::Func;
use crate::ir::Expr;
use crate::source::Span;

/// Resolves a (possibly qualified, possibly indexed) name to an IR expression.
pub type Resolve<'a> = dyn FnMut(&[String], &[usize], Span) -> Result<Expr, SpecError> + 'a;

/// Lowers `e`, resolving every name with `resolve`; checks functions, arities and literals.
pub fn lower(e: &ast::Expr, resolve: &mut Resolve<'_>) -> Result<Expr, SpecError> {
    Ok(match &e.kind {
        ExprKind::Number(v) => {
            if !v.is_finite() {
                return Err(SpecError::new(
                    ErrorCode::NonFinite,
                    e.span,
                    "this number is not finite",
                )
                .label("overflows to infinity")
                .help("write a finite number"));
            }
            Expr::Const(*v)
        }
        ExprKind::Name { path, index } => resolve(path, index, e.span)?,
        ExprKind::Neg(a) => Expr::Neg(Box::new(lower(a, resolve)?)),
        ExprKind::Binary(op, a, b) => {
            let (a, b) = (lower(a, resolve)?, lower(b, resolve)?);
            finite_parts(*op, &a, &b, e.span)?;
            Expr::Binary(*op, Box::new(a), Box::new(b))
        }
        ExprKind::Call {
            func,
            func_span,
            args,
        } => {
            let Some(f) = Func::lookup(func) else {
                return Err(SpecError::new(
                    ErrorCode::UnknownFunction,
                    *func_span,
                    format!("unknown function `{func}`"),
                )
                .label("not a built-in function")
                .help(format!("the functions are: {}", Func::all_names())));
            };
            if args.len() != f.arity() {
                return Err(SpecError::new(
                    ErrorCode::Arity,
                    e.span,
                    format!(
                        "`{func}` takes {} argument{}, found {}",
                        f.arity(),
                        if f.arity() == 1 { "" } else { "s" },
                        args.len()
                    ),
                )
                .label("wrong number of arguments")
                .help(if f.arity() == 1 {
                    format!("write `{func}(x)`")
                } else {
                    format!("write `{func}(a, b)`")
                }));
            }
            let mut out = Vec::with_capacity(args.len());
            for a in args {
                out.push(lower(a, resolve)?);
            }
            Expr::Call(f, out)
        }
    })
}

/// In an expression that depends on variables, no operand that is a constant may be infinite
/// or NaN and no divisor a constant zero (`v / 0`, `x * (1 / 0)`): the expression would be
/// non-finite wherever it is evaluated. (An expression that is constant as a whole is checked
/// where its value is used.)
fn finite_parts(op: BinOp, a: &Expr, b: &Expr, span: Span) -> Result<(), SpecError> {
    if a.is_constant() && b.is_constant() {
        return Ok(());
    }
    if op == BinOp::Div && b.is_constant() && eval_const(b) == 0.0 {
        return Err(
            SpecError::new(ErrorCode::NonFinite, span, "division by a constant zero")
                .label("the divisor is 0")
                .help("write a divisor that is not zero"),
        );
    }
    for part in [a, b] {
        let v = if part.is_constant() {
            eval_const(part)
        } else {
            0.0
        };
        if !v.is_finite() {
            return Err(SpecError::new(
                ErrorCode::NonFinite,
                span,
                format!("a constant part of this expression is not finite ({v})"),
            )
            .label("not finite")
            .help("write finite constants"));
        }
    }
    Ok(())
}

/// Levenshtein distance, for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The closest candidate to `name`, if one is close enough to be a likely typo.
pub fn suggest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= (name.len().max(c.len()) / 3).max(1))
        .min()
        .map(|(_, c)| c)
}
