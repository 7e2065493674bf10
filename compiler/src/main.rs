//! The `mpcgen` command line: `check` a spec, `generate` its solver crate, or `explain` why a
//! dumped QP is infeasible.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Compile YAML MPC specs into specialised, allocation-free Rust solver crates.
#[derive(Parser)]
#[command(name = "mpcgen", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a spec and print a summary of its problems.
    Check {
        /// The spec file (YAML).
        spec: PathBuf,
    },
    /// Generate the solver crate of a spec into DIR/<spec name>/.
    Generate {
        /// The spec file (YAML).
        spec: PathBuf,
        /// Output folder; the crate is written to DIR/<spec name>/.
        #[arg(long, value_name = "DIR", default_value = "generated")]
        out_dir: PathBuf,
    },
    /// Explain why a dumped QP (mpcgen-qp-1 JSON, from a solver's write_qp_json) is
    /// infeasible: the hard constraints, by stage and spec name, that cannot all hold.
    Explain {
        /// The QP dump (JSON).
        qp: PathBuf,
    },
}

fn report(d: mpcgen::Diagnostics) -> ExitCode {
    let handler = miette::GraphicalReportHandler::new();
    for e in &d.errors {
        let mut out = String::new();
        if handler.render_report(&mut out, e).is_err() {
            out = e.short();
        }
        eprintln!("{}", e.short());
        eprintln!("{out}");
    }
    let n = d.errors.len();
    eprintln!(
        "error: {n} problem{} found in the spec",
        if n == 1 { "" } else { "s" }
    );
    ExitCode::from(1)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { spec } => match mpcgen::compile_file(&spec) {
            Ok(c) => {
                print!("{}", mpcgen::summary::summary(&c.ir, &c.source.name));
                ExitCode::SUCCESS
            }
            Err(d) => report(d),
        },
        Command::Generate { spec, out_dir } => match mpcgen::generate_file(&spec, &out_dir) {
            Ok(dir) => {
                println!("generated {}", dir.display());
                ExitCode::SUCCESS
            }
            Err(d) => report(d),
        },
        Command::Explain { qp } => explain(&qp),
    }
}

/// `mpcgen explain QP.json`: prints the explanation; exit code 0 when the dump could be
/// explained (feasible or not), 1 when it cannot be read or Clarabel cannot decide.
fn explain(path: &std::path::Path) -> ExitCode {
    let dump = std::fs::read_to_string(path)
        .map_err(|e| e.to_string())
        .and_then(|t| mpcgen::explain::read_dump(&t));
    let qp = match dump {
        Ok(qp) => qp,
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            return ExitCode::from(1);
        }
    };
    let e = mpcgen::explain::explain(&qp);
    print!("{}", mpcgen::explain::render(&qp, &e));
    if matches!(e, mpcgen::explain::Explanation::Undecided(_)) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
