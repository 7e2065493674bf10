//! The summary `mpcgen check` prints for a valid spec.

use std::fmt::Write;

use crate::ir::{Integrator, ProblemKind, Spec};

/// A human-readable summary: each problem's sizes, horizon, sample time and constraint counts.
pub fn summary(spec: &Spec, source_name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{source_name}: spec `{}` is valid", spec.name);
    let _ = writeln!(
        s,
        "  {} parameters, {} models, {} problems",
        spec.parameters.len(),
        spec.models.len(),
        spec.problems.len()
    );
    for p in &spec.problems {
        let kind = match p.kind {
            ProblemKind::Linear => "linear",
            ProblemKind::Nonlinear => "nonlinear",
        };
        let integ = match p.integrator {
            Integrator::Rk4 { substeps } => format!("rk4 × {substeps}"),
            Integrator::Zoh => "exact zoh".into(),
            Integrator::Discrete => "discrete".into(),
        };
        let _ = writeln!(
            s,
            "  problem `{}` ({kind}, models: {})",
            p.name,
            p.models.join(", ")
        );
        let _ = writeln!(
            s,
            "    nx = {}, nu = {}, online parameters = {}, N = {}, dt = {} s, integrator: {integ}",
            p.nx(),
            p.nu(),
            p.np(),
            p.horizon,
            p.dt
        );
        let c = p.constraint_counts();
        let _ = writeln!(
            s,
            "    constraints per stage: {} state bounds, {} input bounds, {} path, {} region rows, {} touchdown rows; {} terminal; {} soft",
            c.state_bounds,
            c.input_bounds,
            c.path,
            c.region_rows,
            c.touchdown_rows,
            c.terminal,
            c.soft
        );
        let _ = writeln!(
            s,
            "    cost: {} stage terms ({} residuals), {} terminal terms ({} residuals)",
            p.stage_cost.len(),
            p.stage_cost.iter().map(|t| t.residual.len()).sum::<usize>(),
            p.terminal_cost.len(),
            p.terminal_cost
                .iter()
                .map(|t| t.residual.len())
                .sum::<usize>()
        );
    }
    s
}
