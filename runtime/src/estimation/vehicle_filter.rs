//! One vehicle's filter: the EKF core on a fixed prediction grid, partial updates from
//! whichever sensors have data, re-propagation for late measurements, and staleness.
//!
//! The same type serves a vehicle's filter of its own state (sensors arrive almost on time) and
//! its filter of the other vehicle (measurements relayed over the link arrive ~75 ms late, with
//! jitter, drops, duplicates and reordering); see [`delay_buffer`](super::delay_buffer) for how
//! late data is used at the time it was taken.
//!
//! Typical loop, once per control or simulation tick:
//! 1. [`push`](VehicleFilter::push) every measurement that arrived since the last tick,
//!    in any order;
//! 2. [`predict_to`](VehicleFilter::predict_to) the current time with the input being applied;
//! 3. read [`state`](VehicleFilter::state) and [`is_reliable`](VehicleFilter::is_reliable).

use nalgebra::{SMatrix, SVector};

use super::delay_buffer::{GateStreaks, History, HistoryEntry, MeasurementBuffer, SlotStatus};
use super::ekf::{Ekf, InnovationGate, ProcessModel, UpdateOutcome, discretize};
use super::error::{
    ConfigError, MeasurementError, NumericalError, StepError, check_non_negative, check_positive,
};
use super::sensors::TimedMeasurement;

/// Sub-steps shorter than this (s) are skipped: the measurement counts as taken at the grid time.
const MIN_SUBSTEP: f64 = 1e-9;

/// A process model with its sensors: what a [`VehicleFilter`] needs to know about a vehicle.
pub trait VehicleModel<const N: usize, const U: usize>: ProcessModel<N, U> {
    /// The vehicle's measurement type (an enum over its sensors).
    type Measurement: TimedMeasurement;

    /// Partial update of `ekf` with one measurement; `u` is the input held at that time (some
    /// measurement functions, e.g. an accelerometer, depend on it). The update is gated with
    /// `gate.threshold(dim)` for the measurement's dimension `dim`.
    fn apply_measurement(
        &self,
        ekf: &mut Ekf<N>,
        m: &Self::Measurement,
        u: &SVector<f64, U>,
        gate: &InnovationGate,
    ) -> Result<UpdateOutcome, NumericalError>;

    /// Rate of the fastest sensor (Hz); the prediction rate must be higher.
    fn fastest_sensor_rate_hz(&self) -> f64;

    /// Sum of all sensor rates (Hz); sizes the measurement buffer.
    fn total_sensor_rate_hz(&self) -> f64;
}

/// Timing of a [`VehicleFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterConfig {
    /// Prediction period (s); must be shorter than the fastest sensor's period.
    pub dt: f64,
    /// How far back (s) a late measurement is still used; older ones are rejected as too old.
    /// Must cover the link latency with its jitter.
    pub history_s: f64,
    /// How far ahead of the filter's time (s) a timestamp may lie (clock skew, a measurement
    /// pushed just before the `predict_to` that reaches it); later ones are rejected.
    pub max_future_s: f64,
    /// Data age (s) after which the vehicle's estimate is flagged unreliable.
    pub stale_after_s: f64,
    /// Safety factor on the measurement buffer size computed from the sensor rates.
    pub buffer_margin: f64,
    /// Innovation gate as a normal quantile ("sigmas"), converted to a chi-square threshold
    /// for each measurement's dimension; `f64::INFINITY` disables gating.
    pub gate_sigma: f64,
    /// After this many consecutive gated measurements of one sensor, its measurements are
    /// applied ungated (and counted as forced) until one passes the gate again. This keeps a
    /// real but unmodelled jump (a gust front, a GNSS re-acquisition) from locking the sensor
    /// out for good. 0 disables forcing.
    pub max_consecutive_gated: u32,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            dt: 0.005,
            history_s: 1.0,
            max_future_s: 0.05,
            stale_after_s: 0.5,
            buffer_margin: 2.0,
            gate_sigma: 5.0,
            max_consecutive_gated: 10,
        }
    }
}

impl FilterConfig {
    /// Checks the timing against itself and against the fastest sensor rate.
    pub fn validate(&self, fastest_sensor_rate_hz: f64) -> Result<(), ConfigError> {
        check_positive("dt", self.dt)?;
        check_positive("history_s", self.history_s)?;
        check_non_negative("max_future_s", self.max_future_s)?;
        check_positive("stale_after_s", self.stale_after_s)?;
        check_positive("buffer_margin", self.buffer_margin)?;
        if self.gate_sigma.is_nan() || self.gate_sigma <= 0.0 {
            return Err(ConfigError::NotPositive {
                field: "gate_sigma",
                value: self.gate_sigma,
            });
        }
        if self.buffer_margin < 1.0 {
            return Err(ConfigError::Inconsistent {
                field: "buffer_margin",
                reason: "must be at least 1",
            });
        }
        if self.dt * fastest_sensor_rate_hz >= 1.0 {
            return Err(ConfigError::Inconsistent {
                field: "dt",
                reason: "the prediction rate must be higher than the fastest sensor rate",
            });
        }
        if self.history_s < self.dt {
            return Err(ConfigError::Inconsistent {
                field: "history_s",
                reason: "must be at least one prediction period",
            });
        }
        Ok(())
    }
}

/// Counts of what happened to measurements and predictions, for monitoring.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FilterCounters {
    /// Measurements that currently count as having corrected the state.
    pub accepted: u64,
    /// Measurements rejected by the innovation gate (absurd innovation).
    pub gated: u64,
    /// Updates skipped because of a numerical failure.
    pub numerical_failures: u64,
    /// Measurements applied ungated after `max_consecutive_gated` rejections (included in
    /// `accepted`).
    pub forced: u64,
    /// Rejected: non-finite value or timestamp.
    pub rejected_non_finite: u64,
    /// Rejected: timestamp too far in the future.
    pub rejected_future: u64,
    /// Rejected: older than the history.
    pub rejected_too_old: u64,
    /// Rejected: duplicate of a buffered measurement.
    pub rejected_duplicate: u64,
    /// Rejected: buffer full.
    pub rejected_buffer_full: u64,
    /// Late measurements that triggered a re-propagation.
    pub late: u64,
    /// Re-propagations run (several late measurements between two steps share one).
    pub replays: u64,
    /// Grid intervals re-run by re-propagations.
    pub replayed_intervals: u64,
}

impl FilterCounters {
    fn record(&mut self, old: SlotStatus, new: SlotStatus) {
        match old {
            SlotStatus::Accepted => self.accepted -= 1,
            SlotStatus::Forced => {
                self.accepted -= 1;
                self.forced -= 1;
            }
            SlotStatus::Gated => self.gated -= 1,
            SlotStatus::Failed => self.numerical_failures -= 1,
            SlotStatus::Pending => {}
        }
        match new {
            SlotStatus::Accepted => self.accepted += 1,
            SlotStatus::Forced => {
                self.accepted += 1;
                self.forced += 1;
            }
            SlotStatus::Gated => self.gated += 1,
            SlotStatus::Failed => self.numerical_failures += 1,
            SlotStatus::Pending => {}
        }
    }
}

/// A vehicle's EKF on a fixed prediction grid with delayed-measurement handling.
#[derive(Debug, Clone)]
pub struct VehicleFilter<M, const N: usize, const U: usize>
where
    M: VehicleModel<N, U>,
{
    model: M,
    config: FilterConfig,
    ekf: Ekf<N>,
    t0: f64,
    k: u64,
    history: History<N, U>,
    buffer: MeasurementBuffer<M::Measurement>,
    dirty_from: Option<u64>,
    newest_data: Option<f64>,
    counters: FilterCounters,
    streaks: GateStreaks,
    gate: InnovationGate,
    no_gate: InnovationGate,
}

impl<M, const N: usize, const U: usize> VehicleFilter<M, N, U>
where
    M: VehicleModel<N, U>,
{
    /// Creates a filter at time `t0` with initial estimate `x0` and covariance `p0`.
    ///
    /// All memory is allocated here. Fails on an invalid timing configuration, a non-finite
    /// `t0` or `x0`, or a `p0` that is not symmetric positive definite.
    pub fn new(
        model: M,
        config: FilterConfig,
        t0: f64,
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
    ) -> Result<Self, ConfigError> {
        config.validate(model.fastest_sensor_rate_hz())?;
        if !t0.is_finite() {
            return Err(ConfigError::NonFinite { field: "t0" });
        }
        let ekf = Ekf::new(x0, p0).map_err(|e| match e {
            NumericalError::CovarianceNotPositiveDefinite => ConfigError::Inconsistent {
                field: "p0",
                reason: "not symmetric positive definite",
            },
            _ => ConfigError::NonFinite { field: "x0/p0" },
        })?;
        let steps = (config.history_s / config.dt).ceil() as usize + 2;
        let window = config.history_s + config.max_future_s + config.dt;
        let capacity =
            (window * model.total_sensor_rate_hz() * config.buffer_margin).ceil() as usize + 16;
        Ok(Self {
            model,
            config,
            ekf,
            t0,
            k: 0,
            history: History::new(
                steps,
                0,
                HistoryEntry {
                    ekf,
                    input: SVector::zeros(),
                    streaks: GateStreaks::default(),
                },
            ),
            buffer: MeasurementBuffer::with_capacity(capacity),
            dirty_from: None,
            newest_data: None,
            counters: FilterCounters::default(),
            streaks: GateStreaks::default(),
            gate: InnovationGate::new(config.gate_sigma),
            no_gate: InnovationGate::disabled(),
        })
    }

    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The timing configuration.
    pub fn config(&self) -> &FilterConfig {
        &self.config
    }

    /// Time of grid point `k`.
    fn grid_time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.config.dt
    }

    /// The filter's current time (its newest grid point).
    pub fn time(&self) -> f64 {
        self.grid_time(self.k)
    }

    /// The state estimate at [`time`](Self::time), including every measurement pushed so far
    /// once [`predict_to`](Self::predict_to) or [`flush`](Self::flush) has run.
    pub fn state(&self) -> &SVector<f64, N> {
        self.ekf.state()
    }

    /// The estimate's covariance.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        self.ekf.covariance()
    }

    /// Counters of accepted, gated and rejected measurements and of re-propagations.
    pub fn counters(&self) -> &FilterCounters {
        &self.counters
    }

    /// Timestamp of the newest measurement accepted into the buffer.
    pub fn newest_data_time(&self) -> Option<f64> {
        self.newest_data
    }

    /// Age of the newest data at the filter's time (∞ if none has arrived).
    pub fn data_age(&self) -> f64 {
        self.newest_data
            .map_or(f64::INFINITY, |t| (self.time() - t).max(0.0))
    }

    /// Whether data has arrived within the configured staleness time.
    pub fn is_reliable(&self) -> bool {
        self.data_age() <= self.config.stale_after_s
    }

    /// The posterior at the last grid point at or before `t`, if it is still in the history:
    /// `(grid time, state, covariance)`. Late measurements pushed since the last
    /// `predict_to`/`flush` are not yet included.
    pub fn past_estimate(&self, t: f64) -> Option<(f64, &SVector<f64, N>, &SMatrix<f64, N, N>)> {
        if !t.is_finite() || t < self.t0 {
            return None;
        }
        let mut k = ((t - self.t0) / self.config.dt).floor() as u64;
        if self.grid_time(k + 1) <= t {
            k += 1;
        }
        let k = k.min(self.k);
        let e = self.history.get(k)?;
        Some((self.grid_time(k), e.ekf.state(), e.ekf.covariance()))
    }

    /// Index of the grid interval `(t_{j−1}, t_j]` that contains time `t` (`t > t0`).
    fn interval_of(&self, t: f64) -> u64 {
        let mut j = ((t - self.t0) / self.config.dt).ceil().max(1.0) as u64;
        while j > 1 && self.grid_time(j - 1) >= t {
            j -= 1;
        }
        while self.grid_time(j) < t {
            j += 1;
        }
        j
    }

    /// Hands a measurement to the filter; it is used at its own timestamp.
    ///
    /// A measurement with a timestamp up to [`FilterConfig::max_future_s`] ahead is held until
    /// the grid reaches it; one in an interval already processed (late) marks the filter for
    /// re-propagation from that interval, which the next `predict_to` or `flush` runs. Every
    /// rejection is counted; the filter is never modified by a rejected measurement.
    pub fn push(&mut self, m: M::Measurement) -> Result<(), MeasurementError> {
        if !m.is_finite() {
            self.counters.rejected_non_finite += 1;
            return Err(MeasurementError::NonFinite);
        }
        let t = m.timestamp();
        let now = self.time();
        if t > now + self.config.max_future_s {
            self.counters.rejected_future += 1;
            return Err(MeasurementError::FromFuture { timestamp: t, now });
        }
        let oldest = self.grid_time(self.history.oldest());
        if t <= oldest {
            self.counters.rejected_too_old += 1;
            return Err(MeasurementError::TooOld {
                timestamp: t,
                oldest,
            });
        }
        match self.buffer.insert(m) {
            Ok(_) => {}
            Err(e) => {
                match e {
                    MeasurementError::Duplicate { .. } => self.counters.rejected_duplicate += 1,
                    _ => self.counters.rejected_buffer_full += 1,
                }
                return Err(e);
            }
        }
        self.newest_data = Some(self.newest_data.map_or(t, |n| n.max(t)));
        if t <= now {
            self.counters.late += 1;
            let j = self.interval_of(t);
            self.dirty_from = Some(self.dirty_from.map_or(j, |d| d.min(j)));
        }
        Ok(())
    }

    /// Re-propagates from the earliest interval touched by late measurements, if any.
    pub fn flush(&mut self) {
        let Some(j) = self.dirty_from.take() else {
            return;
        };
        let Some(start) = self.history.get(j - 1) else {
            // Cannot happen: push rejects measurements older than the history.
            return;
        };
        self.ekf = start.ekf;
        self.streaks = start.streaks;
        self.counters.replays += 1;
        for kk in j..=self.k {
            let input = match self.history.get(kk) {
                Some(e) => e.input,
                None => return,
            };
            self.run_interval(kk, &input);
            self.counters.replayed_intervals += 1;
        }
    }

    /// Advances the filter to the last grid point at or before `t`, holding input `u` over the
    /// new intervals, after re-propagating for any late measurements. Returns the number of
    /// grid steps taken (0 if `t` is not past the next grid point).
    pub fn predict_to(&mut self, t: f64, u: &SVector<f64, U>) -> Result<u64, StepError> {
        if !t.is_finite() {
            return Err(StepError::NonFiniteTime);
        }
        if !u.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFiniteInput);
        }
        self.flush();
        let mut steps = 0;
        let eps = 1e-9 * self.config.dt;
        while self.grid_time(self.k + 1) <= t + eps {
            let k_new = self.k + 1;
            self.run_interval(k_new, u);
            self.k = k_new;
            steps += 1;
        }
        if steps > 0 {
            let oldest = self.grid_time(self.history.oldest());
            self.buffer.prune_up_to(oldest);
        }
        Ok(steps)
    }

    /// Predicts one sub-step of length `dt` with input `u`.
    fn predict_sub(&mut self, dt: f64, u: &SVector<f64, U>) {
        let (x, f, q) = discretize(&self.model, self.ekf.state(), u, dt);
        self.ekf.predict(x, &f, &q);
    }

    /// Processes interval `(t_{k−1}, t_k]` from the current posterior at `t_{k−1}` and stores
    /// the posterior at `t_k` in the history.
    fn run_interval(&mut self, k: u64, u: &SVector<f64, U>) {
        let t_start = self.grid_time(k - 1);
        let t_end = self.grid_time(k);
        let mut t_cur = t_start;
        for i in self.buffer.range(t_start, t_end) {
            let slot = *self.buffer.slot(i);
            let tm = slot.measurement.timestamp();
            if tm - t_cur > MIN_SUBSTEP {
                self.predict_sub(tm - t_cur, u);
                t_cur = tm;
            }
            let id = slot.measurement.sensor_id();
            let mut result =
                self.model
                    .apply_measurement(&mut self.ekf, &slot.measurement, u, &self.gate);
            let mut status = SlotStatus::from_outcome(&result);
            if status == SlotStatus::Gated {
                let max = self.config.max_consecutive_gated;
                if max > 0 && self.streaks.get(id) >= max {
                    // A gated update left the filter untouched, so it can be re-applied.
                    result = self.model.apply_measurement(
                        &mut self.ekf,
                        &slot.measurement,
                        u,
                        &self.no_gate,
                    );
                    status = match SlotStatus::from_outcome(&result) {
                        SlotStatus::Accepted => SlotStatus::Forced,
                        other => other,
                    };
                } else {
                    self.streaks.increment(id);
                }
            } else if status == SlotStatus::Accepted {
                self.streaks.reset(id);
            }
            self.counters.record(slot.status, status);
            self.buffer.slot_mut(i).status = status;
        }
        if t_end - t_cur > MIN_SUBSTEP {
            self.predict_sub(t_end - t_cur, u);
        }
        self.history.set(
            k,
            HistoryEntry {
                ekf: self.ekf,
                input: *u,
                streaks: self.streaks,
            },
        );
    }
}
