//! The C API of a generated crate: `src/capi.rs` (the `extern "C"` functions of every problem)
//! and `include/<crate>.h` (their C declarations, with the sizes and index constants).

use askama::Template;

use super::views::{CrateView, IndexView};
use crate::ir;

/// What the C templates need of one problem.
pub struct CapiProblem<'a> {
    /// The problem's module name.
    pub module: &'a str,
    /// Prefix of its C symbols: `<crate>_<problem>`.
    pub prefix: String,
    /// The prefix in upper case, for macros.
    pub upper: String,
    /// `linear` or `nonlinear`.
    pub kind: &'static str,
    /// Sizes: states, inputs, online parameters, horizon.
    pub nx: usize,
    /// Number of inputs.
    pub nu: usize,
    /// Number of online parameters per stage.
    pub np: usize,
    /// Horizon N.
    pub n: usize,
    /// Index constants of the states (upper-case names).
    pub states: &'a [IndexView],
    /// Index constants of the inputs.
    pub inputs: &'a [IndexView],
    /// Index constants of the online parameters.
    pub online: &'a [IndexView],
}

#[derive(Template)]
#[template(path = "capi.rs.txt", escape = "none")]
struct CapiRs<'a> {
    krate: &'a str,
    package: &'a str,
    problems: &'a [CapiProblem<'a>],
}

#[derive(Template)]
#[template(path = "capi.h.txt", escape = "none")]
struct CapiH<'a> {
    version: &'a str,
    spec_file: &'a str,
    package: &'a str,
    krate: &'a str,
    upper: &'a str,
    problems: &'a [CapiProblem<'a>],
}

/// The problems of `view` as the C templates see them (`spec` gives the horizons).
fn problems<'a>(view: &'a CrateView, spec: &ir::Spec, krate: &str) -> Vec<CapiProblem<'a>> {
    view.problems
        .iter()
        .zip(&spec.problems)
        .map(|(p, q)| {
            let prefix = format!("{krate}_{}", p.module);
            CapiProblem {
                module: &p.module,
                upper: prefix.to_uppercase(),
                prefix,
                kind: if p.linear { "linear" } else { "nonlinear" },
                nx: p.states.len(),
                nu: p.inputs.len(),
                np: p.online.len(),
                n: q.horizon,
                states: &p.states,
                inputs: &p.inputs,
                online: &p.online,
            }
        })
        .collect()
}

/// Renders `src/capi.rs` and `include/<crate>.h` (without their provenance headers), as
/// `(path, text)` pairs.
pub fn render(view: &CrateView, spec: &ir::Spec) -> askama::Result<[(String, String); 2]> {
    let krate = view.package.replace('-', "_");
    let problems = problems(view, spec, &krate);
    let rs = CapiRs {
        krate: &krate,
        package: &view.package,
        problems: &problems,
    }
    .render()?;
    let h = CapiH {
        version: &view.prov.version,
        spec_file: &view.prov.spec_file,
        package: &view.package,
        krate: &krate,
        upper: &krate.to_uppercase(),
        problems: &problems,
    }
    .render()?;
    Ok([
        ("src/capi.rs".to_string(), rs),
        (format!("include/{krate}.h"), h),
    ])
}
