//! Scenario files (`specs/scenarios/*.yaml`): the initial states, the environment (wind, waves),
//! the link and the landing parameters of one closed-loop run. Unknown keys, wrong types and
//! out-of-range values are reported with their location (`file:line:col`).

use std::path::Path;

use miette::{Diagnostic, NamedSource, SourceSpan};
use mpcgen_runtime::landing::{CommandLimits, LandingConfig, SafetyRegion, TouchdownLimit};
use mpcgen_runtime::sim::{DeckMotion, MAX_WAVE_COMPONENTS, Waves};
use serde::{Deserialize, Serialize};
use ship_landing::params as model;

use crate::plant::PlantSpec;

/// A closed-loop scenario.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used in plot titles).
    pub name: String,
    /// What the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Seed of every random source (wind gusts, sensors, link).
    pub seed: u64,
    /// Longest simulated time (s).
    pub duration_s: f64,
    /// Simulated time kept after the touchdown (s).
    #[serde(default = "default_after_touchdown")]
    pub after_touchdown_s: f64,
    /// The boat.
    pub boat: BoatSpec,
    /// The drone.
    pub drone: DroneSpec,
    /// Wind.
    #[serde(default)]
    pub wind: WindSpec,
    /// Deck heave (none: calm sea).
    #[serde(default)]
    pub waves: Option<WavesSpec>,
    /// The link between the vehicles (both directions).
    #[serde(default)]
    pub link: LinkSpec,
    /// Landing parameters (overrides of the defaults).
    #[serde(default)]
    pub landing: LandingSpec,
    /// Tolerances of the safety-violation count.
    #[serde(default)]
    pub tolerance: ToleranceSpec,
    /// The simulated vehicles' own parameters (model errors); the model's by default.
    #[serde(default)]
    pub plant: PlantSpec,
    /// What the controller's computation costs: when a controller step's commands take effect.
    #[serde(default)]
    pub compute: ComputeSpec,
    /// The drone's relative sensors for the final approach (marker camera, UWB); none unless
    /// given.
    #[serde(default)]
    pub sensing: crate::relative::SensingSpec,
}

/// When the commands of a controller step take effect.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, Default, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ComputeDelay {
    /// At once: the computation is free (the solve times are only logged).
    #[default]
    None,
    /// After the step's measured solve time (horizontal + vertical) times `factor`: slow
    /// solves degrade the landing, but the run depends on the machine's speed.
    Measured,
    /// After `fixed_ms` (deterministic: a compute model, e.g. a multiple of a reference
    /// machine's solve time).
    Fixed,
}

/// The compute model (`compute:` in a scenario). The delay is rounded up to the simulation
/// step (5 ms); the motor cut is not delayed (it is a threshold, not a solve).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ComputeSpec {
    /// Which delay.
    #[serde(default)]
    pub delay: ComputeDelay,
    /// Multiplier of the measured solve time (`delay: measured`).
    #[serde(default = "one")]
    pub factor: f64,
    /// The delay of `delay: fixed` (ms).
    #[serde(default)]
    pub fixed_ms: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for ComputeSpec {
    fn default() -> Self {
        Self {
            delay: ComputeDelay::None,
            factor: 1.0,
            fixed_ms: 0.0,
        }
    }
}

impl ComputeSpec {
    /// Whether the run depends on the wall clock (a measured delay).
    pub fn is_measured(&self) -> bool {
        self.delay == ComputeDelay::Measured
    }

    /// The delay (s) of a controller step whose solves took `solve_us` (µs).
    pub fn delay_s(&self, solve_us: f64) -> f64 {
        match self.delay {
            ComputeDelay::None => 0.0,
            ComputeDelay::Measured => self.factor * solve_us * 1e-6,
            ComputeDelay::Fixed => self.fixed_ms * 1e-3,
        }
    }
}

fn default_after_touchdown() -> f64 {
    1.0
}

/// The boat's initial state, mission and positioning.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoatSpec {
    /// Initial east position (m).
    #[serde(default)]
    pub x: f64,
    /// Initial north position (m).
    #[serde(default)]
    pub y: f64,
    /// Initial heading (deg, from east, counter-clockwise).
    #[serde(default)]
    pub heading_deg: f64,
    /// Initial speed (m/s).
    #[serde(default)]
    pub speed: f64,
    /// Mission speed (m/s); the initial speed if absent.
    #[serde(default)]
    pub mission_speed: Option<f64>,
    /// Mission heading (deg); the initial heading if absent.
    #[serde(default)]
    pub mission_heading_deg: Option<f64>,
    /// Positioning: `rtk` (10 Hz, 5 cm) or `standard` (1 Hz, 0.5 m).
    #[serde(default)]
    pub gnss: Gnss,
}

/// The boat's GNSS.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, Default, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Gnss {
    /// RTK at 10 Hz, σ = 0.05 m.
    #[default]
    Rtk,
    /// NMEA at 1 Hz, σ = 0.5 m, as on the real boat.
    Standard,
}

/// The drone's initial state.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DroneSpec {
    /// East position (m).
    pub x: f64,
    /// North position (m).
    pub y: f64,
    /// Altitude above the mean sea level (m).
    pub z: f64,
    /// Yaw (deg).
    #[serde(default)]
    pub heading_deg: f64,
    /// East velocity (m/s).
    #[serde(default)]
    pub vx: f64,
    /// North velocity (m/s).
    #[serde(default)]
    pub vy: f64,
}

/// Wind: mean plus Gauss–Markov gusts, acting through drag on the air-relative velocity.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Mean speed (m/s).
    #[serde(default)]
    pub speed: f64,
    /// Direction the air moves towards (deg, from east, counter-clockwise).
    #[serde(default)]
    pub towards_deg: f64,
    /// Gust standard deviation per axis (m/s).
    #[serde(default)]
    pub gust_sigma: f64,
    /// Gust correlation time (s).
    #[serde(default = "default_gust_tau")]
    pub gust_time_constant_s: f64,
    /// Vertical gust standard deviation (m/s); it acts through `plant.drone.vertical_drag`.
    #[serde(default)]
    pub vertical_gust_sigma: f64,
}

fn default_gust_tau() -> f64 {
    2.0
}

impl Default for WindSpec {
    fn default() -> Self {
        Self {
            speed: 0.0,
            towards_deg: 0.0,
            gust_sigma: 0.0,
            gust_time_constant_s: default_gust_tau(),
            vertical_gust_sigma: 0.0,
        }
    }
}

/// Deck motion: heave as one sinusoid (`period_s`, `amplitude_m`) or an irregular sea
/// (`spectrum`), with optional deck roll and pitch at the wave (or peak) period.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WavesSpec {
    /// Period of the sinusoid (s).
    pub period_s: Option<f64>,
    /// Amplitude of the sinusoid (m).
    pub amplitude_m: Option<f64>,
    /// Phase of the sinusoid at t = 0 (deg).
    #[serde(default)]
    pub phase_deg: f64,
    /// An irregular sea instead of the sinusoid.
    pub spectrum: Option<SpectrumSpec>,
    /// Deck roll amplitude (deg), at the wave period, a quarter period after the heave.
    #[serde(default)]
    pub roll_deg: f64,
    /// Deck pitch amplitude (deg), at the wave period, in phase with the heave.
    #[serde(default)]
    pub pitch_deg: f64,
}

/// A Pierson–Moskowitz sea.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SpectrumSpec {
    /// Significant wave height H_s (m).
    pub significant_height_m: f64,
    /// Peak period T_p (s).
    pub peak_period_s: f64,
    /// Seed of the components' phases.
    #[serde(default)]
    pub seed: u64,
    /// Number of sinusoids sampling the spectrum.
    #[serde(default = "default_components")]
    pub components: usize,
}

fn default_components() -> usize {
    MAX_WAVE_COMPONENTS
}

impl WavesSpec {
    /// The heave's period: the sinusoid's, or the spectrum's peak period.
    fn period(&self) -> f64 {
        self.spectrum
            .as_ref()
            .map_or(self.period_s.unwrap_or(f64::NAN), |s| s.peak_period_s)
    }

    /// The deck motion it describes (checked by [`Scenario::check`] first).
    pub fn deck_motion(&self) -> Result<DeckMotion, mpcgen_runtime::estimation::ConfigError> {
        let heave = match &self.spectrum {
            Some(s) => Waves::pierson_moskowitz(
                s.significant_height_m,
                s.peak_period_s,
                s.components,
                s.seed,
            )?,
            None => Waves::single(
                self.period(),
                self.amplitude_m.unwrap_or(0.0),
                self.phase_deg.to_radians(),
            )?,
        };
        let phase = self.phase_deg.to_radians();
        let tilt = |amp_deg: f64, lead: f64| {
            if amp_deg == 0.0 {
                Ok(Waves::calm())
            } else {
                Waves::single(self.period(), amp_deg.to_radians(), phase + lead)
            }
        };
        Ok(DeckMotion {
            heave,
            roll: tilt(self.roll_deg, std::f64::consts::FRAC_PI_2)?,
            pitch: tilt(self.pitch_deg, 0.0)?,
        })
    }
}

/// One direction's link parameters, applied to both directions.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Mean latency (ms).
    #[serde(default = "default_latency")]
    pub mean_latency_ms: f64,
    /// Latency standard deviation (ms).
    #[serde(default = "default_jitter")]
    pub jitter_ms: f64,
    /// Probability of losing a message.
    #[serde(default = "default_drop")]
    pub drop_probability: f64,
    /// Outages (both directions).
    #[serde(default)]
    pub outages: Vec<OutageSpec>,
}

fn default_latency() -> f64 {
    75.0
}
fn default_jitter() -> f64 {
    20.0
}
fn default_drop() -> f64 {
    0.01
}

impl Default for LinkSpec {
    fn default() -> Self {
        Self {
            mean_latency_ms: default_latency(),
            jitter_ms: default_jitter(),
            drop_probability: default_drop(),
            outages: Vec::new(),
        }
    }
}

/// A link outage.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutageSpec {
    /// Start (s).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
}

/// Overrides of the landing controller's configuration ([`LandingConfig`]).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LandingSpec {
    /// Feed the estimated disturbances to the horizontal MPC (Fig. 9).
    #[serde(default = "yes")]
    pub compensate_disturbances: bool,
    /// d_land (m): compiled into the vertical solver, so only its compiled value is accepted.
    pub d_land: Option<f64>,
    /// d_safe (m): compiled, like `d_land`.
    pub d_safe: Option<f64>,
    /// h_safe (m): compiled, like `d_land`.
    pub h_safe: Option<f64>,
    /// d_bin / d_safe.
    pub bin_factor: Option<f64>,
    /// Motor-cut height (m).
    pub cut_height: Option<f64>,
    /// Distance at which landing may start (m).
    pub start_distance: Option<f64>,
    /// Back-off of the planned descent from the touchdown limit (m/s).
    pub touchdown_margin_mps: Option<f64>,
    /// Back-off of the planned height from the safety region (m).
    pub region_margin_m: Option<f64>,
    /// How many estimated standard deviations are added to the back-offs.
    pub uncertainty_factor: Option<f64>,
    /// Relative speed at which landing may start (m/s).
    pub start_relative_speed: Option<f64>,
    /// Distance beyond which landing is aborted (m).
    pub abort_distance: Option<f64>,
    /// Height margin below the safety region before aborting (m).
    pub abort_height_margin: Option<f64>,
    /// Go-around height above the deck (m).
    pub go_around_height: Option<f64>,
    /// Hold time at the go-around height before a retry (s).
    pub retry_delay_s: Option<f64>,
    /// Whether the relative sensor must be locked before the final descent starts.
    pub require_relative_lock: Option<bool>,
    /// How long the lock must be held before the descent, when required (s).
    pub relative_lock_hold_s: Option<f64>,
    /// Newest relative fix at most this old counts as locked (s).
    pub relative_lock_timeout_s: Option<f64>,
    /// Extra height back-off while the lock is lost (m).
    pub lost_lock_margin_m: Option<f64>,
    /// Extra touchdown back-off while the lock is lost (m/s).
    pub lost_lock_margin_mps: Option<f64>,
}

fn yes() -> bool {
    true
}

impl Default for LandingSpec {
    fn default() -> Self {
        Self {
            compensate_disturbances: true,
            d_land: None,
            d_safe: None,
            h_safe: None,
            bin_factor: None,
            cut_height: None,
            start_distance: None,
            touchdown_margin_mps: None,
            region_margin_m: None,
            uncertainty_factor: None,
            start_relative_speed: None,
            abort_distance: None,
            abort_height_margin: None,
            go_around_height: None,
            retry_delay_s: None,
            require_relative_lock: None,
            relative_lock_hold_s: None,
            relative_lock_timeout_s: None,
            lost_lock_margin_m: None,
            lost_lock_margin_mps: None,
        }
    }
}

/// Tolerances of the safety-violation count (the true state against the region and the
/// touchdown constraint).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ToleranceSpec {
    /// Height below the safety region that still counts as inside (m).
    #[serde(default = "default_tol_h")]
    pub height_m: f64,
    /// Velocity below the touchdown constraint that still counts as satisfying it (m/s).
    #[serde(default = "default_tol_w")]
    pub velocity_mps: f64,
}

fn default_tol_h() -> f64 {
    0.1
}
fn default_tol_w() -> f64 {
    0.1
}

impl Default for ToleranceSpec {
    fn default() -> Self {
        Self {
            height_m: default_tol_h(),
            velocity_mps: default_tol_w(),
        }
    }
}

impl Scenario {
    /// The landing configuration: the safety region, the touchdown limit and the command
    /// limits the generated solvers were compiled with (`ship_landing::params`), the runtime's
    /// defaults elsewhere, with this scenario's overrides.
    pub fn landing_config(&self) -> LandingConfig {
        let mut c = LandingConfig {
            compensate_disturbances: self.landing.compensate_disturbances,
            ..compiled_landing_config()
        };
        let l = &self.landing;
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut c.bin_factor, l.bin_factor);
        set(&mut c.cut_height, l.cut_height);
        set(&mut c.start_distance, l.start_distance);
        set(&mut c.start_relative_speed, l.start_relative_speed);
        set(&mut c.abort_distance, l.abort_distance);
        set(&mut c.abort_height_margin, l.abort_height_margin);
        set(&mut c.go_around_height, l.go_around_height);
        set(&mut c.retry_delay_s, l.retry_delay_s);
        set(&mut c.touchdown_margin_mps, l.touchdown_margin_mps);
        set(&mut c.region_margin_m, l.region_margin_m);
        set(&mut c.uncertainty_factor, l.uncertainty_factor);
        set(&mut c.relative_lock_hold_s, l.relative_lock_hold_s);
        set(&mut c.relative_lock_timeout_s, l.relative_lock_timeout_s);
        set(&mut c.lost_lock_margin_m, l.lost_lock_margin_m);
        set(&mut c.lost_lock_margin_mps, l.lost_lock_margin_mps);
        if let Some(v) = l.require_relative_lock {
            c.require_relative_lock = v;
        }
        c
    }

    /// The mission speed (m/s).
    pub fn mission_speed(&self) -> f64 {
        self.boat.mission_speed.unwrap_or(self.boat.speed)
    }

    /// The mission heading (rad).
    pub fn mission_heading(&self) -> f64 {
        self.boat
            .mission_heading_deg
            .unwrap_or(self.boat.heading_deg)
            .to_radians()
    }

    /// Parses and checks a scenario from `text`; `name` is the file name used in errors.
    pub fn parse(name: &str, text: &str) -> Result<Self, Box<ScenarioError>> {
        let options = serde_saphyr::options! { with_snippet: false };
        let s: Scenario = serde_saphyr::from_str_with_options(text, options)
            .map_err(|e| Box::new(ScenarioError::from_yaml(name, text, &e)))?;
        s.check(name, text)?;
        Ok(s)
    }

    /// The scenario as a YAML document that [`Scenario::parse`] reads back to an equal
    /// scenario (floats bit for bit): what a campaign writes for each failed run.
    pub fn to_yaml(&self) -> String {
        let value = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        crate::yaml::to_yaml(&value)
    }

    /// Reads and parses a scenario file.
    pub fn load(path: &Path) -> Result<Self, Box<ScenarioError>> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            Box::new(ScenarioError {
                file: name.clone(),
                line: 0,
                column: 0,
                message: format!("cannot read the scenario file: {e}"),
                src: NamedSource::new(name.clone(), String::new()),
                span: None,
                help: None,
            })
        })?;
        Self::parse(&name, &text)
    }

    /// Range checks, each located at the offending key.
    fn check(&self, name: &str, text: &str) -> Result<(), Box<ScenarioError>> {
        self.check_times()
            .and_then(|()| self.check_boat())
            .and_then(|()| self.check_drone())
            .and_then(|()| self.check_wind())
            .and_then(|()| self.check_link())
            .and_then(|()| self.check_plant_and_sensing())
            .and_then(|()| self.check_landing())
            .and_then(|()| self.check_compute())
            .and_then(|()| self.check_tolerance())
            .map_err(|(path, msg)| Box::new(ScenarioError::at_key(name, text, &path, msg)))
    }

    /// The run's duration and the time kept after the touchdown.
    fn check_times(&self) -> Result<(), FieldError> {
        if !finite_pos(self.duration_s) || self.duration_s > 3600.0 {
            return bad(
                &["duration_s"],
                format!("must be in (0, 3600] s, got {}", self.duration_s),
            );
        }
        if !finite_nonneg(self.after_touchdown_s) {
            return bad(&["after_touchdown_s"], "must be >= 0".into());
        }
        Ok(())
    }

    /// The boat's start and mission.
    fn check_boat(&self) -> Result<(), FieldError> {
        for (k, v) in [
            ("x", self.boat.x),
            ("y", self.boat.y),
            ("heading_deg", self.boat.heading_deg),
        ] {
            if !v.is_finite() {
                return bad(&["boat", k], "must be finite".into());
            }
        }
        if !finite_nonneg(self.boat.speed) || self.boat.speed > 10.0 {
            return bad(
                &["boat", "speed"],
                format!("must be in [0, 10] m/s, got {}", self.boat.speed),
            );
        }
        if let Some(v) = self.boat.mission_speed
            && (!finite_nonneg(v) || v > 10.0)
        {
            return bad(
                &["boat", "mission_speed"],
                format!("must be in [0, 10] m/s (the spec's bound on v_ref_b), got {v}"),
            );
        }
        if let Some(v) = self.boat.mission_heading_deg
            && !v.is_finite()
        {
            return bad(&["boat", "mission_heading_deg"], "must be finite".into());
        }
        Ok(())
    }

    /// The drone's start.
    fn check_drone(&self) -> Result<(), FieldError> {
        let d = &self.drone;
        for (k, v) in [
            ("x", d.x),
            ("y", d.y),
            ("heading_deg", d.heading_deg),
            ("vx", d.vx),
            ("vy", d.vy),
        ] {
            if !v.is_finite() {
                return bad(&["drone", k], "must be finite".into());
            }
        }
        if !d.z.is_finite() || d.z <= 0.0 {
            return bad(
                &["drone", "z"],
                format!("must be above the sea (> 0 m), got {}", d.z),
            );
        }
        Ok(())
    }

    /// The wind, its gusts, and the sea.
    fn check_wind(&self) -> Result<(), FieldError> {
        let w = &self.wind;
        if !finite_nonneg(w.speed) || w.speed > 20.0 {
            return bad(
                &["wind", "speed"],
                format!("must be in [0, 20] m/s, got {}", w.speed),
            );
        }
        if !w.towards_deg.is_finite() {
            return bad(&["wind", "towards_deg"], "must be finite".into());
        }
        if !finite_nonneg(w.gust_sigma) {
            return bad(&["wind", "gust_sigma"], "must be >= 0".into());
        }
        if !finite_nonneg(w.vertical_gust_sigma) || w.vertical_gust_sigma > 3.0 {
            return bad(
                &["wind", "vertical_gust_sigma"],
                format!("must be in [0, 3] m/s, got {}", w.vertical_gust_sigma),
            );
        }
        if !finite_pos(w.gust_time_constant_s) {
            return bad(&["wind", "gust_time_constant_s"], "must be > 0".into());
        }
        if let Some(Err((path, msg))) = self.waves.as_ref().map(check_waves) {
            let n = path.iter().position(|k| k.is_empty()).unwrap_or(path.len());
            return bad(&path[..n], msg);
        }
        Ok(())
    }

    /// The link's latency, drops and outages.
    fn check_link(&self) -> Result<(), FieldError> {
        let l = &self.link;
        if !finite_pos(l.mean_latency_ms) || l.mean_latency_ms > 2000.0 {
            return bad(
                &["link", "mean_latency_ms"],
                format!("must be in (0, 2000] ms, got {}", l.mean_latency_ms),
            );
        }
        if !finite_nonneg(l.jitter_ms) {
            return bad(&["link", "jitter_ms"], "must be >= 0".into());
        }
        if !(0.0..=1.0).contains(&l.drop_probability) {
            return bad(
                &["link", "drop_probability"],
                format!(
                    "must be a probability in [0, 1], got {}",
                    l.drop_probability
                ),
            );
        }
        for o in &l.outages {
            if !(o.start_s.is_finite() && o.end_s.is_finite() && o.end_s > o.start_s) {
                return bad(
                    &["link", "outages"],
                    format!(
                        "an outage must end after it starts, got [{}, {}]",
                        o.start_s, o.end_s
                    ),
                );
            }
        }
        Ok(())
    }

    /// The plant's own parameters and the relative sensors.
    fn check_plant_and_sensing(&self) -> Result<(), FieldError> {
        if let Err(e) = self.plant.check() {
            let path = ["plant", e.path[0], e.path[1]];
            return bad(&path, e.message);
        }
        if let Err((path, message)) = self.sensing.check() {
            return bad(&["sensing", path[0], path[1]], message);
        }
        Ok(())
    }

    /// The landing configuration: what the compiled solver cannot honour, then its ranges.
    fn check_landing(&self) -> Result<(), FieldError> {
        let compiled = compiled_landing_config().region;
        for (key, asked, value) in [
            ("d_land", self.landing.d_land, compiled.d_land),
            ("d_safe", self.landing.d_safe, compiled.d_safe),
            ("h_safe", self.landing.h_safe, compiled.h_safe),
        ] {
            if let Some(v) = asked
                && v != value
            {
                return bad(
                    &["landing", key],
                    format!(
                        "is {v}, but the generated vertical solver was compiled with {key} = \
                         {value} (specs/ship_landing.yaml); change the spec and regenerate to fly \
                         another safety region"
                    ),
                );
            }
        }
        if let Err(e) = self.landing_config().validate() {
            let field = match e {
                mpcgen_runtime::estimation::ConfigError::NonFinite { field }
                | mpcgen_runtime::estimation::ConfigError::NotPositive { field, .. }
                | mpcgen_runtime::estimation::ConfigError::Negative { field, .. }
                | mpcgen_runtime::estimation::ConfigError::Inconsistent { field, .. } => field,
            };
            let key = field.rsplit('.').next().unwrap_or(field);
            return bad(&["landing", key], e.to_string());
        }
        if self.landing_config().require_relative_lock && !self.sensing.any_on() {
            return bad(
                &["landing", "require_relative_lock"],
                "needs a relative sensor, but sensing turns both the camera and UWB off".into(),
            );
        }
        Ok(())
    }

    /// The compute model.
    fn check_compute(&self) -> Result<(), FieldError> {
        let c = &self.compute;
        if !finite_pos(c.factor) || c.factor > 1000.0 {
            return bad(
                &["compute", "factor"],
                format!("must be in (0, 1000], got {}", c.factor),
            );
        }
        if !finite_nonneg(c.fixed_ms) || c.fixed_ms > 1000.0 {
            return bad(
                &["compute", "fixed_ms"],
                format!("must be in [0, 1000] ms, got {}", c.fixed_ms),
            );
        }
        Ok(())
    }

    /// The violation tolerances.
    fn check_tolerance(&self) -> Result<(), FieldError> {
        let t = &self.tolerance;
        if !finite_nonneg(t.height_m) {
            return bad(&["tolerance", "height_m"], "must be >= 0".into());
        }
        if !finite_nonneg(t.velocity_mps) {
            return bad(&["tolerance", "velocity_mps"], "must be >= 0".into());
        }
        Ok(())
    }
}

/// A field out of range: its key path and what is wrong.
type FieldError = (Vec<&'static str>, String);

/// The error of the field at `path`.
fn bad(path: &[&'static str], message: String) -> Result<(), FieldError> {
    Err((path.to_vec(), message))
}

fn finite_pos(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn finite_nonneg(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

/// The landing configuration whose safety region, touchdown limit and command limits are those
/// the generated solvers were compiled with: one source of truth, `specs/ship_landing.yaml`.
pub fn compiled_landing_config() -> LandingConfig {
    LandingConfig {
        region: SafetyRegion {
            d_land: model::D_LAND,
            d_safe: model::D_SAFE,
            h_safe: model::H_SAFE,
        },
        touchdown: TouchdownLimit {
            w_min: model::W_MIN,
            k1: model::K_1,
            w_min_land: model::W_MIN_LAND,
        },
        limits: CommandLimits {
            tilt_max: model::TILT_MAX,
            yaw_rate_max: model::PSI_DOT_MAX,
            w_cmd_min: model::W_CMD_MIN,
            w_cmd_max: model::W_CMD_MAX,
            boat_thrust_min: model::T_B_MIN,
            boat_thrust_max: model::T_B_MAX,
            boat_yaw_rate_max: model::PSI_DOT_B_MAX,
        },
        ..LandingConfig::default()
    }
}

/// A field of `waves` out of range: its key path (three keys, the unused ones empty) and what
/// is wrong.
type WavesError = ([&'static str; 3], String);

/// Range checks of `waves`: the key path and the message of the first failure.
fn check_waves(wv: &WavesSpec) -> Result<(), WavesError> {
    check_heave_kind(wv)?;
    check_sinusoid(wv)?;
    if let Some(s) = &wv.spectrum {
        check_spectrum(s)?;
    }
    check_phase_and_tilt(wv)
}

/// The error of the field `waves.k`.
fn waves_bad(k: &'static str, msg: String) -> Result<(), WavesError> {
    Err((["waves", k, ""], msg))
}

/// The heave is one of a sinusoid (`period_s` and `amplitude_m`) and a `spectrum`.
fn check_heave_kind(wv: &WavesSpec) -> Result<(), WavesError> {
    match (&wv.spectrum, wv.period_s, wv.amplitude_m) {
        (Some(_), None, None) | (None, Some(_), Some(_)) => Ok(()),
        (Some(_), _, _) => waves_bad(
            "spectrum",
            "is an irregular sea: leave out `period_s` and `amplitude_m`".into(),
        ),
        (None, _, _) => waves_bad(
            "period_s",
            "and `amplitude_m` describe the heave; give both, or a `spectrum`".into(),
        ),
    }
}

/// The sinusoid's period and amplitude, where given.
fn check_sinusoid(wv: &WavesSpec) -> Result<(), WavesError> {
    if let Some(p) = wv.period_s
        && (!p.is_finite() || p < 2.0)
    {
        return waves_bad(
            "period_s",
            format!("must be at least 2 s (the heave estimator's band), got {p}"),
        );
    }
    if let Some(a) = wv.amplitude_m
        && (!a.is_finite() || !(0.0..=1.0).contains(&a))
    {
        return waves_bad(
            "amplitude_m",
            format!("must be in [0, 1] m (the spec's bound on h_deck), got {a}"),
        );
    }
    Ok(())
}

/// The irregular sea's significant height, peak period and number of components.
fn check_spectrum(s: &SpectrumSpec) -> Result<(), WavesError> {
    let bad = |k: &'static str, msg: String| Err((["waves", "spectrum", k], msg));
    let hs = s.significant_height_m;
    if !hs.is_finite() || !(0.0..=2.0).contains(&hs) || hs == 0.0 {
        return bad(
            "significant_height_m",
            format!("must be in (0, 2] m (heave within the spec's ±1 m), got {hs}"),
        );
    }
    let tp = s.peak_period_s;
    if !tp.is_finite() || tp < 4.0 {
        return bad(
            "peak_period_s",
            format!("must be at least 4 s (the heave estimator's band), got {tp}"),
        );
    }
    if s.components == 0 || s.components > MAX_WAVE_COMPONENTS {
        return bad(
            "components",
            format!(
                "must be between 1 and {MAX_WAVE_COMPONENTS}, got {}",
                s.components
            ),
        );
    }
    Ok(())
}

/// The heave's phase and the deck's roll and pitch amplitudes.
fn check_phase_and_tilt(wv: &WavesSpec) -> Result<(), WavesError> {
    if !wv.phase_deg.is_finite() {
        return waves_bad("phase_deg", "must be finite".into());
    }
    for (k, v) in [("roll_deg", wv.roll_deg), ("pitch_deg", wv.pitch_deg)] {
        if !v.is_finite() || !(0.0..=10.0).contains(&v) {
            return waves_bad(k, format!("must be in [0, 10] deg, got {v}"));
        }
    }
    Ok(())
}

/// A bad scenario file, located.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct ScenarioError {
    /// File name.
    pub file: String,
    /// 1-based line (0 if unknown).
    pub line: usize,
    /// 1-based column (0 if unknown).
    pub column: usize,
    /// What is wrong.
    pub message: String,
    src: NamedSource<String>,
    span: Option<SourceSpan>,
    help: Option<String>,
}

impl Diagnostic for ScenarioError {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        Some(Box::new("landing_sim::scenario"))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h.as_str()) as Box<dyn std::fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.span.map(|_| &self.src as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        self.span.map(|s| {
            Box::new(std::iter::once(miette::LabeledSpan::new_with_span(
                Some("here".into()),
                s,
            ))) as Box<dyn Iterator<Item = miette::LabeledSpan>>
        })
    }
}

impl ScenarioError {
    /// `file:line:col: message`.
    pub fn short(&self) -> String {
        format!(
            "{}:{}:{}: error: {}",
            self.file, self.line, self.column, self.message
        )
    }

    /// An error without a location (e.g. an unreadable file).
    pub(crate) fn unlocated(file: &str, message: String) -> Self {
        Self {
            file: file.to_string(),
            line: 0,
            column: 0,
            message,
            src: NamedSource::new(file, String::new()),
            span: None,
            help: None,
        }
    }

    /// The same with another help line.
    pub(crate) fn with_help(mut self, help: &str) -> Self {
        self.help = Some(help.to_string());
        self
    }

    pub(crate) fn new(file: &str, text: &str, offset: usize, len: usize, message: String) -> Self {
        let offset = offset.min(text.len());
        let (line, column) = line_col(text, offset);
        Self {
            file: file.to_string(),
            line,
            column,
            message,
            src: NamedSource::new(file, text.to_string()),
            span: Some(SourceSpan::new(offset.into(), len.min(text.len() - offset))),
            help: Some("see the scenario files in specs/scenarios/ for the format".into()),
        }
    }

    pub(crate) fn from_yaml(file: &str, text: &str, e: &serde_saphyr::Error) -> Self {
        let mut msg = e.without_snippet().to_string();
        if let Some(i) = msg.rfind(" at line ") {
            msg.truncate(i);
        }
        let msg = msg.trim().trim_start_matches("error: ").to_string();
        let (offset, len) = e
            .location()
            .and_then(|l| {
                let s = l.span();
                match s.byte_offset() {
                    Some(b) => Some((b as usize, s.byte_len().unwrap_or(1).max(1) as usize)),
                    None if l.line() > 0 => Some((
                        offset_of(text, l.line() as usize, l.column().max(1) as usize),
                        1,
                    )),
                    None => None,
                }
            })
            .unwrap_or((0, 1));
        Self::new(file, text, offset, len, msg)
    }

    /// An error at the value of the key `path` (e.g. `["waves", "period_s"]`).
    pub(crate) fn at_key(file: &str, text: &str, path: &[&str], message: String) -> Self {
        let (offset, len) = locate_key(text, path).unwrap_or((0, 1));
        Self::new(
            file,
            text,
            offset,
            len,
            format!("`{}` {message}", path.join(".")),
        )
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(offset, |i| offset - i - 1) + 1;
    (line, col)
}

fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return off + (col - 1).min(l.len());
        }
        off += l.len();
    }
    text.len()
}

/// Finds the value of `path` in block or flow YAML: each key is searched after its parent,
/// within the parent's block (lines indented deeper, or the parent's own line). Returns the
/// byte offset and length of the value (or of the key if the value is not on its line).
fn locate_key(text: &str, path: &[&str]) -> Option<(usize, usize)> {
    let mut from = 0usize;
    let mut until = text.len();
    let mut parent_indent: Option<usize> = None;
    let mut found = None;
    for key in path {
        let pat = format!("{key}:");
        let region = &text[from..until];
        let mut hit = None;
        let mut search = 0;
        while let Some(i) = region[search..].find(&pat) {
            let at = from + search + i;
            let prev = text[..at].chars().last();
            let ok = matches!(prev, None | Some(' ' | '\n' | '{' | ',' | '\t'));
            let line_start = text[..at].rfind('\n').map_or(0, |p| p + 1);
            let in_comment = text[line_start..at].contains('#');
            if ok && !in_comment {
                hit = Some(at);
                break;
            }
            search += i + pat.len();
        }
        let at = hit?;
        let line_start = text[..at].rfind('\n').map_or(0, |p| p + 1);
        let indent = text[line_start..].chars().take_while(|c| *c == ' ').count();
        if let Some(pi) = parent_indent
            && at - line_start == indent
            && indent <= pi
        {
            return found.or(Some((at, key.len())));
        }
        // the value: after the colon, up to a delimiter on this line
        let vstart = at + pat.len();
        let line_end = text[vstart..].find('\n').map_or(text.len(), |p| vstart + p);
        let rest = &text[vstart..line_end];
        let trimmed = rest.trim_start();
        let v_off = vstart + (rest.len() - trimmed.len());
        let v_end = trimmed.find([',', '}', '#']).unwrap_or(trimmed.len());
        let v_len = trimmed[..v_end].trim_end().len().max(1);
        found = if trimmed.is_empty() || trimmed.starts_with('#') {
            Some((at, key.len()))
        } else {
            Some((v_off, v_len))
        };
        // the child block: the rest of this line and the following deeper-indented lines
        from = vstart;
        let mut end = line_end;
        for l in text[line_end..].split_inclusive('\n').skip(1) {
            let li = l.chars().take_while(|c| *c == ' ').count();
            if !l.trim().is_empty() && !l.trim_start().starts_with('#') && li <= indent {
                break;
            }
            end += l.len();
        }
        until = (end + 1).min(text.len());
        parent_indent = Some(indent);
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_block_and_flow_keys() {
        let t = "name: a\nwaves:\n  amplitude_m: 2\n  period_s: 1.0\nlink: { jitter_ms: -3, drop_probability: 2 }\n";
        let (o, l) = locate_key(t, &["waves", "period_s"]).unwrap();
        assert_eq!(&t[o..o + l], "1.0");
        let (o, l) = locate_key(t, &["link", "drop_probability"]).unwrap();
        assert_eq!(&t[o..o + l], "2");
        let (o, _) = locate_key(t, &["waves"]).unwrap();
        assert_eq!(line_col(t, o).0, 2);
    }
}
