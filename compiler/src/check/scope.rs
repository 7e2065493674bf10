//! Name resolution for model and problem expressions.

use super::lower::suggest;
use super::params::{CONSTANTS, ParamTable};
use crate::diagnostic::{ErrorCode, SpecError};
use crate::ir::Expr;
use crate::source::Span;

/// What kind of variable a name denotes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarKind {
    /// A state.
    State,
    /// An input.
    Input,
    /// An online parameter.
    Online,
}

impl VarKind {
    /// The kind's name for messages.
    pub fn noun(self) -> &'static str {
        match self {
            VarKind::State => "state",
            VarKind::Input => "input",
            VarKind::Online => "online parameter",
        }
    }
}

/// One variable visible in a scope.
#[derive(Clone, Debug)]
pub struct VarEntry {
    /// Its name.
    pub name: String,
    /// The model it belongs to, if any.
    pub model: Option<String>,
    /// State, input or online parameter.
    pub kind: VarKind,
    /// Index within its kind (stacked, in a problem scope).
    pub index: usize,
    /// Where it is declared.
    pub span: Span,
}

/// Which variables an expression may depend on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Allow {
    /// States, inputs, online parameters and parameters.
    Everything,
    /// Online parameters and parameters (bounds, references).
    OnlineOnly,
    /// Parameters only (weights, shapes, options).
    ConstantOnly,
}

/// The names visible to an expression: variables, parameters and constants.
pub struct Scope<'t> {
    /// Variables, in declaration order.
    pub vars: Vec<VarEntry>,
    /// Parameters.
    pub params: &'t ParamTable,
    /// Model names usable as qualifiers.
    pub models: Vec<String>,
}

impl Scope<'_> {
    /// The variable a plain name denotes, if declared.
    pub fn lookup(&self, name: &str) -> Vec<&VarEntry> {
        self.vars.iter().filter(|v| v.name == name).collect()
    }

    /// Resolves `path[index]` at `span`, allowing the variables of `allow`; `what` names the
    /// context for messages ("a bound", "a weight"). A variable (qualified `model.name` or
    /// plain), else a parameter or a built-in constant, else an error that suggests a name.
    pub fn resolve(
        &self,
        path: &[String],
        index: &[usize],
        span: Span,
        allow: Allow,
        what: &str,
    ) -> Result<Expr, SpecError> {
        let entry = match path {
            [model, name] => Some(self.qualified(model, name, span)?),
            [name] => self.unqualified(name, span)?,
            _ => None,
        };
        if let Some(v) = entry {
            return Self::variable(v, index, span, allow, what);
        }
        if let [name] = path {
            if let Some(r) = self.params.scalar_ref(name, index, span) {
                return r;
            }
            if let Some((_, c)) = CONSTANTS.iter().find(|(n, _)| n == name) {
                return Ok(Expr::Const(*c));
            }
        }
        Err(self.undefined(path, span))
    }

    /// The variable `model.name`, or an error naming the models or the model's variables.
    fn qualified(&self, model: &str, name: &str, span: Span) -> Result<&VarEntry, SpecError> {
        if !self.models.iter().any(|m| m == model) {
            let e = SpecError::new(
                ErrorCode::UndefinedName,
                span,
                format!("unknown model `{model}` in `{model}.{name}`"),
            )
            .label("not a model of this problem");
            return Err(e.help(if self.models.is_empty() {
                "qualified names `model.name` are available in problems".to_string()
            } else {
                format!("the models here are: {}", self.models.join(", "))
            }));
        }
        let of_model = || {
            self.vars
                .iter()
                .filter(move |v| v.model.as_deref() == Some(model))
        };
        if let Some(v) = of_model().find(|v| v.name == name) {
            return Ok(v);
        }
        let mut e = SpecError::new(
            ErrorCode::UndefinedName,
            span,
            format!("model `{model}` has no variable `{name}`"),
        )
        .label("undefined");
        if let Some(s) = suggest(name, of_model().map(|v| v.name.as_str())) {
            e = e.help(format!("did you mean `{model}.{s}`?"));
        }
        Err(e)
    }

    /// The variable a plain `name` denotes, if any; an error if several models define it.
    fn unqualified(&self, name: &str, span: Span) -> Result<Option<&VarEntry>, SpecError> {
        let found = self.lookup(name);
        if found.len() > 1 {
            let owners: Vec<String> = found
                .iter()
                .map(|v| format!("`{}.{}`", v.model.as_deref().unwrap_or("problem"), v.name))
                .collect();
            return Err(SpecError::new(
                ErrorCode::AmbiguousName,
                span,
                format!("`{name}` is ambiguous: several models of this problem define it"),
            )
            .label("ambiguous")
            .help(format!("qualify it: {}", owners.join(" or "))));
        }
        Ok(found.into_iter().next())
    }

    /// The expression of variable `v`, if it is not indexed and `allow` lets the context
    /// (`what`) depend on it.
    fn variable(
        v: &VarEntry,
        index: &[usize],
        span: Span,
        allow: Allow,
        what: &str,
    ) -> Result<Expr, SpecError> {
        if !index.is_empty() {
            return Err(SpecError::new(
                ErrorCode::Shape,
                span,
                format!(
                    "{} `{}` is a scalar and cannot be indexed",
                    v.kind.noun(),
                    v.name
                ),
            )
            .label("scalar")
            .help(format!("write `{}`", v.name)));
        }
        let denied = match allow {
            Allow::Everything => false,
            Allow::OnlineOnly => v.kind != VarKind::Online,
            Allow::ConstantOnly => true,
        };
        if denied {
            let may = if allow == Allow::OnlineOnly {
                "parameters and online parameters"
            } else {
                "parameters only"
            };
            return Err(SpecError::new(
                ErrorCode::WrongKind,
                span,
                format!(
                    "{what} may depend on {may}, not on the {} `{}`",
                    v.kind.noun(),
                    v.name
                ),
            )
            .label(format!("a {}", v.kind.noun()))
            .help("move the expression into a path constraint or cost term, or use a parameter"));
        }
        Ok(match v.kind {
            VarKind::State => Expr::State(v.index),
            VarKind::Input => Expr::Input(v.index),
            VarKind::Online => Expr::Online(v.index),
        })
    }

    /// The error for a name that is nothing in scope, with the closest name as a suggestion.
    fn undefined(&self, path: &[String], span: Span) -> SpecError {
        let full = path.join(".");
        let candidates = self
            .vars
            .iter()
            .map(|v| v.name.as_str())
            .chain(self.params.list.iter().map(|p| p.name.as_str()))
            .chain(CONSTANTS.iter().map(|c| c.0));
        let e = SpecError::new(
            ErrorCode::UndefinedName,
            span,
            format!("undefined name `{full}`"),
        )
        .label("not defined");
        match suggest(&full, candidates) {
            Some(s) => e.help(format!("did you mean `{s}`?")),
            None => e.help(
                "names must be parameters, or states, inputs or online parameters of the models in scope",
            ),
        }
    }
}
