//! Recordings of what the flight loop gives the generated solvers: one file per problem, the
//! `mpcgen-inputs-1` format, so benchmarks can replay the exact closed-loop sequence of a run
//! (`landing-sim SCENARIO --record-inputs DIR`; `benches/` replays the files it ships).
//!
//! The format is JSON lines. The first line is a header:
//!
//! ```text
//! {"format":"mpcgen-inputs-1","crate":"ship_landing","problem":"vertical","n":40,"dt":0.1,
//!  "states":["z","w"],"online":["a_z",…]}
//! ```
//!
//! then one object per solve, in the order of the run:
//!
//! ```text
//! {"reset":false,"converge":false,"x0":[…],"online":[[…],…]}
//! ```
//!
//! `reset` is true on the first solve after the solver started cold (its creation or a
//! `reset()`), `converge` when the solve ran the full SQP instead of one real-time iteration
//! (nonlinear problems only), `x0` the initial state in the header's order and `online` the
//! online parameters of stages 0 … N. Numbers are written in the shortest form that reads back
//! to the same `f64`, so a replay gives the solver bit-identical inputs.

use std::cell::RefCell;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::rc::Rc;

/// What the header of a recording says about its problem.
pub struct RecordingHeader<'a> {
    /// The generated crate.
    pub crate_name: &'a str,
    /// The problem within it.
    pub problem: &'a str,
    /// The horizon N.
    pub n: usize,
    /// The step (s).
    pub dt: f64,
    /// The state names, in the order of `x0`.
    pub states: &'a [&'a str],
    /// The online-parameter names, in the order of each stage of `online`.
    pub online: &'a [&'a str],
}

/// Writes the solves of one problem to a recording file.
pub struct InputRecorder {
    out: BufWriter<File>,
    /// The first write error, reported by [`InputRecorder::finish`].
    error: Option<io::Error>,
    /// The next solve is the first since the solver started cold.
    cold: bool,
}

impl InputRecorder {
    /// Creates `path` (never overwriting an existing file) and writes the header.
    pub fn create(path: &Path, header: &RecordingHeader) -> io::Result<Self> {
        let file = File::create_new(path).map_err(|e| {
            io::Error::new(e.kind(), format!("cannot create {}: {e}", path.display()))
        })?;
        let mut out = BufWriter::new(file);
        let head = serde_json::json!({
            "format": "mpcgen-inputs-1",
            "crate": header.crate_name,
            "problem": header.problem,
            "n": header.n,
            "dt": header.dt,
            "states": header.states,
            "online": header.online,
        });
        writeln!(out, "{head}")?;
        Ok(Self {
            out,
            error: None,
            cold: true,
        })
    }

    /// Marks that the solver was reset: the next solve starts cold.
    pub fn reset(&mut self) {
        self.cold = true;
    }

    /// Records one solve's inputs.
    pub fn solve<const NP: usize>(&mut self, converge: bool, x0: &[f64], online: &[[f64; NP]]) {
        let mut line = format!("{{\"reset\":{},\"converge\":{converge},\"x0\":", self.cold);
        push_numbers(&mut line, x0);
        line.push_str(",\"online\":[");
        for (k, stage) in online.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            push_numbers(&mut line, stage);
        }
        line.push_str("]}");
        self.cold = false;
        if self.error.is_none()
            && let Err(e) = writeln!(self.out, "{line}")
        {
            self.error = Some(e);
        }
    }

    /// Flushes the file; the first error of any write.
    pub fn finish(mut self) -> io::Result<()> {
        self.flush()
    }

    /// Flushes what is written so far; the first error of any write.
    fn flush(&mut self) -> io::Result<()> {
        match self.error.take() {
            Some(e) => Err(e),
            None => self.out.flush(),
        }
    }
}

/// A shared handle on a recorder: the solver adapter writes through one clone, and the caller
/// that set up the recording finishes the file through another once the run is over.
#[derive(Clone)]
pub struct Recording(Rc<RefCell<InputRecorder>>);

impl Recording {
    /// Shares `recorder`.
    pub fn new(recorder: InputRecorder) -> Self {
        Self(Rc::new(RefCell::new(recorder)))
    }

    /// See [`InputRecorder::solve`].
    pub fn solve<const NP: usize>(&self, converge: bool, x0: &[f64], online: &[[f64; NP]]) {
        self.0.borrow_mut().solve(converge, x0, online);
    }

    /// See [`InputRecorder::reset`].
    pub fn reset(&self) {
        self.0.borrow_mut().reset();
    }

    /// Flushes the file; the first error of any write. The adapters' clones may still be
    /// alive: they only write when the solver is called.
    pub fn finish(&self) -> io::Result<()> {
        self.0.borrow_mut().flush()
    }
}

/// Appends `[v0,v1,…]` with each number in its shortest round-trip form (non-finite numbers,
/// which JSON lacks, as `null`).
fn push_numbers(line: &mut String, values: &[f64]) {
    line.push('[');
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        if v.is_finite() {
            line.push_str(&format!("{v:?}"));
        } else {
            line.push_str("null");
        }
    }
    line.push(']');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_reads_back_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("mpcgen-record-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.jsonl");
        let _ = std::fs::remove_file(&path);
        let header = RecordingHeader {
            crate_name: "c",
            problem: "p",
            n: 1,
            dt: 0.1,
            states: &["a", "b"],
            online: &["q"],
        };
        let mut r = InputRecorder::create(&path, &header).unwrap();
        let x0 = [0.1 + 0.2, -1e-300];
        r.solve(false, &x0, &[[1.0 / 3.0], [f64::NAN]]);
        r.reset();
        r.solve(true, &x0, &[[2.0], [3.0]]);
        r.finish().unwrap();
        assert!(
            InputRecorder::create(&path, &header).is_err(),
            "an existing recording is never overwritten"
        );
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<serde_json::Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0]["format"], "mpcgen-inputs-1");
        assert_eq!(lines[1]["reset"], true, "the first solve starts cold");
        assert_eq!(lines[1]["x0"][0].as_f64().unwrap(), x0[0]);
        assert_eq!(lines[1]["x0"][1].as_f64().unwrap(), x0[1]);
        assert_eq!(lines[1]["online"][0][0].as_f64().unwrap(), 1.0 / 3.0);
        assert!(lines[1]["online"][1][0].is_null());
        assert_eq!(lines[2]["reset"], true);
        assert_eq!(lines[2]["converge"], true);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
