//! The simulated world: both plants integrated together on a fixed grid with RK4, the wind and
//! the waves, and the contact between the drone and the deck.
//!
//! Each [`World::step`] holds the commands (zero-order hold) and the air velocity over one step
//! of `dt = 1/rate_hz` (≥ 200 Hz; 200 Hz by default, on which every default sensor rate falls
//! exactly), advances the gusts, and checks the contact. Time is `k·dt` for step `k`, so it
//! does not accumulate rounding. A step does not allocate.
//!
//! # Contact
//! With `Δh = z − h_deck(x, y)` the drone's height above the deck plane under it and `(f, l)`
//! its position in the boat frame relative to the platform centre:
//! * while the drone is over the deck (`|f|, |l| ≤ deck_half_size`) and `Δh ≤ 0`, it has
//!   touched down: a [`TouchdownEvent`] records the time, the vertical velocity relative to the
//!   deck (negative when sinking), the horizontal distance from the platform centre, whether it
//!   was on the platform (`|f|, |l| ≤ platform_half_size`), and the drone then rides on the deck
//!   ([`DroneMode::Landed`]), its commands ignored;
//! * a drone below the mean sea level `z = 0` anywhere else has gone into the water
//!   ([`DroneMode::Crashed`]) and stays there.
//!
//! The landing controller cuts the motors at `Δh ≤ 0.1 m` ([`World::cut_motors`]); the drone
//! then falls freely to the deck.

use nalgebra::{Vector2, Vector3};

use super::boat::{Boat, BoatCommand, BoatParams, BoatState, DeckMotion, DeckState, idx as bidx};
use super::drone::{
    Drone, DroneCommand, DroneParams, DroneState, Surroundings, hover_state, idx as didx,
};
use super::wind::{Wind, WindConfig};
use super::{derive_seed, streams};
use crate::estimation::error::ConfigError;

/// Configuration of a [`World`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldConfig {
    /// Integration rate (Hz), at least 200.
    pub rate_hz: f64,
    /// Drone parameters.
    pub drone: DroneParams,
    /// Boat parameters and deck geometry.
    pub boat: BoatParams,
    /// Deck heave, roll and pitch.
    pub deck: DeckMotion,
    /// Wind.
    pub wind: WindConfig,
    /// Initial drone state.
    pub drone_initial: DroneState,
    /// Initial boat state.
    pub boat_initial: BoatState,
    /// Scenario seed; the wind draws from `derive_seed(seed, streams::WIND)`.
    pub seed: u64,
}

impl Default for WorldConfig {
    /// 200 Hz, default vehicles, calm sea and air; the boat at the origin heading east at
    /// rest, the drone hovering 10 m above the mean sea level, 20 m behind it.
    fn default() -> Self {
        Self {
            rate_hz: 200.0,
            drone: DroneParams::default(),
            boat: BoatParams::default(),
            deck: DeckMotion::default(),
            wind: WindConfig::default(),
            drone_initial: hover_state(-20.0, 0.0, 10.0, 0.0),
            boat_initial: BoatState::zeros(),
            seed: 0,
        }
    }
}

impl WorldConfig {
    /// Checks the rate, every component and the initial states.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !self.rate_hz.is_finite() {
            return Err(ConfigError::NonFinite { field: "rate_hz" });
        }
        if self.rate_hz < 200.0 {
            return Err(ConfigError::Inconsistent {
                field: "rate_hz",
                reason: "the plants are integrated at 200 Hz or faster",
            });
        }
        self.drone.validate()?;
        self.boat.validate()?;
        self.wind.validate()?;
        if !self.drone_initial.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "drone_initial",
            });
        }
        if !self.boat_initial.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "boat_initial",
            });
        }
        Ok(())
    }
}

/// What the drone is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DroneMode {
    /// Flying under its autopilot.
    Flying,
    /// Motors cut, falling.
    MotorsCut,
    /// On the deck, carried by the boat.
    Landed {
        /// Position on the deck in the boat frame (forward, left) from the platform centre (m).
        deck_position: Vector2<f64>,
        /// Yaw relative to the boat's heading (rad).
        relative_yaw: f64,
    },
    /// In the water.
    Crashed {
        /// Time of the splash (s).
        t: f64,
    },
}

/// The moment the drone reached the deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchdownEvent {
    /// Time (s), the end of the step in which the contact happened.
    pub t: f64,
    /// Drone vertical velocity relative to the deck point under it (m/s; negative sinking).
    pub relative_vertical_velocity: f64,
    /// Horizontal velocity relative to the boat (m/s, ENU).
    pub relative_horizontal_velocity: Vector2<f64>,
    /// Position in the boat frame (forward, left) from the platform centre (m).
    pub deck_position: Vector2<f64>,
    /// Horizontal distance from the platform centre (m).
    pub horizontal_error: f64,
    /// Whether it was on the landing platform (else elsewhere on the deck).
    pub on_platform: bool,
    /// Whether the motors had been cut.
    pub motors_cut: bool,
}

/// The true state of the world after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Time (s).
    pub t: f64,
    /// Drone state.
    pub drone: DroneState,
    /// Drone command applied during the last step (clamped; zero when landed or crashed).
    pub drone_command: DroneCommand,
    /// Drone mode.
    pub drone_mode: DroneMode,
    /// Boat state.
    pub boat: BoatState,
    /// Boat command applied during the last step (clamped).
    pub boat_command: BoatCommand,
    /// Boat horizontal acceleration (m/s², ENU), at `t` under the last command.
    pub boat_accel: Vector2<f64>,
    /// Deck motion at `t`.
    pub deck: DeckState,
    /// Air velocity at `t` (m/s, ENU).
    pub wind: Vector2<f64>,
}

impl Truth {
    /// Drone position minus platform-centre position, horizontal (m, ENU).
    pub fn relative_position(&self) -> Vector2<f64> {
        Vector2::new(
            self.drone[didx::X] - self.boat[bidx::X],
            self.drone[didx::Y] - self.boat[bidx::Y],
        )
    }

    /// Drone velocity minus boat velocity, horizontal (m/s, ENU).
    pub fn relative_velocity(&self) -> Vector2<f64> {
        Vector2::new(
            self.drone[didx::VX] - self.boat[bidx::VX],
            self.drone[didx::VY] - self.boat[bidx::VY],
        )
    }

    /// Horizontal distance d from the platform centre (m).
    pub fn horizontal_distance(&self) -> f64 {
        self.relative_position().norm()
    }

    /// Height Δh above the platform centre's height (m), as the controller defines it.
    pub fn height_above_deck(&self) -> f64 {
        self.drone[didx::Z] - self.deck.height
    }

    /// Vertical velocity relative to the platform centre (m/s).
    pub fn relative_vertical_velocity(&self) -> f64 {
        self.drone[didx::W] - self.deck.vertical_velocity
    }

    /// Drone position (m, ENU).
    pub fn drone_position(&self) -> Vector3<f64> {
        Vector3::new(
            self.drone[didx::X],
            self.drone[didx::Y],
            self.drone[didx::Z],
        )
    }
}

/// Both vehicles, the wind and the waves.
#[derive(Debug, Clone)]
pub struct World {
    config: WorldConfig,
    dt: f64,
    steps: u64,
    drone: Drone,
    boat: Boat,
    wind: Wind,
    mode: DroneMode,
    touchdown: Option<TouchdownEvent>,
    truth: Truth,
}

impl World {
    /// A world in its initial state at t = 0.
    pub fn new(config: WorldConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let drone = Drone::new(config.drone, config.drone_initial)?;
        let boat = Boat::new(config.boat, config.boat_initial)?;
        let wind = Wind::new(config.wind, derive_seed(config.seed, streams::WIND))?;
        let deck = config.deck.state(0.0, config.boat.deck_height);
        let boat_accel = Boat::acceleration(&config.boat, &boat.state, &BoatCommand::default());
        let truth = Truth {
            t: 0.0,
            drone: drone.state,
            drone_command: DroneCommand::HOVER,
            drone_mode: DroneMode::Flying,
            boat: boat.state,
            boat_command: BoatCommand::default(),
            boat_accel,
            deck,
            wind: wind.velocity(),
        };
        Ok(Self {
            dt: 1.0 / config.rate_hz,
            config,
            steps: 0,
            drone,
            boat,
            wind,
            mode: DroneMode::Flying,
            touchdown: None,
            truth,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Integration step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.truth.t
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The current true state.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// The drone's mode.
    pub fn drone_mode(&self) -> DroneMode {
        self.mode
    }

    /// The touchdown, once it happened.
    pub fn touchdown(&self) -> Option<&TouchdownEvent> {
        self.touchdown.as_ref()
    }

    /// The wind process (to script changes of its mean).
    pub fn wind_mut(&mut self) -> &mut Wind {
        &mut self.wind
    }

    /// Cuts the drone's motors (Algorithm 1 at Δh ≤ 0.1 m); no effect unless flying.
    pub fn cut_motors(&mut self) {
        if self.mode == DroneMode::Flying {
            self.mode = DroneMode::MotorsCut;
            self.truth.drone_mode = self.mode;
        }
    }

    /// Puts the drone in `state`, flying (for scripted scenarios, e.g. a take-off); clears the
    /// touchdown record. Non-finite states are refused.
    pub fn reset_drone(&mut self, state: DroneState) -> Result<(), ConfigError> {
        if !state.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "drone state",
            });
        }
        self.drone.state = state;
        self.mode = DroneMode::Flying;
        self.touchdown = None;
        self.truth.drone = state;
        self.truth.drone_mode = self.mode;
        Ok(())
    }

    /// Advances the world by one step with the commands held, and returns the new true state.
    pub fn step(&mut self, drone_cmd: &DroneCommand, boat_cmd: &BoatCommand) -> &Truth {
        let dt = self.dt;
        let env = Surroundings {
            wind: self.wind.velocity(),
            vertical_wind: self.wind.vertical(),
            deck_height: self.deck_below(),
        };
        let drone_applied = match self.mode {
            DroneMode::Flying => self.drone.step_in(drone_cmd, &env, true, dt),
            DroneMode::MotorsCut => {
                self.drone.step_in(&DroneCommand::HOVER, &env, false, dt);
                DroneCommand::HOVER
            }
            DroneMode::Landed { .. } | DroneMode::Crashed { .. } => DroneCommand::HOVER,
        };
        let boat_applied = self.boat.step(boat_cmd, dt);
        self.steps += 1;
        let t = self.steps as f64 * dt;
        self.wind.advance(dt);
        let deck = self.config.deck.state(t, self.config.boat.deck_height);
        self.contact(t, &deck);
        self.truth = Truth {
            t,
            drone: self.drone.state,
            drone_command: drone_applied,
            drone_mode: self.mode,
            boat: self.boat.state,
            boat_command: boat_applied,
            boat_accel: Boat::acceleration(&self.config.boat, &self.boat.state, &boat_applied),
            deck,
            wind: self.wind.velocity(),
        };
        &self.truth
    }

    /// Runs `n` steps with the commands held; returns the final true state.
    pub fn run(&mut self, n: u64, drone_cmd: &DroneCommand, boat_cmd: &BoatCommand) -> &Truth {
        for _ in 0..n {
            self.step(drone_cmd, boat_cmd);
        }
        &self.truth
    }

    /// Height of the deck below the drone (m above the mean sea level), −∞ when the drone is
    /// not over the stern deck.
    fn deck_below(&self) -> f64 {
        let s = &self.drone.state;
        let fl = Boat::to_boat_frame(&self.boat.state, &Vector2::new(s[didx::X], s[didx::Y]));
        let half = self.config.boat.deck_half_size;
        if fl.x.abs() <= half && fl.y.abs() <= half {
            self.truth.deck.height_at(&fl)
        } else {
            f64::NEG_INFINITY
        }
    }

    fn contact(&mut self, t: f64, deck: &DeckState) {
        let b = self.boat.state;
        let s = &mut self.drone.state;
        match self.mode {
            DroneMode::Flying | DroneMode::MotorsCut => {
                let fl = Boat::to_boat_frame(&b, &Vector2::new(s[didx::X], s[didx::Y]));
                let p = &self.config.boat;
                let over_deck = fl.x.abs() <= p.deck_half_size && fl.y.abs() <= p.deck_half_size;
                if over_deck && s[didx::Z] <= deck.height_at(&fl) {
                    let deck_velocity = Self::deck_point_velocity(&b, deck, &fl);
                    let rel_h =
                        Vector2::new(s[didx::VX] - deck_velocity.x, s[didx::VY] - deck_velocity.y);
                    self.touchdown = Some(TouchdownEvent {
                        t,
                        relative_vertical_velocity: s[didx::W] - deck_velocity.z,
                        relative_horizontal_velocity: rel_h,
                        deck_position: fl,
                        horizontal_error: fl.norm(),
                        on_platform: fl.x.abs() <= p.platform_half_size
                            && fl.y.abs() <= p.platform_half_size,
                        motors_cut: self.mode == DroneMode::MotorsCut,
                    });
                    self.mode = DroneMode::Landed {
                        deck_position: fl,
                        relative_yaw: s[didx::PSI] - b[bidx::PSI],
                    };
                    self.pin_to_deck(deck);
                } else if s[didx::Z] <= 0.0 && !over_deck {
                    s[didx::Z] = 0.0;
                    self.mode = DroneMode::Crashed { t };
                }
            }
            DroneMode::Landed { .. } => self.pin_to_deck(deck),
            DroneMode::Crashed { .. } => {}
        }
    }

    /// ENU velocity of the deck point at boat-frame coordinates `fl`.
    fn deck_point_velocity(b: &BoatState, deck: &DeckState, fl: &Vector2<f64>) -> Vector3<f64> {
        // v_b + ψ̇_b ẑ × r, with r the ENU offset of the point
        let r = Boat::from_boat_frame(b, fl) - Vector2::new(b[bidx::X], b[bidx::Y]);
        let w = b[bidx::PSI_RATE];
        Vector3::new(
            b[bidx::VX] - w * r.y,
            b[bidx::VY] + w * r.x,
            deck.vertical_velocity_at(fl),
        )
    }

    /// Places a landed drone on its deck point, moving with the boat; its roll and pitch are
    /// the deck's (exact when it is aligned with the boat).
    fn pin_to_deck(&mut self, deck: &DeckState) {
        let DroneMode::Landed {
            deck_position,
            relative_yaw,
        } = self.mode
        else {
            return;
        };
        let b = self.boat.state;
        let p = Boat::from_boat_frame(&b, &deck_position);
        let v = Self::deck_point_velocity(&b, deck, &deck_position);
        let s = &mut self.drone.state;
        *s = DroneState::zeros();
        s[didx::X] = p.x;
        s[didx::Y] = p.y;
        s[didx::Z] = deck.height_at(&deck_position);
        s[didx::VX] = v.x;
        s[didx::VY] = v.y;
        s[didx::W] = v.z;
        s[didx::PHI] = deck.roll;
        s[didx::PHI_RATE] = deck.roll_rate;
        s[didx::THETA] = deck.pitch;
        s[didx::THETA_RATE] = deck.pitch_rate;
        s[didx::PSI] = b[bidx::PSI] + relative_yaw;
        s[didx::PSI_RATE] = b[bidx::PSI_RATE];
    }
}
