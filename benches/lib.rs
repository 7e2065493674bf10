//! Instances and timing helpers shared by the benchmarks of the generated flagship solvers.
//!
//! The benchmarks (`cargo bench -p mpcgen-benches`) time the generated solvers against Clarabel
//! on the same instances, at the horizons N = 10, 20, 40, 80 (vertical) and 10, 20, 40
//! (horizontal). The variants at N ≠ 40 are generated from `benches/specs/`, which
//! `benches/specs/derive.sh` derives from the flagship spec.
#![warn(missing_docs)]

use std::path::{Path, PathBuf};
use std::time::Instant;

/// One solve of a recorded closed loop (`landing-sim --record-inputs`): what the flight loop
/// gave the solver.
#[derive(Debug, Clone)]
pub struct RecordedSolve {
    /// The solver had started cold (created or reset) just before this solve.
    pub reset: bool,
    /// The flight loop asked for the full SQP instead of one real-time iteration.
    pub converge: bool,
    /// The initial state, in the recording's state order.
    pub x0: Vec<f64>,
    /// The online parameters of stages 0 … N (non-finite numbers, written as `null`, are NaN).
    pub online: Vec<Vec<f64>>,
}

/// A recorded closed-loop sequence of one problem: the `mpcgen-inputs-1` files under
/// `benches/recordings/<scenario>/<problem>.jsonl`, written by
/// `landing-sim SCENARIO --record-inputs DIR` (format: `landing-sim/src/record.rs`).
#[derive(Debug, Clone)]
pub struct Recording {
    /// The scenario it was recorded on (the folder's name).
    pub scenario: String,
    /// The problem (`vertical`, `horizontal`).
    pub problem: String,
    /// The horizon it was recorded at.
    pub n: usize,
    /// The state names, in the order of `x0`.
    pub states: Vec<String>,
    /// The online-parameter names, in the order of each stage.
    pub online: Vec<String>,
    /// The solves, in the order of the run.
    pub solves: Vec<RecordedSolve>,
}

impl Recording {
    /// Reads one recording file.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines().enumerate();
        let bad = |line: usize, what: &str| format!("{}:{}: {what}", path.display(), line + 1);
        let (_, head) = lines.next().ok_or_else(|| bad(0, "empty recording"))?;
        let head: serde_json::Value =
            serde_json::from_str(head).map_err(|e| bad(0, &e.to_string()))?;
        if head["format"] != "mpcgen-inputs-1" {
            return Err(bad(0, "not an mpcgen-inputs-1 recording"));
        }
        let names = |key: &str| -> Vec<String> {
            head[key]
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|v| v.as_str().map(String::from))
                        .collect()
                })
                .unwrap_or_default()
        };
        let mut solves = Vec::new();
        for (i, line) in lines {
            let v: serde_json::Value =
                serde_json::from_str(line).map_err(|e| bad(i, &e.to_string()))?;
            solves.push(RecordedSolve {
                reset: v["reset"].as_bool().ok_or_else(|| bad(i, "no reset"))?,
                converge: v["converge"].as_bool().unwrap_or(false),
                x0: numbers(&v["x0"]).ok_or_else(|| bad(i, "no x0"))?,
                online: v["online"]
                    .as_array()
                    .ok_or_else(|| bad(i, "no online"))?
                    .iter()
                    .map(|s| numbers(s).ok_or_else(|| bad(i, "bad online stage")))
                    .collect::<Result<_, _>>()?,
            });
        }
        Ok(Self {
            scenario: path
                .parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            problem: head["problem"].as_str().unwrap_or_default().to_string(),
            n: head["n"].as_u64().unwrap_or(0) as usize,
            states: names("states"),
            online: names("online"),
            solves,
        })
    }

    /// Every shipped recording of `problem`, one per scenario, in the scenarios' order.
    pub fn shipped(problem: &str) -> Vec<Self> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings");
        let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| e.ok().map(|e| e.path().join(format!("{problem}.jsonl"))))
            .filter(|p| p.is_file())
            .collect();
        paths.sort();
        paths
            .iter()
            .map(|p| Self::read(p).unwrap_or_else(|e| panic!("{e}")))
            .collect()
    }
}

impl RecordedSolve {
    /// The online parameters of stage `k` of a horizon other than the recorded one: the
    /// recorded stage `k` where there is one, else the recorded terminal stage (so a recording
    /// at N = 40 drives the variants at N = 10, 20 and 80).
    pub fn stage(&self, k: usize) -> &[f64] {
        &self.online[k.min(self.online.len() - 1)]
    }
}

/// The numbers of a JSON array, `null` read as NaN.
fn numbers(v: &serde_json::Value) -> Option<Vec<f64>> {
    v.as_array()?
        .iter()
        .map(|x| {
            if x.is_null() {
                Some(f64::NAN)
            } else {
                x.as_f64()
            }
        })
        .collect()
}

/// A small deterministic generator (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    /// The next number, uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A number uniform in [lo, hi].
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// One landing-like vertical instance, as plain data: the initial height and vertical velocity,
/// and per stage the online parameters in the spec's order (a_z, deck height, deck rate,
/// distance d(i), b₁, b₂, height back-off, velocity back-off).
pub struct VerticalCase {
    /// Initial [z, w].
    pub x0: [f64; 2],
    /// Per stage: a_z, h_deck, w_deck, d, b1, b2, h_margin, w_margin.
    pub online: Vec<[f64; 8]>,
}

/// `count` landing-like vertical instances over `n + 1` stages of `dt` seconds: heave with
/// random amplitude, period and phase; an approach closing at a random rate; the binaries of
/// Algorithm 1 (b₁ = 1 where d < 0.8·d_safe); a small vertical disturbance estimate and the
/// back-offs the landing controller flies with (0.15 m, 0.25 m/s).
pub fn vertical_cases(count: usize, n: usize, dt: f64, d_safe: f64) -> Vec<VerticalCase> {
    let mut rng = Rng(0xBE4C_0001);
    (0..count)
        .map(|_| {
            let amplitude = rng.uniform(0.0, 0.8);
            let omega = 2.0 * std::f64::consts::PI / rng.uniform(5.0, 12.0);
            let phase = rng.uniform(0.0, 2.0 * std::f64::consts::PI);
            let d0 = rng.uniform(0.0, 8.0);
            let closing = rng.uniform(0.0, 2.5);
            let x0 = [rng.uniform(0.3, 8.0), rng.uniform(-2.5, 1.0)];
            let a_z = rng.uniform(-0.3, 0.3);
            let online = (0..=n)
                .map(|k| {
                    let t = k as f64 * dt;
                    let d = (d0 - closing * t).max(0.0);
                    let inside = d < 0.8 * d_safe;
                    [
                        a_z,
                        amplitude * (omega * t + phase).sin(),
                        amplitude * omega * (omega * t + phase).cos(),
                        d,
                        if inside { 1.0 } else { 0.0 },
                        if inside { 0.0 } else { 1.0 },
                        0.15,
                        0.25,
                    ]
                })
                .collect();
            VerticalCase { x0, online }
        })
        .collect()
}

/// Median, 99th percentile and maximum (µs) of a sample of times.
pub fn quantiles(times: &mut [f64]) -> (f64, f64, f64) {
    times.sort_by(f64::total_cmp);
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), at(1.0))
}

/// Median and 99th percentile (µs) of `f` run once on each of `count` items.
pub fn distribution(count: usize, mut f: impl FnMut(usize)) -> (f64, f64) {
    let mut times: Vec<f64> = (0..count)
        .map(|i| {
            let t = Instant::now();
            f(i);
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99))
}

/// The largest difference between `ours` and `reference`, relative to the reference's scale
/// (1 + its largest magnitude).
pub fn relative_error(ours: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(
        ours.len(),
        reference.len(),
        "trajectories of different lengths"
    );
    let scale = 1.0 + reference.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let diff = ours
        .iter()
        .zip(reference)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    diff / scale
}

/// Panics unless a timed solution agrees with Clarabel's as the generated crates' golden tests
/// require: inputs and states to 1e-6 relative to their scale, and (where both are given) the
/// objective to 1e-8 relative. So the timings are of solves that are right.
pub fn assert_agrees(
    what: &str,
    (u, x, objective): (&[f64], &[f64], Option<f64>),
    (ref_u, ref_x, ref_objective): (&[f64], &[f64], Option<f64>),
) {
    let (eu, ex) = (relative_error(u, ref_u), relative_error(x, ref_x));
    assert!(
        eu <= 1e-6 && ex <= 1e-6,
        "{what}: inputs differ from Clarabel's by {eu:e}, states by {ex:e} (relative)"
    );
    if let (Some(f), Some(r)) = (objective, ref_objective) {
        let d = (f - r).abs();
        assert!(
            d <= 1e-8 * (1.0 + r.abs()),
            "{what}: objective {f} against Clarabel's {r} (difference {d:e})"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::Recording;

    #[test]
    fn the_shipped_recordings_fit_the_flagship() {
        use ship_landing::{horizontal, vertical};
        for (problem, nx, np) in [
            ("vertical", vertical::NX, vertical::NP),
            ("horizontal", horizontal::NX, horizontal::NP),
        ] {
            let recordings = Recording::shipped(problem);
            assert!(
                recordings.len() >= 3,
                "{problem}: {} recordings",
                recordings.len()
            );
            for r in &recordings {
                assert!(
                    r.solves[0].reset,
                    "{}: the first solve starts cold",
                    r.scenario
                );
                assert!(
                    r.solves.len() > 50,
                    "{}: {} solves",
                    r.scenario,
                    r.solves.len()
                );
                for s in &r.solves {
                    assert_eq!(s.x0.len(), nx);
                    assert_eq!(s.online.len(), r.n + 1);
                    assert!(s.online.iter().all(|p| p.len() == np));
                }
            }
        }
    }
}
