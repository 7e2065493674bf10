//! The interface between the landing logic and the solvers: two small traits in the terms of
//! the landing problem (positions, velocities, distances, deck heights), not in the indices of
//! one generated crate. An adapter maps a generated solver's `Input`/`Solution` to them, so a
//! spec with other state names, another horizon or another solver plugs in by writing an
//! adapter, without editing the runtime.

use core::fmt::{self, Write};

/// The drone's state as the horizontal planner sees it (ENU, rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DroneHorizontalState {
    /// East, north position (m).
    pub position: [f64; 2],
    /// East, north velocity (m/s).
    pub velocity: [f64; 2],
    /// Roll φ and its rate (rad, rad/s).
    pub roll: [f64; 2],
    /// Pitch θ and its rate (rad, rad/s).
    pub pitch: [f64; 2],
    /// Yaw ψ and its rate (rad, rad/s).
    pub yaw: [f64; 2],
}

/// The boat's state as the horizontal planner sees it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoatHorizontalState {
    /// East, north position of the platform centre (m).
    pub position: [f64; 2],
    /// East, north velocity (m/s).
    pub velocity: [f64; 2],
    /// Heading ψ_b and yaw rate (rad, rad/s).
    pub heading: [f64; 2],
}

/// The boat's mission: the speed and heading it holds unless cooperation pays.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoatMission {
    /// Reference speed (m/s).
    pub speed: f64,
    /// Reference heading (rad, from east, counter-clockwise).
    pub heading: f64,
}

/// What one horizontal solve gets.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HorizontalRequest {
    /// The drone now.
    pub drone: DroneHorizontalState,
    /// The boat now.
    pub boat: BoatHorizontalState,
    /// External acceleration on the drone (wind, m/s²); zero without compensation.
    pub drone_disturbance: [f64; 2],
    /// Drift acceleration of the boat (m/s²); zero without compensation.
    pub boat_drift: [f64; 2],
    /// The boat's mission.
    pub mission: BoatMission,
}

/// The first inputs of a horizontal plan, for both vehicles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HorizontalCommand {
    /// Drone roll command φ_cmd (rad).
    pub roll: f64,
    /// Drone pitch command θ_cmd (rad).
    pub pitch: f64,
    /// Drone yaw-rate command (rad/s).
    pub yaw_rate: f64,
    /// Boat thrust acceleration T_b (m/s²).
    pub boat_thrust: f64,
    /// Boat yaw-rate command (rad/s).
    pub boat_yaw_rate: f64,
}

impl HorizontalCommand {
    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.roll,
            self.pitch,
            self.yaw_rate,
            self.boat_thrust,
            self.boat_yaw_rate,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// One stage of the vertical problem: the predicted deck, the planned distance and the
/// binary. Heights are relative to a reference the controller chooses (the middle of the
/// predicted deck motion), so they stay small.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VerticalStage {
    /// Predicted deck height (m, relative to the reference).
    pub deck_height: f64,
    /// Predicted deck vertical velocity (m/s).
    pub deck_velocity: f64,
    /// Planned horizontal distance d(i) to the platform centre (m).
    pub distance: f64,
    /// `b₁(i)`: inside the landing set (the cone applies); otherwise `b₂(i)`, the floor.
    pub inside: bool,
    /// Estimated external vertical acceleration `a_z` on the drone (m/s², up); zero without
    /// disturbance compensation.
    pub disturbance: f64,
    /// Back-off of the planned height from the safety region (m, ≥ 0).
    pub height_margin: f64,
    /// Back-off of the planned relative vertical velocity from the touchdown limit (m/s, ≥ 0).
    pub velocity_margin: f64,
}

/// How a successful solve went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SolveReport {
    /// Iterations used.
    pub iterations: usize,
    /// Whether it converged (else it stopped at its iteration cap, which is still usable).
    pub converged: bool,
    /// Whether the planner relaxed its hard rows on states because they could not all hold
    /// (a measured state beyond a limit): the command is the least-violation one.
    pub relaxed: bool,
}

/// A short status text without heap allocation (the `Debug` of a generated `Status`, cut to
/// its capacity).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct StatusText {
    len: u8,
    bytes: [u8; 40],
}

impl StatusText {
    /// The text of `value`'s `Debug`, cut at 40 bytes.
    pub fn debug(value: &impl fmt::Debug) -> Self {
        let mut s = Self::default();
        let _ = write!(s, "{value:?}");
        s
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        // only whole UTF-8 sequences are written
        core::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("?")
    }
}

impl Default for StatusText {
    fn default() -> Self {
        Self {
            len: 0,
            bytes: [0; 40],
        }
    }
}

impl From<&str> for StatusText {
    fn from(s: &str) -> Self {
        let mut t = Self::default();
        let _ = t.write_str(s);
        t
    }
}

impl Write for StatusText {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for c in s.chars() {
            let mut buf = [0u8; 4];
            let e = c.encode_utf8(&mut buf).as_bytes();
            let at = self.len as usize;
            if at + e.len() > self.bytes.len() {
                return Err(fmt::Error);
            }
            self.bytes[at..at + e.len()].copy_from_slice(e);
            self.len += e.len() as u8;
        }
        Ok(())
    }
}

impl fmt::Debug for StatusText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl fmt::Display for StatusText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A failed solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlannerFailure {
    /// The solver's status.
    pub status: StatusText,
    /// Iterations used.
    pub iterations: usize,
}

impl fmt::Display for PlannerFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} after {} iterations", self.status, self.iterations)
    }
}

impl std::error::Error for PlannerFailure {}

/// The horizontal MPC of both vehicles (Eq. 14).
pub trait HorizontalPlanner {
    /// Horizon length N (intervals).
    fn horizon(&self) -> usize;
    /// Sample time (s).
    fn dt(&self) -> f64;
    /// Solves for `request` and writes the planned drone position relative to the platform
    /// centre at stages `0 ..= horizon` into `relative` (length `horizon + 1`).
    fn plan(
        &mut self,
        request: &HorizontalRequest,
        relative: &mut [[f64; 2]],
    ) -> Result<(HorizontalCommand, SolveReport), PlannerFailure>;
    /// Forgets the previous solution (after a failure or a long pause).
    fn reset(&mut self);
    /// Copies the commands of the plan the last `plan` returned, stage by stage (`commands[0]`
    /// is the command `plan` returned, `commands[i]` the one planned `i` steps later), as many
    /// as fit; returns how many it wrote. The controller keeps them to fly the plan on, shifted
    /// a step at a time, when a later solve fails or stops at its cap. The default writes none:
    /// such a planner has no fallback plan, and a failure aborts at once.
    fn planned_commands(&self, commands: &mut [HorizontalCommand]) -> usize {
        let _ = commands;
        0
    }
}

/// The vertical MPC with the safety region and the touchdown constraint.
pub trait VerticalPlanner {
    /// Horizon length N (intervals).
    fn horizon(&self) -> usize;
    /// Sample time (s).
    fn dt(&self) -> f64;
    /// Solves from the drone's `height` (relative to the same reference as the stages' deck
    /// heights) and vertical velocity `velocity`, with `stages` of length `horizon + 1`;
    /// returns the vertical velocity command.
    fn plan(
        &mut self,
        height: f64,
        velocity: f64,
        stages: &[VerticalStage],
    ) -> Result<(f64, SolveReport), PlannerFailure>;
    /// Forgets the previous solution.
    fn reset(&mut self);
    /// Copies the vertical-velocity commands of the plan the last `plan` returned, stage by
    /// stage, as many as fit; returns how many it wrote (see
    /// [`HorizontalPlanner::planned_commands`]). The default writes none.
    fn planned_commands(&self, commands: &mut [f64]) -> usize {
        let _ = commands;
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_text_keeps_debug_and_cuts() {
        #[derive(Debug)]
        #[allow(dead_code)]
        enum S {
            NumericalFailure,
        }
        assert_eq!(
            StatusText::debug(&S::NumericalFailure).as_str(),
            "NumericalFailure"
        );
        let long = "é".repeat(30);
        let t = StatusText::from(long.as_str());
        assert_eq!(t.as_str().chars().count(), 20);
    }
}
