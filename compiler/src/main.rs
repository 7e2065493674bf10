//! The `mpcgen` command line: `check` a spec, `generate` its solver crate, or `explain` why a
//! dumped QP is infeasible.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};

/// `print!`, `println!` and `eprintln!` that end the output instead of panicking when the
/// reader has gone (`mpcgen check spec.yaml | head -1`: the standard macros panic on the closed
/// pipe and the exit code is 101); the exit code stays the command's own.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
macro_rules! errln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// Examples and pointers printed after `mpcgen --help`.
const AFTER_HELP: &str = "\
Examples:
  mpcgen check specs/ship_landing.yaml
  mpcgen generate specs/ship_landing.yaml --out-dir generated
  mpcgen check spec.yaml --message-format json
  mpcgen schema > docs/spec.schema.json
  mpcgen completions bash > ~/.local/share/bash-completion/completions/mpcgen

Exit codes: 0 success, 1 the spec has errors, 2 usage error.
The spec format: docs/spec-format.md; generated crates: docs/generated-crates.md.";

/// Compile YAML MPC specs into specialised, allocation-free Rust solver crates.
#[derive(Parser)]
#[command(name = "mpcgen", version, about, after_help = AFTER_HELP)]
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
        /// How to print diagnostics: for people, or one JSON object per line.
        #[arg(long, value_enum, value_name = "FMT", default_value_t = MessageFormat::Human)]
        message_format: MessageFormat,
    },
    /// Generate the solver crate of a spec into DIR/<spec name>/.
    Generate {
        /// The spec file (YAML).
        spec: PathBuf,
        /// Output folder; the crate is written to DIR/<spec name>/.
        #[arg(long, value_name = "DIR", default_value = "generated")]
        out_dir: PathBuf,
        /// How to print diagnostics: for people, or one JSON object per line.
        #[arg(long, value_enum, value_name = "FMT", default_value_t = MessageFormat::Human)]
        message_format: MessageFormat,
    },
    /// Explain why a dumped QP (mpcgen-qp-1 JSON, from a solver's write_qp_json) is
    /// infeasible: the hard constraints, by stage and spec name, that cannot all hold.
    Explain {
        /// The QP dump (JSON).
        qp: PathBuf,
    },
    /// Print the JSON Schema of the spec format (the contents of docs/spec.schema.json).
    Schema,
    /// Print a shell completion script for mpcgen.
    Completions {
        /// The shell to complete in.
        shell: clap_complete::Shell,
    },
}

/// The form of diagnostics and summaries.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MessageFormat {
    /// Located, rendered errors on standard error.
    Human,
    /// One JSON object per line on standard output: each diagnostic, then a summary.
    Json,
}

/// The human form of one error: the short line, then the rendered source snippet.
fn render(e: &mpcgen::SpecError, handler: &miette::GraphicalReportHandler) -> String {
    let mut out = String::new();
    if handler.render_report(&mut out, e).is_err() {
        out = e.short();
    }
    format!("{}\n{out}", e.short())
}

fn report(d: mpcgen::Diagnostics) -> ExitCode {
    let handler = miette::GraphicalReportHandler::new();
    for e in &d.errors {
        errln!("{}", render(e, &handler));
    }
    let n = d.errors.len();
    errln!(
        "error: {n} problem{} found in the spec",
        if n == 1 { "" } else { "s" }
    );
    ExitCode::from(1)
}

fn report_json(command: &str, spec: &Path, d: mpcgen::Diagnostics) -> ExitCode {
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor());
    let spec = spec.display().to_string();
    for line in mpcgen::message::diagnostics_lines(command, &spec, &d, |e| render(e, &handler)) {
        outln!("{line}");
    }
    ExitCode::from(1)
}

fn check(spec: &Path, format: MessageFormat) -> ExitCode {
    match (mpcgen::compile_file(spec), format) {
        (Ok(c), MessageFormat::Human) => {
            out!("{}", mpcgen::summary::summary(&c.ir, &c.source.name));
            ExitCode::SUCCESS
        }
        (Ok(c), MessageFormat::Json) => {
            let s = spec.display().to_string();
            let mut warnings = 0;
            for p in &c.ir.problems {
                for (code, w) in mpcgen::summary::warnings(p) {
                    let line = mpcgen::message::warning_json(code, &w, &s, &p.name);
                    outln!("{line}");
                    warnings += 1;
                }
            }
            let extra = serde_json::json!({ "warnings": warnings });
            outln!("{}", mpcgen::message::summary_json("check", &s, 0, extra));
            ExitCode::SUCCESS
        }
        (Err(d), MessageFormat::Human) => report(d),
        (Err(d), MessageFormat::Json) => report_json("check", spec, d),
    }
}

fn generate(spec: &Path, out_dir: &Path, format: MessageFormat) -> ExitCode {
    match (mpcgen::generate_file(spec, out_dir), format) {
        (Ok(dir), MessageFormat::Human) => {
            outln!("generated {}", dir.display());
            ExitCode::SUCCESS
        }
        (Ok(dir), MessageFormat::Json) => {
            let s = spec.display().to_string();
            let extra = serde_json::json!({ "generated": dir.display().to_string() });
            outln!(
                "{}",
                mpcgen::message::summary_json("generate", &s, 0, extra)
            );
            ExitCode::SUCCESS
        }
        (Err(d), MessageFormat::Human) => report(d),
        (Err(d), MessageFormat::Json) => report_json("generate", spec, d),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check {
            spec,
            message_format,
        } => check(&spec, message_format),
        Command::Generate {
            spec,
            out_dir,
            message_format,
        } => generate(&spec, &out_dir, message_format),
        Command::Schema => {
            out!("{}", mpcgen::schema::spec_schema_text());
            ExitCode::SUCCESS
        }
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "mpcgen", &mut std::io::stdout());
            ExitCode::SUCCESS
        }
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
            errln!("error: {}: {e}", path.display());
            return ExitCode::from(1);
        }
    };
    let e = mpcgen::explain::explain(&qp);
    out!("{}", mpcgen::explain::render(&qp, &e));
    if matches!(e, mpcgen::explain::Explanation::Undecided(_)) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
