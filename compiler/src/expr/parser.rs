//! A hand-written lexer and recursive-descent parser for spec expressions.
//!
//! Precedence, lowest first: `+ -`, `* /`, unary `-`, `^` (right-associative), calls and atoms.
//! Nesting deeper than [`MAX_DEPTH`] is an error, never a stack overflow.

use super::ast::{BinOp, Expr, ExprKind};
use crate::diagnostic::{ErrorCode, SpecError};
use crate::source::Span;

/// The deepest nesting of sub-expressions the parser accepts.
pub const MAX_DEPTH: usize = 64;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    span: Span,
}

fn lex(text: &str, base: usize) -> Result<Vec<Token>, SpecError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if c.is_ascii_digit() || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let mut j = i + 1;
                if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                    j += 1;
                }
                if j < bytes.len() && bytes[j].is_ascii_digit() {
                    i = j;
                    while i < bytes.len() && bytes[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let s = &text[start..i];
            let span = Span::new(base + start, base + i);
            let v: f64 = s.parse().map_err(|_| {
                SpecError::new(
                    ErrorCode::ExprSyntax,
                    span,
                    format!("`{s}` is not a number"),
                )
                .label("malformed number")
                .help("write numbers as 12, 0.5, 1e-3 or 2.5E+2")
            })?;
            out.push(Token {
                tok: Tok::Num(v),
                span,
            });
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push(Token {
                tok: Tok::Ident(text[start..i].to_string()),
                span: Span::new(base + start, base + i),
            });
        } else if b"+-*/^(),.[]".contains(&c) {
            i += 1;
            out.push(Token {
                tok: Tok::Op(c as char),
                span: Span::new(base + start, base + i),
            });
        } else {
            let ch = text[start..].chars().next().unwrap_or('?');
            let span = Span::new(base + start, base + start + ch.len_utf8());
            return Err(SpecError::new(ErrorCode::ExprSyntax, span, format!("unexpected character `{ch}` in expression"))
                .label("not part of the expression language")
                .help("expressions use numbers, names, + - * / ^, parentheses and built-in functions; names are ASCII letters, digits and `_`"));
        }
    }
    out.push(Token {
        tok: Tok::End,
        span: Span::new(base + text.len(), base + text.len()),
    });
    Ok(out)
}

struct Parser {
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    whole: Span,
}

/// Parses `text`, which starts at byte `base` of the spec file.
pub fn parse_expr(text: &str, base: usize) -> Result<Expr, SpecError> {
    let toks = lex(text, base)?;
    let whole = Span::new(base, base + text.len());
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        whole,
    };
    if matches!(p.peek().tok, Tok::End) {
        return Err(
            SpecError::new(ErrorCode::ExprSyntax, whole, "empty expression")
                .label("expected an expression")
                .help("write a number or an expression such as `k_w * w_cmd - w`"),
        );
    }
    let e = p.additive()?;
    let t = p.peek().clone();
    if t.tok != Tok::End {
        return Err(p.unexpected(&t, "an operator or the end of the expression"));
    }
    Ok(e)
}

impl Parser {
    fn peek(&self) -> &Token {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    fn eat(&mut self, c: char) -> bool {
        if self.peek().tok == Tok::Op(c) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: char) -> Result<Token, SpecError> {
        let t = self.peek().clone();
        if t.tok == Tok::Op(c) {
            Ok(self.bump())
        } else {
            Err(self.unexpected(&t, &format!("`{c}`")))
        }
    }

    fn unexpected(&self, t: &Token, wanted: &str) -> SpecError {
        let found = match &t.tok {
            Tok::Num(_) => "a number".to_string(),
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Op(c) => format!("`{c}`"),
            Tok::End => "the end of the expression".to_string(),
        };
        let span = if t.tok == Tok::End {
            Span::new(
                t.span.start.saturating_sub(1).max(self.whole.start),
                t.span.end,
            )
        } else {
            t.span
        };
        SpecError::new(
            ErrorCode::ExprSyntax,
            span,
            format!("expected {wanted}, found {found}"),
        )
        .label(format!("expected {wanted}"))
        .help("expressions use numbers, names, + - * / ^, parentheses and calls such as sin(x)")
    }

    fn enter(&mut self, span: Span) -> Result<(), SpecError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(SpecError::new(
                ErrorCode::TooDeep,
                span,
                format!("expression nested deeper than {MAX_DEPTH} levels"),
            )
            .label("too deep from here on")
            .help("split the expression into parameters or simplify it"));
        }
        Ok(())
    }

    fn additive(&mut self) -> Result<Expr, SpecError> {
        let mut lhs = self.multiplicative()?;
        loop {
            let op = match self.peek().tok {
                Tok::Op('+') => BinOp::Add,
                Tok::Op('-') => BinOp::Sub,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.multiplicative()?;
            let span = lhs.span.join(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
    }

    fn multiplicative(&mut self) -> Result<Expr, SpecError> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().tok {
                Tok::Op('*') => BinOp::Mul,
                Tok::Op('/') => BinOp::Div,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.unary()?;
            let span = lhs.span.join(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
    }

    fn unary(&mut self) -> Result<Expr, SpecError> {
        let t = self.peek().clone();
        self.enter(t.span)?;
        let r = match t.tok {
            Tok::Op('-') => {
                self.bump();
                let e = self.unary()?;
                let span = t.span.join(e.span);
                Ok(Expr {
                    kind: ExprKind::Neg(Box::new(e)),
                    span,
                })
            }
            Tok::Op('+') => {
                self.bump();
                self.unary()
            }
            _ => self.power(),
        };
        self.depth -= 1;
        r
    }

    fn power(&mut self) -> Result<Expr, SpecError> {
        let base = self.primary()?;
        if self.eat('^') {
            let exp = self.unary()?;
            let span = base.span.join(exp.span);
            return Ok(Expr {
                kind: ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(exp)),
                span,
            });
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Expr, SpecError> {
        let t = self.bump();
        match t.tok {
            Tok::Num(v) => Ok(Expr {
                kind: ExprKind::Number(v),
                span: t.span,
            }),
            // Depth is counted in `unary`, which every nested operand passes through.
            Tok::Op('(') => {
                let e = self.additive()?;
                self.expect(')')?;
                Ok(e)
            }
            Tok::Ident(name) => {
                if self.eat('(') {
                    let mut args = Vec::new();
                    if !self.eat(')') {
                        loop {
                            args.push(self.additive()?);
                            if self.eat(')') {
                                break;
                            }
                            self.expect(',')?;
                        }
                    }
                    let end = self.toks[self.pos.saturating_sub(1)].span;
                    return Ok(Expr {
                        kind: ExprKind::Call {
                            func: name,
                            func_span: t.span,
                            args,
                        },
                        span: t.span.join(end),
                    });
                }
                let mut path = vec![name];
                let mut span = t.span;
                if self.eat('.') {
                    let n = self.bump();
                    match n.tok {
                        Tok::Ident(s) => {
                            path.push(s);
                            span = span.join(n.span);
                        }
                        _ => return Err(self.unexpected(&n, "a name after `.`")),
                    }
                }
                let mut index = Vec::new();
                if self.eat('[') {
                    loop {
                        let n = self.bump();
                        match n.tok {
                            Tok::Num(v) if v >= 0.0 && v.fract() == 0.0 && v < 1e9 => {
                                index.push(v as usize)
                            }
                            _ => {
                                return Err(SpecError::new(
                                    ErrorCode::ExprSyntax,
                                    n.span,
                                    "an index must be a non-negative whole number",
                                )
                                .label("expected an index such as 0 or 1")
                                .help("index vectors as v[i] and matrices as A[i, j], counting from 0"));
                            }
                        }
                        if self.eat(']') {
                            break;
                        }
                        self.expect(',')?;
                    }
                    span = span.join(self.toks[self.pos - 1].span);
                }
                Ok(Expr {
                    kind: ExprKind::Name { path, index },
                    span,
                })
            }
            _ => Err(self.unexpected(&t, "a number, a name or `(`")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn show(e: &Expr) -> String {
        match &e.kind {
            ExprKind::Number(v) => format!("{v}"),
            ExprKind::Name { path, index } => {
                let mut s = path.join(".");
                if !index.is_empty() {
                    s += &format!("{index:?}");
                }
                s
            }
            ExprKind::Neg(a) => format!("(-{})", show(a)),
            ExprKind::Binary(op, a, b) => format!("({} {} {})", show(a), op.symbol(), show(b)),
            ExprKind::Call { func, args, .. } => {
                format!(
                    "{func}({})",
                    args.iter().map(show).collect::<Vec<_>>().join(", ")
                )
            }
        }
    }

    #[test]
    fn precedence_and_associativity() {
        let e = parse_expr("-x^2 + 3*y/2 - 2^3^2", 0).unwrap();
        assert_eq!(show(&e), "(((-(x ^ 2)) + ((3 * y) / 2)) - (2 ^ (3 ^ 2)))");
        let e = parse_expr("atan2(drone.y, D[0, 1]) * 1e-3", 0).unwrap();
        assert_eq!(show(&e), "(atan2(drone.y, D[0, 1]) * 0.001)");
    }

    #[test]
    fn spans_point_into_the_file() {
        let e = parse_expr("a + bb", 10).unwrap();
        assert_eq!(e.span, Span::new(10, 16));
        let err = parse_expr("a + * b", 10).unwrap_err();
        assert_eq!(err.span, Some(Span::new(14, 15)));
    }

    #[test]
    fn deep_nesting_is_an_error_not_an_overflow() {
        let text = format!("{}x{}", "(".repeat(10_000), ")".repeat(10_000));
        let err = parse_expr(&text, 0).unwrap_err();
        assert_eq!(err.code, ErrorCode::TooDeep);
        let text = "-".repeat(100_000) + "x";
        assert_eq!(parse_expr(&text, 0).unwrap_err().code, ErrorCode::TooDeep);
        let ok = format!(
            "{}x{}",
            "(".repeat(MAX_DEPTH / 2),
            ")".repeat(MAX_DEPTH / 2)
        );
        assert!(parse_expr(&ok, 0).is_ok());
    }

    #[test]
    fn syntax_errors() {
        for bad in [
            "", "a +", "(a", "f(a,", "a b", "3..4", "x[1.5]", "a $ b", "x.1",
        ] {
            assert!(parse_expr(bad, 0).is_err(), "{bad:?} should not parse");
        }
    }
}
