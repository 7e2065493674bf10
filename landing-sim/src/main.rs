//! `landing-sim SCENARIO --out-dir DIR`: runs a scenario and writes `DIR/log.csv`,
//! `DIR/summary.json` and PNG plots.
//!
//! `landing-sim campaign CAMPAIGN --out-dir DIR [--jobs N] [--shard I/N]`: a Monte Carlo
//! campaign (docs/campaigns.md); `landing-sim merge --out-dir DIR SHARD_DIR…` combines shards.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};

use clap::{Parser, Subcommand};
use landing_sim::ScenarioError;
use landing_sim::campaign::{self, Campaign, Shard};

/// Prints a line on standard output. A closed pipe (`landing-sim … | head`) is no reason to
/// panic, so write errors are ignored.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Runs a cooperative-landing scenario in closed loop on the generated solvers, or a Monte
/// Carlo campaign of them.
#[derive(Parser)]
#[command(version, about, args_conflicts_with_subcommands = true)]
struct Cli {
    /// The scenario file (YAML), e.g. specs/scenarios/moving_boat.yaml.
    scenario: Option<PathBuf>,
    /// Folder for log.csv, summary.json and the plots.
    #[arg(long, value_name = "DIR", default_value = "out")]
    out_dir: PathBuf,
    /// Do not draw the PNG plots.
    #[arg(long)]
    no_plots: bool,
    /// Record every solve's inputs in DIR (vertical.jsonl, horizontal.jsonl; the
    /// mpcgen-inputs-1 format), for benchmarks that replay the closed loop.
    #[arg(long, value_name = "DIR")]
    record_inputs: Option<PathBuf>,
    /// Also write the run as MCAP for Foxglove (poses, deck, margins, solve times).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Runs a campaign: randomised landings drawn from a campaign file, in parallel; writes
    /// runs.csv, summary.json, report.md and failures/run_NNNN.yaml.
    Campaign {
        /// The campaign file (YAML), e.g. specs/campaigns/paper.yaml.
        campaign: PathBuf,
        /// Output folder (empty, absent, or written by a campaign); a shard writes into
        /// DIR/shard-I-of-N. Required unless --check.
        #[arg(long, value_name = "DIR", required_unless_present = "check")]
        out_dir: Option<PathBuf>,
        /// Worker threads (default: all cores). The results do not depend on it.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Run only shard I of N (0-based). Without it, read from SLURM_ARRAY_TASK_ID /
        /// SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX (with --shards).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// The number of shards when the index comes from JOB_COMPLETION_INDEX (Kubernetes).
        #[arg(long, value_name = "N")]
        shards: Option<u64>,
        /// Check the campaign file (every run's scenario) and exit.
        #[arg(long)]
        check: bool,
        /// Do not draw the PNG plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Combines the shard folders of a campaign into one, as a single unsharded run.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder (empty, absent, or written by a campaign).
        #[arg(long, value_name = "DIR")]
        out_dir: PathBuf,
        /// Do not draw the PNG plots.
        #[arg(long)]
        no_plots: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Campaign {
            campaign,
            out_dir,
            jobs,
            shard,
            shards,
            check,
            no_plots,
        }) => run_campaign(
            &campaign,
            out_dir.as_deref().unwrap_or(Path::new("")),
            jobs,
            shard.as_deref(),
            shards,
            check,
            !no_plots,
        ),
        Some(Command::Merge {
            shards,
            out_dir,
            no_plots,
        }) => merge(&shards, &out_dir, !no_plots),
        None => match cli.scenario {
            Some(s) => run_scenario(
                &s,
                &cli.out_dir,
                cli.no_plots,
                cli.record_inputs.as_deref(),
                cli.mcap.as_deref(),
            ),
            None => Err(Failure::Message(
                "give a scenario file, or a subcommand (campaign, merge); see --help".into(),
            )),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Located(e)) => {
            eprintln!("{}", e.short());
            let mut out = String::new();
            if e.line > 0
                && miette::GraphicalReportHandler::new()
                    .render_report(&mut out, e.as_ref())
                    .is_ok()
            {
                eprintln!("{out}");
            }
            ExitCode::from(1)
        }
        Err(Failure::Message(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(1)
        }
    }
}

/// Why a command failed.
enum Failure {
    /// A bad input file, located.
    Located(Box<ScenarioError>),
    /// Anything else.
    Message(String),
}

impl From<String> for Failure {
    fn from(m: String) -> Self {
        Failure::Message(m)
    }
}

fn run_scenario(
    path: &Path,
    out_dir: &Path,
    no_plots: bool,
    record_inputs: Option<&Path>,
    mcap: Option<&Path>,
) -> Result<(), Failure> {
    let scenario = landing_sim::Scenario::load(path).map_err(Failure::Located)?;
    let run = match record_inputs {
        Some(dir) => landing_sim::run_recording(&scenario, dir).map_err(|e| e.to_string())?,
        None => landing_sim::run(&scenario).map_err(|e| e.to_string())?,
    };
    let mut files = if no_plots {
        std::fs::create_dir_all(out_dir)
            .map_err(|e| e.to_string())
            .and_then(|_| {
                let log = out_dir.join("log.csv");
                let sum = out_dir.join("summary.json");
                landing_sim::output::write_log(&run, &log).map_err(|e| e.to_string())?;
                landing_sim::output::write_summary(&run, &sum).map_err(|e| e.to_string())?;
                Ok(vec![log, sum])
            })
    } else {
        landing_sim::output::write_all(&run, out_dir)
    }?;
    if let Some(m) = mcap {
        landing_sim::mcap_log::write_mcap(&run, m)?;
        files.push(m.to_path_buf());
    }
    let s = &run.summary;
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    say!(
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
        say!("wrote {}", f.display());
    }
    Ok(())
}

/// `landing-sim campaign`: the campaign file checked, or this shard's runs made and written.
fn run_campaign(
    path: &Path,
    out_dir: &Path,
    jobs: Option<usize>,
    shard: Option<&str>,
    shards: Option<u64>,
    check: bool,
    plots: bool,
) -> Result<(), Failure> {
    if jobs == Some(0) {
        return Err("--jobs must be at least 1".to_string().into());
    }
    let shard = match shard {
        Some(s) => Some(Shard::parse(s)?),
        None => Shard::from_env(|k| std::env::var(k).ok(), shards)?,
    };
    let campaign = Campaign::load(path).map_err(Failure::Located)?;
    if check {
        say!(
            "{}: {} runs, {} drawn keys: every run's scenario is valid",
            path.display(),
            campaign.count,
            campaign.vary.len()
        );
        return Ok(());
    }
    let dir = shard_dir(out_dir, shard);
    campaign::output::check_out_dir(&dir)?;
    let shard = shard.unwrap_or(Shard::ALL);
    let (records, wall_s) = execute(&campaign, shard.range(campaign.count), jobs)?;
    let keys: Vec<String> = campaign.vary.keys().cloned().collect();
    let summary = campaign::output::write(
        &dir,
        &campaign::output::manifest(&campaign, shard),
        &keys,
        &records,
        &|i| campaign.index_label(i),
        Some(wall_s),
        plots,
    )?;
    print_summary(&summary, &dir, Some(wall_s));
    Ok(())
}

/// The folder a shard writes into: `out_dir/shard-I-of-N`, or `out_dir` itself for the whole
/// campaign.
fn shard_dir(out_dir: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        Some(s) if s.count > 1 => out_dir.join(format!("shard-{}-of-{}", s.index, s.count)),
        _ => out_dir.to_path_buf(),
    }
}

/// The runs of `range`, with a progress bar on a terminal: their records and the wall time.
fn execute(
    campaign: &Campaign,
    range: std::ops::Range<u64>,
    jobs: Option<usize>,
) -> Result<(Vec<campaign::stats::RunRecord>, f64), Failure> {
    let bar = progress_bar(range.end - range.start);
    let done = AtomicU64::new(0);
    let ok = AtomicU64::new(0);
    let wall = std::time::Instant::now();
    let progress = |success: bool| {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        let s = ok.fetch_add(success as u64, Ordering::Relaxed) + success as u64;
        bar.set_message(format!("{s} clean ({:.1} %)", 100.0 * s as f64 / d as f64));
        bar.inc(1);
    };
    let records = campaign::execute(campaign, range, jobs, &progress)?;
    bar.finish_and_clear();
    Ok((records, wall.elapsed().as_secs_f64()))
}

/// A bar of `n` runs on standard error if it is a terminal, else a hidden one.
fn progress_bar(n: u64) -> indicatif::ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(n)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} runs, {msg}, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

fn merge(shards: &[PathBuf], out_dir: &Path, plots: bool) -> Result<(), Failure> {
    let summary = campaign::output::merge(shards, out_dir, plots)?;
    print_summary(&summary, out_dir, None);
    Ok(())
}

fn print_summary(s: &campaign::stats::CampaignSummary, dir: &Path, wall_s: Option<f64>) {
    let cm = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.1}", 100.0 * v));
    say!(
        "{}: {} of {} runs clean ({:.1} %, 95 % Wilson [{:.1} %, {:.1} %]); touchdown error \
         median {} cm, p99 {} cm; {} runs with violations, {} with aborts{}",
        s.campaign,
        s.successes,
        s.runs,
        100.0 * s.success_rate,
        100.0 * s.success_rate_wilson95[0],
        100.0 * s.success_rate_wilson95[1],
        cm(s.touchdown_error_m.p50),
        cm(s.touchdown_error_m.p99),
        s.runs_with_violations,
        s.runs_with_aborts,
        wall_s.map_or(String::new(), |w| format!("; {w:.1} s wall"))
    );
    say!("wrote {}", dir.display());
}
