//! The drone's relative sensors for the final approach (`sensing:` in a scenario): the
//! downward camera on the deck marker and UWB ranging to anchors on the stern deck, both from
//! `mpcgen_runtime::sim`, fused on the drone by
//! [`CooperativeEstimator::push_marker`] and [`CooperativeEstimator::push_uwb`]: their fixes
//! update the boat's position on the drone and the deck height of the heave fit. Both are on
//! unless the scenario turns them off (`enabled: false`), each with the defaults of
//! [`MarkerCameraConfig`] / [`UwbConfig`] for what it does not say:
//!
//! ```yaml
//! sensing:
//!   camera: { latency_ms: 60, sigma_per_m: 0.02, dropout_probability: 0.05 }
//!   uwb: { enabled: false }
//! ```

use std::collections::VecDeque;

use mpcgen_runtime::estimation::{CooperativeEstimator, MarkerObservation};
use mpcgen_runtime::sim::{
    MarkerCamera, MarkerCameraConfig, Truth, UwbConfig, UwbTag, derive_seed, streams,
};
use serde::{Deserialize, Serialize};

/// The relative sensors of a scenario: both on by default.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensingSpec {
    /// The marker camera (on, with its defaults, when absent).
    #[serde(default)]
    pub camera: CameraSpec,
    /// UWB ranging (on, with its defaults, when absent).
    #[serde(default)]
    pub uwb: UwbSpec,
}

/// The marker camera: every field defaults to [`MarkerCameraConfig::default`].
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Whether the drone has it (`true` when the key is given).
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Frame rate (Hz).
    pub rate_hz: Option<f64>,
    /// Time from exposure to the observation (ms).
    pub latency_ms: Option<f64>,
    /// Half the field of view (deg).
    pub half_fov_deg: Option<f64>,
    /// Largest detection range (m).
    pub max_range_m: Option<f64>,
    /// Largest roll or pitch with detections (deg).
    pub max_tilt_deg: Option<f64>,
    /// Noise at zero range (m).
    pub sigma_m: Option<f64>,
    /// Noise growth with range (m per m).
    pub sigma_per_m: Option<f64>,
    /// Probability of a lost frame.
    pub dropout_probability: Option<f64>,
    /// Probability of a false detection.
    pub outlier_probability: Option<f64>,
}

/// UWB ranging: every field defaults to [`UwbConfig::default`].
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct UwbSpec {
    /// Whether the drone and the boat have it (`true` when the key is given).
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Ranging rate per anchor (Hz).
    pub rate_hz: Option<f64>,
    /// Range noise (m).
    pub sigma_m: Option<f64>,
    /// Probability of a non-line-of-sight range.
    pub outlier_probability: Option<f64>,
}

fn yes() -> bool {
    true
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            rate_hz: None,
            latency_ms: None,
            half_fov_deg: None,
            max_range_m: None,
            max_tilt_deg: None,
            sigma_m: None,
            sigma_per_m: None,
            dropout_probability: None,
            outlier_probability: None,
        }
    }
}

impl Default for UwbSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            rate_hz: None,
            sigma_m: None,
            outlier_probability: None,
        }
    }
}

impl CameraSpec {
    /// The camera's configuration, `None` when it is off.
    pub fn config(&self) -> Option<MarkerCameraConfig> {
        let d = MarkerCameraConfig::default();
        self.enabled.then(|| MarkerCameraConfig {
            rate_hz: self.rate_hz.unwrap_or(d.rate_hz),
            latency_s: self.latency_ms.map_or(d.latency_s, |v| v * 1e-3),
            half_fov_deg: self.half_fov_deg.unwrap_or(d.half_fov_deg),
            max_range_m: self.max_range_m.unwrap_or(d.max_range_m),
            max_tilt_deg: self.max_tilt_deg.unwrap_or(d.max_tilt_deg),
            sigma_m: self.sigma_m.unwrap_or(d.sigma_m),
            sigma_per_m: self.sigma_per_m.unwrap_or(d.sigma_per_m),
            dropout_probability: self.dropout_probability.unwrap_or(d.dropout_probability),
            outlier_probability: self.outlier_probability.unwrap_or(d.outlier_probability),
            ..d
        })
    }
}

impl UwbSpec {
    /// The UWB configuration, `None` when it is off.
    pub fn config(&self) -> Option<UwbConfig> {
        let d = UwbConfig::default();
        self.enabled.then(|| UwbConfig {
            rate_hz: self.rate_hz.unwrap_or(d.rate_hz),
            sigma_m: self.sigma_m.unwrap_or(d.sigma_m),
            outlier_probability: self.outlier_probability.unwrap_or(d.outlier_probability),
            ..d
        })
    }
}

impl SensingSpec {
    /// Both sensors off: the drone has only the boat's relayed GNSS for the relative state.
    pub fn off() -> Self {
        Self {
            camera: CameraSpec {
                enabled: false,
                ..CameraSpec::default()
            },
            uwb: UwbSpec {
                enabled: false,
                ..UwbSpec::default()
            },
        }
    }

    /// Whether either sensor is on.
    pub fn any_on(&self) -> bool {
        self.camera.enabled || self.uwb.enabled
    }

    /// The first invalid field, as a key path below `sensing` and a message.
    pub fn check(&self) -> Result<(), ([&'static str; 2], String)> {
        if let Some(c) = self.camera.config() {
            c.validate()
                .map_err(|e| (["camera", field_of(&e)], e.to_string()))?;
        }
        if let Some(u) = self.uwb.config() {
            u.validate()
                .map_err(|e| (["uwb", field_of(&e)], e.to_string()))?;
        }
        Ok(())
    }
}

fn field_of(e: &mpcgen_runtime::estimation::ConfigError) -> &'static str {
    use mpcgen_runtime::estimation::ConfigError as E;
    match e {
        E::NonFinite { field }
        | E::NotPositive { field, .. }
        | E::Negative { field, .. }
        | E::Inconsistent { field, .. } => match *field {
            "latency_s" => "latency_ms",
            f => f,
        },
    }
}

/// The drone's relative sensors in a run: what they see of the truth reaches the drone's
/// estimator after the camera's latency (UWB ranges at once). Allocates only when built.
#[derive(Debug, Clone)]
pub struct RelativeSensors {
    camera: Option<MarkerCamera>,
    uwb: Option<UwbTag>,
    in_processing: VecDeque<MarkerObservation>,
    latency: f64,
    last_fused_marker: f64,
}

impl RelativeSensors {
    /// The sensors of `spec` (checked by the scenario), seeded from the run's seed.
    pub fn new(
        spec: &SensingSpec,
        seed: u64,
    ) -> Result<Self, mpcgen_runtime::estimation::ConfigError> {
        let camera = spec.camera.config();
        let latency = camera.map_or(0.0, |c| c.latency_s);
        let frames = camera.map_or(0, |c| (c.rate_hz * c.latency_s).ceil() as usize + 2);
        Ok(Self {
            camera: camera
                .map(|c| MarkerCamera::new(c, derive_seed(seed, streams::MARKER_CAMERA)))
                .transpose()?,
            uwb: spec
                .uwb
                .config()
                .map(|u| UwbTag::new(u, derive_seed(seed, streams::UWB)))
                .transpose()?,
            in_processing: VecDeque::with_capacity(frames),
            latency,
            last_fused_marker: f64::NEG_INFINITY,
        })
    }

    /// The rate of the boat position fixes and ranges they add to the boat filter (Hz).
    pub fn rate_hz(&self) -> f64 {
        let c = self.camera.as_ref().map_or(0.0, |c| c.config().rate_hz);
        let u = self.uwb.as_ref().map_or(0.0, |u| {
            let cfg = u.config();
            cfg.rate_hz * cfg.anchors.len() as f64
        });
        c + u
    }

    /// Samples both sensors at the truth's instant and fuses what is available now into the
    /// drone's estimator (`nominal_deck_height` for UWB before a heave estimate exists).
    pub fn sense(
        &mut self,
        truth: &Truth,
        est: &mut CooperativeEstimator,
        nominal_deck_height: f64,
    ) {
        let t = truth.t;
        if let Some(o) = self.camera.as_mut().and_then(|c| c.sample_truth(truth)) {
            self.in_processing.push_back(o);
        }
        while self
            .in_processing
            .front()
            .is_some_and(|o| o.t + self.latency <= t + 1e-9)
        {
            if let Some(o) = self.in_processing.pop_front()
                && est.push_marker(&o).is_ok()
            {
                self.last_fused_marker = o.t;
            }
        }
        if let Some(r) = self.uwb.as_mut().and_then(|u| u.sample_truth(truth)) {
            let _ = est.push_uwb(&r, nominal_deck_height);
        }
    }

    /// Time of the newest marker observation handed to the estimator (s; −∞ before one).
    pub fn last_marker_time(&self) -> f64 {
        self.last_fused_marker
    }
}
