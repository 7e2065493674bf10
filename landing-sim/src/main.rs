//! `landing-sim SCENARIO --out-dir DIR`: runs a scenario and writes `DIR/log.csv`,
//! `DIR/summary.json` and PNG plots.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// Runs a cooperative-landing scenario in closed loop on the generated solvers.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    /// The scenario file (YAML), e.g. specs/scenarios/moving_boat.yaml.
    scenario: PathBuf,
    /// Folder for log.csv, summary.json and the plots.
    #[arg(long, value_name = "DIR", default_value = "out")]
    out_dir: PathBuf,
    /// Do not draw the PNG plots.
    #[arg(long)]
    no_plots: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let scenario = match landing_sim::Scenario::load(&cli.scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{}", e.short());
            let mut out = String::new();
            if miette::GraphicalReportHandler::new()
                .render_report(&mut out, e.as_ref())
                .is_ok()
            {
                eprintln!("{out}");
            }
            return ExitCode::from(1);
        }
    };
    let run = match landing_sim::run(&scenario) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let files = if cli.no_plots {
        std::fs::create_dir_all(&cli.out_dir)
            .map_err(|e| e.to_string())
            .and_then(|_| {
                let log = cli.out_dir.join("log.csv");
                let sum = cli.out_dir.join("summary.json");
                landing_sim::output::write_log(&run, &log).map_err(|e| e.to_string())?;
                landing_sim::output::write_summary(&run, &sum).map_err(|e| e.to_string())?;
                Ok(vec![log, sum])
            })
    } else {
        landing_sim::output::write_all(&run, &cli.out_dir)
    };
    let files = match files {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let s = &run.summary;
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    println!(
        "{}: landed {} at {} s, horizontal error {} m, relative vertical velocity {} m/s \
         (at the motor cut {} m/s, limit {}), safety violations {}, aborts {}, max solve \
         horizontal {:.0} µs / vertical {:.0} µs (budget {:.0} µs); {:.1} s simulated in {:.1} s",
        s.scenario,
        s.landed,
        opt(s.touchdown_time_s),
        opt(s.touchdown_horizontal_error_m),
        opt(s.touchdown_relative_vertical_velocity_mps),
        opt(s.motor_cut_relative_vertical_velocity_mps),
        opt(s.motor_cut_velocity_limit_mps),
        s.safety_violations,
        s.aborts,
        s.max_horizontal_solve_us,
        s.max_vertical_solve_us,
        s.step_budget_us,
        s.simulated_s,
        s.wall_s,
    );
    for f in files {
        println!("wrote {}", f.display());
    }
    ExitCode::SUCCESS
}
