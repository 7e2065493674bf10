//! A campaign's output folder: `campaign.json` (what was run: the marker that the folder is a
//! campaign's), `runs.csv`, `summary.json`, `report.md`, `failures/run_NNNN.yaml` and the PNG
//! plots ([`super::plots`]).
//!
//! A folder is written only if it is empty, absent, or was written by a campaign (it holds a
//! `campaign.json`); in that last case the campaign's files are replaced and its old failure
//! files removed, nothing else is touched.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::stats::{self, CampaignSummary, RunRecord};
use super::{Campaign, Shard};

/// `campaign.json`: what a folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Campaign name.
    pub campaign: String,
    /// The campaign's digest.
    pub fingerprint: String,
    /// Runs in the whole campaign.
    pub count: u64,
    /// The campaign's seed.
    pub seed: u64,
    /// The controller period (µs).
    pub step_budget_us: f64,
    /// The runs in this folder: `[first, end)`, or the runs of the merged shards.
    pub runs: [u64; 2],
    /// This folder's shard (`[index, count]`), `[0, 1]` for a whole campaign or a merge.
    pub shard: [u64; 2],
    /// The folders merged into this one (empty unless a merge).
    #[serde(default)]
    pub merged_from: Vec<String>,
}

const MANIFEST: &str = "campaign.json";

/// Checks that `dir` may be written: absent, empty, or a campaign's folder.
pub fn check_out_dir(dir: &Path) -> Result<(), String> {
    match std::fs::read_dir(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(format!("cannot read {}: {e}", dir.display())),
        Ok(mut entries) => {
            if entries.next().is_none() || dir.join(MANIFEST).is_file() {
                Ok(())
            } else {
                Err(format!(
                    "{} is not empty and was not written by a campaign (no {MANIFEST}): \
                     refusing to write into it",
                    dir.display()
                ))
            }
        }
    }
}

/// Writes the campaign's files for `records` into `dir` (checked by [`check_out_dir`]);
/// returns the summary.
pub fn write(
    dir: &Path,
    manifest: &Manifest,
    keys: &[String],
    records: &[RunRecord],
    label: &dyn Fn(u64) -> String,
    wall_s: Option<f64>,
    plots: bool,
) -> Result<CampaignSummary, String> {
    check_out_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    // the marker first, so a folder half-written is still recognised as a campaign's
    write_json(&dir.join(MANIFEST), manifest)?;
    let fdir = dir.join("failures");
    remove_old_failures(&fdir)?;
    let mut sorted: Vec<&RunRecord> = records.iter().collect();
    sorted.sort_by_key(|r| r.index);
    let failures: Vec<&RunRecord> = sorted.iter().copied().filter(|r| !r.success()).collect();
    if !failures.is_empty() {
        std::fs::create_dir_all(&fdir).map_err(|e| io(&fdir, e))?;
    }
    write_runs(dir, manifest, keys, &sorted, label)?;
    let summary = CampaignSummary::of(
        &manifest.campaign,
        &manifest.fingerprint,
        manifest.count,
        manifest.seed,
        manifest.step_budget_us,
        records,
    );
    write_json(&dir.join("summary.json"), &summary)?;
    write_file(&dir.join("report.md"), summary.report(&failures, wall_s))?;
    if plots {
        super::plots::write_plots(records, dir)?;
    }
    Ok(summary)
}

/// An I/O error on `p`, as the commands report it.
fn io(p: &Path, e: std::io::Error) -> String {
    format!("{}: {e}", p.display())
}

/// Writes `contents` to the file `p`.
fn write_file(p: &Path, contents: impl AsRef<[u8]>) -> Result<(), String> {
    std::fs::write(p, contents).map_err(|e| io(p, e))
}

/// Writes `value` to the file `p` as pretty JSON with a final newline.
fn write_json(p: &Path, value: &impl Serialize) -> Result<(), String> {
    let json = serde_json::to_string_pretty(value).map_err(|e| e.to_string())? + "\n";
    write_file(p, json)
}

/// Removes the `run_*.yaml` failure files an earlier campaign left in `fdir` (and nothing
/// else).
fn remove_old_failures(fdir: &Path) -> Result<(), String> {
    if fdir.is_dir() {
        for e in std::fs::read_dir(fdir).map_err(|e| io(fdir, e))?.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with("run_") && name.ends_with(".yaml") {
                std::fs::remove_file(e.path()).map_err(|er| io(&e.path(), er))?;
            }
        }
    }
    Ok(())
}

/// Writes `runs.csv` for the `sorted` records, and each failed run's replayable scenario.
fn write_runs(
    dir: &Path,
    manifest: &Manifest,
    keys: &[String],
    sorted: &[&RunRecord],
    label: &dyn Fn(u64) -> String,
) -> Result<(), String> {
    let mut csv = stats::csv_header(keys) + "\n";
    for r in sorted {
        let file = if r.success() {
            String::new()
        } else {
            write_failure(dir, manifest, r, label)?
        };
        csv.push_str(&stats::csv_row(r, &file));
        csv.push('\n');
    }
    write_file(&dir.join("runs.csv"), csv)
}

/// Writes failed run `r`'s scenario (if it has one) to `failures/run_NNNN.yaml` under a
/// comment saying how to replay it; returns that file's name relative to `dir`.
fn write_failure(
    dir: &Path,
    manifest: &Manifest,
    r: &RunRecord,
    label: &dyn Fn(u64) -> String,
) -> Result<String, String> {
    let name = format!("failures/run_{}.yaml", label(r.index));
    if !r.scenario_yaml.is_empty() {
        let p = dir.join(&name);
        let text = format!(
            "# run {} of campaign `{}` ({}): {}; replay with `landing-sim {}`\n{}",
            r.index,
            manifest.campaign,
            manifest.fingerprint,
            r.outcome.name(),
            p.display(),
            r.scenario_yaml
        );
        write_file(&p, text)?;
    }
    Ok(name)
}

/// The manifest of `campaign`'s `shard`.
pub fn manifest(campaign: &Campaign, shard: Shard) -> Manifest {
    let r = shard.range(campaign.count);
    Manifest {
        campaign: campaign.name.clone(),
        fingerprint: campaign.fingerprint(),
        count: campaign.count,
        seed: campaign.seed,
        step_budget_us: ship_landing::vertical::DT * 1e6,
        runs: [r.start, r.end],
        shard: [shard.index, shard.count],
        merged_from: Vec::new(),
    }
}

/// Combines the shard folders `dirs` (each written by `landing-sim campaign --shard`) into
/// `out`: the same `runs.csv`, `summary.json` and failure files as one unsharded run. The
/// shards must be of the same campaign and together hold every run exactly once.
pub fn merge(dirs: &[PathBuf], out: &Path, plots: bool) -> Result<CampaignSummary, String> {
    if dirs.is_empty() {
        return Err("merge needs at least one shard folder".into());
    }
    let (mut m, keys, mut records) = read_shards(dirs)?;
    records.sort_by_key(|r| r.index);
    check_every_run_once(&records, m.count)?;
    m.runs = [0, m.count];
    m.shard = [0, 1];
    m.merged_from = dirs.iter().map(|d| d.display().to_string()).collect();
    let count = m.count;
    write(
        out,
        &m,
        &keys,
        &records,
        &|i| index_label(count, i),
        None,
        plots,
    )
}

/// Reads the shard folders `dirs` (at least one) of one campaign: the first one's manifest,
/// the drawn keys they share, and all their records with their failure files' scenarios.
fn read_shards(dirs: &[PathBuf]) -> Result<(Manifest, Vec<String>, Vec<RunRecord>), String> {
    let mut manifest: Option<Manifest> = None;
    let mut keys: Option<Vec<String>> = None;
    let mut records: Vec<RunRecord> = Vec::new();
    for d in dirs {
        let m = read_manifest(d)?;
        if let Some(first) = &manifest {
            check_same_campaign(first, &m, d, &dirs[0])?;
        }
        let (k, mut r) = stats::parse_csv(&read_in(d, "runs.csv")?)
            .map_err(|e| format!("{}: {e}", d.display()))?;
        if keys.as_ref().is_some_and(|prev| *prev != k) {
            return Err(format!("{}: runs.csv has other columns", d.display()));
        }
        read_failures(d, m.count, &mut r)?;
        keys = Some(k);
        records.extend(r);
        if manifest.is_none() {
            manifest = Some(m);
        }
    }
    let manifest = manifest.expect("one shard at least");
    Ok((manifest, keys.unwrap_or_default(), records))
}

/// The text of the file `name` in the folder `d`.
fn read_in(d: &Path, name: &str) -> Result<String, String> {
    let p = d.join(name);
    std::fs::read_to_string(&p).map_err(|e| io(&p, e))
}

/// The manifest of the campaign folder `d`.
fn read_manifest(d: &Path) -> Result<Manifest, String> {
    if !d.join(MANIFEST).is_file() {
        return Err(format!(
            "{} is not a campaign's folder (no {MANIFEST})",
            d.display()
        ));
    }
    serde_json::from_str(&read_in(d, MANIFEST)?)
        .map_err(|e| format!("{}: {e}", d.join(MANIFEST).display()))
}

/// Checks that shard `d`'s manifest `m` is of the same campaign as the `first` shard's
/// (`first_dir`).
fn check_same_campaign(
    first: &Manifest,
    m: &Manifest,
    d: &Path,
    first_dir: &Path,
) -> Result<(), String> {
    if first.fingerprint != m.fingerprint || first.count != m.count {
        return Err(format!(
            "{} is campaign `{}` ({}), not `{}` ({}) like {}",
            d.display(),
            m.campaign,
            m.fingerprint,
            first.campaign,
            first.fingerprint,
            first_dir.display()
        ));
    }
    Ok(())
}

/// Reads the failed records' scenarios from shard `d`'s failure files (of a campaign of
/// `count`), without their comment line.
fn read_failures(d: &Path, count: u64, records: &mut [RunRecord]) -> Result<(), String> {
    for rec in records.iter_mut().filter(|r| !r.success()) {
        let label = index_label(count, rec.index);
        rec.scenario_yaml = read_in(d, &format!("failures/run_{label}.yaml"))?
            .lines()
            .filter(|l| !l.starts_with("# run "))
            .map(|l| format!("{l}\n"))
            .collect();
    }
    Ok(())
}

/// Checks that the `sorted` records hold every run of a campaign of `count` exactly once.
fn check_every_run_once(sorted: &[RunRecord], count: u64) -> Result<(), String> {
    for (expected, r) in (0..count).zip(sorted) {
        if r.index != expected {
            return Err(if r.index < expected {
                format!("run {} is in two shards", r.index)
            } else {
                format!("run {expected} is in no shard given")
            });
        }
    }
    if sorted.len() as u64 != count {
        return Err(if (sorted.len() as u64) < count {
            format!("run {} is in no shard given", sorted.len())
        } else {
            format!("{} runs for a campaign of {}", sorted.len(), count)
        });
    }
    Ok(())
}

/// Run `index` of a campaign of `count` zero-padded (at least four digits).
pub fn index_label(count: u64, index: u64) -> String {
    let width = count.saturating_sub(1).to_string().len().max(4);
    format!("{index:0width$}")
}
