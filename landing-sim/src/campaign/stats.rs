//! A campaign's per-run records (`runs.csv`) and their statistics (`summary.json`,
//! `report.md`). The statistics are a function of the records alone, and the records survive a
//! round trip through `runs.csv` bit for bit, so merging shards gives the summary of one
//! unsharded run.

use serde::Serialize;
use serde_json::Value;

use crate::envelope::Outcome;
use crate::scenario::Scenario;
use crate::sim::Summary;

/// One run of a campaign: what was drawn and how it went.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Index in the campaign.
    pub index: u64,
    /// The scenario's seed.
    pub seed: u64,
    /// The drawn values, by key path.
    pub sampled: Vec<(String, Value)>,
    /// How it ended.
    pub outcome: Outcome,
    /// Touched down on the platform.
    pub landed: bool,
    /// Went into the water.
    pub crashed: bool,
    /// Touchdown time (s).
    pub touchdown_time_s: Option<f64>,
    /// Horizontal distance from the platform centre at touchdown (m).
    pub touchdown_error_m: Option<f64>,
    /// Where the drone touched the deck: forward of the platform centre (m).
    pub touchdown_fwd_m: Option<f64>,
    /// Where the drone touched the deck: left of the platform centre (m).
    pub touchdown_left_m: Option<f64>,
    /// Impact speed: minus the relative vertical velocity at touchdown (m/s).
    pub impact_speed_mps: Option<f64>,
    /// Relative vertical velocity at the motor cut (m/s).
    pub cut_w_rel_mps: Option<f64>,
    /// The touchdown constraint's lowest velocity at the cut height (m/s).
    pub cut_limit_mps: Option<f64>,
    /// Controller steps with a safety violation.
    pub violations: u64,
    /// Aborts (go-arounds).
    pub aborts: u64,
    /// Horizontal plus vertical solver failures.
    pub solver_failures: u64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Longest delay of a command by the compute model (ms).
    pub max_command_delay_ms: f64,
    /// Longest horizontal solve (µs, measured).
    pub max_horizontal_us: f64,
    /// Longest vertical solve (µs, measured).
    pub max_vertical_us: f64,
    /// Longest horizontal + vertical solve of one step, bounded by their maxima (µs, measured).
    pub max_step_us: f64,
    /// Wall time of the run (s, measured).
    pub wall_s: f64,
    /// The scenario as YAML (kept for failures; not in `runs.csv`).
    pub scenario_yaml: String,
}

/// The fixed columns of `runs.csv` after `run`, `seed` and the drawn keys; the last five are
/// measured on the wall clock (the others are deterministic).
pub const COLUMNS: [&str; 20] = [
    "outcome",
    "landed",
    "crashed",
    "touchdown_time_s",
    "touchdown_error_m",
    "touchdown_fwd_m",
    "touchdown_left_m",
    "impact_speed_mps",
    "cut_w_rel_mps",
    "cut_limit_mps",
    "violations",
    "aborts",
    "solver_failures",
    "simulated_s",
    "max_command_delay_ms",
    "max_horizontal_us",
    "max_vertical_us",
    "max_step_us",
    "wall_s",
    "scenario",
];

/// Columns of `runs.csv` measured on the wall clock (they differ between runs of the same
/// campaign).
pub const MEASURED_COLUMNS: [&str; 4] = [
    "max_horizontal_us",
    "max_vertical_us",
    "max_step_us",
    "wall_s",
];

impl Outcome {
    /// The outcome's name in `runs.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Clean => "clean",
            Outcome::LandedWithViolations => "landed_with_violations",
            Outcome::MotorsOnAtTouchdown => "motors_on_at_touchdown",
            Outcome::NotLanded => "not_landed",
        }
    }

    fn from_name(s: &str) -> Option<Self> {
        [
            Outcome::Clean,
            Outcome::LandedWithViolations,
            Outcome::MotorsOnAtTouchdown,
            Outcome::NotLanded,
        ]
        .into_iter()
        .find(|o| o.name() == s)
    }
}

impl RunRecord {
    /// The record of run `index`.
    pub fn new(
        index: u64,
        sampled: Vec<(String, Value)>,
        scenario: &Scenario,
        s: &Summary,
        scenario_yaml: String,
    ) -> Self {
        Self {
            index,
            seed: scenario.seed,
            sampled,
            outcome: Outcome::of(s),
            landed: s.landed,
            crashed: s.crashed,
            touchdown_time_s: s.touchdown_time_s,
            touchdown_error_m: s.touchdown_horizontal_error_m,
            touchdown_fwd_m: s.touchdown_deck_position_m.map(|p| p[0]),
            touchdown_left_m: s.touchdown_deck_position_m.map(|p| p[1]),
            impact_speed_mps: s.touchdown_relative_vertical_velocity_mps.map(|w| -w),
            cut_w_rel_mps: s.motor_cut_relative_vertical_velocity_mps,
            cut_limit_mps: s.motor_cut_velocity_limit_mps,
            violations: s.safety_violations,
            aborts: s.aborts,
            solver_failures: s.horizontal_failures + s.vertical_failures,
            simulated_s: s.simulated_s,
            max_command_delay_ms: s.max_command_delay_ms,
            max_horizontal_us: s.max_horizontal_solve_us,
            max_vertical_us: s.max_vertical_solve_us,
            max_step_us: s.max_horizontal_solve_us + s.max_vertical_solve_us,
            wall_s: s.wall_s,
            scenario_yaml,
        }
    }

    /// A clean landing: on the platform, no safety violation, motors cut before touchdown.
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Clean
    }

    /// Why the run failed, in words (empty for a clean landing).
    pub fn why(&self) -> String {
        match self.outcome {
            Outcome::Clean => String::new(),
            Outcome::LandedWithViolations => {
                format!(
                    "{} controller steps broke the safety region or the touchdown limit",
                    self.violations
                )
            }
            Outcome::MotorsOnAtTouchdown => "touched the deck with the motors on".into(),
            Outcome::NotLanded if self.crashed => "went into the water".into(),
            Outcome::NotLanded => match self.touchdown_error_m {
                Some(e) => {
                    format!("touched down {e:.2} m from the platform's centre, off the platform")
                }
                None => format!(
                    "no touchdown in {:.0} s ({} aborts)",
                    self.simulated_s, self.aborts
                ),
            },
        }
    }

    /// The relative sink at the cut minus its limit (m/s; ≥ 0 within the limit).
    pub fn cut_margin_mps(&self) -> Option<f64> {
        Some(self.cut_w_rel_mps? - self.cut_limit_mps?)
    }
}

/// The header of `runs.csv` for the drawn `keys`.
pub fn csv_header(keys: &[String]) -> String {
    let mut h = vec!["run".to_string(), "seed".to_string()];
    h.extend(keys.iter().cloned());
    h.extend(COLUMNS.iter().map(|c| c.to_string()));
    h.join(",")
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One line of `runs.csv` (`scenario` is the failure file's name, or empty).
pub fn csv_row(r: &RunRecord, scenario: &str) -> String {
    let mut f = vec![r.index.to_string(), r.seed.to_string()];
    for (_, v) in &r.sampled {
        f.push(quote(&match v {
            Value::String(s) => s.clone(),
            Value::Number(n) if n.is_f64() => n.as_f64().unwrap_or(f64::NAN).to_string(),
            v => v.to_string(),
        }));
    }
    f.extend([
        r.outcome.name().to_string(),
        r.landed.to_string(),
        r.crashed.to_string(),
        opt(r.touchdown_time_s),
        opt(r.touchdown_error_m),
        opt(r.touchdown_fwd_m),
        opt(r.touchdown_left_m),
        opt(r.impact_speed_mps),
        opt(r.cut_w_rel_mps),
        opt(r.cut_limit_mps),
        r.violations.to_string(),
        r.aborts.to_string(),
        r.solver_failures.to_string(),
        r.simulated_s.to_string(),
        r.max_command_delay_ms.to_string(),
        r.max_horizontal_us.to_string(),
        r.max_vertical_us.to_string(),
        r.max_step_us.to_string(),
        r.wall_s.to_string(),
        quote(scenario),
    ]);
    f.join(",")
}

/// Splits one CSV line (fields quoted with `"` where they hold commas or quotes).
pub fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Parses `runs.csv` back into records (without their scenario text), with the drawn keys.
pub fn parse_csv(text: &str) -> Result<(Vec<String>, Vec<RunRecord>), String> {
    let mut lines = text.lines();
    let header = split_csv(lines.next().ok_or("runs.csv is empty")?);
    let keys = drawn_keys(&header)?;
    let mut records = Vec::new();
    for (ln, line) in lines.enumerate() {
        let row = Row {
            fields: split_csv(line),
            line: ln + 2,
        };
        if row.fields.len() != header.len() {
            return Err(row.error(format!(
                "{} fields, the header has {}",
                row.fields.len(),
                header.len()
            )));
        }
        records.push(row.record(&keys)?);
    }
    Ok((keys, records))
}

/// The drawn keys of a `runs.csv` header (`run`, `seed`, the keys, then [`COLUMNS`]).
fn drawn_keys(header: &[String]) -> Result<Vec<String>, String> {
    let n = header.len();
    if n < 2 + COLUMNS.len()
        || header[0] != "run"
        || header[1] != "seed"
        || header[n - COLUMNS.len()..] != COLUMNS
    {
        return Err("runs.csv does not have a campaign's columns".into());
    }
    Ok(header[2..n - COLUMNS.len()].to_vec())
}

/// One data line of `runs.csv`, split into its fields, with its 1-based line number.
struct Row {
    fields: Vec<String>,
    line: usize,
}

impl Row {
    /// The record of this line, whose drawn values are those of `keys`.
    fn record(&self, keys: &[String]) -> Result<RunRecord, String> {
        let f = &self.fields;
        let c = 2 + keys.len();
        Ok(RunRecord {
            index: self.int(0)?,
            seed: self.int(1)?,
            sampled: keys
                .iter()
                .cloned()
                .zip(f[2..c].iter().map(|v| drawn_value(v)))
                .collect(),
            outcome: Outcome::from_name(&f[c])
                .ok_or_else(|| self.error(format!("unknown outcome `{}`", f[c])))?,
            landed: self.bool(c + 1)?,
            crashed: self.bool(c + 2)?,
            touchdown_time_s: self.opt_num(c + 3)?,
            touchdown_error_m: self.opt_num(c + 4)?,
            touchdown_fwd_m: self.opt_num(c + 5)?,
            touchdown_left_m: self.opt_num(c + 6)?,
            impact_speed_mps: self.opt_num(c + 7)?,
            cut_w_rel_mps: self.opt_num(c + 8)?,
            cut_limit_mps: self.opt_num(c + 9)?,
            violations: self.int(c + 10)?,
            aborts: self.int(c + 11)?,
            solver_failures: self.int(c + 12)?,
            simulated_s: self.num(c + 13)?,
            max_command_delay_ms: self.num(c + 14)?,
            max_horizontal_us: self.num(c + 15)?,
            max_vertical_us: self.num(c + 16)?,
            max_step_us: self.num(c + 17)?,
            wall_s: self.num(c + 18)?,
            scenario_yaml: String::new(),
        })
    }

    /// The error `m`, located at this line.
    fn error(&self, m: String) -> String {
        format!("runs.csv:{}: {m}", self.line)
    }

    /// Field `i` as a number.
    fn num(&self, i: usize) -> Result<f64, String> {
        let f = &self.fields[i];
        f.parse::<f64>()
            .map_err(|_| self.error(format!("`{f}` is not a number")))
    }

    /// Field `i` as a number, or `None` if empty.
    fn opt_num(&self, i: usize) -> Result<Option<f64>, String> {
        if self.fields[i].is_empty() {
            Ok(None)
        } else {
            self.num(i).map(Some)
        }
    }

    /// Field `i` as a count or an index.
    fn int(&self, i: usize) -> Result<u64, String> {
        let f = &self.fields[i];
        f.parse::<u64>()
            .map_err(|_| self.error(format!("`{f}` is not an integer")))
    }

    /// Field `i` as `true` or `false`.
    fn bool(&self, i: usize) -> Result<bool, String> {
        let f = &self.fields[i];
        f.parse::<bool>()
            .map_err(|_| self.error(format!("`{f}` is not true/false")))
    }
}

/// A drawn value as [`csv_row`] wrote it: an integer, a float, JSON, else a string.
fn drawn_value(v: &str) -> Value {
    if let Ok(x) = v.parse::<u64>() {
        Value::from(x)
    } else if let Ok(x) = v.parse::<f64>() {
        Value::from(x)
    } else {
        serde_json::from_str(v).unwrap_or_else(|_| Value::String(v.to_string()))
    }
}

/// Percentiles of a sample (linear interpolation between order statistics).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Percentiles {
    /// Sample size.
    pub n: usize,
    /// Smallest.
    pub min: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

impl Percentiles {
    /// Of `values`.
    pub fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        let q = |p: f64| {
            if values.is_empty() {
                return None;
            }
            let x = p * (values.len() - 1) as f64;
            let (i, frac) = (x.floor() as usize, x - x.floor());
            let hi = values[(i + 1).min(values.len() - 1)];
            Some(values[i] + frac * (hi - values[i]))
        };
        Self {
            n: values.len(),
            min: values.first().copied(),
            p50: q(0.5),
            p90: q(0.9),
            p99: q(0.99),
            max: values.last().copied(),
        }
    }
}

/// The 95 % Wilson score interval of `k` successes in `n` trials.
pub fn wilson95(k: u64, n: u64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (z, n, p) = (1.959_963_984_540_054, n as f64, k as f64 / n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// `summary.json`: the campaign's statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignSummary {
    /// Campaign name.
    pub campaign: String,
    /// The campaign's digest ([`super::Campaign::fingerprint`]).
    pub fingerprint: String,
    /// Runs in the campaign.
    pub count: u64,
    /// The campaign's seed.
    pub seed: u64,
    /// Runs summarised here.
    pub runs: u64,
    /// Clean landings (on the platform, no violation, motors cut before touchdown).
    pub successes: u64,
    /// successes / runs.
    pub success_rate: f64,
    /// 95 % Wilson interval of the success rate.
    pub success_rate_wilson95: [f64; 2],
    /// Runs by outcome.
    pub outcomes: Outcomes,
    /// Touchdown horizontal error of the landings on the platform (m).
    pub touchdown_error_m: Percentiles,
    /// Impact speed of the landings on the platform (m/s).
    pub impact_speed_mps: Percentiles,
    /// Relative sink at the motor cut minus its limit (m/s; ≥ 0 is within the limit).
    pub cut_margin_mps: Percentiles,
    /// Runs whose motor cut was below its limit (sinking faster than allowed).
    pub cut_beyond_limit: u64,
    /// Runs with a safety violation.
    pub runs_with_violations: u64,
    /// Safety violations (controller steps) in all.
    pub violations: u64,
    /// Runs with an abort (go-around).
    pub runs_with_aborts: u64,
    /// Aborts in all.
    pub aborts: u64,
    /// Runs that went into the water.
    pub crashed: u64,
    /// Solver failures in all.
    pub solver_failures: u64,
    /// Longest command delay of the compute model (ms).
    pub max_command_delay_ms: f64,
    /// The failed runs' indices.
    pub failed_runs: Vec<u64>,
    /// Wall-clock figures: they differ between runs of the same campaign.
    pub measured: Measured,
}

/// Runs by outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcomes {
    /// Clean landings.
    pub clean: u64,
    /// On the platform with safety violations.
    pub landed_with_violations: u64,
    /// Touched the deck with the motors on.
    pub motors_on_at_touchdown: u64,
    /// Not on the platform in time.
    pub not_landed: u64,
}

/// The measured (wall-clock) part of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    /// The controller period: the budget of one step's solves (µs).
    pub step_budget_us: f64,
    /// Each run's longest horizontal + vertical solve (µs).
    pub run_max_step_us: Percentiles,
    /// Each run's longest horizontal solve (µs).
    pub run_max_horizontal_us: Percentiles,
    /// Each run's longest vertical solve (µs).
    pub run_max_vertical_us: Percentiles,
    /// Runs whose longest step exceeded the budget.
    pub runs_over_budget: u64,
    /// Wall time of the runs, summed over the runs (s).
    pub run_wall_s_total: f64,
}

impl CampaignSummary {
    /// The statistics of `records` (in any order) of the campaign described by the rest.
    pub fn of(
        campaign: &str,
        fingerprint: &str,
        count: u64,
        seed: u64,
        step_budget_us: f64,
        records: &[RunRecord],
    ) -> Self {
        let mut r: Vec<&RunRecord> = records.iter().collect();
        r.sort_by_key(|r| r.index);
        let n = r.len() as u64;
        let count_if = |f: &dyn Fn(&RunRecord) -> bool| r.iter().filter(|x| f(x)).count() as u64;
        let successes = count_if(&|x| x.success());
        let on_platform = || r.iter().filter(|x| x.landed);
        Self {
            campaign: campaign.to_string(),
            fingerprint: fingerprint.to_string(),
            count,
            seed,
            runs: n,
            successes,
            success_rate: if n > 0 {
                successes as f64 / n as f64
            } else {
                0.0
            },
            success_rate_wilson95: wilson95(successes, n),
            outcomes: Outcomes {
                clean: successes,
                landed_with_violations: count_if(&|x| x.outcome == Outcome::LandedWithViolations),
                motors_on_at_touchdown: count_if(&|x| x.outcome == Outcome::MotorsOnAtTouchdown),
                not_landed: count_if(&|x| x.outcome == Outcome::NotLanded),
            },
            touchdown_error_m: Percentiles::of(
                on_platform().filter_map(|x| x.touchdown_error_m).collect(),
            ),
            impact_speed_mps: Percentiles::of(
                on_platform().filter_map(|x| x.impact_speed_mps).collect(),
            ),
            cut_margin_mps: Percentiles::of(r.iter().filter_map(|x| x.cut_margin_mps()).collect()),
            cut_beyond_limit: count_if(&|x| x.cut_margin_mps().is_some_and(|m| m < 0.0)),
            runs_with_violations: count_if(&|x| x.violations > 0),
            violations: r.iter().map(|x| x.violations).sum(),
            runs_with_aborts: count_if(&|x| x.aborts > 0),
            aborts: r.iter().map(|x| x.aborts).sum(),
            crashed: count_if(&|x| x.crashed),
            solver_failures: r.iter().map(|x| x.solver_failures).sum(),
            max_command_delay_ms: r.iter().map(|x| x.max_command_delay_ms).fold(0.0, f64::max),
            failed_runs: r.iter().filter(|x| !x.success()).map(|x| x.index).collect(),
            measured: Measured {
                step_budget_us,
                run_max_step_us: Percentiles::of(r.iter().map(|x| x.max_step_us).collect()),
                run_max_horizontal_us: Percentiles::of(
                    r.iter().map(|x| x.max_horizontal_us).collect(),
                ),
                run_max_vertical_us: Percentiles::of(r.iter().map(|x| x.max_vertical_us).collect()),
                runs_over_budget: count_if(&|x| x.max_step_us > step_budget_us),
                run_wall_s_total: r.iter().map(|x| x.wall_s).sum(),
            },
        }
    }

    /// `report.md`: the summary for a reader; `failures` are the failed runs' records.
    pub fn report(&self, failures: &[&RunRecord], wall_s: Option<f64>) -> String {
        let mut s = String::new();
        self.write_headline(&mut s);
        self.write_quantities(&mut s);
        self.write_counts(&mut s, wall_s);
        write_failures(&mut s, failures);
        s
    }

    /// The campaign, its runs, the success rate with its interval, and the outcomes' table.
    fn write_headline(&self, s: &mut String) {
        use std::fmt::Write;
        let _ = writeln!(s, "# Campaign `{}`\n", self.campaign);
        let _ = writeln!(
            s,
            "{} of {} runs (seed {}, fingerprint {}).\n",
            self.runs, self.count, self.seed, self.fingerprint
        );
        let [lo, hi] = self.success_rate_wilson95;
        let _ = writeln!(
            s,
            "**Success rate: {:.1} %** ({} of {} clean landings: on the platform, no safety \
             violation, motors cut before touchdown); 95 % Wilson interval [{:.1} %, {:.1} %].\n",
            100.0 * self.success_rate,
            self.successes,
            self.runs,
            100.0 * lo,
            100.0 * hi
        );
        let o = &self.outcomes;
        let _ = writeln!(s, "| outcome | runs |\n|---|---|");
        let _ = writeln!(
            s,
            "| clean | {} |\n| landed with safety violations | {} |\n| motors on at touchdown | {} |\n| not landed | {} |\n",
            o.clean, o.landed_with_violations, o.motors_on_at_touchdown, o.not_landed
        );
    }

    /// The table of the distributions over the runs: touchdown, margins and solve times.
    fn write_quantities(&self, s: &mut String) {
        use std::fmt::Write;
        let m = &self.measured;
        let rows: [(&str, &Percentiles, f64, usize); 6] = [
            ("touchdown error (cm)", &self.touchdown_error_m, 100.0, 1),
            ("impact speed (m/s)", &self.impact_speed_mps, 1.0, 2),
            (
                "sink at the cut − its limit (m/s, ≥ 0 within)",
                &self.cut_margin_mps,
                1.0,
                3,
            ),
            (
                "longest step solve per run (µs)",
                &m.run_max_step_us,
                1.0,
                0,
            ),
            (
                "longest horizontal solve per run (µs)",
                &m.run_max_horizontal_us,
                1.0,
                0,
            ),
            (
                "longest vertical solve per run (µs)",
                &m.run_max_vertical_us,
                1.0,
                0,
            ),
        ];
        let _ = writeln!(
            s,
            "| quantity | n | min | median | p90 | p99 | max |\n|---|---|---|---|---|---|---|"
        );
        for (name, p, scale, digits) in rows {
            let cells = [p.min, p.p50, p.p90, p.p99, p.max].map(|v| cell(v, scale, digits));
            let _ = writeln!(s, "| {name} | {} | {} |", p.n, cells.join(" | "));
        }
        let _ = writeln!(s);
    }

    /// The counts of what went wrong, the step budget and the wall time.
    fn write_counts(&self, s: &mut String, wall_s: Option<f64>) {
        use std::fmt::Write;
        let m = &self.measured;
        let _ = writeln!(
            s,
            "- motor cut sinking faster than its limit: {} runs\n- safety violations: {} steps in {} runs\n- aborts (go-arounds): {} in {} runs\n- in the water: {} runs\n- solver failures: {}\n- step budget {:.0} µs: {} runs over it (measured: the solve times vary with the machine and its load)\n- longest command delay of the compute model: {:.1} ms\n- wall time of the runs, summed: {:.1} s{}\n",
            self.cut_beyond_limit,
            self.violations,
            self.runs_with_violations,
            self.aborts,
            self.runs_with_aborts,
            self.crashed,
            self.solver_failures,
            m.step_budget_us,
            m.runs_over_budget,
            self.max_command_delay_ms,
            m.run_wall_s_total,
            wall_s.map_or(String::new(), |w| format!(
                "; this campaign's wall time {w:.1} s"
            ))
        );
    }
}

/// How many failed runs `report.md` lists (runs.csv has them all).
const LISTED_FAILURES: usize = 200;

/// A table cell: `v` times `scale` to `digits` decimals, or a dash when there is no value.
fn cell(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{:.digits$}", v * scale))
}

/// The failed runs' table (the first [`LISTED_FAILURES`]), each with why it failed and what
/// was drawn for it; or a line saying there is none.
fn write_failures(s: &mut String, failures: &[&RunRecord]) {
    use std::fmt::Write;
    if failures.is_empty() {
        let _ = writeln!(s, "No failed run.");
        return;
    }
    let _ = writeln!(
        s,
        "## Failed runs\n\nEach is replayed by `landing-sim failures/<run>.yaml`.\n"
    );
    let _ = writeln!(
        s,
        "| run | outcome | why | violations | aborts | touchdown error (m) | cut margin (m/s) | drawn |\n|---|---|---|---|---|---|---|---|"
    );
    for r in failures.iter().take(LISTED_FAILURES) {
        let drawn: Vec<String> = r
            .sampled
            .iter()
            .map(|(k, v)| format!("{k} = {}", short(v)))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.index,
            r.outcome.name(),
            r.why(),
            r.violations,
            r.aborts,
            cell(r.touchdown_error_m, 1.0, 3),
            cell(r.cut_margin_mps(), 1.0, 3),
            drawn.join(", ")
        );
    }
    if failures.len() > LISTED_FAILURES {
        let _ = writeln!(
            s,
            "\n… and {} more (runs.csv has them all).",
            failures.len() - LISTED_FAILURES
        );
    }
}

fn short(v: &Value) -> String {
    match v.as_f64() {
        Some(x) if v.is_f64() => format!("{x:.3}"),
        _ => crate::yaml::scalar(v),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_formula_at_known_points() {
        // 95 of 100: [0.8883, 0.9785] (Wilson 1927; e.g. Newcombe 1998, table I)
        let [lo, hi] = wilson95(95, 100);
        assert!(
            (lo - 0.8883).abs() < 1e-4 && (hi - 0.9785).abs() < 1e-4,
            "{lo} {hi}"
        );
        let [lo, hi] = wilson95(0, 10);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.2775).abs() < 1e-4, "{hi}");
        let [lo, hi] = wilson95(10, 10);
        assert!(
            (lo - 0.7225).abs() < 1e-4 && (hi - 1.0).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn percentiles_interpolate() {
        let p = Percentiles::of(vec![4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!((p.min, p.p50, p.max), (Some(1.0), Some(3.0), Some(5.0)));
        assert!((p.p90.unwrap() - 4.6).abs() < 1e-12);
        assert_eq!(Percentiles::of(vec![]).p50, None);
    }

    #[test]
    fn csv_fields_with_commas_and_quotes_survive() {
        let f = split_csv(&format!("1,{},x", quote("a,\"b\"")));
        assert_eq!(f, vec!["1", "a,\"b\"", "x"]);
    }
}
