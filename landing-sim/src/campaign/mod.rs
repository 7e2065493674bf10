//! Monte Carlo campaigns (`specs/campaigns/*.yaml`): a base scenario, distributions over its
//! fields by key path, a count and a seed. Run `i`'s scenario is a function of the campaign
//! file and `i` alone, so the results do not depend on how many threads or machines fly them
//! ([`execute`] in parallel, sharded with [`Shard`], combined by [`output::merge`]).
//!
//! ```yaml
//! name: paper
//! base: ../scenarios/moving_boat.yaml   # or an inline scenario mapping
//! count: 1000
//! seed: 1
//! set:                                  # fixed values on top of the base
//!   compute: { delay: fixed, fixed_ms: 20 }
//! vary:
//!   boat.speed: { uniform: [0, 5] }
//!   wind.speed: { normal: { mean: 5, std: 3, min: 0, max: 10 } }
//!   link.mean_latency_ms: { log_uniform: [40, 150] }
//!   boat.gnss: { choice: [rtk, standard] }
//!   plant.drone.k_w: { scale: { uniform: [0.85, 1.15] } }   # × the base value
//!   drone.vx: { same_as: boat.speed }
//! ```
//!
//! The base's `plant:` is resolved first (every parameter set to its value, the model's by
//! default), so `scale` works on plant parameters and the failure files carry every value.
//! Each run's `seed` is drawn from the campaign's seed and the run's index (unless `seed` is
//! varied), and its name is `<campaign>_<index>`. Every key draws from its own random stream
//! (the campaign seed, the run and the key), so adding a key does not change the others' draws.

pub mod output;
pub mod plots;
pub mod stats;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use serde::Deserialize;
use serde_json::Value;

use crate::scenario::{Scenario, ScenarioError};

/// A distribution of one scenario field.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform in `[low, high]`.
    Uniform([f64; 2]),
    /// Normal, optionally truncated to `[min, max]` (by rejection).
    Normal(NormalSpec),
    /// Log-uniform in `[low, high]` (`0 < low`).
    LogUniform([f64; 2]),
    /// One of the values, each equally likely (any YAML values: numbers, strings, mappings).
    Choice(Vec<Value>),
    /// The base scenario's value times a draw of the inner distribution.
    Scale(Box<Distribution>),
    /// The value this run drew (or the base has) at another key path.
    SameAs(String),
}

/// A normal distribution.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalSpec {
    /// Mean.
    pub mean: f64,
    /// Standard deviation (≥ 0).
    pub std: f64,
    /// Lower truncation bound.
    pub min: Option<f64>,
    /// Upper truncation bound.
    pub max: Option<f64>,
}

/// A campaign file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    name: String,
    #[serde(default)]
    description: String,
    base: Value,
    count: u64,
    seed: u64,
    #[serde(default)]
    set: BTreeMap<String, Value>,
    #[serde(default)]
    vary: BTreeMap<String, Distribution>,
}

/// A checked campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Name (prefix of the runs' names).
    pub name: String,
    /// What it shows.
    pub description: String,
    /// Number of runs.
    pub count: u64,
    /// Seed of every draw.
    pub seed: u64,
    /// The distributions, by key path, in key order.
    pub vary: BTreeMap<String, Distribution>,
    /// The base scenario (plant resolved), as a serialisable tree.
    base: Value,
    /// The campaign file's name (for errors).
    file: String,
    /// The campaign file's text (for errors).
    text: String,
}

/// The largest campaign.
pub const MAX_COUNT: u64 = 1_000_000;

impl Campaign {
    /// Reads and checks a campaign file; a relative `base` path is relative to its folder.
    pub fn load(path: &Path) -> Result<Self, Box<ScenarioError>> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            Box::new(ScenarioError::unlocated(
                &name,
                format!("cannot read the campaign file: {e}"),
            ))
        })?;
        Self::parse(&name, &text, path.parent().unwrap_or(Path::new(".")))
    }

    /// Parses and checks a campaign from `text` (`file` names it in errors, `dir` resolves a
    /// relative base path). Every run's scenario is drawn and checked, so a campaign that would
    /// fail half-way is refused before it starts.
    pub fn parse(file: &str, text: &str, dir: &Path) -> Result<Self, Box<ScenarioError>> {
        let options = serde_saphyr::options! { with_snippet: false };
        let c: CampaignFile = serde_saphyr::from_str_with_options(text, options).map_err(|e| {
            Box::new(ScenarioError::from_yaml(file, text, &e).with_help(CAMPAIGN_HELP))
        })?;
        let at = Located { file, text };
        check_count_and_name(&c, &at)?;
        let mut base = base_tree(&c.base, dir, &at)?;
        apply_set(&mut base, &c.set, &at)?;
        check_vary(&c.vary, &base, &at)?;
        let campaign = Self {
            name: c.name,
            description: c.description,
            count: c.count,
            seed: c.seed,
            vary: c.vary,
            base,
            file: file.to_string(),
            text: text.to_string(),
        };
        // every run's scenario must be valid; the first that is not is reported at the key
        // that made it so
        for i in 0..campaign.count {
            campaign.draw(i)?;
        }
        Ok(campaign)
    }

    /// The seed of run `index`'s scenario (its random sources), unless `seed` is varied.
    pub fn run_seed(&self, index: u64) -> u64 {
        mix(self.seed, index.wrapping_add(0x5EED))
    }

    /// Run `index`'s drawn values, by key path (in key order).
    pub fn sample(&self, index: u64) -> Vec<(String, Value)> {
        let mut drawn: Vec<(String, Value)> = Vec::with_capacity(self.vary.len());
        for (key, d) in &self.vary {
            let mut rng = rand::rngs::StdRng::seed_from_u64(mix(
                mix(self.seed, index),
                fnv1a(key.as_bytes()),
            ));
            let base = get(&self.base, key);
            let v = match d {
                Distribution::SameAs(_) => Value::Null, // resolved below
                d => draw(d, &mut rng, base),
            };
            drawn.push((key.clone(), v));
        }
        for i in 0..drawn.len() {
            if let Distribution::SameAs(other) = &self.vary[&drawn[i].0] {
                let v = drawn
                    .iter()
                    .find(|(k, _)| k == other)
                    .map(|(_, v)| v.clone())
                    .or_else(|| get(&self.base, other).cloned())
                    .unwrap_or(Value::Null);
                drawn[i].1 = v;
            }
        }
        drawn
    }

    /// Run `index`'s scenario (as YAML that reads back to it, and parsed), or the campaign key
    /// that made it invalid.
    pub fn draw(&self, index: u64) -> Result<(String, Scenario), Box<ScenarioError>> {
        let mut v = self.base.clone();
        set(&mut v, "name", Value::String(self.run_name(index)));
        set(&mut v, "seed", Value::from(self.run_seed(index)));
        let sampled = self.sample(index);
        for (key, value) in &sampled {
            let integer = get(&v, key).is_some_and(|x| x.is_u64() || x.is_i64());
            let value = match value.as_f64() {
                Some(f) if integer && value.is_f64() => {
                    if f >= 0.0 {
                        Value::from(f.round() as u64)
                    } else {
                        Value::from(f.round() as i64)
                    }
                }
                _ => value.clone(),
            };
            set(&mut v, key, value);
        }
        let text = crate::yaml::to_yaml(&v);
        let name = format!("{}.yaml", self.run_name(index));
        match Scenario::parse(&name, &text) {
            // the canonical text (floats where the scenario has floats), which reads back to
            // the same scenario (tested)
            Ok(s) => Ok((s.to_yaml(), s)),
            Err(e) => {
                // at the varied key the message names, else at `vary`
                let key = key_named(self.vary.keys(), &e.message)
                    .map(|k| vec!["vary", k.as_str()])
                    .unwrap_or_else(|| vec!["vary"]);
                Err(Box::new(
                    ScenarioError::at_key(
                        &self.file,
                        &self.text,
                        &key,
                        format!(
                            "gives run {index} an invalid scenario: {} (drawn: {})",
                            e.message,
                            sampled
                                .iter()
                                .map(|(k, v)| format!("{k} = {}", crate::yaml::scalar(v)))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                    .with_help(CAMPAIGN_HELP),
                ))
            }
        }
    }

    /// The name of run `index`: `<campaign>_<index>`, zero-padded to four digits at least.
    pub fn run_name(&self, index: u64) -> String {
        format!("{}_{}", self.name, self.index_label(index))
    }

    /// Run `index` zero-padded to the width of the largest index (at least four digits).
    pub fn index_label(&self, index: u64) -> String {
        output::index_label(self.count, index)
    }

    /// A digest of everything that determines the runs (base, distributions, count, seed):
    /// shards are merged only if they agree on it.
    pub fn fingerprint(&self) -> String {
        let vary: Vec<String> = self
            .vary
            .iter()
            .map(|(k, d)| format!("{k}={d:?}"))
            .collect();
        let all = format!(
            "{}|{}|{}|{}|{}",
            self.name,
            self.count,
            self.seed,
            self.base,
            vary.join(";")
        );
        format!("{:016x}", fnv1a(all.as_bytes()))
    }
}

const CAMPAIGN_HELP: &str = "see the campaign files in specs/campaigns/ and docs/campaigns.md";

/// The campaign file being parsed, to locate its errors at a key.
struct Located<'a> {
    file: &'a str,
    text: &'a str,
}

impl Located<'_> {
    /// The error `msg` at the value of the key `path`, with the campaign help.
    fn at(&self, path: &[&str], msg: String) -> Box<ScenarioError> {
        Box::new(ScenarioError::at_key(self.file, self.text, path, msg).with_help(CAMPAIGN_HELP))
    }
}

/// Checks the campaign's `count` (in `[1, MAX_COUNT]`) and `name` (a word).
fn check_count_and_name(c: &CampaignFile, at: &Located) -> Result<(), Box<ScenarioError>> {
    if c.count == 0 || c.count > MAX_COUNT {
        return Err(at.at(
            &["count"],
            format!("must be in [1, {MAX_COUNT}], got {}", c.count),
        ));
    }
    if c.name.is_empty()
        || !c
            .name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || "_-".contains(ch))
    {
        return Err(at.at(
            &["name"],
            "must be a non-empty word of letters, digits, `_` and `-`".into(),
        ));
    }
    Ok(())
}

/// The base scenario (a path relative to `dir`, or inline) with its plant resolved, as a
/// tree.
fn base_tree(base: &Value, dir: &Path, at: &Located) -> Result<Value, Box<ScenarioError>> {
    let mut base = match base {
        Value::String(p) => {
            let p = PathBuf::from(p);
            let p = if p.is_relative() { dir.join(p) } else { p };
            Scenario::load(&p)
                .map_err(|e| at.at(&["base"], format!("is not a valid scenario: {}", e.short())))?
        }
        Value::Object(_) => {
            let text = crate::yaml::to_yaml(base);
            Scenario::parse("base", &text)
                .map_err(|e| at.at(&["base"], format!("is not a valid scenario: {}", e.message)))?
        }
        _ => {
            return Err(at.at(
                &["base"],
                "must be a scenario file's path or an inline scenario mapping".into(),
            ));
        }
    };
    base.plant = base.plant.resolved();
    serde_json::to_value(&base).map_err(|e| at.at(&["base"], e.to_string()))
}

/// Sets the `set:` values on `base`, each at a key path, and checks that the base is still a
/// valid scenario (the error at the key it names, else at `set`).
fn apply_set(
    base: &mut Value,
    values: &BTreeMap<String, Value>,
    at: &Located,
) -> Result<(), Box<ScenarioError>> {
    for (key, value) in values {
        if key.is_empty() || key.split('.').any(str::is_empty) || key == "name" {
            return Err(at.at(
                &["set", key.as_str()],
                "is not a key path like `wind.speed` (or is `name`)".into(),
            ));
        }
        set(base, key, value.clone());
    }
    if !values.is_empty() {
        let text = crate::yaml::to_yaml(base);
        Scenario::parse("base", &text).map_err(|e| {
            let msg = format!("makes the base invalid: {}", e.message);
            match key_named(values.keys(), &e.message) {
                Some(k) => at.at(&["set", k.as_str()], msg),
                None => at.at(&["set"], msg),
            }
        })?;
    }
    Ok(())
}

/// Checks every `vary:` key path and its distribution's parameters.
fn check_vary(
    vary: &BTreeMap<String, Distribution>,
    base: &Value,
    at: &Located,
) -> Result<(), Box<ScenarioError>> {
    for (key, d) in vary {
        let here = ["vary", key.as_str()];
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(at.at(&here, "is not a key path like `wind.speed`".into()));
        }
        if matches!(key.as_str(), "name") {
            return Err(at.at(
                &here,
                "cannot be varied (runs are named by their index)".into(),
            ));
        }
        check_distribution(d, base, key, vary).map_err(|m| at.at(&here, m))?;
    }
    Ok(())
}

/// The first of `keys` that a scenario error `message` names (as `` `a.b` `` or by its last
/// part as ``field `b` ``).
fn key_named<'k>(mut keys: impl Iterator<Item = &'k String>, message: &str) -> Option<&'k String> {
    keys.find(|k| {
        message.contains(&format!("`{k}`"))
            || k.rsplit('.')
                .next()
                .is_some_and(|last| message.contains(&format!("field `{last}`")))
    })
}

/// Parameter checks of a distribution at `key`.
fn check_distribution(
    d: &Distribution,
    base: &Value,
    key: &str,
    vary: &BTreeMap<String, Distribution>,
) -> Result<(), String> {
    match d {
        Distribution::Uniform([lo, hi]) => check_uniform(*lo, *hi),
        Distribution::LogUniform([lo, hi]) => check_log_uniform(*lo, *hi),
        Distribution::Normal(n) => check_normal(n),
        Distribution::Choice(v) if v.is_empty() => Err("choice needs at least one value".into()),
        Distribution::Choice(_) => Ok(()),
        Distribution::Scale(inner) => check_scale(inner, base, key, vary),
        Distribution::SameAs(other) => check_same_as(other, base, key, vary),
    }
}

/// `uniform: [lo, hi]` needs finite bounds in order.
fn check_uniform(lo: f64, hi: f64) -> Result<(), String> {
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(format!(
            "uniform needs finite low <= high, got [{lo}, {hi}]"
        ));
    }
    Ok(())
}

/// `log_uniform: [lo, hi]` needs finite positive bounds in order.
fn check_log_uniform(lo: f64, hi: f64) -> Result<(), String> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
        return Err(format!(
            "log_uniform needs 0 < low <= high, got [{lo}, {hi}]"
        ));
    }
    Ok(())
}

/// `normal` needs a finite mean and std ≥ 0, and truncation bounds its rejection can meet.
fn check_normal(n: &NormalSpec) -> Result<(), String> {
    if !(n.mean.is_finite() && n.std.is_finite() && n.std >= 0.0) {
        return Err(format!(
            "normal needs a finite mean and std >= 0, got mean {} std {}",
            n.mean, n.std
        ));
    }
    let (lo, hi) = (
        n.min.unwrap_or(f64::NEG_INFINITY),
        n.max.unwrap_or(f64::INFINITY),
    );
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return Err(format!("normal needs min < max, got [{lo}, {hi}]"));
    }
    if !normal_reaches(n, lo, hi) {
        return Err("normal's [min, max] is out of reach of its mean and std".into());
    }
    Ok(())
}

/// Whether the rejection can succeed: the bounds `[lo, hi]` within 6 std of the mean.
fn normal_reaches(n: &NormalSpec, lo: f64, hi: f64) -> bool {
    let z = |b: f64| {
        if n.std > 0.0 {
            (b - n.mean) / n.std
        } else {
            (b - n.mean).signum() * f64::INFINITY
        }
    };
    !(z(lo) > 6.0 || z(hi) < -6.0 || (n.std == 0.0 && !(lo..=hi).contains(&n.mean)))
}

/// `scale` takes a continuous distribution and a number at `key` in the base.
fn check_scale(
    inner: &Distribution,
    base: &Value,
    key: &str,
    vary: &BTreeMap<String, Distribution>,
) -> Result<(), String> {
    if matches!(
        inner,
        Distribution::Scale(_) | Distribution::SameAs(_) | Distribution::Choice(_)
    ) {
        return Err("scale takes uniform, normal or log_uniform".into());
    }
    check_distribution(inner, base, key, vary)?;
    if !get(base, key).is_some_and(Value::is_number) {
        return Err(format!(
            "scale needs a number at `{key}` in the base scenario"
        ));
    }
    Ok(())
}

/// `same_as: other` names another key, varied (not by `same_as`) or in the base.
fn check_same_as(
    other: &str,
    base: &Value,
    key: &str,
    vary: &BTreeMap<String, Distribution>,
) -> Result<(), String> {
    if other == key {
        return Err("same_as names its own key".into());
    }
    match vary.get(other) {
        Some(Distribution::SameAs(_)) => {
            Err(format!("same_as `{other}`, which is itself a same_as"))
        }
        Some(_) => Ok(()),
        None if get(base, other).is_some() => Ok(()),
        None => Err(format!(
            "same_as `{other}`, which is neither varied nor in the base scenario"
        )),
    }
}

/// A draw of `d` (not `same_as`); `base` is the base scenario's value at the key.
fn draw(d: &Distribution, rng: &mut impl Rng, base: Option<&Value>) -> Value {
    let f = |x: f64| Value::from(x);
    match d {
        Distribution::Uniform([lo, hi]) => f(if lo == hi {
            *lo
        } else {
            rng.random_range(*lo..=*hi)
        }),
        Distribution::LogUniform([lo, hi]) => f(if lo == hi {
            *lo
        } else {
            rng.random_range(lo.ln()..=hi.ln()).exp()
        }),
        Distribution::Normal(n) => {
            let (lo, hi) = (
                n.min.unwrap_or(f64::NEG_INFINITY),
                n.max.unwrap_or(f64::INFINITY),
            );
            let mut x = n.mean;
            for _ in 0..100_000 {
                // Box–Muller
                let u1: f64 = 1.0 - rng.random::<f64>();
                let u2: f64 = rng.random();
                x = n.mean + n.std * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                if (lo..=hi).contains(&x) {
                    break;
                }
            }
            f(x.clamp(lo, hi))
        }
        Distribution::Choice(v) => v[rng.random_range(0..v.len())].clone(),
        Distribution::Scale(inner) => {
            let m = base.and_then(Value::as_f64).unwrap_or(f64::NAN);
            let s = draw(inner, rng, None).as_f64().unwrap_or(f64::NAN);
            f(m * s)
        }
        Distribution::SameAs(_) => Value::Null,
    }
}

/// The value at a dotted key path.
fn get<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.')
        .try_fold(v, |v, k| v.get(k))
        .filter(|v| !v.is_null())
}

/// Sets the value at a dotted key path, creating the mappings on the way.
fn set(v: &mut Value, path: &str, value: Value) {
    let mut cur = v;
    for k in path.split('.') {
        if !cur.is_object() {
            *cur = Value::Object(Default::default());
        }
        cur = cur
            .as_object_mut()
            .map(|m| m.entry(k.to_string()).or_insert(Value::Null))
            .expect("an object");
    }
    *cur = value;
}

/// SplitMix64 of `a` combined with `b`.
fn mix(a: u64, b: u64) -> u64 {
    mpcgen_runtime::sim::derive_seed(a, b)
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Which runs a process flies: shard `index` of `count` takes the contiguous slice
/// `[index·n/count, (index+1)·n/count)` of the `n` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole campaign.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` (0-based `I < N`).
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard must be I/N, got `{s}`"))?;
        let (i, n): (u64, u64) = match (i.trim().parse(), n.trim().parse()) {
            (Ok(i), Ok(n)) => (i, n),
            _ => return Err(format!("--shard must be I/N with integers, got `{s}`")),
        };
        Self::new(i, n)
    }

    /// Shard `index` of `count`.
    pub fn new(index: u64, count: u64) -> Result<Self, String> {
        if count == 0 || index >= count {
            return Err(format!("shard {index}/{count}: needs 0 <= I < N"));
        }
        Ok(Self { index, count })
    }

    /// The shard from the environment of a cluster's array job, when no `--shard` is given:
    /// Slurm's `SLURM_ARRAY_TASK_ID` (less `SLURM_ARRAY_TASK_MIN`, if set) of
    /// `SLURM_ARRAY_TASK_COUNT`, or Kubernetes' `JOB_COMPLETION_INDEX` of `shards` (the
    /// job's `completions`, given with `--shards`).
    pub fn from_env(
        get: impl Fn(&str) -> Option<String>,
        shards: Option<u64>,
    ) -> Result<Option<Self>, String> {
        let num = |k: &str| -> Result<Option<u64>, String> {
            get(k)
                .map(|v| {
                    v.trim()
                        .parse::<u64>()
                        .map_err(|_| format!("{k}={v} is not a number"))
                })
                .transpose()
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let n = num("SLURM_ARRAY_TASK_COUNT")?
                .or(shards)
                .ok_or("SLURM_ARRAY_TASK_ID is set but not SLURM_ARRAY_TASK_COUNT (or --shards)")?;
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let i = id
                .checked_sub(min)
                .ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?;
            return Self::new(i, n).map(Some);
        }
        if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            let n = shards
                .ok_or("JOB_COMPLETION_INDEX is set: give the job's completions with --shards N")?;
            return Self::new(i, n).map(Some);
        }
        Ok(None)
    }

    /// The runs of this shard out of `n`.
    pub fn range(&self, n: u64) -> std::ops::Range<u64> {
        let at = |i: u64| ((i as u128 * n as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// Runs `indices` of `campaign` on `jobs` threads (all cores if `None`), calling `progress`
/// after each run with whether it succeeded; the records come back in index order, so the
/// results do not depend on `jobs`.
pub fn execute(
    campaign: &Campaign,
    indices: std::ops::Range<u64>,
    jobs: Option<usize>,
    progress: &(dyn Fn(bool) + Sync),
) -> Result<Vec<stats::RunRecord>, String> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| format!("cannot start the worker threads: {e}"))?;
    pool.install(|| {
        indices
            .into_par_iter()
            .map(|i| {
                let (text, scenario) = campaign.draw(i).map_err(|e| e.short())?;
                let run = crate::run(&scenario)
                    .map_err(|e| format!("run {i} ({}): {e}", campaign.run_name(i)))?;
                let record =
                    stats::RunRecord::new(i, campaign.sample(i), &scenario, &run.summary, text);
                progress(record.success());
                Ok(record)
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: &str = "name: c\ncount: 20\nseed: 3\nbase:\n  name: b\n  seed: 1\n  duration_s: 20\n  boat: { speed: 3.0 }\n  drone: { x: -10, y: 2, z: 7, vx: 3.0 }\nvary:\n  wind.speed: { uniform: [0, 8] }\n  boat.speed: { log_uniform: [1, 4] }\n";

    #[test]
    fn a_key_draws_the_same_whatever_the_other_keys() {
        let a = Campaign::parse("a.yaml", C, Path::new(".")).unwrap();
        let more = C.replace(
            "vary:\n",
            "vary:\n  link.jitter_ms: { normal: { mean: 20, std: 5, min: 0 } }\n",
        );
        let b = Campaign::parse("b.yaml", &more, Path::new(".")).unwrap();
        for i in 0..20 {
            let (sa, sb) = (a.draw(i).unwrap().1, b.draw(i).unwrap().1);
            assert_eq!(sa.wind.speed, sb.wind.speed);
            assert_eq!(sa.boat.speed, sb.boat.speed);
            assert_eq!(sa.seed, sb.seed);
            assert!((0.0..=8.0).contains(&sa.wind.speed));
            assert!((1.0..=4.0).contains(&sa.boat.speed));
            assert!(sb.link.jitter_ms >= 0.0);
        }
        // the runs differ from one another
        assert_ne!(
            a.draw(0).unwrap().1.wind.speed,
            a.draw(1).unwrap().1.wind.speed
        );
        assert_ne!(a.run_seed(0), a.run_seed(1));
    }

    #[test]
    fn shards_cover_every_run_once() {
        for n in [1u64, 7, 1000] {
            for count in [1u64, 3, 16] {
                let mut all: Vec<u64> = (0..count)
                    .flat_map(|i| Shard::new(i, count).unwrap().range(n))
                    .collect();
                all.sort();
                assert_eq!(all, (0..n).collect::<Vec<_>>());
            }
        }
        assert!(Shard::parse("2/2").is_err());
        assert!(Shard::parse("1of2").is_err());
        let env = |k: &str| match k {
            "JOB_COMPLETION_INDEX" => Some("3".to_string()),
            _ => None,
        };
        assert!(Shard::from_env(env, None).is_err());
        assert_eq!(
            Shard::from_env(env, Some(4)).unwrap(),
            Some(Shard { index: 3, count: 4 })
        );
    }

    #[test]
    fn shipped_scenarios_and_campaign_draws_survive_the_yaml_round_trip() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs");
        for e in std::fs::read_dir(root.join("scenarios")).unwrap().flatten() {
            let s = Scenario::load(&e.path()).unwrap();
            let back = Scenario::parse("back.yaml", &s.to_yaml())
                .unwrap_or_else(|e| panic!("{}\n{}", e.short(), s.to_yaml()));
            assert_eq!(back, s, "{}", e.path().display());
        }
        for name in ["paper.yaml", "harsh.yaml"] {
            let c = Campaign::load(&root.join("campaigns").join(name)).unwrap();
            for i in [0, 1, c.count - 1] {
                let (text, s) = c.draw(i).unwrap();
                assert_eq!(Scenario::parse("back.yaml", &text).unwrap(), s);
                assert_eq!(s.to_yaml(), text);
            }
        }
    }
}
