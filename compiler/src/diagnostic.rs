//! Located spec errors, rendered with miette.
//!
//! Every error the compiler reports about a spec names the file, line and column, carries a label on
//! the offending text and, where it can, says what would be valid.

use crate::source::{SourceFile, Span};
use std::fmt;

/// A stable code for each kind of spec error, printed as `mpcgen::<code>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorCode {
    /// The file could not be read.
    Io,
    /// The file is not valid UTF-8.
    Encoding,
    /// The file holds no YAML document.
    Empty,
    /// YAML syntax error, unknown key, wrong type or missing key.
    Yaml,
    /// Syntax error inside an expression.
    ExprSyntax,
    /// An expression nests deeper than the stated limit.
    TooDeep,
    /// A name that is defined nowhere in scope.
    UndefinedName,
    /// A name defined twice in one scope.
    DuplicateName,
    /// A plain name that several models of a problem define.
    AmbiguousName,
    /// A function the expression language does not have.
    UnknownFunction,
    /// A function called with the wrong number of arguments.
    Arity,
    /// Matrix or vector sizes that do not fit together.
    Shape,
    /// A value outside its valid range (N < 1, dt <= 0, negative weight, …).
    Range,
    /// A lower bound above its upper bound.
    BoundOrder,
    /// A number that is infinite or NaN.
    NonFinite,
    /// A weight matrix that is not symmetric positive semidefinite.
    NotPsd,
    /// A problem declared linear whose expressions are not affine in its states and inputs.
    NotLinear,
    /// Parameters whose definitions refer to each other in a cycle.
    Cycle,
    /// A name used where a different kind of thing is required.
    WrongKind,
    /// Dynamics that miss a state, define a non-state, or mix kinds.
    Dynamics,
    /// The output folder holds files mpcgen did not write.
    Output,
}

impl ErrorCode {
    /// The code's name as printed in diagnostics.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::Io => "io",
            ErrorCode::Encoding => "encoding",
            ErrorCode::Empty => "empty",
            ErrorCode::Yaml => "yaml",
            ErrorCode::ExprSyntax => "expr_syntax",
            ErrorCode::TooDeep => "too_deep",
            ErrorCode::UndefinedName => "undefined_name",
            ErrorCode::DuplicateName => "duplicate_name",
            ErrorCode::AmbiguousName => "ambiguous_name",
            ErrorCode::UnknownFunction => "unknown_function",
            ErrorCode::Arity => "arity",
            ErrorCode::Shape => "shape",
            ErrorCode::Range => "range",
            ErrorCode::BoundOrder => "bound_order",
            ErrorCode::NonFinite => "non_finite",
            ErrorCode::NotPsd => "not_psd",
            ErrorCode::NotLinear => "not_linear",
            ErrorCode::Cycle => "cycle",
            ErrorCode::WrongKind => "wrong_kind",
            ErrorCode::Dynamics => "dynamics",
            ErrorCode::Output => "output",
        }
    }
}

/// One error about a spec file, with its location.
#[derive(Clone, Debug)]
pub struct SpecError {
    /// What kind of error this is.
    pub code: ErrorCode,
    /// One-sentence description of what is wrong.
    pub message: String,
    /// Where in the file it is wrong (`None` only for errors about the file as a whole).
    pub span: Option<Span>,
    /// Text of the label under the offending source.
    pub label: String,
    /// What would be valid instead.
    pub help: Option<String>,
    /// The file the error is about.
    pub source: Option<SourceFile>,
}

impl SpecError {
    /// A new error of `code` at `span` with a one-line `message`.
    pub fn new(code: ErrorCode, span: Span, message: impl Into<String>) -> Self {
        SpecError {
            code,
            message: message.into(),
            span: Some(span),
            label: String::from("here"),
            help: None,
            source: None,
        }
    }

    /// An error about the file as a whole, without a location inside it.
    pub fn whole_file(code: ErrorCode, message: impl Into<String>) -> Self {
        SpecError {
            code,
            message: message.into(),
            span: None,
            label: String::new(),
            help: None,
            source: None,
        }
    }

    /// Sets the label shown under the offending text.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// Sets the help line that says what would be valid.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Attaches the file the error is about.
    pub fn in_file(mut self, source: &SourceFile) -> Self {
        self.source = Some(source.clone());
        self
    }

    /// The 1-based line and column of the error, when it has a location.
    pub fn line_col(&self) -> Option<(usize, usize)> {
        match (&self.source, self.span) {
            (Some(src), Some(span)) => Some(src.line_col(span.start)),
            _ => None,
        }
    }

    /// The one-line form `file:line:col: error[mpcgen::code]: message`, as the fixtures expect.
    pub fn short(&self) -> String {
        let file = self
            .source
            .as_ref()
            .map_or("<unknown>", |s| s.name.as_str());
        match self.line_col() {
            Some((l, c)) => format!(
                "{file}:{l}:{c}: error[mpcgen::{}]: {}",
                self.code.as_str(),
                self.message
            ),
            None => format!(
                "{file}: error[mpcgen::{}]: {}",
                self.code.as_str(),
                self.message
            ),
        }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for SpecError {}

impl miette::Diagnostic for SpecError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(format!("mpcgen::{}", self.code.as_str())))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let span = self.span?;
        Some(Box::new(std::iter::once(
            miette::LabeledSpan::new_with_span(Some(self.label.clone()), span),
        )))
    }
}

impl miette::SourceCode for SourceFile {
    fn read_span<'a>(
        &'a self,
        span: &miette::SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'a> + 'a>, miette::MietteError> {
        let inner = self
            .text
            .read_span(span, context_lines_before, context_lines_after)?;
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            *inner.span(),
            inner.line(),
            inner.column(),
            inner.line_count(),
        )))
    }
}

/// All errors found in one spec, in source order.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics {
    /// The errors, first found first.
    pub errors: Vec<SpecError>,
}

impl Diagnostics {
    /// True when no error was recorded.
    pub fn is_empty(&self) -> bool {
        self.errors.is_empty()
    }

    /// Records an error.
    pub fn push(&mut self, e: SpecError) {
        self.errors.push(e);
    }

    /// Attaches `source` to every error that has none yet and sorts errors by position.
    pub fn finish(mut self, source: &SourceFile) -> Self {
        for e in &mut self.errors {
            if e.source.is_none() {
                e.source = Some(source.clone());
            }
        }
        self.errors.sort_by_key(|e| e.span.map_or(0, |s| s.start));
        self.errors
            .dedup_by(|a, b| a.span == b.span && a.message == b.message);
        self
    }
}

impl From<SpecError> for Diagnostics {
    fn from(e: SpecError) -> Self {
        Diagnostics { errors: vec![e] }
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for e in &self.errors {
            writeln!(f, "{}", e.short())?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}
