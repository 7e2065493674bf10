//! The expression language of specs: syntax tree, parser, built-in functions and evaluation.

pub mod ast;
pub mod eval;
pub mod functions;
pub mod parser;
