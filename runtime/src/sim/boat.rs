//! The boat of Eq. 9 and the motion of its deck.
//!
//! State ([`idx`]): `x_b, y_b, vx_b, vy_b, ψ_b, ψ̇_b`; the position is that of the centre of
//! the landing platform. Inputs ([`BoatCommand`]): forward thrust acceleration `T_b` (m/s²) and
//! yaw-rate command `ψ̇_cmd,b` (rad/s), clamped to their limits.
//!
//! ```text
//! [ẋ_b, ẏ_b]   = [vx_b, vy_b]
//! [v̇x_b, v̇y_b] = T_b [cosψ_b, sinψ_b] − D_b ([vx_b, vy_b] − v_current)
//! ψ̇_b          = ψ̇_b
//! ψ̈_b          = (k ψ̇_cmd,b − ψ̇_b)/τ
//! ```
//!
//! The drag acts on the velocity relative to the water; a current `v_current` (zero by default)
//! is the paper's `a_ext = D_b v_current`. At constant thrust the speed tends to `T_b / D_b`.
//!
//! The deck ([`DeckMotion`]) heaves by a [`Waves`] signal around `deck_height` and may roll
//! and pitch (about the boat's forward and left axes, the same FLU convention as the drone);
//! the platform height at a point `(f, l)` of the boat frame is
//! `z_deck + heave − f sinθ_d + l cosθ_d sinφ_d` (third row of R_ib, Eq. 1).

use nalgebra::{SVector, Vector2};

use super::clamp_finite;
use super::waves::Waves;
use crate::estimation::error::{ConfigError, check_non_negative, check_positive};

/// Number of boat states.
pub const BOAT_STATE_DIM: usize = 6;

/// The boat's state vector, indexed by [`idx`].
pub type BoatState = SVector<f64, BOAT_STATE_DIM>;

/// Indices into [`BoatState`].
pub mod idx {
    /// East position of the platform centre (m).
    pub const X: usize = 0;
    /// North position of the platform centre (m).
    pub const Y: usize = 1;
    /// East velocity (m/s).
    pub const VX: usize = 2;
    /// North velocity (m/s).
    pub const VY: usize = 3;
    /// Heading ψ_b (rad, from east, counter-clockwise; not wrapped).
    pub const PSI: usize = 4;
    /// Yaw rate ψ̇_b (rad/s).
    pub const PSI_RATE: usize = 5;
}

/// A boat at `(x, y)` heading `psi` with forward speed `speed` (m/s) and no yaw rate.
pub fn cruising_state(x: f64, y: f64, psi: f64, speed: f64) -> BoatState {
    BoatState::from([x, y, speed * psi.cos(), speed * psi.sin(), psi, 0.0])
}

/// Limits on the boat's commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatLimits {
    /// Smallest thrust acceleration (m/s²); −2 (reverse/braking).
    pub min_thrust: f64,
    /// Largest thrust acceleration (m/s²); 2.5.
    pub max_thrust: f64,
    /// Largest |ψ̇_cmd,b| (rad/s); 0.3.
    pub max_yaw_rate_cmd: f64,
}

impl Default for BoatLimits {
    fn default() -> Self {
        Self {
            min_thrust: -2.0,
            max_thrust: 2.5,
            max_yaw_rate_cmd: 0.3,
        }
    }
}

/// Parameters of the boat plant and its deck geometry (`landing-problem.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatParams {
    /// Yaw-rate gain k.
    pub k_psi: f64,
    /// Yaw-rate time constant τ (s).
    pub tau_psi: f64,
    /// Linear drag D_b = diag(d_x, d_y) (1/s), on the water-relative velocity.
    pub drag: Vector2<f64>,
    /// Water current (m/s, ENU).
    pub current: Vector2<f64>,
    /// Command limits.
    pub limits: BoatLimits,
    /// Mean height of the landing platform above the mean sea level (m).
    pub deck_height: f64,
    /// Half side of the square landing platform (m); 1.0 for the 2 × 2 m platform.
    pub platform_half_size: f64,
    /// Half side of the square stern deck around it (m); 2.0 for the 4 × 4 m deck.
    pub deck_half_size: f64,
}

impl Default for BoatParams {
    fn default() -> Self {
        Self {
            k_psi: 1.0,
            tau_psi: 1.5,
            drag: Vector2::new(0.1, 0.1),
            current: Vector2::zeros(),
            limits: BoatLimits::default(),
            deck_height: 1.0,
            platform_half_size: 1.0,
            deck_half_size: 2.0,
        }
    }
}

impl BoatParams {
    /// Checks that every parameter is finite and in range, and the limits ordered.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("k_psi", self.k_psi)?;
        check_positive("tau_psi", self.tau_psi)?;
        check_non_negative("drag.x", self.drag.x)?;
        check_non_negative("drag.y", self.drag.y)?;
        if !self.current.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite { field: "current" });
        }
        let l = &self.limits;
        if !(l.min_thrust.is_finite() && l.max_thrust.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "thrust limits",
            });
        }
        if l.min_thrust >= l.max_thrust {
            return Err(ConfigError::Inconsistent {
                field: "min_thrust",
                reason: "must be below max_thrust",
            });
        }
        check_positive("max_yaw_rate_cmd", l.max_yaw_rate_cmd)?;
        if !self.deck_height.is_finite() {
            return Err(ConfigError::NonFinite {
                field: "deck_height",
            });
        }
        check_positive("platform_half_size", self.platform_half_size)?;
        check_positive("deck_half_size", self.deck_half_size)?;
        if self.deck_half_size < self.platform_half_size {
            return Err(ConfigError::Inconsistent {
                field: "deck_half_size",
                reason: "the deck must contain the platform",
            });
        }
        Ok(())
    }
}

/// The boat's commands.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoatCommand {
    /// Forward thrust acceleration T_b (m/s²).
    pub thrust: f64,
    /// Yaw-rate command ψ̇_cmd,b (rad/s).
    pub yaw_rate: f64,
}

impl BoatCommand {
    /// The command clamped to `limits`; a NaN component becomes 0 (coast straight).
    pub fn clamped(&self, limits: &BoatLimits) -> Self {
        Self {
            thrust: clamp_finite(self.thrust, limits.min_thrust, limits.max_thrust, 0.0),
            yaw_rate: clamp_finite(
                self.yaw_rate,
                -limits.max_yaw_rate_cmd,
                limits.max_yaw_rate_cmd,
                0.0,
            ),
        }
    }

    /// Whether both components are finite.
    pub fn is_finite(&self) -> bool {
        self.thrust.is_finite() && self.yaw_rate.is_finite()
    }
}

/// The boat plant: parameters and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boat {
    /// Parameters.
    pub params: BoatParams,
    /// Current true state.
    pub state: BoatState,
}

impl Boat {
    /// A boat with validated parameters in the given state.
    pub fn new(params: BoatParams, state: BoatState) -> Result<Self, ConfigError> {
        params.validate()?;
        if !state.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "boat state",
            });
        }
        Ok(Self { params, state })
    }

    /// The state derivative for an already clamped command.
    #[inline]
    pub fn derivative(p: &BoatParams, s: &BoatState, cmd: &BoatCommand) -> BoatState {
        let (sin, cos) = s[idx::PSI].sin_cos();
        BoatState::from([
            s[idx::VX],
            s[idx::VY],
            cmd.thrust * cos - p.drag.x * (s[idx::VX] - p.current.x),
            cmd.thrust * sin - p.drag.y * (s[idx::VY] - p.current.y),
            s[idx::PSI_RATE],
            (p.k_psi * cmd.yaw_rate - s[idx::PSI_RATE]) / p.tau_psi,
        ])
    }

    /// Horizontal acceleration (m/s², ENU) in state `s` under the clamped command `cmd`.
    pub fn acceleration(p: &BoatParams, s: &BoatState, cmd: &BoatCommand) -> Vector2<f64> {
        let d = Self::derivative(p, s, cmd);
        Vector2::new(d[idx::VX], d[idx::VY])
    }

    /// Advances the state by one RK4 step of `h` seconds with `cmd` (clamped here) held;
    /// returns the clamped command that was applied.
    pub fn step(&mut self, cmd: &BoatCommand, h: f64) -> BoatCommand {
        let c = cmd.clamped(&self.params.limits);
        let p = self.params;
        self.state = super::rk4(&self.state, h, |s| Self::derivative(&p, s, &c));
        c
    }

    /// Horizontal position of the platform centre (m).
    pub fn position(&self) -> Vector2<f64> {
        Vector2::new(self.state[idx::X], self.state[idx::Y])
    }

    /// Horizontal velocity (m/s).
    pub fn velocity(&self) -> Vector2<f64> {
        Vector2::new(self.state[idx::VX], self.state[idx::VY])
    }

    /// Coordinates `(forward, left)` in the boat frame of the ENU point `p` relative to the
    /// platform centre.
    pub fn to_boat_frame(s: &BoatState, p: &Vector2<f64>) -> Vector2<f64> {
        let (sin, cos) = s[idx::PSI].sin_cos();
        let r = p - Vector2::new(s[idx::X], s[idx::Y]);
        Vector2::new(cos * r.x + sin * r.y, -sin * r.x + cos * r.y)
    }

    /// The ENU point at boat-frame coordinates `(forward, left)` from the platform centre.
    pub fn from_boat_frame(s: &BoatState, fl: &Vector2<f64>) -> Vector2<f64> {
        let (sin, cos) = s[idx::PSI].sin_cos();
        Vector2::new(
            s[idx::X] + cos * fl.x - sin * fl.y,
            s[idx::Y] + sin * fl.x + cos * fl.y,
        )
    }
}

/// Motion of the deck: heave (m) around the mean deck height, and roll and pitch (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeckMotion {
    /// Heave h(t) (m, up).
    pub heave: Waves,
    /// Deck roll φ_d(t) (rad, about the boat's forward axis; positive lowers the right side).
    pub roll: Waves,
    /// Deck pitch θ_d(t) (rad, about the boat's left axis; positive lowers the bow).
    pub pitch: Waves,
}

impl DeckMotion {
    /// Heave only.
    pub fn heave_only(heave: Waves) -> Self {
        Self {
            heave,
            ..Self::default()
        }
    }

    /// The deck's state at `t`, for a deck of mean height `deck_height`.
    pub fn state(&self, t: f64, deck_height: f64) -> DeckState {
        let h = self.heave.sample(t);
        let r = self.roll.sample(t);
        let p = self.pitch.sample(t);
        DeckState {
            t,
            height: deck_height + h.value,
            vertical_velocity: h.rate,
            vertical_accel: h.accel,
            roll: r.value,
            roll_rate: r.rate,
            pitch: p.value,
            pitch_rate: p.rate,
        }
    }
}

/// The deck's vertical motion at one time (at the platform centre) and its tilt.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeckState {
    /// Time (s).
    pub t: f64,
    /// Height of the platform centre above the mean sea level (m).
    pub height: f64,
    /// Vertical velocity of the platform centre (m/s).
    pub vertical_velocity: f64,
    /// Vertical acceleration of the platform centre (m/s², gravity not included).
    pub vertical_accel: f64,
    /// Deck roll (rad).
    pub roll: f64,
    /// Deck roll rate (rad/s).
    pub roll_rate: f64,
    /// Deck pitch (rad).
    pub pitch: f64,
    /// Deck pitch rate (rad/s).
    pub pitch_rate: f64,
}

impl DeckState {
    /// Height (m) of the deck plane at boat-frame coordinates `fl = (forward, left)`.
    pub fn height_at(&self, fl: &Vector2<f64>) -> f64 {
        let (st, ct) = self.pitch.sin_cos();
        self.height - fl.x * st + fl.y * ct * self.roll.sin()
    }

    /// Vertical velocity (m/s) of the deck plane at boat-frame coordinates `fl` (for a point
    /// fixed on the deck).
    pub fn vertical_velocity_at(&self, fl: &Vector2<f64>) -> f64 {
        let (st, ct) = self.pitch.sin_cos();
        let (sr, cr) = self.roll.sin_cos();
        self.vertical_velocity - fl.x * ct * self.pitch_rate
            + fl.y * (ct * cr * self.roll_rate - st * sr * self.pitch_rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 0.005;

    fn run(b: &mut Boat, cmd: BoatCommand, seconds: f64) {
        for _ in 0..(seconds / H).round() as usize {
            b.step(&cmd, H);
        }
    }

    #[test]
    fn reaches_the_steady_speed_thrust_over_drag() {
        let p = BoatParams::default();
        for (thrust, psi) in [(0.5, 0.0), (1.0, 1.0), (2.5, -2.0)] {
            let mut b = Boat::new(p, cruising_state(0.0, 0.0, psi, 0.0)).unwrap();
            run(
                &mut b,
                BoatCommand {
                    thrust,
                    yaw_rate: 0.0,
                },
                150.0,
            );
            let v = b.velocity();
            let expected = thrust / p.drag.x;
            assert!((v.norm() - expected).abs() < 1e-5 * expected, "{v:?}");
            assert!(
                (v.y.atan2(v.x) - psi).abs() < 1e-9,
                "moves along the heading"
            );
            // one time constant 1/D = 10 s: 63.2 %
            let mut b = Boat::new(p, cruising_state(0.0, 0.0, psi, 0.0)).unwrap();
            run(
                &mut b,
                BoatCommand {
                    thrust,
                    yaw_rate: 0.0,
                },
                10.0,
            );
            let f = 1.0 - (-1.0f64).exp();
            assert!((b.velocity().norm() - expected * f).abs() < 1e-8);
        }
    }

    #[test]
    fn yaw_rate_is_first_order_and_clamped() {
        let p = BoatParams::default();
        let mut b = Boat::new(p, cruising_state(0.0, 0.0, 0.0, 5.0)).unwrap();
        let cmd = BoatCommand {
            thrust: 0.5,
            yaw_rate: 1.0, // clamped to 0.3
        };
        let applied = b.step(&cmd, H);
        assert_eq!(applied.yaw_rate, 0.3);
        run(&mut b, cmd, 1.5 - H);
        let expected = 0.3 * (1.0 - (-1.0f64).exp());
        assert!((b.state[idx::PSI_RATE] - expected).abs() < 1e-8);
        // turning left (ψ̇ > 0) from east bends the track towards +y
        run(&mut b, cmd, 3.0);
        assert!(b.state[idx::VY] > 0.0 && b.state[idx::Y] > 0.0);
    }

    #[test]
    fn thrust_limits_and_nan() {
        let l = BoatLimits::default();
        let c = BoatCommand {
            thrust: 10.0,
            yaw_rate: -1.0,
        }
        .clamped(&l);
        assert_eq!((c.thrust, c.yaw_rate), (2.5, -0.3));
        let c = BoatCommand {
            thrust: -10.0,
            yaw_rate: f64::NAN,
        }
        .clamped(&l);
        assert_eq!((c.thrust, c.yaw_rate), (-2.0, 0.0));
    }

    #[test]
    fn current_carries_a_drifting_boat() {
        let p = BoatParams {
            current: Vector2::new(0.0, 1.0),
            ..BoatParams::default()
        };
        let mut b = Boat::new(p, cruising_state(0.0, 0.0, 0.0, 0.0)).unwrap();
        run(&mut b, BoatCommand::default(), 150.0);
        assert!((b.velocity() - Vector2::new(0.0, 1.0)).norm() < 1e-5);
    }

    #[test]
    fn boat_frame_round_trip_and_axes() {
        let s = cruising_state(10.0, -5.0, std::f64::consts::FRAC_PI_2, 3.0);
        // facing north: a point 1 m north is 1 m forward, a point 1 m west is 1 m left
        let fwd = Boat::to_boat_frame(&s, &Vector2::new(10.0, -4.0));
        assert!((fwd - Vector2::new(1.0, 0.0)).norm() < 1e-12);
        let left = Boat::to_boat_frame(&s, &Vector2::new(9.0, -5.0));
        assert!((left - Vector2::new(0.0, 1.0)).norm() < 1e-12);
        let p = Vector2::new(12.3, 4.5);
        let back = Boat::from_boat_frame(&s, &Boat::to_boat_frame(&s, &p));
        assert!((back - p).norm() < 1e-12);
    }

    #[test]
    fn deck_tilt_moves_its_edges() {
        let motion = DeckMotion {
            heave: Waves::paper_landing(),
            roll: Waves::single(6.0, 0.05, 0.4).unwrap(),
            pitch: Waves::single(8.0, 0.03, -0.2).unwrap(),
        };
        let fl = Vector2::new(1.0, -0.8);
        let h = 1e-5;
        for k in 0..40 {
            let t = 0.71 * k as f64;
            let d = motion.state(t, 1.0);
            // the centre follows the heave
            assert!((d.height - 1.0 - Waves::paper_landing().height(t)).abs() < 1e-12);
            // rate at a point = derivative of its height
            let fd = (motion.state(t + h, 1.0).height_at(&fl)
                - motion.state(t - h, 1.0).height_at(&fl))
                / (2.0 * h);
            assert!((fd - d.vertical_velocity_at(&fl)).abs() < 1e-7);
        }
        // positive pitch lowers the bow
        let pitched = DeckState {
            pitch: 0.1,
            ..DeckState::default()
        };
        assert!(pitched.height_at(&Vector2::new(1.0, 0.0)) < 0.0);
        // positive roll lowers the right (−left) side
        let rolled = DeckState {
            roll: 0.1,
            ..DeckState::default()
        };
        assert!(rolled.height_at(&Vector2::new(0.0, -1.0)) < 0.0);
    }

    #[test]
    fn rejects_bad_parameters() {
        let p = BoatParams {
            deck_half_size: 0.5,
            ..BoatParams::default()
        };
        assert!(p.validate().is_err());
        let mut p = BoatParams::default();
        p.limits.min_thrust = 3.0;
        assert!(p.validate().is_err());
    }
}
