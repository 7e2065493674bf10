//! FFT heave estimation and deck prediction (Section IV.B of the paper).
//!
//! The deck's vertical motion is modelled as a sum of `K` sinusoids (the paper uses `K = 1`)
//! around a mean height,
//!
//! ```text
//! p_z(t) = c + Σ_j A_j sin(2π f_j (t − t_ref) + ξ_j),
//! a_z(t) = −Σ_j (2π f_j)² A_j sin(2π f_j (t − t_ref) + ξ_j).
//! ```
//!
//! A ring buffer keeps the last `M` samples of deck height and vertical acceleration. Each
//! [`HeaveEstimator::update`]:
//!
//! 1. takes the spectrum of the (mean-removed, Hann-windowed, zero-padded to `M`) acceleration
//!    with a pre-planned rustfft FFT, picks the dominant bin in the configured band and
//!    interpolates between bins (Gaussian, i.e. parabolic on the log magnitude);
//! 2. optionally refines the frequency by a golden-section search of the least-squares cost
//!    within ±0.6 natural bins (`1/T_obs`) of the FFT value; the FFT alone is biased when the
//!    buffer holds only a few periods, because the window's negative-frequency image overlaps;
//! 3. at that frequency, fits offset, amplitude and phase to heights and accelerations jointly
//!    by weighted linear least squares (weights `1/σ²`: the configuration's for the boat's
//!    samples, each fix's own for the [`DeckHeightFix`]es of other sensors);
//! 4. takes the amplitude either from that fit or from the signal power, the paper's
//!    `A = sqrt(2/M Σ p_z²)` on the mean-removed heights, with the noise variance removed;
//! 5. for `K > 1`, subtracts the fitted component and repeats on the residual (deflation).
//!
//! Deck height fixes from the drone's relative sensors ([`HeaveEstimator::push_fix`]: the
//! marker camera's relative height on the drone's altitude, UWB ranges) carry their own σ, so
//! near the deck the centimetre-level fixes dominate the boat's 1 Hz, σ 1 m GNSS heights in the
//! fit's offset. They are kept in a second time-ordered buffer (they do not lie on the
//! accelerometer's grid, which the FFT needs), used in the fit only over the span of the main
//! buffer, and gated against the current estimate's prediction (`fix_gate_sigma` standard
//! deviations of the innovation, the fix's and the prediction's combined; after
//! `fix_forced_after` gated in a row the next one is taken, so a wrong estimate cannot lock
//! the fixes out).
//!
//! Time is referenced to the newest sample (`t_ref`), so the phase at "now" is what the fit
//! determines best and the prediction over the MPC horizon extrapolates forward from it.
//! All buffers and the FFT plan are made at construction; `push`, `update` and `predict` do
//! not allocate.

use std::f64::consts::TAU;
use std::sync::Arc;

use nalgebra::{Matrix4, Vector4};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::error::{ConfigError, HeaveError, check_non_negative, check_positive};

/// Most sinusoids a [`HeaveEstimator`] can fit.
pub const MAX_HEAVE_COMPONENTS: usize = 3;

/// How the wave amplitude is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AmplitudeMethod {
    /// From the joint least-squares fit of heights and accelerations.
    LeastSquares,
    /// From the power of the mean-removed height signal (the paper's formula), with the
    /// height noise variance `σ_h²` subtracted: `A = sqrt(max(0, 2/n Σ r_i² − 2σ_h²))`.
    SignalPower,
}

/// Configuration of the heave estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeaveConfig {
    /// Nominal sample period h (s).
    pub sample_period: f64,
    /// Buffer length M (samples); also the FFT size.
    pub capacity: usize,
    /// Samples needed before an estimate is produced.
    pub min_samples: usize,
    /// Lowest wave frequency searched (Hz).
    pub min_frequency_hz: f64,
    /// Highest wave frequency searched (Hz); below the Nyquist frequency `1/(2h)`.
    pub max_frequency_hz: f64,
    /// Number of sinusoids K (1 to [`MAX_HEAVE_COMPONENTS`]).
    pub components: usize,
    /// Standard deviation of the height samples (m).
    pub sigma_height: f64,
    /// Standard deviation of the vertical acceleration samples (m/s²).
    pub sigma_accel: f64,
    /// Amplitude method.
    pub amplitude_method: AmplitudeMethod,
    /// Golden-section iterations refining the FFT frequency (0: FFT interpolation only).
    pub refine_iterations: usize,
    /// A gap between samples longer than this (s) restarts the buffer.
    pub max_gap_s: f64,
    /// How often the owner re-runs [`HeaveEstimator::update`] (s): the fit costs about a
    /// millisecond, so it is refreshed at this interval rather than at every sample.
    pub refit_interval_s: f64,
    /// How often the owner re-runs the fit while deck height fixes of other sensors arrive
    /// (s): they are the precise heights near the deck, and the fit's extrapolation from a
    /// second ago is not, so they are taken in promptly.
    pub fix_refit_interval_s: f64,
    /// Deck height fixes of other sensors kept (the newest; 0: none are taken).
    pub fix_capacity: usize,
    /// How fast a fix's reference drifts (m/√s): a relative sensor's deck height is the
    /// drone's estimated altitude plus the measured height below it, and the altitude's error
    /// wanders over seconds, so a fix `a` seconds older than the newest data counts with the
    /// variance `σ² + fix_drift_rate² · a`. The fit's offset then follows the recent fixes,
    /// whose altitude error is the drone's now (it cancels in the height above the deck).
    pub fix_drift_rate: f64,
    /// Gate of the fixes, in standard deviations of the innovation.
    pub fix_gate_sigma: f64,
    /// After this many fixes gated in a row, the next one is taken whatever its innovation.
    pub fix_forced_after: usize,
}

impl Default for HeaveConfig {
    /// The paper's Fig. 6 setting: h = 0.05 s (20 Hz), M = 1000.
    fn default() -> Self {
        Self {
            sample_period: 0.05,
            capacity: 1000,
            min_samples: 64,
            min_frequency_hz: 0.04,
            max_frequency_hz: 1.0,
            components: 1,
            sigma_height: 0.05,
            sigma_accel: 0.05,
            amplitude_method: AmplitudeMethod::LeastSquares,
            refine_iterations: 20,
            max_gap_s: 1.0,
            refit_interval_s: 1.0,
            fix_refit_interval_s: 0.2,
            fix_capacity: 400,
            fix_drift_rate: 0.1,
            fix_gate_sigma: 3.0,
            fix_forced_after: 10,
        }
    }
}

impl HeaveConfig {
    /// Checks every field and their relations.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("sample_period", self.sample_period)?;
        check_positive("min_frequency_hz", self.min_frequency_hz)?;
        check_positive("max_frequency_hz", self.max_frequency_hz)?;
        check_positive("sigma_height", self.sigma_height)?;
        check_positive("sigma_accel", self.sigma_accel)?;
        check_positive("max_gap_s", self.max_gap_s)?;
        check_positive("refit_interval_s", self.refit_interval_s)?;
        check_positive("fix_gate_sigma", self.fix_gate_sigma)?;
        check_non_negative("fix_drift_rate", self.fix_drift_rate)?;
        check_positive("fix_refit_interval_s", self.fix_refit_interval_s)?;
        if self.capacity < 16 {
            return Err(ConfigError::Inconsistent {
                field: "capacity",
                reason: "must be at least 16 samples",
            });
        }
        if self.min_samples < 8 || self.min_samples > self.capacity {
            return Err(ConfigError::Inconsistent {
                field: "min_samples",
                reason: "must be between 8 and capacity",
            });
        }
        if self.min_frequency_hz >= self.max_frequency_hz {
            return Err(ConfigError::Inconsistent {
                field: "min_frequency_hz",
                reason: "must be below max_frequency_hz",
            });
        }
        if self.max_frequency_hz >= 0.5 / self.sample_period {
            return Err(ConfigError::Inconsistent {
                field: "max_frequency_hz",
                reason: "must be below the Nyquist frequency 1/(2 sample_period)",
            });
        }
        if self.components == 0 || self.components > MAX_HEAVE_COMPONENTS {
            return Err(ConfigError::Inconsistent {
                field: "components",
                reason: "must be between 1 and MAX_HEAVE_COMPONENTS",
            });
        }
        if self.max_gap_s <= self.sample_period {
            return Err(ConfigError::Inconsistent {
                field: "max_gap_s",
                reason: "must exceed sample_period",
            });
        }
        Ok(())
    }
}

/// One sample of the deck's vertical motion: the deck accelerometer at its rate, with the
/// deck height where a position fix (the boat's GNSS) was taken at the same instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeaveSample {
    /// Timestamp (s).
    pub t: f64,
    /// Deck height (m, up); NaN when the sample has none (accelerometer only, see
    /// [`HeaveSample::accel_only`]).
    pub height: f64,
    /// Vertical acceleration (m/s², up, gravity removed).
    pub vertical_accel: f64,
}

impl HeaveSample {
    /// A sample of the accelerometer alone, between two position fixes.
    pub fn accel_only(t: f64, vertical_accel: f64) -> Self {
        Self {
            t,
            height: f64::NAN,
            vertical_accel,
        }
    }

    /// Whether it carries a deck height.
    pub fn has_height(&self) -> bool {
        !self.height.is_nan()
    }
}

/// A deck height from a sensor other than the boat's own (the drone's marker camera or UWB),
/// with its own standard deviation: its weight in the fit is `1/σ²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckHeightFix {
    /// Timestamp (s).
    pub t: f64,
    /// Deck height (m, up).
    pub height: f64,
    /// Standard deviation (m), positive.
    pub sigma: f64,
}

/// One fitted sinusoid: `A sin(2π f (t − t_ref) + ξ)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeaveComponent {
    /// Frequency f (Hz).
    pub frequency_hz: f64,
    /// Amplitude A (m).
    pub amplitude: f64,
    /// Phase ξ at `t_ref` (rad).
    pub phase: f64,
    /// Covariance of the fitted coefficients `(A sin ξ, A cos ξ)` (m²), from the weighted
    /// least-squares fit, scaled by the reduced χ² when the residuals exceed the noise model.
    pub coefficient_covariance: [[f64; 2]; 2],
    /// Variance of the angular frequency ω = 2πf ((rad/s)²), from the curvature of the fit's
    /// χ² in ω (`2 / ∂²χ²/∂ω²`), scaled likewise.
    pub frequency_variance: f64,
}

impl HeaveComponent {
    /// Period 1/f (s).
    pub fn period(&self) -> f64 {
        1.0 / self.frequency_hz
    }
}

/// The current heave estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeaveEstimate {
    /// Reference time of the phases (the newest sample's timestamp).
    pub t_ref: f64,
    /// Mean deck height c (m).
    pub mean_height: f64,
    /// Fitted sinusoids; the first `n_components` are valid.
    pub components: [HeaveComponent; MAX_HEAVE_COMPONENTS],
    /// Number of valid components.
    pub n_components: usize,
    /// Dominant frequency from the FFT interpolation alone, before refinement (Hz).
    pub fft_frequency_hz: f64,
    /// Samples the estimate is based on.
    pub samples_used: usize,
    /// Deck height fixes of other sensors the estimate is based on.
    pub fixes_used: usize,
    /// Variance of the mean deck height c (m²).
    pub mean_height_variance: f64,
}

/// Deck height and vertical velocity at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeckPoint {
    /// Time (s).
    pub t: f64,
    /// Deck height (m).
    pub height: f64,
    /// Deck vertical velocity (m/s).
    pub vertical_velocity: f64,
}

impl HeaveEstimate {
    /// The valid components.
    pub fn components(&self) -> &[HeaveComponent] {
        &self.components[..self.n_components]
    }

    /// Predicted deck height and vertical velocity at time `t`.
    pub fn deck_at(&self, t: f64) -> DeckPoint {
        let tau = t - self.t_ref;
        let mut height = self.mean_height;
        let mut rate = 0.0;
        for c in self.components() {
            let w = TAU * c.frequency_hz;
            let (s, co) = (w * tau + c.phase).sin_cos();
            height += c.amplitude * s;
            rate += c.amplitude * w * co;
        }
        DeckPoint {
            t,
            height,
            vertical_velocity: rate,
        }
    }
}

impl HeaveEstimate {
    /// Standard deviations of the predicted deck height (m) and vertical velocity (m/s) at
    /// time `t`, propagated to first order from the fit's parameter uncertainty (offset,
    /// coefficients and frequency of each component). They grow with the distance from
    /// `t_ref` through the frequency's uncertainty, and are large when the buffer holds less
    /// than a period. Always finite and non-negative.
    pub fn deck_sigma_at(&self, t: f64) -> [f64; 2] {
        let tau = t - self.t_ref;
        let (mut var_h, mut var_w) = (self.mean_height_variance, 0.0);
        for c in self.components() {
            let w = TAU * c.frequency_hz;
            let (ca, sb) = (c.amplitude * c.phase.sin(), c.amplitude * c.phase.cos());
            let (s, co) = (w * tau).sin_cos();
            let h_c = ca * co + sb * s;
            let w_c = w * (-ca * s + sb * co);
            let cov = c.coefficient_covariance;
            let quad = |g: [f64; 2]| {
                g[0] * g[0] * cov[0][0] + 2.0 * g[0] * g[1] * cov[0][1] + g[1] * g[1] * cov[1][1]
            };
            let dh_dw = tau * (-ca * s + sb * co);
            let dw_dw = w_c / w - w * tau * h_c;
            var_h += quad([co, s]) + dh_dw * dh_dw * c.frequency_variance;
            var_w += quad([-w * s, w * co]) + dw_dw * dw_dw * c.frequency_variance;
        }
        let sigma = |v: f64| {
            if v.is_finite() {
                v.max(0.0).sqrt()
            } else {
                f64::MAX.sqrt()
            }
        };
        [sigma(var_h), sigma(var_w)]
    }
}

/// Result of the linear least-squares fit at one frequency.
#[derive(Debug, Clone, Copy)]
struct Fit {
    /// Offset c, cosine and sine coefficients, acceleration bias.
    theta: Vector4<f64>,
    /// Weighted residual sum of squares.
    cost: f64,
    /// Inverse of the weighted normal matrix: the covariance of `theta` when the noise model
    /// holds.
    covariance: Matrix4<f64>,
    /// Number of residuals (heights and accelerations).
    residuals: usize,
}

/// Estimates the heave from a ring buffer of height and vertical-acceleration samples.
pub struct HeaveEstimator {
    config: HeaveConfig,
    times: Vec<f64>,
    heights: Vec<f64>,
    accels: Vec<f64>,
    head: usize,
    len: usize,
    fft: Arc<dyn Fft<f64>>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    work_tau: Vec<f64>,
    work_z: Vec<f64>,
    work_a: Vec<f64>,
    /// Deck height fixes in time order (at most `fix_capacity`), and their working copies
    /// (time from `t_ref`, height, weight `1/σ²`) over the main buffer's span.
    fixes: Vec<DeckHeightFix>,
    work_fix: Vec<[f64; 3]>,
    fixes_gated: u64,
    gated_in_a_row: usize,
    estimate: Option<HeaveEstimate>,
    rejected: u64,
    restarts: u64,
}

impl core::fmt::Debug for HeaveEstimator {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("HeaveEstimator")
            .field("config", &self.config)
            .field("len", &self.len)
            .field("estimate", &self.estimate)
            .field("rejected", &self.rejected)
            .finish_non_exhaustive()
    }
}

impl HeaveEstimator {
    /// Creates an estimator, planning the FFT and allocating every buffer.
    pub fn new(config: HeaveConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let m = config.capacity;
        let fft = FftPlanner::new().plan_fft_forward(m);
        let scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Ok(Self {
            config,
            times: vec![0.0; m],
            heights: vec![0.0; m],
            accels: vec![0.0; m],
            head: 0,
            len: 0,
            fft,
            spectrum: vec![Complex::new(0.0, 0.0); m],
            scratch,
            work_tau: vec![0.0; m],
            work_z: vec![0.0; m],
            work_a: vec![0.0; m],
            fixes: Vec::with_capacity(config.fix_capacity),
            work_fix: Vec::with_capacity(config.fix_capacity),
            fixes_gated: 0,
            gated_in_a_row: 0,
            estimate: None,
            rejected: 0,
            restarts: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &HeaveConfig {
        &self.config
    }

    /// Samples currently buffered.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no sample is buffered.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Samples rejected by [`push`](Self::push) (non-finite or not increasing in time).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Deck height fixes gated out as outliers.
    pub fn fixes_gated(&self) -> u64 {
        self.fixes_gated
    }

    /// Deck height fixes buffered.
    pub fn fixes_len(&self) -> usize {
        self.fixes.len()
    }

    /// Times the buffer was restarted after a gap longer than `max_gap_s`.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// The latest estimate, if [`update`](Self::update) has succeeded.
    pub fn estimate(&self) -> Option<&HeaveEstimate> {
        self.estimate.as_ref()
    }

    fn newest_time(&self) -> Option<f64> {
        (self.len > 0).then(|| self.times[self.slot(self.len - 1)])
    }

    /// The ring-buffer slot of the `i`-th buffered sample, oldest first.
    fn slot(&self, i: usize) -> usize {
        let m = self.config.capacity;
        (self.head + m - self.len + i) % m
    }

    /// Adds a sample in time order, overwriting the oldest when the buffer is full.
    ///
    /// A sample that arrives late (over a link, after newer ones) is inserted where its
    /// timestamp belongs, so the buffer is the same whatever order the samples came in.
    /// Rejects (and counts) samples with non-finite values (a NaN height is a sample without a
    /// height, not an error), duplicates of a buffered timestamp,
    /// and samples older than every sample of a full buffer; a gap longer than `max_gap_s`
    /// after the newest sample restarts the buffer.
    pub fn push(&mut self, s: HeaveSample) -> Result<(), HeaveError> {
        let height_ok = s.height.is_finite() || !s.has_height();
        if !(s.t.is_finite() && height_ok && s.vertical_accel.is_finite()) {
            self.rejected += 1;
            return Err(HeaveError::NonFinite);
        }
        let m = self.config.capacity;
        // where it belongs: after the buffered samples older than it
        let mut at = self.len;
        while at > 0 && self.times[self.slot(at - 1)] > s.t {
            at -= 1;
        }
        let duplicate = at > 0 && self.times[self.slot(at - 1)] == s.t;
        let too_old = at == 0 && self.len == m;
        if duplicate || too_old {
            self.rejected += 1;
            return Err(HeaveError::NotNew {
                timestamp: s.t,
                oldest: self.times[self.slot(0)],
            });
        }
        if at == self.len
            && let Some(last) = self.newest_time()
            && s.t - last > self.config.max_gap_s
        {
            self.len = 0;
            self.head = 0;
            self.restarts += 1;
            at = 0;
        }
        if self.len == m {
            // drop the oldest to make room
            self.len -= 1;
            at -= 1;
        }
        // shift the newer samples up by one slot, then write the sample in its place
        self.head = (self.head + 1) % m;
        self.len += 1;
        for i in (at + 1..self.len).rev() {
            let (to, from) = (self.slot(i), self.slot(i - 1));
            self.times[to] = self.times[from];
            self.heights[to] = self.heights[from];
            self.accels[to] = self.accels[from];
        }
        let k = self.slot(at);
        self.times[k] = s.t;
        self.heights[k] = s.height;
        self.accels[k] = s.vertical_accel;
        Ok(())
    }

    /// Adds a deck height fix of another sensor in time order (late fixes where their
    /// timestamps belong, as [`push`](Self::push)), dropping the oldest when `fix_capacity`
    /// are buffered. With an estimate, a fix whose innovation against the predicted deck
    /// exceeds `fix_gate_sigma` standard deviations (the fix's σ and the prediction's,
    /// [`HeaveEstimate::deck_sigma_at`], combined) is gated ([`HeaveError::Gated`], counted),
    /// unless `fix_forced_after` were gated in a row. Rejects non-finite values, σ ≤ 0 and
    /// duplicates of a buffered timestamp. Does not allocate.
    pub fn push_fix(&mut self, f: DeckHeightFix) -> Result<(), HeaveError> {
        if !(f.t.is_finite() && f.height.is_finite() && f.sigma.is_finite() && f.sigma > 0.0) {
            self.rejected += 1;
            return Err(HeaveError::NonFinite);
        }
        let at = self.fixes.partition_point(|g| g.t < f.t);
        let duplicate = self.fixes.get(at).is_some_and(|g| g.t == f.t);
        let full = self.fixes.len() == self.config.fix_capacity;
        if duplicate || (full && at == 0) {
            self.rejected += 1;
            return Err(HeaveError::NotNew {
                timestamp: f.t,
                oldest: self.fixes.first().map_or(f64::NAN, |g| g.t),
            });
        }
        self.gate_fix(&f)?;
        if full {
            self.fixes.remove(0);
            self.fixes.insert(at - 1, f);
        } else {
            self.fixes.insert(at, f);
        }
        Ok(())
    }

    /// The innovation gate of a fix against the current estimate (none without one).
    fn gate_fix(&mut self, f: &DeckHeightFix) -> Result<(), HeaveError> {
        let Some(e) = self.estimate.as_ref() else {
            return Ok(());
        };
        let innovation = f.height - e.deck_at(f.t).height;
        let sigma = f.sigma.hypot(e.deck_sigma_at(f.t)[0]);
        let inside = innovation.abs() <= self.config.fix_gate_sigma * sigma;
        if inside || self.gated_in_a_row >= self.config.fix_forced_after {
            self.gated_in_a_row = 0;
            return Ok(());
        }
        self.gated_in_a_row += 1;
        self.fixes_gated += 1;
        Err(HeaveError::Gated { innovation, sigma })
    }

    /// The fixes within the main buffer's span `[t_first, ∞)` as working rows (time from
    /// `t_ref`, height, weight), each weight from its σ and its age (`fix_drift_rate`).
    fn load_fixes(&mut self, t_first: f64, t_ref: f64) {
        self.work_fix.clear();
        let newest = self.fixes.last().map_or(t_ref, |f| f.t.max(t_ref));
        let drift = self.config.fix_drift_rate * self.config.fix_drift_rate;
        for f in self.fixes.iter().filter(|f| f.t >= t_first) {
            let var = f.sigma * f.sigma + drift * (newest - f.t);
            self.work_fix.push([f.t - t_ref, f.height, 1.0 / var]);
        }
    }

    /// Weighted least-squares fit of offset, cos/sin coefficients and acceleration bias at
    /// angular frequency `w` to the first `n` working samples.
    fn fit_at(&self, w: f64, n: usize) -> Result<Fit, HeaveError> {
        let wz = 1.0 / (self.config.sigma_height * self.config.sigma_height);
        let wa = 1.0 / (self.config.sigma_accel * self.config.sigma_accel);
        let w2 = w * w;
        let mut a = Matrix4::<f64>::zeros();
        let mut b = Vector4::<f64>::zeros();
        let mut yy = 0.0;
        let mut residuals = 0;
        for i in 0..n {
            let (s, c) = (w * self.work_tau[i]).sin_cos();
            let z = self.work_z[i];
            let acc = self.work_a[i];
            let ra = Vector4::new(0.0, -w2 * c, -w2 * s, 1.0);
            a += ra * ra.transpose() * wa;
            b += ra * (wa * acc);
            yy += wa * acc * acc;
            residuals += 1;
            if !z.is_nan() {
                residuals += 1;
                let rz = Vector4::new(1.0, c, s, 0.0);
                a += rz * rz.transpose() * wz;
                b += rz * (wz * z);
                yy += wz * z * z;
            }
        }
        for &[tau, z, wf] in &self.work_fix {
            let (s, c) = (w * tau).sin_cos();
            let rz = Vector4::new(1.0, c, s, 0.0);
            a += rz * rz.transpose() * wf;
            b += rz * (wf * z);
            yy += wf * z * z;
            residuals += 1;
        }
        let chol = a.cholesky().ok_or(HeaveError::SingularFit)?;
        let theta = chol.solve(&b);
        let cost = yy - b.dot(&theta);
        if !cost.is_finite() {
            return Err(HeaveError::SingularFit);
        }
        Ok(Fit {
            theta,
            cost,
            covariance: chol.inverse(),
            residuals,
        })
    }

    /// The fit's uncertainty at `w`: the covariance of the coefficients `(ca, sb)`, the
    /// variance of ω (from `2 / ∂²χ²/∂ω²` by central differences) and the offset's variance,
    /// each scaled by the reduced χ² when it exceeds 1 (residuals larger than the noise model:
    /// an irregular sea, or a wave the buffer does not yet resolve).
    fn uncertainty(
        &self,
        fit: &Fit,
        w: f64,
        n: usize,
    ) -> Result<([[f64; 2]; 2], f64, f64), HeaveError> {
        let dof = fit.residuals.saturating_sub(5).max(1) as f64;
        let scale = (fit.cost / dof).max(1.0);
        let p = fit.covariance * scale;
        let dw = 1e-3 * w;
        let (lo, hi) = (self.fit_at(w - dw, n)?.cost, self.fit_at(w + dw, n)?.cost);
        let curvature = (lo - 2.0 * fit.cost + hi) / (dw * dw);
        // a flat or concave χ² says nothing about ω: take a 10 % uncertainty
        let frequency_variance = if curvature > 0.0 && curvature.is_finite() {
            (2.0 / curvature * scale).min((0.1 * w).powi(2))
        } else {
            (0.1 * w).powi(2)
        };
        Ok((
            [[p[(1, 1)], p[(1, 2)]], [p[(2, 1)], p[(2, 2)]]],
            frequency_variance,
            p[(0, 0)],
        ))
    }

    /// Dominant frequency (Hz) of the working acceleration by FFT with bin interpolation.
    fn fft_peak(&mut self, n: usize, h: f64) -> Result<f64, HeaveError> {
        let m = self.config.capacity;
        let mean = self.work_a[..n].iter().sum::<f64>() / n as f64;
        for i in 0..m {
            self.spectrum[i] = if i < n {
                let hann = 0.5 - 0.5 * (TAU * i as f64 / (n - 1) as f64).cos();
                Complex::new((self.work_a[i] - mean) * hann, 0.0)
            } else {
                Complex::new(0.0, 0.0)
            };
        }
        self.fft
            .process_with_scratch(&mut self.spectrum, &mut self.scratch);
        let df = 1.0 / (m as f64 * h);
        let k_lo = ((self.config.min_frequency_hz / df).floor() as usize).max(1);
        let k_hi = ((self.config.max_frequency_hz / df).ceil() as usize).min(m / 2 - 1);
        let mut best = 0usize;
        let mut best_mag = 0.0;
        for k in k_lo..=k_hi {
            let mag = self.spectrum[k].norm_sqr();
            if mag > best_mag {
                best_mag = mag;
                best = k;
            }
        }
        if best == 0 || best_mag <= 0.0 {
            return Err(HeaveError::NoPeak);
        }
        // Gaussian interpolation: parabola through the log magnitudes of the peak and its
        // neighbours.
        let lm = |k: usize| self.spectrum[k].norm().max(f64::MIN_POSITIVE).ln();
        let (l0, l1, l2) = (lm(best - 1), lm(best), lm(best + 1));
        let denom = l0 - 2.0 * l1 + l2;
        let delta = if denom < 0.0 {
            (0.5 * (l0 - l2) / denom).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        Ok((best as f64 + delta) * df)
    }

    /// Re-estimates frequency, amplitude and phase from the buffered samples: the window
    /// loaded, then per component its frequency (the spectrum's peak, refined), its fit and
    /// uncertainty, and the signals deflated by it for the next.
    pub fn update(&mut self) -> Result<&HeaveEstimate, HeaveError> {
        let n = self.len;
        let not_enough = HeaveError::NotEnoughData {
            have: n,
            need: self.config.min_samples,
        };
        if n < self.config.min_samples {
            return Err(not_enough);
        }
        let (t_ref, h) = self.load_window(n);
        if h.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err(not_enough);
        }
        let mut est = HeaveEstimate {
            t_ref,
            mean_height: 0.0,
            components: [HeaveComponent::default(); MAX_HEAVE_COMPONENTS],
            n_components: 0,
            fft_frequency_hz: 0.0,
            samples_used: n,
            fixes_used: self.work_fix.len(),
            mean_height_variance: 0.0,
        };
        for c in 0..self.config.components {
            let f_fft = self.fft_peak(n, h)?;
            if c == 0 {
                est.fft_frequency_hz = f_fft;
            }
            let f = if self.config.refine_iterations > 0 {
                self.refined_frequency(f_fft, n, h)?
            } else {
                f_fft
            };
            let w = TAU * f;
            let fit = self.fit_at(w, n)?;
            let (coefficient_covariance, frequency_variance, offset_variance) =
                self.uncertainty(&fit, w, n)?;
            est.mean_height_variance += offset_variance;
            let (offset, ca, sb, bias) = (fit.theta[0], fit.theta[1], fit.theta[2], fit.theta[3]);
            // ca cos + sb sin = A sin(w τ + ξ) with A cos ξ = sb, A sin ξ = ca.
            let amplitude = self.amplitude(ca.hypot(sb), n);
            let phase = ca.atan2(sb);
            est.mean_height += offset;
            est.components[c] = HeaveComponent {
                frequency_hz: f,
                amplitude,
                phase,
                coefficient_covariance,
                frequency_variance,
            };
            est.n_components = c + 1;
            self.deflate(w, [offset, ca, sb, bias], n);
        }
        self.estimate = Some(est);
        Ok(self.estimate.as_ref().expect("just set"))
    }

    /// The last `n` samples into the working signals, times relative to the newest (`t_ref`),
    /// and the fixes in the window; returns `t_ref` and the mean sample spacing.
    fn load_window(&mut self, n: usize) -> (f64, f64) {
        let m = self.config.capacity;
        let start = (self.head + m - n) % m;
        let t_ref = self.times[(self.head + m - 1) % m];
        for i in 0..n {
            let j = (start + i) % m;
            self.work_tau[i] = self.times[j] - t_ref;
            self.work_z[i] = self.heights[j];
            self.work_a[i] = self.accels[j];
        }
        self.load_fixes(self.times[start], t_ref);
        let span = -self.work_tau[0];
        (t_ref, span / (n - 1) as f64)
    }

    /// The frequency of least fit cost near the spectrum's peak `f_fft`, by golden-section
    /// search over half a bin either side (within the configured band).
    fn refined_frequency(&mut self, f_fft: f64, n: usize, h: f64) -> Result<f64, HeaveError> {
        let (f_lo, f_hi) = (self.config.min_frequency_hz, self.config.max_frequency_hz);
        let half = 0.6 / (n as f64 * h);
        let (mut a, mut b) = ((f_fft - half).max(f_lo), (f_fft + half).min(f_hi));
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = b - g * (b - a);
        let mut x2 = a + g * (b - a);
        let mut j1 = self.fit_at(TAU * x1, n)?.cost;
        let mut j2 = self.fit_at(TAU * x2, n)?.cost;
        for _ in 0..self.config.refine_iterations {
            if j1 < j2 {
                b = x2;
                x2 = x1;
                j2 = j1;
                x1 = b - g * (b - a);
                j1 = self.fit_at(TAU * x1, n)?.cost;
            } else {
                a = x1;
                x1 = x2;
                j1 = j2;
                x2 = a + g * (b - a);
                j2 = self.fit_at(TAU * x2, n)?.cost;
            }
        }
        Ok(0.5 * (a + b))
    }

    /// A component's amplitude: the fit's (`fitted`), or with
    /// [`AmplitudeMethod::SignalPower`] the one the working heights' power implies, less
    /// the sensor noise's.
    fn amplitude(&self, fitted: f64, n: usize) -> f64 {
        let heights = || self.work_z[..n].iter().filter(|z| !z.is_nan());
        let n_heights = heights().count();
        if self.config.amplitude_method != AmplitudeMethod::SignalPower || n_heights < 2 {
            return fitted;
        }
        let mean = heights().sum::<f64>() / n_heights as f64;
        let power =
            heights().map(|z| (z - mean) * (z - mean)).sum::<f64>() * 2.0 / n_heights as f64;
        let noise = 2.0 * self.config.sigma_height * self.config.sigma_height;
        (power - noise).max(0.0).sqrt()
    }

    /// Removes a fitted component (`[offset, ca, sb, bias]` at angular frequency `w`) and the
    /// offsets from the working signals and fixes, for the next component's fit.
    fn deflate(&mut self, w: f64, [offset, ca, sb, bias]: [f64; 4], n: usize) {
        for i in 0..n {
            let (s, co) = (w * self.work_tau[i]).sin_cos();
            let zc = ca * co + sb * s;
            self.work_z[i] -= offset + zc;
            self.work_a[i] -= bias - w * w * zc;
        }
        for r in self.work_fix.iter_mut() {
            let (s, co) = (w * r[0]).sin_cos();
            r[1] -= offset + ca * co + sb * s;
        }
    }

    /// Fills `out[i]` with the predicted deck height and vertical velocity at `t0 + i·dt`,
    /// e.g. over the vertical MPC's horizon. Fails if no estimate exists yet.
    pub fn predict(&self, t0: f64, dt: f64, out: &mut [DeckPoint]) -> Result<(), HeaveError> {
        let est = self.estimate.as_ref().ok_or(HeaveError::NotEnoughData {
            have: self.len,
            need: self.config.min_samples,
        })?;
        for (i, p) in out.iter_mut().enumerate() {
            *p = est.deck_at(t0 + i as f64 * dt);
        }
        Ok(())
    }
}
