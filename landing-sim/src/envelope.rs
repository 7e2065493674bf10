//! Randomised landings over an operating envelope: a base scenario with the boat's speed and
//! heading, the drone's start, the wind, the sea, the link and the plant's parameters drawn
//! from seeded uniform distributions, and the outcome of a run judged as a user would
//! ([`Outcome`]).
//!
//! A draw is a function of the seed alone, so a failed run is reproduced by its seed.

use rand::{Rng, SeedableRng};

use crate::scenario::{OutageSpec, Scenario, WavesSpec};
use crate::sim::Summary;

/// The ranges a randomised landing is drawn from (uniform in each).
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Largest boat speed (m/s); drawn in `[0, max]`.
    pub boat_speed_max: f64,
    /// Largest wind speed (m/s); the direction is uniform.
    pub wind_speed_max: f64,
    /// Largest gust standard deviation (m/s).
    pub gust_sigma_max: f64,
    /// Largest heave amplitude (m); the period is drawn in `[6, 12]` s, the phase uniform.
    pub heave_max: f64,
    /// Largest link drop probability.
    pub drop_max: f64,
    /// Relative spread of every Table 1 parameter of the plant around the model's.
    pub plant_spread: f64,
    /// Relative spread of the plant's drag around the model's.
    pub drag_spread: f64,
    /// Whether the plant also has the effects the model leaves out, each drawn in
    /// `[0, max]`: quadratic drag (0.02 1/m), a thrust lag (0.08 s), ground effect (rotor radius
    /// 0.2 m), vertical gusts (σ 0.5 m/s through a vertical drag of 0.3 1/s) and a current
    /// (0.5 m/s, any direction).
    pub unmodelled_effects: bool,
}

impl Envelope {
    /// The conditions of the measurements in issue 15 (boat 0–8 m/s, wind 0–10 m/s, heave
    /// 0–0.8 m, link drops up to 10 %) with the plant exactly the model.
    pub fn issue15() -> Self {
        Self {
            boat_speed_max: 8.0,
            wind_speed_max: 10.0,
            gust_sigma_max: 1.0,
            heave_max: 0.8,
            drop_max: 0.1,
            plant_spread: 0.0,
            drag_spread: 0.0,
            unmodelled_effects: false,
        }
    }

    /// The paper's conditions (issue 13's paper campaign): boat up to 5 m/s, wind up to
    /// 10 m/s, heave up to 0.8 m, the 75 ms link with up to 10 % drops; every Table 1 parameter
    /// of the plant within ±15 % of the model's, its drag within ±30 %, and the unmodelled
    /// effects on.
    pub fn paper_with_model_error() -> Self {
        Self {
            boat_speed_max: 5.0,
            unmodelled_effects: true,
            ..Self::issue15().with_plant_error(0.15, 0.30)
        }
    }

    /// The same with the plant's Table 1 parameters within `± spread` and drag within
    /// `± drag_spread` of the model's.
    pub fn with_plant_error(self, spread: f64, drag_spread: f64) -> Self {
        Self {
            plant_spread: spread,
            drag_spread,
            ..self
        }
    }

    /// The scenario of run `seed`: `base` with every drawn field replaced.
    pub fn draw(&self, base: &Scenario, seed: u64) -> Scenario {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0x4c41_4e44);
        let mut s = base.clone();
        s.name = format!("{}_{seed:04}", base.name);
        s.seed = seed;
        let heading = rng.random_range(0.0..360.0f64);
        let speed = rng.random_range(0.0..=self.boat_speed_max);
        s.boat.heading_deg = heading;
        s.boat.speed = speed;
        s.boat.mission_speed = None;
        s.boat.mission_heading_deg = None;
        // the drone starts 15-30 m behind the boat and up to 8 m to a side, 6-10 m up
        let (back, side) = (rng.random_range(15.0..30.0), rng.random_range(-8.0..8.0));
        let (sh, ch) = heading.to_radians().sin_cos();
        s.drone.x = s.boat.x - back * ch - side * sh;
        s.drone.y = s.boat.y - back * sh + side * ch;
        s.drone.z = rng.random_range(6.0..10.0);
        s.drone.heading_deg = heading;
        s.drone.vx = speed * ch;
        s.drone.vy = speed * sh;
        s.wind.speed = rng.random_range(0.0..=self.wind_speed_max);
        s.wind.towards_deg = rng.random_range(0.0..360.0);
        s.wind.gust_sigma = rng.random_range(0.0..=self.gust_sigma_max);
        let amplitude = rng.random_range(0.0..=self.heave_max);
        s.waves = (amplitude > 0.0).then(|| WavesSpec {
            period_s: Some(rng.random_range(6.0..12.0)),
            amplitude_m: Some(amplitude),
            phase_deg: rng.random_range(0.0..360.0),
            spectrum: None,
            roll_deg: 0.0,
            pitch_deg: 0.0,
        });
        s.link.drop_probability = rng.random_range(0.0..=self.drop_max);
        s.link.outages = Vec::<OutageSpec>::new();
        s.plant = if self.plant_spread > 0.0 || self.drag_spread > 0.0 {
            base.plant
                .drawn(&mut rng, self.plant_spread, self.drag_spread)
        } else {
            base.plant.clone()
        };
        if self.unmodelled_effects {
            let d = &mut s.plant.drone;
            d.drag_quadratic = Some(rng.random_range(0.0..=0.02));
            d.thrust_lag_s = Some(rng.random_range(0.0..=0.08));
            d.ground_effect_rotor_radius_m = Some(rng.random_range(0.0..=0.2));
            d.vertical_drag = Some(0.3);
            s.wind.vertical_gust_sigma = rng.random_range(0.0..=0.5);
            s.plant.boat.current_speed = rng.random_range(0.0..=0.5);
            s.plant.boat.current_towards_deg = rng.random_range(0.0..360.0);
        }
        s
    }
}

/// How a run ended, judged as a user would.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// On the platform, no safety violation, the motors cut before the touchdown.
    Clean,
    /// On the platform, but with safety violations.
    LandedWithViolations,
    /// Touched the deck with the motors still on.
    MotorsOnAtTouchdown,
    /// Not on the platform in the time (or in the water).
    NotLanded,
}

impl Outcome {
    /// The outcome of a run's summary.
    pub fn of(s: &Summary) -> Self {
        if !s.landed {
            Self::NotLanded
        } else if s.touchdown_motors_cut == Some(false) {
            Self::MotorsOnAtTouchdown
        } else if s.safety_violations > 0 {
            Self::LandedWithViolations
        } else {
            Self::Clean
        }
    }
}
