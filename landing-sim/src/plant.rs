//! The simulated vehicles' own numbers (`plant:` in a scenario file): what the drone and the
//! boat really are, as opposed to the controller's model. Every field defaults to the value the
//! generated solver was compiled with (`ship_landing::params`, i.e. `specs/ship_landing.yaml`),
//! so a scenario without `plant:` flies a drone that is exactly its model; each field a scenario
//! sets is a model error the controller has to cope with.
//!
//! ```yaml
//! plant:
//!   drone: { k_w: 1.1, tau_w: 0.45, drag: 0.13, drag_quadratic: 0.01, thrust_lag_s: 0.05,
//!            ground_effect_rotor_radius_m: 0.17, vertical_drag: 0.3 }
//!   boat: { k_b: 0.9, tau_b: 1.8, drag: 0.12, current_speed: 0.5, current_towards_deg: 90 }
//! ```
//!
//! [`PlantSpec::drawn`] draws every parameter around the model's (uniformly, within a relative
//! spread), for randomised runs.

use nalgebra::Vector2;
use rand::Rng;
use serde::{Deserialize, Serialize};
use ship_landing::params as model;

use mpcgen_runtime::sim::boat::BoatParams;
use mpcgen_runtime::sim::drone::DroneParams;

/// The plant's parameters; `None` is the model's value.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// The drone (Table 1, drag, and effects the model leaves out).
    #[serde(default)]
    pub drone: DronePlantSpec,
    /// The boat (Eq. 9) and the water it moves in.
    #[serde(default)]
    pub boat: BoatPlantSpec,
}

/// The drone's plant parameters (Eq. 2–8, Table 1).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DronePlantSpec {
    /// Roll gain k_φ.
    pub k_phi: Option<f64>,
    /// Roll natural frequency ω_φ (rad/s).
    pub omega_phi: Option<f64>,
    /// Roll damping ξ_φ.
    pub xi_phi: Option<f64>,
    /// Pitch gain k_θ.
    pub k_theta: Option<f64>,
    /// Pitch natural frequency ω_θ (rad/s).
    pub omega_theta: Option<f64>,
    /// Pitch damping ξ_θ.
    pub xi_theta: Option<f64>,
    /// Yaw-rate gain k_ψ.
    pub k_psi: Option<f64>,
    /// Yaw-rate time constant τ_ψ (s).
    pub tau_psi: Option<f64>,
    /// Vertical-velocity gain k_w.
    pub k_w: Option<f64>,
    /// Vertical-velocity time constant τ_w (s).
    pub tau_w: Option<f64>,
    /// Linear horizontal drag D on both axes (1/s).
    pub drag: Option<f64>,
    /// Quadratic horizontal drag D_q on both axes (1/m); 0 in the model.
    pub drag_quadratic: Option<f64>,
    /// Vertical drag D_z through which vertical gusts act (1/s); 0 in the model.
    pub vertical_drag: Option<f64>,
    /// Thrust lag τ_T (s); 0 in the model.
    pub thrust_lag_s: Option<f64>,
    /// Rotor radius of the ground effect near the deck (m); 0 (none) in the model.
    pub ground_effect_rotor_radius_m: Option<f64>,
}

/// The boat's plant parameters (Eq. 9) and the current.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoatPlantSpec {
    /// Yaw-rate gain k_b.
    pub k_b: Option<f64>,
    /// Yaw-rate time constant τ_b (s).
    pub tau_b: Option<f64>,
    /// Linear drag D_b on both axes (1/s), on the water-relative velocity.
    pub drag: Option<f64>,
    /// Water current speed (m/s); 0 in the model (the drift estimate absorbs it).
    #[serde(default)]
    pub current_speed: f64,
    /// Direction the current flows towards (deg, from east, counter-clockwise).
    #[serde(default)]
    pub current_towards_deg: f64,
}

/// A plant field that is out of its range: the path below `plant` and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantFieldError {
    /// The keys below `plant`, e.g. `["drone", "k_w"]`.
    pub path: [&'static str; 2],
    /// What is wrong.
    pub message: String,
}

impl DronePlantSpec {
    /// Each field with its name, its value, whether it must be positive (else non-negative),
    /// and the model's value.
    fn fields(&self) -> [(&'static str, Option<f64>, bool, f64); 15] {
        [
            ("k_phi", self.k_phi, true, model::K_PHI),
            ("omega_phi", self.omega_phi, true, model::OMEGA_PHI),
            ("xi_phi", self.xi_phi, false, model::XI_PHI),
            ("k_theta", self.k_theta, true, model::K_THETA),
            ("omega_theta", self.omega_theta, true, model::OMEGA_THETA),
            ("xi_theta", self.xi_theta, false, model::XI_THETA),
            ("k_psi", self.k_psi, true, model::K_PSI),
            ("tau_psi", self.tau_psi, true, model::TAU_PSI),
            ("k_w", self.k_w, true, model::K_W),
            ("tau_w", self.tau_w, true, model::TAU_W),
            ("drag", self.drag, false, model::D[0][0]),
            ("drag_quadratic", self.drag_quadratic, false, 0.0),
            ("vertical_drag", self.vertical_drag, false, 0.0),
            ("thrust_lag_s", self.thrust_lag_s, false, 0.0),
            (
                "ground_effect_rotor_radius_m",
                self.ground_effect_rotor_radius_m,
                false,
                0.0,
            ),
        ]
    }

    /// The plant's drone parameters: the model's, with this spec's values.
    pub fn params(&self) -> DroneParams {
        let v = |x: Option<f64>, m: f64| x.unwrap_or(m);
        let drag = v(self.drag, model::D[0][0]);
        let quad = v(self.drag_quadratic, 0.0);
        DroneParams {
            k_phi: v(self.k_phi, model::K_PHI),
            omega_phi: v(self.omega_phi, model::OMEGA_PHI),
            xi_phi: v(self.xi_phi, model::XI_PHI),
            k_theta: v(self.k_theta, model::K_THETA),
            omega_theta: v(self.omega_theta, model::OMEGA_THETA),
            xi_theta: v(self.xi_theta, model::XI_THETA),
            k_psi: v(self.k_psi, model::K_PSI),
            tau_psi: v(self.tau_psi, model::TAU_PSI),
            k_w: v(self.k_w, model::K_W),
            tau_w: v(self.tau_w, model::TAU_W),
            g: model::G,
            drag: Vector2::new(drag, drag),
            drag_quadratic: Vector2::new(quad, quad),
            vertical_drag: v(self.vertical_drag, 0.0),
            thrust_lag_s: v(self.thrust_lag_s, 0.0),
            ground_effect_rotor_radius_m: v(self.ground_effect_rotor_radius_m, 0.0),
            rotor_height_m: DroneParams::default().rotor_height_m,
            limits: mpcgen_runtime::sim::drone::DroneLimits {
                max_tilt_cmd: model::TILT_MAX,
                max_yaw_rate_cmd: model::PSI_DOT_MAX,
                min_w_cmd: model::W_CMD_MIN,
                max_w_cmd: model::W_CMD_MAX,
            },
        }
    }
}

impl BoatPlantSpec {
    fn fields(&self) -> [(&'static str, Option<f64>, bool, f64); 3] {
        [
            ("k_b", self.k_b, true, model::K_B),
            ("tau_b", self.tau_b, true, model::TAU_B),
            ("drag", self.drag, false, model::D_B[0][0]),
        ]
    }

    /// The plant's boat parameters: `base` (deck geometry, limits) with the model's dynamics
    /// and this spec's values.
    pub fn params(&self, base: BoatParams) -> BoatParams {
        let drag = self.drag.unwrap_or(model::D_B[0][0]);
        let c = self.current_towards_deg.to_radians();
        BoatParams {
            k_psi: self.k_b.unwrap_or(model::K_B),
            tau_psi: self.tau_b.unwrap_or(model::TAU_B),
            drag: Vector2::new(drag, drag),
            current: Vector2::new(c.cos(), c.sin()) * self.current_speed,
            ..base
        }
    }
}

impl PlantSpec {
    /// Range checks: finite, positive gains, frequencies and time constants, non-negative
    /// damping and drag, a rotor radius below 1 m, a current of at most 3 m/s.
    pub fn check(&self) -> Result<(), PlantFieldError> {
        let bad = |path, message: String| Err(PlantFieldError { path, message });
        let fields = self
            .drone
            .fields()
            .map(|(k, v, p, _)| (["drone", k], v, p))
            .into_iter()
            .chain(self.boat.fields().map(|(k, v, p, _)| (["boat", k], v, p)));
        for (path, v, positive) in fields {
            let Some(v) = v else { continue };
            if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                let what = if positive { "> 0" } else { ">= 0" };
                return bad(path, format!("must be finite and {what}, got {v}"));
            }
        }
        if self.drone.ground_effect_rotor_radius_m.unwrap_or(0.0) > 1.0 {
            return bad(
                ["drone", "ground_effect_rotor_radius_m"],
                "must be at most 1 m (a quadcopter's rotor)".into(),
            );
        }
        let b = &self.boat;
        if !b.current_speed.is_finite() || !(0.0..=3.0).contains(&b.current_speed) {
            return bad(
                ["boat", "current_speed"],
                format!("must be in [0, 3] m/s, got {}", b.current_speed),
            );
        }
        if !b.current_towards_deg.is_finite() {
            return bad(["boat", "current_towards_deg"], "must be finite".into());
        }
        Ok(())
    }

    /// The same with every parameter set to its value (the model's where this spec has none),
    /// so that the plant a scenario flies is explicit (and can be scaled by a campaign).
    pub fn resolved(&self) -> Self {
        let mut d = self.drone.clone();
        let set = |x: &mut Option<f64>, m: f64| {
            x.get_or_insert(m);
        };
        set(&mut d.k_phi, model::K_PHI);
        set(&mut d.omega_phi, model::OMEGA_PHI);
        set(&mut d.xi_phi, model::XI_PHI);
        set(&mut d.k_theta, model::K_THETA);
        set(&mut d.omega_theta, model::OMEGA_THETA);
        set(&mut d.xi_theta, model::XI_THETA);
        set(&mut d.k_psi, model::K_PSI);
        set(&mut d.tau_psi, model::TAU_PSI);
        set(&mut d.k_w, model::K_W);
        set(&mut d.tau_w, model::TAU_W);
        set(&mut d.drag, model::D[0][0]);
        set(&mut d.drag_quadratic, 0.0);
        set(&mut d.vertical_drag, 0.0);
        set(&mut d.thrust_lag_s, 0.0);
        set(&mut d.ground_effect_rotor_radius_m, 0.0);
        let mut b = self.boat.clone();
        set(&mut b.k_b, model::K_B);
        set(&mut b.tau_b, model::TAU_B);
        set(&mut b.drag, model::D_B[0][0]);
        Self { drone: d, boat: b }
    }

    /// Every Table 1 parameter of the drone and the boat's dynamics drawn uniformly within
    /// `± spread` (relative) of the model's, the drags within `± drag_spread`; the effects the
    /// model leaves out keep this spec's values.
    pub fn drawn(&self, rng: &mut impl Rng, spread: f64, drag_spread: f64) -> Self {
        let mut draw = |m: f64, s: f64| m * (1.0 + rng.random_range(-s..=s));
        let d = &self.drone;
        let drone = DronePlantSpec {
            k_phi: Some(draw(model::K_PHI, spread)),
            omega_phi: Some(draw(model::OMEGA_PHI, spread)),
            xi_phi: Some(draw(model::XI_PHI, spread)),
            k_theta: Some(draw(model::K_THETA, spread)),
            omega_theta: Some(draw(model::OMEGA_THETA, spread)),
            xi_theta: Some(draw(model::XI_THETA, spread)),
            k_psi: Some(draw(model::K_PSI, spread)),
            tau_psi: Some(draw(model::TAU_PSI, spread)),
            k_w: Some(draw(model::K_W, spread)),
            tau_w: Some(draw(model::TAU_W, spread)),
            drag: Some(draw(model::D[0][0], drag_spread)),
            ..d.clone()
        };
        let boat = BoatPlantSpec {
            k_b: Some(draw(model::K_B, spread)),
            tau_b: Some(draw(model::TAU_B, spread)),
            drag: Some(draw(model::D_B[0][0], drag_spread)),
            ..self.boat.clone()
        };
        Self { drone, boat }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn defaults_are_the_compiled_model() {
        let p = PlantSpec::default();
        let d = p.drone.params();
        assert_eq!(d.k_w, model::K_W);
        assert_eq!(d.tau_w, model::TAU_W);
        assert_eq!(d.drag.x, model::D[0][0]);
        assert_eq!(d.thrust_lag_s, 0.0);
        assert_eq!(d.limits.min_w_cmd, model::W_CMD_MIN);
        let b = p.boat.params(BoatParams::default());
        assert_eq!(b.tau_psi, model::TAU_B);
        assert_eq!(b.current, Vector2::zeros());
        assert!(p.check().is_ok());
    }

    #[test]
    fn drawn_parameters_stay_within_their_spread() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for _ in 0..200 {
            let p = PlantSpec::default().drawn(&mut rng, 0.15, 0.3);
            assert!(p.check().is_ok());
            for (k, v, _, m) in p.drone.fields() {
                let Some(v) = v else { continue };
                let s = if k == "drag" { 0.3 } else { 0.15 };
                if m == 0.0 {
                    assert_eq!(v, 0.0, "{k}");
                } else {
                    assert!((v / m - 1.0).abs() <= s + 1e-12, "{k}: {v} vs {m}");
                }
            }
        }
    }

    #[test]
    fn out_of_range_fields_are_named() {
        let mut p = PlantSpec::default();
        p.drone.tau_w = Some(0.0);
        assert_eq!(p.check().unwrap_err().path, ["drone", "tau_w"]);
        let mut p = PlantSpec::default();
        p.boat.current_speed = 9.0;
        assert_eq!(p.check().unwrap_err().path, ["boat", "current_speed"]);
    }
}
