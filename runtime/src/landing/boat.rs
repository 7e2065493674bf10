//! The boat's side of the cooperation: it applies the first boat inputs of the plan the drone
//! sends over the link while they are fresh, and otherwise follows its mission with a simple
//! speed and heading autopilot on its own estimate.

use super::config::CommandLimits;
use super::controller::BoatSetpoint;
use super::planner::BoatMission;

/// Configuration of a [`BoatAgent`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatAgentConfig {
    /// The mission (reference speed and heading).
    pub mission: BoatMission,
    /// A plan's command older than this (s, by its send time) is no longer applied.
    pub command_timeout_s: f64,
    /// Linear drag of the boat (1/s): the thrust that holds the mission speed is `drag · v`.
    pub drag: f64,
    /// Speed gain of the autopilot (1/s).
    pub speed_gain: f64,
    /// Heading gain of the autopilot (1/s).
    pub heading_gain: f64,
    /// Command limits (the boat's fields are used).
    pub limits: CommandLimits,
}

impl Default for BoatAgentConfig {
    fn default() -> Self {
        Self {
            mission: BoatMission::default(),
            command_timeout_s: 0.5,
            drag: 0.1,
            speed_gain: 0.5,
            heading_gain: 0.5,
            limits: CommandLimits::default(),
        }
    }
}

/// The boat's command source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatAgent {
    config: BoatAgentConfig,
    last: Option<(f64, BoatSetpoint)>,
}

/// Where a boat command came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoatCommandSource {
    /// The cooperative plan (received from the drone).
    Plan,
    /// The boat's own mission autopilot.
    Mission,
}

impl BoatAgent {
    /// A boat following its mission until a plan arrives.
    pub fn new(config: BoatAgentConfig) -> Self {
        Self { config, last: None }
    }

    /// The configuration.
    pub fn config(&self) -> &BoatAgentConfig {
        &self.config
    }

    /// Takes a command of the plan sent at `sent_at`; older than the newest one is ignored
    /// (the link may reorder), as is a non-finite one.
    pub fn receive(&mut self, sent_at: f64, command: BoatSetpoint) {
        if !(sent_at.is_finite() && command.thrust.is_finite() && command.yaw_rate.is_finite()) {
            return;
        }
        if self.last.is_none_or(|(t, _)| sent_at > t) {
            self.last = Some((sent_at, command));
        }
    }

    /// The command at `t` given the boat's own estimate of its velocity and heading.
    pub fn command(
        &self,
        t: f64,
        velocity: [f64; 2],
        heading: f64,
    ) -> (BoatSetpoint, BoatCommandSource) {
        let c = &self.config;
        let l = &c.limits;
        if let Some((sent, cmd)) = self.last
            && t - sent <= c.command_timeout_s
        {
            return (
                BoatSetpoint {
                    thrust: cmd.thrust.clamp(l.boat_thrust_min, l.boat_thrust_max),
                    yaw_rate: cmd
                        .yaw_rate
                        .clamp(-l.boat_yaw_rate_max, l.boat_yaw_rate_max),
                },
                BoatCommandSource::Plan,
            );
        }
        let m = c.mission;
        let along = velocity[0] * heading.cos() + velocity[1] * heading.sin();
        let thrust = c.drag * m.speed + c.speed_gain * (m.speed - along);
        let err = wrap_angle(m.heading - heading);
        let yaw_rate = c.heading_gain * err;
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        (
            BoatSetpoint {
                thrust: finite(thrust).clamp(l.boat_thrust_min, l.boat_thrust_max),
                yaw_rate: finite(yaw_rate).clamp(-l.boat_yaw_rate_max, l.boat_yaw_rate_max),
            },
            BoatCommandSource::Mission,
        )
    }
}

/// `a` wrapped to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * core::f64::consts::PI;
    let r = (a + core::f64::consts::PI).rem_euclid(two_pi) - core::f64::consts::PI;
    if r <= -core::f64::consts::PI {
        r + two_pi
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_while_fresh_then_mission() {
        let mut a = BoatAgent::new(BoatAgentConfig {
            mission: BoatMission {
                speed: 4.0,
                heading: 0.0,
            },
            ..Default::default()
        });
        let (c, s) = a.command(0.0, [4.0, 0.0], 0.0);
        assert_eq!(s, BoatCommandSource::Mission);
        assert!((c.thrust - 0.4).abs() < 1e-12);
        a.receive(
            1.0,
            BoatSetpoint {
                thrust: 9.0,
                yaw_rate: -1.0,
            },
        );
        a.receive(
            0.9,
            BoatSetpoint {
                thrust: 0.0,
                yaw_rate: 0.0,
            },
        );
        let (c, s) = a.command(1.2, [4.0, 0.0], 0.0);
        assert_eq!(s, BoatCommandSource::Plan);
        assert_eq!(c.thrust, 2.5);
        assert_eq!(c.yaw_rate, -0.3);
        let (_, s) = a.command(1.6, [4.0, 0.0], 0.0);
        assert_eq!(s, BoatCommandSource::Mission);
    }

    #[test]
    fn wraps_angles() {
        assert!((wrap_angle(3.0 * core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
