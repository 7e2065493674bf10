//! Storage for handling late measurements by re-propagation.
//!
//! The filter runs on a fixed time grid `t_k = t₀ + k·dt`. Interval `k` is `(t_{k−1}, t_k]`:
//! it predicts from `t_{k−1}` to each measurement inside the interval in time order, updates,
//! and predicts on to `t_k`. Two fixed-capacity buffers make this replayable:
//!
//! * [`MeasurementBuffer`] keeps every accepted measurement sorted by (timestamp, sensor), so
//!   a late or out-of-order one is simply inserted at its place and a duplicate is detected;
//! * [`History`] keeps, for each recent grid time, the posterior state and covariance and the
//!   input that was applied over the interval ending there.
//!
//! When a measurement arrives whose timestamp lies in an interval already processed, the filter
//! restores the posterior before that interval and re-runs the intervals up to now with the
//! stored inputs and the (now complete) measurement buffer. The result is the same, operation
//! for operation, as if the measurement had arrived on time. Both buffers are allocated once,
//! at construction; nothing allocates afterwards.

use nalgebra::SVector;

use super::ekf::{Ekf, UpdateOutcome};
use super::error::MeasurementError;
use super::sensors::TimedMeasurement;

/// Timestamps closer than this (s) count as equal when detecting duplicates.
pub const DUPLICATE_TOLERANCE: f64 = 1e-9;

/// What the filter did with a buffered measurement the last time its interval was processed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlotStatus {
    /// Not yet processed (its interval lies in the future).
    Pending,
    /// Corrected the state.
    Accepted,
    /// Rejected by the innovation gate.
    Gated,
    /// Applied ungated after too many consecutive gated measurements of its sensor.
    Forced,
    /// The update failed numerically and was skipped.
    Failed,
}

impl SlotStatus {
    /// Status for an update result.
    pub fn from_outcome<E>(r: &Result<UpdateOutcome, E>) -> Self {
        match r {
            Ok(UpdateOutcome::Accepted { .. }) => Self::Accepted,
            Ok(UpdateOutcome::Gated { .. }) => Self::Gated,
            Err(_) => Self::Failed,
        }
    }
}

/// A buffered measurement and its status.
#[derive(Debug, Clone, Copy)]
pub struct Slot<T> {
    /// The measurement.
    pub measurement: T,
    /// What happened to it.
    pub status: SlotStatus,
}

/// Measurements sorted by (timestamp, sensor id), with a fixed capacity.
#[derive(Debug, Clone)]
pub struct MeasurementBuffer<T> {
    slots: Vec<Slot<T>>,
    capacity: usize,
}

impl<T: TimedMeasurement> MeasurementBuffer<T> {
    /// Creates an empty buffer that holds at most `capacity` measurements.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            slots: Vec::with_capacity(capacity),
            capacity,
        }
    }

    /// Number of buffered measurements.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether the buffer is empty.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Inserts `m` at its sorted place and returns its index.
    ///
    /// Fails with [`MeasurementError::Duplicate`] if the same sensor already has a measurement
    /// at the same timestamp, and with [`MeasurementError::BufferFull`] at capacity.
    pub fn insert(&mut self, m: T) -> Result<usize, MeasurementError> {
        let t = m.timestamp();
        let id = m.sensor_id();
        let lo = self
            .slots
            .partition_point(|s| s.measurement.timestamp() < t - DUPLICATE_TOLERANCE);
        for s in &self.slots[lo..] {
            let ts = s.measurement.timestamp();
            if ts > t + DUPLICATE_TOLERANCE {
                break;
            }
            if s.measurement.sensor_id() == id {
                return Err(MeasurementError::Duplicate { timestamp: t });
            }
        }
        if self.slots.len() >= self.capacity {
            return Err(MeasurementError::BufferFull);
        }
        let at = self.slots.partition_point(|s| {
            let ts = s.measurement.timestamp();
            ts < t || (ts == t && s.measurement.sensor_id() < id)
        });
        self.slots.insert(
            at,
            Slot {
                measurement: m,
                status: SlotStatus::Pending,
            },
        );
        Ok(at)
    }

    /// Index range of the measurements with `t_lo < timestamp ≤ t_hi`.
    pub fn range(&self, t_lo: f64, t_hi: f64) -> core::ops::Range<usize> {
        let lo = self
            .slots
            .partition_point(|s| s.measurement.timestamp() <= t_lo);
        let hi = self
            .slots
            .partition_point(|s| s.measurement.timestamp() <= t_hi);
        lo..hi.max(lo)
    }

    /// The slot at `i`.
    pub fn slot(&self, i: usize) -> &Slot<T> {
        &self.slots[i]
    }

    /// Mutable access to the slot at `i`.
    pub fn slot_mut(&mut self, i: usize) -> &mut Slot<T> {
        &mut self.slots[i]
    }

    /// Drops every measurement with `timestamp ≤ t` (they can no longer be replayed).
    pub fn prune_up_to(&mut self, t: f64) {
        let n = self
            .slots
            .partition_point(|s| s.measurement.timestamp() <= t);
        if n > 0 {
            self.slots.drain(..n);
        }
    }
}

/// One grid point of the history: the posterior at `t_k` and the input used over
/// `(t_{k−1}, t_k]`.
#[derive(Debug, Clone, Copy)]
pub struct HistoryEntry<const N: usize, const U: usize> {
    /// Posterior filter state at `t_k`.
    pub ekf: Ekf<N>,
    /// Input held over the interval ending at `t_k`.
    pub input: SVector<f64, U>,
    /// Consecutive gated measurements per sensor at `t_k`.
    pub streaks: GateStreaks,
}

/// Most sensors per vehicle whose gate streaks are tracked (sensor ids `0..MAX_SENSORS`).
pub const MAX_SENSORS: usize = 8;

/// Consecutive gated measurements per sensor: part of the filter state, so it is stored in
/// the history and restored by re-propagation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GateStreaks([u32; MAX_SENSORS]);

impl GateStreaks {
    /// Current streak of sensor `id` (ids beyond `MAX_SENSORS` share the last slot).
    pub fn get(&self, id: u8) -> u32 {
        self.0[(id as usize).min(MAX_SENSORS - 1)]
    }
    /// Adds one gated measurement to sensor `id`'s streak.
    pub fn increment(&mut self, id: u8) {
        let s = &mut self.0[(id as usize).min(MAX_SENSORS - 1)];
        *s = s.saturating_add(1);
    }
    /// Ends sensor `id`'s streak.
    pub fn reset(&mut self, id: u8) {
        self.0[(id as usize).min(MAX_SENSORS - 1)] = 0;
    }
}

/// Ring buffer of the last grid points' posteriors, indexed by grid index `k`.
#[derive(Debug, Clone)]
pub struct History<const N: usize, const U: usize> {
    entries: Vec<HistoryEntry<N, U>>,
    /// Grid index of the newest entry.
    newest: u64,
    /// Number of valid entries.
    len: usize,
}

impl<const N: usize, const U: usize> History<N, U> {
    /// Creates a history with room for `capacity ≥ 2` grid points, holding `first` at index `k0`.
    pub fn new(capacity: usize, k0: u64, first: HistoryEntry<N, U>) -> Self {
        let capacity = capacity.max(2);
        let mut entries = Vec::with_capacity(capacity);
        entries.resize(capacity, first);
        Self {
            entries,
            newest: k0,
            len: 1,
        }
    }

    fn slot_of(&self, k: u64) -> usize {
        (k % self.entries.len() as u64) as usize
    }

    /// Grid index of the oldest stored entry.
    pub fn oldest(&self) -> u64 {
        self.newest + 1 - self.len as u64
    }

    /// Grid index of the newest stored entry.
    pub fn newest(&self) -> u64 {
        self.newest
    }

    /// The entry for grid index `k`, if still stored.
    pub fn get(&self, k: u64) -> Option<&HistoryEntry<N, U>> {
        if k < self.oldest() || k > self.newest {
            None
        } else {
            Some(&self.entries[self.slot_of(k)])
        }
    }

    /// Stores the entry for grid index `k`: either overwrites a stored one (during replay) or
    /// appends the next one (`k = newest + 1`), dropping the oldest when full.
    ///
    /// Any other `k` is a logic error of the caller and is ignored.
    pub fn set(&mut self, k: u64, e: HistoryEntry<N, U>) {
        if k == self.newest + 1 {
            self.newest = k;
            self.len = (self.len + 1).min(self.entries.len());
            let s = self.slot_of(k);
            self.entries[s] = e;
        } else if k >= self.oldest() && k <= self.newest {
            let s = self.slot_of(k);
            self.entries[s] = e;
        }
    }
}
