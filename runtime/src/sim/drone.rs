//! The full nonlinear 12-state quadcopter plant (Eq. 2–8 of the paper, Table 1's responses).
//!
//! State ([`idx`]): `x, y, z, vx, vy, w, φ, φ̇, θ, θ̇, ψ, ψ̇` (ENU position and velocity, roll,
//! pitch and yaw with their rates). Inputs ([`DroneCommand`]) are the autopilot's set-points
//! `φ_cmd, θ_cmd` (rad), `ψ̇_cmd` (rad/s) and `w_cmd` (m/s), clamped to Table 2's limits.
//!
//! ```text
//! ẋ, ẏ, ż = vx, vy, w
//! ẇ       = max((k_w w_cmd − w)/τ_w, −g)                                   (Eq. 2–3)
//! [v̇x, v̇y] = (g + ẇ)·[cosψ tanθ + sinψ tanφ / cosθ,
//!                      sinψ tanθ − cosψ tanφ / cosθ] − D ([vx, vy] − v_wind)   (Eq. 7–8a)
//! φ̈ = k_φ ω_φ² φ_cmd − 2 ξ_φ ω_φ φ̇ − ω_φ² φ                                (Eq. 4, 8b)
//! θ̈ = k_θ ω_θ² θ_cmd − 2 ξ_θ ω_θ θ̇ − ω_θ² θ                                (Eq. 5, 8b)
//! ψ̈ = (k_ψ ψ̇_cmd − ψ̇)/τ_ψ                                                  (Eq. 6, 8c)
//! ```
//!
//! The thrust is `T = (g + ẇ)/(cosφ cosθ)` (Eq. 3) along the body up axis, so its horizontal
//! part `R_ib [0, 0, T]` gives the bracket above. `ẇ` is bounded below by `−g`: rotors only
//! push, so the autopilot cannot pull the drone down faster than free fall.
//!
//! **Wind** acts through the linear drag on the *air-relative* horizontal velocity: the drag
//! `−D (v − v_wind)` equals the paper's `−D v + a_ext` with `a_ext = D v_wind`.
//!
//! **Model errors.** The controller's model is the equations above with the spec's numbers; a
//! scenario may give the plant other numbers and these effects the model does not have (all
//! off by default, so the default plant is exactly the model):
//! - quadratic drag `−D_q |v_rel| v_rel` on each horizontal axis of the air-relative velocity;
//! - a thrust lag: the vertical loop acts on `w_cmd` seen through a first-order lag of time
//!   constant `τ_T` (motor and ESC response), integrated exactly per step;
//! - ground effect near the deck (Cheeseman–Bennett): the thrust grows by the factor
//!   `1 / (1 − (R / 4z_r)²)` for a rotor radius `R` whose rotors are `z_r = Δh + H_r` above the
//!   deck (`Δh` of the landing gear, `H_r` the rotors' height above it; `z_r ≥ R/2`), which adds
//!   `(factor − 1)·(g + ẇ)` to the vertical acceleration;
//! - vertical gusts: a vertical air velocity `w_air` acts through the vertical drag `D_z` as
//!   `D_z·w_air`, the part the closed vertical-velocity loop has not yet rejected.
//!
//! Signs: with ψ = φ = 0 a positive pitch θ accelerates towards +x; with ψ = θ = 0 a positive
//! roll φ accelerates towards −y (right wing down in FLU); with ψ = π/2 a positive pitch
//! accelerates towards +y. The tilt is not clamped in the plant (the second-order responses may
//! overshoot the commanded 35° slightly, as the real attitude loop does); nor is the 22 m/s
//! speed limit, which is the controller's constraint.
//!
//! With the motors cut (after touchdown is imminent, Algorithm 1) the thrust is zero: `ẇ = −g`
//! and the horizontal acceleration is the drag alone.

use nalgebra::{SVector, Vector2, Vector3};

use super::clamp_finite;
use crate::estimation::error::{ConfigError, check_non_negative, check_positive};

/// Number of drone states.
pub const DRONE_STATE_DIM: usize = 12;

/// The drone's state vector, indexed by [`idx`].
pub type DroneState = SVector<f64, DRONE_STATE_DIM>;

/// Indices into [`DroneState`].
pub mod idx {
    /// East position x (m).
    pub const X: usize = 0;
    /// North position y (m).
    pub const Y: usize = 1;
    /// Height z above the mean sea level (m).
    pub const Z: usize = 2;
    /// East velocity vx (m/s).
    pub const VX: usize = 3;
    /// North velocity vy (m/s).
    pub const VY: usize = 4;
    /// Up velocity w (m/s).
    pub const W: usize = 5;
    /// Roll φ (rad).
    pub const PHI: usize = 6;
    /// Roll rate φ̇ (rad/s).
    pub const PHI_RATE: usize = 7;
    /// Pitch θ (rad).
    pub const THETA: usize = 8;
    /// Pitch rate θ̇ (rad/s).
    pub const THETA_RATE: usize = 9;
    /// Yaw ψ (rad, from east, counter-clockwise; not wrapped).
    pub const PSI: usize = 10;
    /// Yaw rate ψ̇ (rad/s).
    pub const PSI_RATE: usize = 11;
}

/// A drone at rest (hovering) at `(x, y, z)` with yaw `psi`.
pub fn hover_state(x: f64, y: f64, z: f64, psi: f64) -> DroneState {
    let mut s = DroneState::zeros();
    s[idx::X] = x;
    s[idx::Y] = y;
    s[idx::Z] = z;
    s[idx::PSI] = psi;
    s
}

/// Limits on the commands (Table 2 of the paper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneLimits {
    /// Largest |φ_cmd| and |θ_cmd| (rad); 35°.
    pub max_tilt_cmd: f64,
    /// Largest |ψ̇_cmd| (rad/s); 150°/s.
    pub max_yaw_rate_cmd: f64,
    /// Smallest w_cmd (m/s); −4 (descent).
    pub min_w_cmd: f64,
    /// Largest w_cmd (m/s); 5 (ascent).
    pub max_w_cmd: f64,
}

impl Default for DroneLimits {
    fn default() -> Self {
        Self {
            max_tilt_cmd: 35f64.to_radians(),
            max_yaw_rate_cmd: 150f64.to_radians(),
            min_w_cmd: -4.0,
            max_w_cmd: 5.0,
        }
    }
}

/// Parameters of the drone plant (Table 1 and `landing-problem.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneParams {
    /// Roll gain k_φ.
    pub k_phi: f64,
    /// Roll natural frequency ω_φ (rad/s).
    pub omega_phi: f64,
    /// Roll damping ξ_φ.
    pub xi_phi: f64,
    /// Pitch gain k_θ.
    pub k_theta: f64,
    /// Pitch natural frequency ω_θ (rad/s).
    pub omega_theta: f64,
    /// Pitch damping ξ_θ.
    pub xi_theta: f64,
    /// Yaw-rate gain k_ψ.
    pub k_psi: f64,
    /// Yaw-rate time constant τ_ψ (s).
    pub tau_psi: f64,
    /// Vertical-velocity gain k_w.
    pub k_w: f64,
    /// Vertical-velocity time constant τ_w (s).
    pub tau_w: f64,
    /// Gravitational acceleration g (m/s²).
    pub g: f64,
    /// Linear horizontal drag D = diag(d_x, d_y) (1/s), on the air-relative velocity.
    pub drag: Vector2<f64>,
    /// Quadratic horizontal drag D_q per axis (1/m): `−D_q |v_rel| v_rel`; 0 in the model.
    pub drag_quadratic: Vector2<f64>,
    /// Vertical drag D_z (1/s) through which a vertical gust acts; 0 in the model.
    pub vertical_drag: f64,
    /// Thrust lag τ_T (s): the vertical command reaches the thrust through a first-order lag;
    /// 0 (none) in the model.
    pub thrust_lag_s: f64,
    /// Rotor radius R (m) of the ground-effect term near the deck; 0 (none) in the model.
    pub ground_effect_rotor_radius_m: f64,
    /// Height H_r of the rotors above the bottom of the landing gear (m), which is what `Δh`
    /// measures; 0.25 m (a Matrice 100's gear).
    pub rotor_height_m: f64,
    /// Command limits.
    pub limits: DroneLimits,
}

impl Default for DroneParams {
    fn default() -> Self {
        Self {
            k_phi: 0.95,
            omega_phi: 9.0,
            xi_phi: 0.72,
            k_theta: 1.02,
            omega_theta: 11.0,
            xi_theta: 0.7,
            k_psi: 1.0,
            tau_psi: 0.1,
            k_w: 1.0,
            tau_w: 0.4,
            g: 9.81,
            drag: Vector2::new(0.1, 0.1),
            drag_quadratic: Vector2::zeros(),
            vertical_drag: 0.0,
            thrust_lag_s: 0.0,
            ground_effect_rotor_radius_m: 0.0,
            rotor_height_m: 0.25,
            limits: DroneLimits::default(),
        }
    }
}

impl DroneParams {
    /// Checks that every parameter is finite, the gains, frequencies, time constants and g
    /// positive, damping and drag non-negative, and the limits ordered.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("k_phi", self.k_phi)?;
        check_positive("omega_phi", self.omega_phi)?;
        check_non_negative("xi_phi", self.xi_phi)?;
        check_positive("k_theta", self.k_theta)?;
        check_positive("omega_theta", self.omega_theta)?;
        check_non_negative("xi_theta", self.xi_theta)?;
        check_positive("k_psi", self.k_psi)?;
        check_positive("tau_psi", self.tau_psi)?;
        check_positive("k_w", self.k_w)?;
        check_positive("tau_w", self.tau_w)?;
        check_positive("g", self.g)?;
        check_non_negative("drag.x", self.drag.x)?;
        check_non_negative("drag.y", self.drag.y)?;
        check_non_negative("drag_quadratic.x", self.drag_quadratic.x)?;
        check_non_negative("drag_quadratic.y", self.drag_quadratic.y)?;
        check_non_negative("vertical_drag", self.vertical_drag)?;
        check_non_negative("thrust_lag_s", self.thrust_lag_s)?;
        check_non_negative(
            "ground_effect_rotor_radius_m",
            self.ground_effect_rotor_radius_m,
        )?;
        check_non_negative("rotor_height_m", self.rotor_height_m)?;
        if self.ground_effect_rotor_radius_m > 1.0 {
            return Err(ConfigError::Inconsistent {
                field: "ground_effect_rotor_radius_m",
                reason: "a rotor radius above 1 m is not a quadcopter's",
            });
        }
        let l = &self.limits;
        check_positive("max_tilt_cmd", l.max_tilt_cmd)?;
        if l.max_tilt_cmd >= 1.2 {
            return Err(ConfigError::Inconsistent {
                field: "max_tilt_cmd",
                reason: "must stay well below 90° (tan φ, tan θ)",
            });
        }
        check_positive("max_yaw_rate_cmd", l.max_yaw_rate_cmd)?;
        if !(l.min_w_cmd.is_finite() && l.max_w_cmd.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "w_cmd limits",
            });
        }
        if l.min_w_cmd >= l.max_w_cmd {
            return Err(ConfigError::Inconsistent {
                field: "min_w_cmd",
                reason: "must be below max_w_cmd",
            });
        }
        Ok(())
    }
}

/// The autopilot set-points sent to the drone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DroneCommand {
    /// Roll command φ_cmd (rad).
    pub phi: f64,
    /// Pitch command θ_cmd (rad).
    pub theta: f64,
    /// Yaw-rate command ψ̇_cmd (rad/s).
    pub psi_rate: f64,
    /// Vertical-velocity command w_cmd (m/s, up).
    pub w: f64,
}

impl DroneCommand {
    /// Hover: level, no yaw rate, no climb.
    pub const HOVER: Self = Self {
        phi: 0.0,
        theta: 0.0,
        psi_rate: 0.0,
        w: 0.0,
    };

    /// The command clamped to `limits`; a NaN component becomes its hover value (0).
    pub fn clamped(&self, limits: &DroneLimits) -> Self {
        let t = limits.max_tilt_cmd;
        let r = limits.max_yaw_rate_cmd;
        Self {
            phi: clamp_finite(self.phi, -t, t, 0.0),
            theta: clamp_finite(self.theta, -t, t, 0.0),
            psi_rate: clamp_finite(self.psi_rate, -r, r, 0.0),
            w: clamp_finite(self.w, limits.min_w_cmd, limits.max_w_cmd, 0.0),
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.phi.is_finite()
            && self.theta.is_finite()
            && self.psi_rate.is_finite()
            && self.w.is_finite()
    }
}

/// The drone plant: parameters and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drone {
    /// Parameters.
    pub params: DroneParams,
    /// Current true state.
    pub state: DroneState,
    /// The vertical command as the thrust sees it, through the thrust lag (m/s).
    pub lagged_w_cmd: f64,
}

/// What the drone flies through at a step: the air and the deck below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surroundings {
    /// Air velocity (m/s, ENU horizontal).
    pub wind: Vector2<f64>,
    /// Vertical air velocity (m/s, up).
    pub vertical_wind: f64,
    /// Height of the deck below the drone (m above the mean sea level); −∞ where there is
    /// none (no ground effect).
    pub deck_height: f64,
}

impl Surroundings {
    /// Horizontal wind only, far from any deck.
    pub fn wind(wind: Vector2<f64>) -> Self {
        Self {
            wind,
            vertical_wind: 0.0,
            deck_height: f64::NEG_INFINITY,
        }
    }
}

impl Drone {
    /// A drone with validated parameters in the given state.
    pub fn new(params: DroneParams, state: DroneState) -> Result<Self, ConfigError> {
        params.validate()?;
        if !state.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "drone state",
            });
        }
        Ok(Self {
            params,
            state,
            lagged_w_cmd: state[idx::W] / params.k_w,
        })
    }

    /// Vertical acceleration ẇ of the closed vertical-velocity loop (Eq. 2), bounded below by
    /// −g; `cmd` must already be clamped.
    #[inline]
    pub fn vertical_accel(p: &DroneParams, s: &DroneState, cmd: &DroneCommand) -> f64 {
        ((p.k_w * cmd.w - s[idx::W]) / p.tau_w).max(-p.g)
    }

    /// The extra vertical acceleration of the ground effect with the landing gear `dh` above
    /// the deck, for a loop acceleration `w_dot`: `(1/(1 − (R/4z_r)²) − 1)·(g + ẇ)` with the
    /// rotors at `z_r = max(dh + H_r, R/2)`.
    #[inline]
    pub fn ground_effect_accel(p: &DroneParams, dh: f64, w_dot: f64) -> f64 {
        let r = p.ground_effect_rotor_radius_m;
        if r <= 0.0 || !dh.is_finite() {
            return 0.0;
        }
        let z_r = (dh + p.rotor_height_m).max(0.5 * r);
        let q = (r / (4.0 * z_r)).powi(2);
        (1.0 / (1.0 - q) - 1.0) * (p.g + w_dot)
    }

    /// The state derivative for an already clamped command, the surroundings `env` (air and
    /// deck) and motors on or cut.
    #[inline]
    pub fn derivative(
        p: &DroneParams,
        s: &DroneState,
        cmd: &DroneCommand,
        env: &Surroundings,
        motors_on: bool,
    ) -> DroneState {
        let (phi, theta, psi) = (s[idx::PHI], s[idx::THETA], s[idx::PSI]);
        let (sin_psi, cos_psi) = psi.sin_cos();
        let (rx, ry) = (s[idx::VX] - env.wind.x, s[idx::VY] - env.wind.y);
        let drag_x = -p.drag.x * rx - p.drag_quadratic.x * rx.abs() * rx;
        let drag_y = -p.drag.y * ry - p.drag_quadratic.y * ry.abs() * ry;
        let (ax, ay, w_dot) = if motors_on {
            let w_loop = Self::vertical_accel(p, s, cmd);
            let dh = s[idx::Z] - env.deck_height;
            let w_dot = (w_loop
                + Self::ground_effect_accel(p, dh, w_loop)
                + p.vertical_drag * env.vertical_wind)
                .max(-p.g);
            let tan_theta = theta.tan();
            let tan_phi_over_cos_theta = phi.tan() / theta.cos();
            let f = p.g + w_dot;
            (
                f * (cos_psi * tan_theta + sin_psi * tan_phi_over_cos_theta) + drag_x,
                f * (sin_psi * tan_theta - cos_psi * tan_phi_over_cos_theta) + drag_y,
                w_dot,
            )
        } else {
            (drag_x, drag_y, -p.g)
        };
        let mut d = DroneState::zeros();
        d[idx::X] = s[idx::VX];
        d[idx::Y] = s[idx::VY];
        d[idx::Z] = s[idx::W];
        d[idx::VX] = ax;
        d[idx::VY] = ay;
        d[idx::W] = w_dot;
        let wp2 = p.omega_phi * p.omega_phi;
        let wt2 = p.omega_theta * p.omega_theta;
        d[idx::PHI] = s[idx::PHI_RATE];
        d[idx::PHI_RATE] =
            p.k_phi * wp2 * cmd.phi - 2.0 * p.xi_phi * p.omega_phi * s[idx::PHI_RATE] - wp2 * phi;
        d[idx::THETA] = s[idx::THETA_RATE];
        d[idx::THETA_RATE] = p.k_theta * wt2 * cmd.theta
            - 2.0 * p.xi_theta * p.omega_theta * s[idx::THETA_RATE]
            - wt2 * theta;
        d[idx::PSI] = s[idx::PSI_RATE];
        d[idx::PSI_RATE] = (p.k_psi * cmd.psi_rate - s[idx::PSI_RATE]) / p.tau_psi;
        d
    }

    /// Advances the state by one RK4 step of `h` seconds with `cmd` (clamped here) and the
    /// air velocity `wind` held, far from any deck; returns the clamped command that was
    /// applied.
    pub fn step(
        &mut self,
        cmd: &DroneCommand,
        wind: &Vector2<f64>,
        motors_on: bool,
        h: f64,
    ) -> DroneCommand {
        self.step_in(cmd, &Surroundings::wind(*wind), motors_on, h)
    }

    /// Advances the state by one RK4 step of `h` seconds with `cmd` (clamped here) and the
    /// surroundings held; returns the clamped command that was applied. The thrust lag's
    /// state advances exactly for the held command.
    pub fn step_in(
        &mut self,
        cmd: &DroneCommand,
        env: &Surroundings,
        motors_on: bool,
        h: f64,
    ) -> DroneCommand {
        let c = cmd.clamped(&self.params.limits);
        let p = self.params;
        let seen = if p.thrust_lag_s > 0.0 {
            let a = (-h / p.thrust_lag_s).exp();
            let start = self.lagged_w_cmd;
            self.lagged_w_cmd = c.w + (start - c.w) * a;
            // the mean of the lagged command over the step, for the held RK4 input
            let mean = c.w + (start - c.w) * p.thrust_lag_s / h * (1.0 - a);
            DroneCommand { w: mean, ..c }
        } else {
            self.lagged_w_cmd = c.w;
            c
        };
        self.state = super::rk4(&self.state, h, |s| {
            Self::derivative(&p, s, &seen, env, motors_on)
        });
        c
    }

    /// Position (m, ENU).
    pub fn position(&self) -> Vector3<f64> {
        self.state.fixed_rows::<3>(idx::X).into()
    }

    /// Velocity (m/s, ENU).
    pub fn velocity(&self) -> Vector3<f64> {
        self.state.fixed_rows::<3>(idx::VX).into()
    }

    /// Roll, pitch, yaw (rad).
    pub fn attitude(&self) -> Vector3<f64> {
        Vector3::new(
            self.state[idx::PHI],
            self.state[idx::THETA],
            self.state[idx::PSI],
        )
    }

    /// Roll, pitch and yaw rates (rad/s).
    pub fn rates(&self) -> Vector3<f64> {
        Vector3::new(
            self.state[idx::PHI_RATE],
            self.state[idx::THETA_RATE],
            self.state[idx::PSI_RATE],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 0.005; // 200 Hz

    fn run(drone: &mut Drone, cmd: DroneCommand, wind: Vector2<f64>, seconds: f64) {
        let n = (seconds / H).round() as usize;
        for _ in 0..n {
            drone.step(&cmd, &wind, true, H);
        }
    }

    fn hovering() -> Drone {
        Drone::new(DroneParams::default(), hover_state(1.0, -2.0, 10.0, 0.3)).unwrap()
    }

    /// Unit-step response of `k ω² / (s² + 2ξω s + ω²)`, ξ < 1.
    fn second_order_step(k: f64, om: f64, xi: f64, t: f64) -> f64 {
        let wd = om * (1.0 - xi * xi).sqrt();
        k * (1.0 - (-xi * om * t).exp() * ((wd * t).cos() + xi * om / wd * (wd * t).sin()))
    }

    #[test]
    fn hovers_without_drift_with_zero_commands() {
        let mut d = hovering();
        let s0 = d.state;
        run(&mut d, DroneCommand::HOVER, Vector2::zeros(), 600.0);
        assert_eq!(d.state, s0, "the hover is an exact equilibrium");
    }

    #[test]
    fn positive_pitch_accelerates_towards_plus_x() {
        let mut d = Drone::new(DroneParams::default(), hover_state(0.0, 0.0, 10.0, 0.0)).unwrap();
        let cmd = DroneCommand {
            theta: 0.1,
            ..DroneCommand::HOVER
        };
        run(&mut d, cmd, Vector2::zeros(), 2.0);
        assert!(d.state[idx::VX] > 1.0, "vx {}", d.state[idx::VX]);
        assert!(d.state[idx::X] > 0.5);
        assert!(d.state[idx::VY].abs() < 1e-12 && d.state[idx::Y].abs() < 1e-12);
        assert!(
            d.state[idx::W].abs() < 1e-12,
            "no height change at constant w"
        );
    }

    #[test]
    fn positive_roll_accelerates_towards_minus_y_and_yaw_rotates_the_frame() {
        let mut d = Drone::new(DroneParams::default(), hover_state(0.0, 0.0, 10.0, 0.0)).unwrap();
        let roll = DroneCommand {
            phi: 0.1,
            ..DroneCommand::HOVER
        };
        run(&mut d, roll, Vector2::zeros(), 2.0);
        assert!(d.state[idx::VY] < -1.0 && d.state[idx::VX].abs() < 1e-9);

        // facing north (ψ = π/2): pitch forward goes north, roll right goes east
        let north = std::f64::consts::FRAC_PI_2;
        let mut d = Drone::new(DroneParams::default(), hover_state(0.0, 0.0, 10.0, north)).unwrap();
        let pitch = DroneCommand {
            theta: 0.1,
            ..DroneCommand::HOVER
        };
        run(&mut d, pitch, Vector2::zeros(), 2.0);
        assert!(d.state[idx::VY] > 1.0 && d.state[idx::VX].abs() < 1e-9);
        let mut d = Drone::new(DroneParams::default(), hover_state(0.0, 0.0, 10.0, north)).unwrap();
        run(&mut d, roll, Vector2::zeros(), 2.0);
        assert!(d.state[idx::VX] > 1.0 && d.state[idx::VY].abs() < 1e-9);
    }

    #[test]
    fn constant_pitch_reaches_the_drag_limited_speed() {
        let p = DroneParams::default();
        let mut d = Drone::new(p, hover_state(0.0, 0.0, 10.0, 0.0)).unwrap();
        let cmd = DroneCommand {
            theta: 0.05,
            ..DroneCommand::HOVER
        };
        run(&mut d, cmd, Vector2::zeros(), 150.0);
        let expected = p.g * (p.k_theta * 0.05).tan() / p.drag.x;
        assert!(
            (d.state[idx::VX] - expected).abs() < 1e-4 * expected,
            "vx {} expected {expected}",
            d.state[idx::VX]
        );
    }

    #[test]
    fn roll_and_pitch_steps_match_the_second_order_responses() {
        let p = DroneParams::default();
        for (axis, k, om, xi) in [
            (idx::PHI, p.k_phi, p.omega_phi, p.xi_phi),
            (idx::THETA, p.k_theta, p.omega_theta, p.xi_theta),
        ] {
            let step = 0.2;
            let cmd = if axis == idx::PHI {
                DroneCommand {
                    phi: step,
                    ..DroneCommand::HOVER
                }
            } else {
                DroneCommand {
                    theta: step,
                    ..DroneCommand::HOVER
                }
            };
            let mut d = hovering();
            let (mut peak, mut t_peak, mut t_settle) = (0.0f64, 0.0, 0.0);
            let final_value = k * step;
            let mut max_err = 0.0f64;
            for n in 1..=600 {
                d.step(&cmd, &Vector2::zeros(), true, H);
                let t = n as f64 * H;
                let y = d.state[axis];
                max_err = max_err.max((y - step * second_order_step(k, om, xi, t)).abs());
                if y > peak {
                    peak = y;
                    t_peak = t;
                }
                if (y - final_value).abs() > 0.02 * final_value {
                    t_settle = t;
                }
            }
            let wd = om * (1.0 - xi * xi).sqrt();
            let overshoot = peak / final_value - 1.0;
            let expected_overshoot = (-std::f64::consts::PI * xi / (1.0 - xi * xi).sqrt()).exp();
            assert!(max_err < 1e-5 * step, "axis {axis}: RK4 error {max_err}");
            assert!((d.state[axis] - final_value).abs() < 1e-6, "final value");
            assert!(
                (overshoot - expected_overshoot).abs() < 1e-3,
                "axis {axis}: overshoot {overshoot} expected {expected_overshoot}"
            );
            assert!(
                (t_peak - std::f64::consts::PI / wd).abs() <= H,
                "axis {axis}: peak time {t_peak}"
            );
            // 2 % settling time of the exact response, found on a fine grid
            let mut t_settle_exact = 0.0;
            for n in 1..=300_000 {
                let t = n as f64 * 1e-5;
                let y = step * second_order_step(k, om, xi, t);
                if (y - final_value).abs() > 0.02 * final_value {
                    t_settle_exact = t;
                }
            }
            println!(
                "axis {axis}: overshoot {overshoot:.4}, peak {t_peak:.3} s, 2 % settling {t_settle:.3} s (exact {t_settle_exact:.4} s)"
            );
            assert!(
                (t_settle - t_settle_exact).abs() <= H,
                "axis {axis}: settling {t_settle}, exact {t_settle_exact}"
            );
        }
    }

    #[test]
    fn yaw_rate_and_vertical_velocity_are_first_order() {
        let p = DroneParams::default();
        let mut d = hovering();
        let cmd = DroneCommand {
            psi_rate: 0.5,
            w: 2.0,
            ..DroneCommand::HOVER
        };
        // one time constant of each loop: 63.2 % of the commanded value
        let mut t = 0.0;
        let mut checked_psi = false;
        for n in 1..=200 {
            d.step(&cmd, &Vector2::zeros(), true, H);
            t = n as f64 * H;
            if (t - p.tau_psi).abs() < 1e-9 {
                let expected = 0.5 * (1.0 - (-1.0f64).exp());
                assert!((d.state[idx::PSI_RATE] - expected).abs() < 1e-6);
                checked_psi = true;
            }
            if (t - p.tau_w).abs() < 1e-9 {
                let expected = 2.0 * (1.0 - (-1.0f64).exp());
                assert!((d.state[idx::W] - expected).abs() < 1e-8);
            }
        }
        assert!(checked_psi);
        assert!((t - 1.0).abs() < 1e-9);
        // height gained: ∫ 2 (1 − e^{−t/τ}) dt = 2 (t − τ (1 − e^{−t/τ}))
        let dz = 2.0 * (1.0 - p.tau_w * (1.0 - (-1.0 / p.tau_w).exp()));
        assert!((d.state[idx::Z] - 10.0 - dz).abs() < 1e-8);
    }

    #[test]
    fn commands_are_clamped_to_table_2() {
        let l = DroneLimits::default();
        let c = DroneCommand {
            phi: 1.0,
            theta: -1.0,
            psi_rate: 10.0,
            w: -10.0,
        }
        .clamped(&l);
        assert!((c.phi - 35f64.to_radians()).abs() < 1e-12);
        assert!((c.theta + 35f64.to_radians()).abs() < 1e-12);
        assert!((c.psi_rate - 150f64.to_radians()).abs() < 1e-12);
        assert_eq!(c.w, -4.0);
        let up = DroneCommand {
            w: 9.0,
            ..DroneCommand::HOVER
        }
        .clamped(&l);
        assert_eq!(up.w, 5.0);
        let nan = DroneCommand {
            phi: f64::NAN,
            theta: f64::NAN,
            psi_rate: f64::NAN,
            w: f64::NAN,
        };
        assert!(!nan.is_finite());
        assert_eq!(nan.clamped(&l), DroneCommand::HOVER);
        // the plant applies the clamped command
        let mut d = hovering();
        let applied = d.step(&nan, &Vector2::zeros(), true, H);
        assert_eq!(applied, DroneCommand::HOVER);
        assert!(d.state.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn level_drone_drifts_with_the_wind_through_drag() {
        let p = DroneParams::default();
        let mut d = hovering();
        let wind = Vector2::new(5.0, -3.0);
        run(&mut d, DroneCommand::HOVER, wind, 1.0);
        // v(t) = v_w (1 − e^{−D t}) for a level drone
        let f = 1.0 - (-p.drag.x).exp();
        assert!((d.state[idx::VX] - 5.0 * f).abs() < 1e-9);
        assert!((d.state[idx::VY] + 3.0 * f).abs() < 1e-9);
        run(&mut d, DroneCommand::HOVER, wind, 150.0);
        assert!((d.state[idx::VX] - 5.0).abs() < 1e-5);
        assert!((d.state[idx::VY] + 3.0).abs() < 1e-5);
    }

    #[test]
    fn tilt_against_the_wind_holds_position() {
        // D v_w = g tan(k_θ θ_cmd): a headwind from +x is cancelled by a negative pitch
        let p = DroneParams::default();
        let wind = Vector2::new(4.0, 0.0);
        let theta_cmd = -(p.drag.x * wind.x / p.g).atan() / p.k_theta;
        let mut d = Drone::new(p, hover_state(0.0, 0.0, 10.0, 0.0)).unwrap();
        let cmd = DroneCommand {
            theta: theta_cmd,
            ..DroneCommand::HOVER
        };
        run(&mut d, cmd, wind, 150.0);
        assert!(d.state[idx::VX].abs() < 1e-6, "vx {}", d.state[idx::VX]);
    }

    #[test]
    fn cut_motors_fall_freely() {
        let mut d = hovering();
        for _ in 0..100 {
            d.step(&DroneCommand::HOVER, &Vector2::zeros(), false, H);
        }
        let t: f64 = 0.5;
        assert!((d.state[idx::W] + 9.81 * t).abs() < 1e-9);
        assert!((d.state[idx::Z] - (10.0 - 0.5 * 9.81 * t * t)).abs() < 1e-9);
    }

    #[test]
    fn descent_command_never_exceeds_free_fall() {
        let p = DroneParams::default();
        let mut s = hover_state(0.0, 0.0, 10.0, 0.0);
        s[idx::W] = 5.0;
        let cmd = DroneCommand {
            w: -4.0,
            ..DroneCommand::HOVER
        };
        assert_eq!(Drone::vertical_accel(&p, &s, &cmd), -p.g);
    }

    #[test]
    fn quadratic_drag_lowers_the_drag_limited_speed_to_its_root() {
        // g tan(k θ) = D v + D_q v²: the speed is the positive root
        let p = DroneParams {
            drag_quadratic: Vector2::new(0.02, 0.02),
            ..DroneParams::default()
        };
        let mut d = Drone::new(p, hover_state(0.0, 0.0, 10.0, 0.0)).unwrap();
        let cmd = DroneCommand {
            theta: 0.05,
            ..DroneCommand::HOVER
        };
        run(&mut d, cmd, Vector2::zeros(), 150.0);
        let a = p.g * (p.k_theta * 0.05).tan();
        let (dl, dq) = (p.drag.x, p.drag_quadratic.x);
        let expected = (-dl + (dl * dl + 4.0 * dq * a).sqrt()) / (2.0 * dq);
        let v = d.state[idx::VX];
        assert!(
            (v - expected).abs() < 1e-4 * expected,
            "vx {v} expected {expected}"
        );
        assert!(expected < a / dl, "slower than with linear drag alone");
    }

    #[test]
    fn thrust_lag_delays_the_vertical_response_by_its_time_constant() {
        // w(t) for a step of w_cmd through two first-order lags (τ_T, then τ_w)
        let p = DroneParams {
            thrust_lag_s: 0.1,
            ..DroneParams::default()
        };
        let mut d = Drone::new(p, hover_state(0.0, 0.0, 10.0, 0.0)).unwrap();
        let cmd = DroneCommand {
            w: 1.0,
            ..DroneCommand::HOVER
        };
        let (a, b) = (p.thrust_lag_s, p.tau_w);
        let mut worst = 0.0f64;
        for n in 1..=400 {
            d.step(&cmd, &Vector2::zeros(), true, H);
            let t = n as f64 * H;
            let exact = p.k_w * (1.0 - (a * (-t / a).exp() - b * (-t / b).exp()) / (a - b));
            worst = worst.max((d.state[idx::W] - exact).abs());
        }
        assert!(worst < 2e-3, "two-lag response error {worst}");
    }

    #[test]
    fn ground_effect_pushes_up_near_the_deck_only() {
        let p = DroneParams {
            ground_effect_rotor_radius_m: 0.17,
            ..DroneParams::default()
        };
        let s = hover_state(0.0, 0.0, 1.1, 0.0);
        let at = |deck: f64| {
            let env = Surroundings {
                deck_height: deck,
                ..Surroundings::wind(Vector2::zeros())
            };
            Drone::derivative(&p, &s, &DroneCommand::HOVER, &env, true)[idx::W]
        };
        // 0.1 m above the deck: rotors at 0.35 m, (R/4z)² = 0.0147, +1.5 % of g
        let q: f64 = (0.17 / (4.0 * 0.35f64)).powi(2);
        assert!((at(1.0) - (1.0 / (1.0 - q) - 1.0) * p.g).abs() < 1e-12);
        assert!(at(1.0) > 0.1);
        assert!(at(-5.0) < 1e-3 && at(-5.0) > 0.0, "fades with height");
        assert_eq!(at(f64::NEG_INFINITY), 0.0, "none without a deck below");
    }

    #[test]
    fn vertical_gusts_act_through_the_vertical_drag() {
        let p = DroneParams {
            vertical_drag: 0.3,
            ..DroneParams::default()
        };
        let s = hover_state(0.0, 0.0, 10.0, 0.0);
        let env = Surroundings {
            vertical_wind: 2.0,
            ..Surroundings::wind(Vector2::zeros())
        };
        let w_dot = Drone::derivative(&p, &s, &DroneCommand::HOVER, &env, true)[idx::W];
        assert!((w_dot - 0.6).abs() < 1e-12);
        // the model (no vertical drag) does not feel it
        let w0 = Drone::derivative(
            &DroneParams::default(),
            &s,
            &DroneCommand::HOVER,
            &env,
            true,
        );
        assert_eq!(w0[idx::W], 0.0);
    }

    #[test]
    fn rejects_bad_parameters() {
        let p = DroneParams {
            tau_w: 0.0,
            ..DroneParams::default()
        };
        assert!(p.validate().is_err());
        let mut p = DroneParams::default();
        p.limits.min_w_cmd = 6.0;
        assert!(p.validate().is_err());
        let mut s = hover_state(0.0, 0.0, 1.0, 0.0);
        s[3] = f64::NAN;
        assert!(Drone::new(DroneParams::default(), s).is_err());
    }
}
