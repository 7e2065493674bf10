//! The `mpcgen` command line: `check` a spec or `generate` its solver crate.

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
    /// Print the JSON Schema of the spec format (the contents of docs/spec.schema.json).
    Schema,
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
        Command::Schema => {
            print!("{}", mpcgen::schema::spec_schema_text());
            ExitCode::SUCCESS
        }
    }
}
