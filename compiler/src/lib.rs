//! mpcgen compiles a YAML description of a model predictive control problem into specialised,
//! allocation-free Rust solver crates.
//!
//! The pipeline, in the order it runs:
//!
//! ```text
//! read (UTF-8) → parse (YAML → syntax) → check (names, shapes, values → IR) → emit (IR → crate)
//! ```
//!
//! ```no_run
//! let spec = mpcgen::compile_file(std::path::Path::new("specs/ship_landing.yaml")).unwrap();
//! for p in &spec.ir.problems {
//!     println!("{}: nx = {}, nu = {}, N = {}", p.name, p.nx(), p.nu(), p.horizon);
//! }
//! ```
#![warn(missing_docs)]
// A `SpecError` carries its source file for miette; errors are built rarely, off any hot path,
// so the size of `Result<_, SpecError>` does not matter.
#![allow(clippy::result_large_err)]

pub mod check;
pub mod diagnostic;
pub mod emit;
pub mod explain;
pub mod expr;
pub mod ir;
pub mod message;
pub mod method;
pub mod schema;
pub mod source;
pub mod stiffness;
pub mod summary;
pub mod syntax;

use std::path::Path;

pub use diagnostic::{Diagnostics, ErrorCode, SpecError};
pub use source::SourceFile;

/// The generator's version, written into every generated file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A checked spec with the source it came from.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The spec file.
    pub source: SourceFile,
    /// The checked, lowered spec.
    pub ir: ir::Spec,
}

/// Reads, parses and checks a spec file.
pub fn compile_file(path: &Path) -> Result<Compiled, Diagnostics> {
    let source = syntax::read_source(path)?;
    compile_source(source)
}

/// Parses and checks spec text that was already read.
pub fn compile_source(source: SourceFile) -> Result<Compiled, Diagnostics> {
    let decl = syntax::parse(&source)?;
    let ir = check::check(&source, &decl)?;
    Ok(Compiled { source, ir })
}

/// Reads, checks and emits a spec into `out_dir/<spec name>/`; returns the crate's folder.
pub fn generate_file(path: &Path, out_dir: &Path) -> Result<std::path::PathBuf, Diagnostics> {
    let compiled = compile_file(path)?;
    emit::write_crate(&compiled, out_dir)
}
