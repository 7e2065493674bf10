//! Evaluating the spec's compile-time parameters, in dependency order, with cycle detection.

use std::collections::BTreeMap;

use super::Checker;
use super::lower::{lower, suggest};
use crate::diagnostic::{ErrorCode, SpecError};
use crate::expr::eval::eval_const;
use crate::ir::{Expr, ParamValue, Parameter};
use crate::source::Span;
use crate::syntax::{OrderedMap, ParameterDecl, SValue, Value, span_of};

/// Built-in constants usable in every expression.
pub const CONSTANTS: [(&str, f64); 1] = [("pi", std::f64::consts::PI)];

/// The longest chain of parameters defined in terms of each other.
const MAX_CHAIN: usize = 256;

/// The evaluated parameters, by name.
#[derive(Debug, Default)]
pub struct ParamTable {
    /// Parameters in file order.
    pub list: Vec<Parameter>,
    /// Name → position in `list`.
    pub index: BTreeMap<String, usize>,
    /// Name → span of the name in the file.
    pub spans: BTreeMap<String, Span>,
}

impl ParamTable {
    /// The parameter of a name.
    pub fn get(&self, name: &str) -> Option<&Parameter> {
        self.index.get(name).map(|&i| &self.list[i])
    }

    /// Resolves a reference `name[index]` to a scalar parameter expression.
    pub fn scalar_ref(
        &self,
        name: &str,
        index: &[usize],
        span: Span,
    ) -> Option<Result<Expr, SpecError>> {
        let p = self.get(name)?;
        Some(scalar_of(name, &p.value, index, span))
    }
}

/// The scalar `value[index]` of the parameter `name`, or an error naming the shape.
fn scalar_of(
    name: &str,
    value: &ParamValue,
    index: &[usize],
    span: Span,
) -> Result<Expr, SpecError> {
    let v = match (value, index) {
        (ParamValue::Scalar(v), []) => Some(*v),
        (ParamValue::Vector(v), [i]) => v.get(*i).copied(),
        (ParamValue::Matrix(m), [i, j]) => m.get(*i).and_then(|r| r.get(*j)).copied(),
        _ => {
            let (how, example) = match value {
                ParamValue::Scalar(_) => ("a scalar; use it without an index", name.to_string()),
                ParamValue::Vector(_) => {
                    ("a vector; index it with one index", format!("{name}[0]"))
                }
                ParamValue::Matrix(_) => (
                    "a matrix; index it with two indices",
                    format!("{name}[0, 1]"),
                ),
            };
            return Err(SpecError::new(
                ErrorCode::Shape,
                span,
                format!("parameter `{name}` is {}", value.describe()),
            )
            .label(format!("`{name}` is {how}"))
            .help(format!("write for example `{example}`")));
        }
    };
    match v {
        Some(value) => Ok(Expr::Param {
            name: name.to_string(),
            index: index.to_vec(),
            value,
        }),
        None => Err(SpecError::new(
            ErrorCode::Shape,
            span,
            format!(
                "index {index:?} is out of range for parameter `{name}`, which is {}",
                value.describe()
            ),
        )
        .label("index out of range")
        .help("indices count from 0")),
    }
}

enum Slot {
    Todo,
    Busy,
    Done(ParamValue),
    Failed,
}

struct ParamEval<'d> {
    checker: &'d Checker<'d>,
    decls: &'d OrderedMap<ParameterDecl>,
    by_name: BTreeMap<&'d str, usize>,
    slots: Vec<Slot>,
    stack: Vec<usize>,
}

/// Evaluates every parameter of the spec; errors go to the checker's diagnostics.
pub fn evaluate<'d>(checker: &mut Checker<'d>, decls: &'d OrderedMap<ParameterDecl>) -> ParamTable {
    let mut table = ParamTable::default();
    let mut by_name = BTreeMap::new();
    let mut upper: BTreeMap<String, &str> = BTreeMap::new();
    for (i, (name, span, _)) in decls.iter().enumerate() {
        if let Some(e) = checker.reserved_name(name, span) {
            checker.diags.push(e);
        } else if let Some(prev) = upper.insert(name.to_uppercase(), name) {
            checker.diags.push(
                SpecError::new(ErrorCode::DuplicateName, span, format!("parameter `{name}` differs from `{prev}` only in case"))
                    .label("same name up to case")
                    .help("parameters become upper-case Rust constants; give them names that differ in more than case"),
            );
        }
        by_name.insert(name, i);
        table.spans.insert(name.to_string(), span);
    }
    let mut errors = Vec::new();
    let values: Vec<Option<ParamValue>> = {
        let mut ev = ParamEval {
            checker,
            decls,
            by_name,
            slots: (0..decls.len()).map(|_| Slot::Todo).collect(),
            stack: Vec::new(),
        };
        for i in 0..decls.len() {
            if let Err(e) = ev.get(i) {
                errors.push(e);
            }
        }
        ev.slots
            .into_iter()
            .map(|s| if let Slot::Done(v) = s { Some(v) } else { None })
            .collect()
    };
    for e in errors.into_iter().filter(|e| !e.message.is_empty()) {
        checker.diags.push(e);
    }
    for ((name, _, decl), v) in decls.iter().zip(values) {
        if let Some(value) = v {
            table.index.insert(name.to_string(), table.list.len());
            table.list.push(Parameter {
                name: name.to_string(),
                value,
                unit: decl.unit.clone(),
                description: decl.description.clone(),
            });
        }
    }
    table
}

impl ParamEval<'_> {
    fn get(&mut self, i: usize) -> Result<ParamValue, SpecError> {
        match &self.slots[i] {
            Slot::Done(v) => return Ok(v.clone()),
            Slot::Failed => {
                // Already reported where it failed: an empty message is dropped by `evaluate`.
                return Err(SpecError::new(ErrorCode::Range, Span::default(), ""));
            }
            Slot::Busy | Slot::Todo => {}
        }
        self.slots[i] = Slot::Busy;
        self.stack.push(i);
        let (_, _, decl) = self
            .decls
            .0
            .get(i)
            .map(|(k, v)| (k, span_of(k), v))
            .expect("index in range");
        let r = if self.stack.len() > MAX_CHAIN {
            Err(SpecError::new(
                ErrorCode::TooDeep,
                span_of(&decl.value),
                format!("parameters are defined in terms of each other more than {MAX_CHAIN} deep"),
            )
            .help("define some of them by value"))
        } else {
            self.value(&decl.value)
        };
        self.stack.pop();
        match r {
            Ok(v) => {
                self.slots[i] = Slot::Done(v.clone());
                Ok(v)
            }
            Err(e) => {
                self.slots[i] = Slot::Failed;
                Err(e)
            }
        }
    }

    fn value(&mut self, v: &SValue) -> Result<ParamValue, SpecError> {
        match &v.value {
            Value::Number(x) => Ok(ParamValue::Scalar(self.checker.finite(*x, span_of(v))?)),
            Value::Text(_) => {
                // A bare name of a vector or matrix parameter copies it.
                if let Value::Text(t) = &v.value
                    && let Some(&j) = self.by_name.get(t.trim())
                {
                    let span = self.checker.text_span(v);
                    self.check_cycle(j, span)?;
                    return self.get(j);
                }
                Ok(ParamValue::Scalar(self.scalar(v)?))
            }
            Value::List(items) => {
                if items.iter().all(|x| !matches!(x.value, Value::List(_))) {
                    let mut out = Vec::with_capacity(items.len());
                    for x in items {
                        out.push(self.scalar(x)?);
                    }
                    if out.is_empty() {
                        return Err(SpecError::new(ErrorCode::Shape, span_of(v), "empty list")
                            .help("a vector needs at least one element"));
                    }
                    return Ok(ParamValue::Vector(out));
                }
                let mut rows = Vec::with_capacity(items.len());
                for r in items {
                    let Value::List(cells) = &r.value else {
                        return Err(SpecError::new(
                            ErrorCode::Shape,
                            span_of(r),
                            "a matrix row must be a list",
                        )
                        .label(format!("{} where a row was expected", r.value.describe()))
                        .help("write a matrix as a list of rows: [[1, 0], [0, 1]]"));
                    };
                    let mut row = Vec::with_capacity(cells.len());
                    for c in cells {
                        row.push(self.scalar(c)?);
                    }
                    rows.push((row, span_of(r)));
                }
                let cols = rows[0].0.len();
                for (row, span) in &rows {
                    if row.len() != cols {
                        return Err(SpecError::new(
                            ErrorCode::Shape,
                            *span,
                            format!(
                                "matrix rows have different lengths: {} and {cols}",
                                row.len()
                            ),
                        )
                        .label(format!("this row has {} elements", row.len()))
                        .help("every row of a matrix must have the same number of elements"));
                    }
                }
                if cols == 0 {
                    return Err(SpecError::new(ErrorCode::Shape, span_of(v), "empty matrix")
                        .help("a matrix needs at least one element"));
                }
                Ok(ParamValue::Matrix(
                    rows.into_iter().map(|(r, _)| r).collect(),
                ))
            }
        }
    }

    fn check_cycle(&self, j: usize, span: Span) -> Result<(), SpecError> {
        if matches!(self.slots[j], Slot::Busy) {
            let start = self.stack.iter().position(|&k| k == j).unwrap_or(0);
            let mut names: Vec<&str> = self.stack[start..]
                .iter()
                .map(|&k| self.decls.0[k].0.value.as_str())
                .collect();
            names.push(self.decls.0[j].0.value.as_str());
            return Err(SpecError::new(
                ErrorCode::Cycle,
                span,
                format!(
                    "parameter `{}` is defined in terms of itself: {}",
                    names[0],
                    names.join(" → ")
                ),
            )
            .label("this reference closes the cycle")
            .help("define one of these parameters by a value"));
        }
        Ok(())
    }

    fn scalar(&mut self, v: &SValue) -> Result<f64, SpecError> {
        let ast = self.checker.expr_ast(v)?;
        let mut resolve = |path: &[String],
                           index: &[usize],
                           span: Span|
         -> Result<Expr, SpecError> {
            if let [name] = path
                && let Some(&j) = self.by_name.get(name.as_str())
            {
                self.check_cycle(j, span)?;
                let value = self.get(j)?;
                return scalar_of(name, &value, index, span);
            }
            if let [name] = path
                && let Some((_, c)) = CONSTANTS.iter().find(|(n, _)| n == name)
            {
                return Ok(Expr::Const(*c));
            }
            let name = path.join(".");
            let mut e = SpecError::new(
                ErrorCode::UndefinedName,
                span,
                format!("undefined parameter `{name}`"),
            )
            .label("not a parameter");
            e = match suggest(&name, self.by_name.keys().copied().chain(CONSTANTS.iter().map(|c| c.0))) {
                Some(s) => e.help(format!("did you mean `{s}`? Parameters may refer only to other parameters")),
                None => e.help("parameters may refer only to other parameters and `pi`; states, inputs and online parameters are not known at generation time"),
            };
            Err(e)
        };
        let ir = lower(&ast, &mut resolve)?;
        let x = eval_const(&ir);
        self.checker.finite(x, ast.span)
    }
}
