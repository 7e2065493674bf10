//! A run as an MCAP file for Foxglove (`landing-sim SCENARIO --mcap FILE`): the log's rows as
//! JSON-encoded messages with JSON Schemas of Foxglove's well-known types, so the 3D panel
//! shows the landing and the plot panel the margins and solve times.
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | `world → drone`, `world → boat` (true states) |
//! | `/drone/pose` | `foxglove.PoseInFrame` | the drone's true pose (position, attitude φ θ ψ) |
//! | `/boat/pose` | `foxglove.PoseInFrame` | the boat's true pose at the deck surface |
//! | `/scene` | `foxglove.SceneUpdate` | the stern deck, the landing platform, the drone |
//! | `/margins` | `landing_sim.Margins` | constraint margins (safety region, touchdown), d, Δh |
//! | `/solver` | `landing_sim.Solver` | statuses, iterations and times of the steps that solved |
//! | `/plan` | `foxglove.SceneUpdate` | the horizontal plan flown: the planned drone positions relative to the boat, drawn from the boat's position |
//!
//! Message times are simulated time (ns since the start). Every row of the log gives one
//! message on each channel but `/solver`, which has one per row with a solve, and `/plan`, one
//! per row from the first converged (or capped) horizontal solve on.

mod foxglove;

use std::io::{BufWriter, Read, Seek, Write};
use std::path::Path;

use serde_json::{Value, json};

use crate::sim::{LogRow, Run};

/// The topics written, in channel order.
pub const TOPICS: [&str; 7] = [
    "/tf",
    "/drone/pose",
    "/boat/pose",
    "/scene",
    "/margins",
    "/solver",
    "/plan",
];

/// The MCAP library string that marks files this module wrote (they may be overwritten).
const LIBRARY: &str = "landing-sim mcap_log";

/// Writes `run` to `path` as MCAP. Refuses to replace a file it did not write.
pub fn write_mcap(run: &Run, path: &Path) -> Result<(), String> {
    refuse_foreign(path)?;
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let file = std::fs::File::create(path).map_err(|e| err(&e))?;
    let mut w = Log::new(BufWriter::new(file)).map_err(|e| err(&e))?;
    let mut planned = false;
    for (i, r) in run.log.iter().enumerate() {
        w.row(r).map_err(|e| err(&e))?;
        planned |= matches!(r.h_status, 1 | 2);
        let plan = run.plans.get(i).filter(|p| planned && !p.is_empty());
        if let Some(plan) = plan {
            let v = foxglove::plan(r.t, &foxglove::boat_pose(r), plan);
            w.put(6, r.t, &v).map_err(|e| err(&e))?;
        }
    }
    w.finish().map_err(|e| err(&e))
}

/// An error unless `path` is absent or an MCAP file this module wrote.
fn refuse_foreign(path: &Path) -> Result<(), String> {
    let Ok(mut f) = std::fs::File::open(path) else {
        return Ok(());
    };
    let mut head = [0u8; 128];
    let n = f.read(&mut head).unwrap_or(0);
    let head = &head[..n];
    let ours = head.starts_with(b"\x89MCAP0\r\n")
        && head.windows(LIBRARY.len()).any(|w| w == LIBRARY.as_bytes());
    if ours {
        Ok(())
    } else {
        Err(format!(
            "{}: exists and was not written by landing-sim; refusing to overwrite it",
            path.display()
        ))
    }
}

/// The channels of an open MCAP file, in the order of [`TOPICS`].
struct Log<W: Write + Seek> {
    writer: mcap::Writer<W>,
    channels: [u16; 7],
    sequence: u32,
}

impl<W: Write + Seek> Log<W> {
    /// Opens the writer and declares the schemas and channels.
    fn new(out: W) -> mcap::McapResult<Self> {
        let options = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(LIBRARY);
        let mut writer = mcap::Writer::with_options(out, options)?;
        let schemas = [
            ("foxglove.FrameTransforms", foxglove::frame_transforms()),
            ("foxglove.PoseInFrame", foxglove::pose_in_frame()),
            ("foxglove.PoseInFrame", foxglove::pose_in_frame()),
            ("foxglove.SceneUpdate", foxglove::scene_update()),
            ("landing_sim.Margins", foxglove::margins()),
            ("landing_sim.Solver", foxglove::solver()),
            ("foxglove.SceneUpdate", foxglove::scene_update()),
        ];
        let mut channels = [0u16; 7];
        for (i, (name, schema)) in schemas.iter().enumerate() {
            let data = serde_json::to_vec(schema).unwrap_or_default();
            let id = writer.add_schema(name, "jsonschema", &data)?;
            channels[i] = writer.add_channel(id, TOPICS[i], "json", &Default::default())?;
        }
        Ok(Log {
            writer,
            channels,
            sequence: 0,
        })
    }

    /// Writes message `v` on channel `i` at time `t` (s).
    fn put(&mut self, i: usize, t: f64, v: &Value) -> mcap::McapResult<()> {
        let ns = (t.max(0.0) * 1e9).round() as u64;
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[i],
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        self.writer
            .write_to_known_channel(&header, v.to_string().as_bytes())
    }

    /// Writes the messages of one log row.
    fn row(&mut self, r: &LogRow) -> mcap::McapResult<()> {
        let t = r.t;
        let drone = foxglove::drone_pose(r);
        let boat = foxglove::boat_pose(r);
        self.put(0, t, &foxglove::transforms(t, &drone, &boat))?;
        self.put(1, t, &foxglove::pose_message(t, &drone))?;
        self.put(2, t, &foxglove::pose_message(t, &boat))?;
        self.put(3, t, &foxglove::scene(t, &drone, &boat))?;
        self.put(4, t, &margins(r))?;
        if r.h_status != 0 || r.v_status != 0 {
            self.put(5, t, &solver(r))?;
        }
        Ok(())
    }

    /// Writes the summary section and closes the file.
    fn finish(mut self) -> mcap::McapResult<()> {
        self.writer.finish()?;
        self.writer.into_inner().flush()?;
        Ok(())
    }
}

/// The constraint margins of a row: positive is inside.
fn margins(r: &LogRow) -> Value {
    json!({
        "timestamp": foxglove::time(r.t),
        "safety_margin_m": r.height_above_deck - r.safety_min_height,
        "touchdown_margin_mps": r.relative_vertical_velocity - r.touchdown_min_velocity,
        "distance_m": r.distance,
        "height_above_deck_m": r.height_above_deck,
        "relative_vertical_velocity_mps": r.relative_vertical_velocity,
        "violation": r.violation,
        "phase": r.phase,
    })
}

/// The solves of a row.
fn solver(r: &LogRow) -> Value {
    json!({
        "timestamp": foxglove::time(r.t),
        "horizontal_status": r.h_status,
        "horizontal_iterations": r.h_iterations,
        "horizontal_us": r.h_us,
        "vertical_status": r.v_status,
        "vertical_iterations": r.v_iterations,
        "vertical_us": r.v_us,
        "horizontal_fallback_steps": r.fallback[0],
        "vertical_fallback_steps": r.fallback[1],
    })
}
