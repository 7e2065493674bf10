//! Configuration of the landing controller: the safety region, the touchdown constraint, the
//! feasible landing set, the go-around and the command limits. Every number is a field, so a
//! flight binary or a scenario file sets them (the defaults are those of
//! `shared/notes/landing-problem.md` and the flagship spec).

use crate::estimation::error::{ConfigError, check_non_negative, check_positive};

/// The safety region of Eq. 10–11 in the horizontal distance `d ≥ 0` and the height above the
/// deck `Δh`: outside the landing set the drone stays above `h_safe` (the floor); inside it,
/// above the cone through `(d_land, 0)` and `(d_safe, h_safe)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyRegion {
    /// Distance at which the cone meets the deck (m).
    pub d_land: f64,
    /// Distance at which the cone reaches `h_safe` (m).
    pub d_safe: f64,
    /// Safe height above the deck outside the landing set (m).
    pub h_safe: f64,
}

impl Default for SafetyRegion {
    fn default() -> Self {
        Self {
            d_land: 0.5,
            d_safe: 2.0,
            h_safe: 2.5,
        }
    }
}

impl SafetyRegion {
    /// Height of the cone at distance `d`, `h_safe (d − d_land) / (d_safe − d_land)`.
    pub fn cone_height(&self, d: f64) -> f64 {
        self.h_safe * (d - self.d_land) / (self.d_safe - self.d_land)
    }

    /// The lowest height above the deck inside the region at distance `d`: the region is the
    /// union of the floor (`Δh ≥ h_safe`) and the cone, so this is
    /// `max(0, min(h_safe, cone(d)))`.
    pub fn min_height(&self, d: f64) -> f64 {
        self.cone_height(d).min(self.h_safe).max(0.0)
    }

    /// Whether `(d, Δh)` lies in the region, with `tolerance` (m) on the height.
    pub fn contains(&self, d: f64, dh: f64, tolerance: f64) -> bool {
        dh >= self.min_height(d) - tolerance
    }
}

/// The touchdown-velocity constraint of Section III.D on the vertical velocity relative to the
/// deck: `w_rel ≥ w_min` and `w_rel ≥ k₁ Δh − w_min,land`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchdownLimit {
    /// Lowest relative vertical velocity (m/s, negative).
    pub w_min: f64,
    /// Slope k₁ of the height-dependent limit (1/s, negative).
    pub k1: f64,
    /// Sink rate allowed at the deck (m/s, positive).
    pub w_min_land: f64,
}

impl Default for TouchdownLimit {
    fn default() -> Self {
        Self {
            w_min: -3.0,
            k1: -0.5,
            w_min_land: 0.5,
        }
    }
}

impl TouchdownLimit {
    /// The lowest allowed relative vertical velocity at height `dh` above the deck.
    pub fn min_velocity(&self, dh: f64) -> f64 {
        self.w_min.max(self.k1 * dh.max(0.0) - self.w_min_land)
    }

    /// Whether `w_rel` at height `dh` satisfies the constraint, with `tolerance` (m/s).
    pub fn satisfied(&self, dh: f64, w_rel: f64, tolerance: f64) -> bool {
        w_rel >= self.min_velocity(dh) - tolerance
    }
}

/// Limits every command is clamped to before it leaves the controller (Table 2 and the boat's
/// actuators).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandLimits {
    /// Largest roll and pitch command (rad).
    pub tilt_max: f64,
    /// Largest drone yaw-rate command (rad/s).
    pub yaw_rate_max: f64,
    /// Fastest commanded descent (m/s, negative).
    pub w_cmd_min: f64,
    /// Fastest commanded ascent (m/s).
    pub w_cmd_max: f64,
    /// Strongest braking thrust acceleration of the boat (m/s², negative).
    pub boat_thrust_min: f64,
    /// Strongest forward thrust acceleration of the boat (m/s²).
    pub boat_thrust_max: f64,
    /// Largest boat yaw-rate command (rad/s).
    pub boat_yaw_rate_max: f64,
}

impl Default for CommandLimits {
    fn default() -> Self {
        Self {
            tilt_max: 35f64.to_radians(),
            yaw_rate_max: 150f64.to_radians(),
            w_cmd_min: -4.0,
            w_cmd_max: 5.0,
            boat_thrust_min: -2.0,
            boat_thrust_max: 2.5,
            boat_yaw_rate_max: 0.3,
        }
    }
}

/// Everything the [`LandingController`](super::LandingController) is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingConfig {
    /// The safety region (Eq. 10–11).
    pub region: SafetyRegion,
    /// The touchdown-velocity constraint (Section III.D).
    pub touchdown: TouchdownLimit,
    /// `d_bin = bin_factor · d_safe`: a stage whose planned distance is below it is inside the
    /// landing set (`b₁ = 1`), else `b₂ = 1` (Algorithm 1; 0.8).
    pub bin_factor: f64,
    /// Height above the deck at which the motors are cut (m; 0.1 in Algorithm 1), at the
    /// `uncertainty_factor`-σ lower bound of the estimated height.
    pub cut_height: f64,
    /// The feasible landing set is entered when the distance is at most this (m) ...
    pub start_distance: f64,
    /// ... the relative horizontal speed at most this (m/s) ...
    pub start_relative_speed: f64,
    /// ... and the state is inside the safety region. It is left (abort) when the distance
    /// exceeds this (m) ...
    pub abort_distance: f64,
    /// ... or the relative horizontal speed exceeds this (m/s) ...
    pub abort_relative_speed: f64,
    /// ... or the height is below the safety region by more than this (m).
    pub abort_height_margin: f64,
    /// Go-around: height above the deck to climb to (m).
    pub go_around_height: f64,
    /// Go-around: fastest climb commanded (m/s).
    pub go_around_climb_rate: f64,
    /// Go-around: proportional gain of the climb towards `go_around_height` (1/s).
    pub go_around_gain: f64,
    /// Go-around: time to hold the safe height (s) before landing is retried.
    pub retry_delay_s: f64,
    /// Deck height used before a heave estimate exists (m above the mean sea level).
    pub nominal_deck_height: f64,
    /// Whether the estimated disturbances (wind on the drone, drift of the boat, the vertical
    /// disturbance acceleration `a_z`) are given to the MPCs (offset-free MPC, Fig. 9).
    pub compensate_disturbances: bool,
    /// Back-off of the vertical plan from the touchdown limit (m/s): the plan keeps
    /// `w_rel ≥ limit + touchdown_margin_mps + uncertainty_factor · σ_w`, so that the model
    /// error the disturbance estimate has not yet absorbed does not become a violation.
    pub touchdown_margin_mps: f64,
    /// Back-off of the vertical plan from the safety region (m): the planned height keeps
    /// `region_margin_m + uncertainty_factor · σ_z` above it.
    pub region_margin_m: f64,
    /// How many of the estimator's standard deviations (σ_w of the vertical velocity, σ_z of
    /// the altitude) are added to the back-offs.
    pub uncertainty_factor: f64,
    /// Command limits.
    pub limits: CommandLimits,
    /// How many steps the controller flies the last converged plan on, shifted a step at a
    /// time, when a solve fails or stops at its iteration cap (0: none). Past them, a landing
    /// aborts to the go-around's climb.
    pub fallback_steps: usize,
    /// The relative sensor (the drone's marker camera or UWB, feeding the heave fit's deck
    /// heights) must be locked, for `relative_lock_hold_s`, before the landing (the final
    /// descent) starts.
    pub require_relative_lock: bool,
    /// The relative sensor is locked while its newest deck height fix is at most this old (s).
    pub relative_lock_timeout_s: f64,
    /// How long the lock must have been held before the landing starts, when it is required
    /// (s): the fixes need a moment to pull the estimates in.
    pub relative_lock_hold_s: f64,
    /// Added to the height back-off (m) while a lock once had is lost: the descent then goes
    /// on the boat's GNSS alone, with this larger margin.
    pub lost_lock_margin_m: f64,
    /// Added to the touchdown back-off (m/s) while the lock is lost.
    pub lost_lock_margin_mps: f64,
}

impl Default for LandingConfig {
    fn default() -> Self {
        Self {
            region: SafetyRegion::default(),
            touchdown: TouchdownLimit::default(),
            bin_factor: 0.8,
            cut_height: 0.1,
            start_distance: 3.0,
            start_relative_speed: 1.5,
            abort_distance: 6.0,
            abort_relative_speed: 4.0,
            abort_height_margin: 0.3,
            go_around_height: 4.0,
            go_around_climb_rate: 2.0,
            go_around_gain: 1.0,
            retry_delay_s: 2.0,
            nominal_deck_height: 1.0,
            compensate_disturbances: true,
            touchdown_margin_mps: 0.3,
            region_margin_m: 0.1,
            uncertainty_factor: 2.0,
            limits: CommandLimits::default(),
            fallback_steps: 5,
            require_relative_lock: false,
            relative_lock_timeout_s: 0.5,
            relative_lock_hold_s: 1.0,
            lost_lock_margin_m: 0.2,
            lost_lock_margin_mps: 0.1,
        }
    }
}

/// `Inconsistent { field, reason }` when `broken`.
fn inconsistent_if(
    broken: bool,
    field: &'static str,
    reason: &'static str,
) -> Result<(), ConfigError> {
    if broken {
        Err(ConfigError::Inconsistent { field, reason })
    } else {
        Ok(())
    }
}

/// Checks that `v` is finite and negative (a lowest velocity or command).
fn finite_negative(field: &'static str, v: f64) -> Result<(), ConfigError> {
    inconsistent_if(
        !v.is_finite() || v >= 0.0,
        field,
        "must be finite and negative",
    )
}

/// Checks that `v` is finite and not positive (a slope or a braking limit).
fn finite_not_positive(field: &'static str, v: f64) -> Result<(), ConfigError> {
    inconsistent_if(
        !v.is_finite() || v > 0.0,
        field,
        "must be finite and not positive",
    )
}

impl LandingConfig {
    /// `d_bin = bin_factor · d_safe` (m).
    pub fn d_bin(&self) -> f64 {
        self.bin_factor * self.region.d_safe
    }

    /// Checks every field and their relations.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_region()?;
        self.validate_touchdown()?;
        self.validate_landing()?;
        self.validate_go_around()?;
        self.validate_limits()
    }

    /// The safety region: a cone from `d_land` to `d_safe`, up to `h_safe`.
    fn validate_region(&self) -> Result<(), ConfigError> {
        let r = &self.region;
        check_non_negative("region.d_land", r.d_land)?;
        check_positive("region.d_safe", r.d_safe)?;
        check_positive("region.h_safe", r.h_safe)?;
        inconsistent_if(r.d_safe <= r.d_land, "region.d_safe", "must exceed d_land")
    }

    /// The touchdown constraint's velocities and slope.
    fn validate_touchdown(&self) -> Result<(), ConfigError> {
        let td = &self.touchdown;
        finite_negative("touchdown.w_min", td.w_min)?;
        finite_not_positive("touchdown.k1", td.k1)?;
        check_non_negative("touchdown.w_min_land", td.w_min_land)
    }

    /// The landing set's bin, the cut height, the plan's back-offs, and the thresholds to
    /// enter and leave the feasible landing set.
    fn validate_landing(&self) -> Result<(), ConfigError> {
        check_positive("bin_factor", self.bin_factor)?;
        inconsistent_if(
            self.bin_factor > 1.0,
            "bin_factor",
            "d_bin must not exceed d_safe",
        )?;
        check_positive("cut_height", self.cut_height)?;
        check_non_negative("touchdown_margin_mps", self.touchdown_margin_mps)?;
        check_non_negative("region_margin_m", self.region_margin_m)?;
        check_non_negative("uncertainty_factor", self.uncertainty_factor)?;
        check_positive("start_distance", self.start_distance)?;
        check_positive("start_relative_speed", self.start_relative_speed)?;
        check_positive("abort_distance", self.abort_distance)?;
        check_positive("abort_relative_speed", self.abort_relative_speed)?;
        check_non_negative("abort_height_margin", self.abort_height_margin)?;
        inconsistent_if(
            self.abort_distance < self.start_distance,
            "abort_distance",
            "must be at least start_distance",
        )?;
        inconsistent_if(
            self.abort_relative_speed < self.start_relative_speed,
            "abort_relative_speed",
            "must be at least start_relative_speed",
        )
    }

    /// The go-around, the relative sensor's lock, and the nominal deck height.
    fn validate_go_around(&self) -> Result<(), ConfigError> {
        check_positive("go_around_height", self.go_around_height)?;
        inconsistent_if(
            self.go_around_height < self.region.h_safe,
            "go_around_height",
            "must be at least h_safe",
        )?;
        check_positive("go_around_climb_rate", self.go_around_climb_rate)?;
        check_positive("go_around_gain", self.go_around_gain)?;
        check_non_negative("retry_delay_s", self.retry_delay_s)?;
        check_positive("relative_lock_timeout_s", self.relative_lock_timeout_s)?;
        check_non_negative("relative_lock_hold_s", self.relative_lock_hold_s)?;
        check_non_negative("lost_lock_margin_m", self.lost_lock_margin_m)?;
        check_non_negative("lost_lock_margin_mps", self.lost_lock_margin_mps)?;
        if !self.nominal_deck_height.is_finite() {
            return Err(ConfigError::NonFinite {
                field: "nominal_deck_height",
            });
        }
        Ok(())
    }

    /// The command limits, and the go-around's climb within them.
    fn validate_limits(&self) -> Result<(), ConfigError> {
        let l = &self.limits;
        check_positive("limits.tilt_max", l.tilt_max)?;
        check_positive("limits.yaw_rate_max", l.yaw_rate_max)?;
        check_positive("limits.w_cmd_max", l.w_cmd_max)?;
        check_positive("limits.boat_thrust_max", l.boat_thrust_max)?;
        check_positive("limits.boat_yaw_rate_max", l.boat_yaw_rate_max)?;
        finite_negative("limits.w_cmd_min", l.w_cmd_min)?;
        finite_not_positive("limits.boat_thrust_min", l.boat_thrust_min)?;
        inconsistent_if(
            self.go_around_climb_rate > l.w_cmd_max,
            "go_around_climb_rate",
            "must not exceed limits.w_cmd_max",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_is_floor_or_cone() {
        let r = SafetyRegion::default();
        assert_eq!(r.min_height(0.0), 0.0);
        assert_eq!(r.min_height(0.5), 0.0);
        assert!((r.min_height(1.25) - 1.25).abs() < 1e-12);
        assert_eq!(r.min_height(2.0), 2.5);
        assert_eq!(r.min_height(10.0), 2.5);
        assert!(r.contains(1.25, 1.2, 0.1));
        assert!(!r.contains(1.25, 1.0, 0.1));
    }

    #[test]
    fn touchdown_limit_depends_on_height() {
        let t = TouchdownLimit::default();
        assert_eq!(t.min_velocity(0.0), -0.5);
        assert_eq!(t.min_velocity(2.0), -1.5);
        assert_eq!(t.min_velocity(20.0), -3.0);
        assert!(t.satisfied(0.0, -0.45, 0.0));
        assert!(!t.satisfied(0.0, -0.7, 0.1));
    }

    #[test]
    fn default_validates_and_bad_values_are_named() {
        LandingConfig::default().validate().unwrap();
        let mut c = LandingConfig::default();
        c.region.d_safe = 0.2;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Inconsistent {
                field: "region.d_safe",
                ..
            })
        ));
        let c = LandingConfig {
            cut_height: f64::NAN,
            ..Default::default()
        };
        assert_eq!(
            c.validate(),
            Err(ConfigError::NonFinite {
                field: "cut_height"
            })
        );
        let c = LandingConfig {
            go_around_height: 1.0,
            ..Default::default()
        };
        assert!(c.validate().is_err());
    }

    /// A way to break one check, and the error it must give.
    type Fault = (fn(&mut LandingConfig), ConfigError);

    /// Every check of [`LandingConfig::validate`], one fault each, in the order they are made.
    fn faults_in_check_order() -> Vec<Fault> {
        [
            region_and_touchdown_faults(),
            landing_faults(),
            go_around_faults(),
            limits_faults(),
        ]
        .concat()
    }

    /// `Negative { field, value }`.
    fn neg(field: &'static str, value: f64) -> ConfigError {
        ConfigError::Negative { field, value }
    }

    /// `NotPositive { field, value }`.
    fn nonpos(field: &'static str, value: f64) -> ConfigError {
        ConfigError::NotPositive { field, value }
    }

    /// `Inconsistent { field, reason }`.
    fn bad(field: &'static str, reason: &'static str) -> ConfigError {
        ConfigError::Inconsistent { field, reason }
    }

    /// The reasons of the sign checks of velocities and slopes.
    const NEGATIVE: &str = "must be finite and negative";
    const NOT_POSITIVE: &str = "must be finite and not positive";

    /// The safety region's and the touchdown constraint's checks ([`LandingConfig::validate_region`], [`LandingConfig::validate_touchdown`]), in their order.
    fn region_and_touchdown_faults() -> Vec<Fault> {
        use ConfigError::NonFinite;
        vec![
            (|c| c.region.d_land = -1.0, neg("region.d_land", -1.0)),
            (|c| c.region.d_safe = 0.0, nonpos("region.d_safe", 0.0)),
            (
                |c| c.region.h_safe = f64::NAN,
                NonFinite {
                    field: "region.h_safe",
                },
            ),
            (
                |c| c.region.d_safe = 0.2,
                bad("region.d_safe", "must exceed d_land"),
            ),
            (
                |c| c.touchdown.w_min = 0.0,
                bad("touchdown.w_min", NEGATIVE),
            ),
            (
                |c| c.touchdown.w_min = f64::NEG_INFINITY,
                bad("touchdown.w_min", NEGATIVE),
            ),
            (|c| c.touchdown.k1 = 0.1, bad("touchdown.k1", NOT_POSITIVE)),
            (
                |c| c.touchdown.k1 = f64::NAN,
                bad("touchdown.k1", NOT_POSITIVE),
            ),
            (
                |c| c.touchdown.w_min_land = -0.1,
                neg("touchdown.w_min_land", -0.1),
            ),
        ]
    }

    /// The landing logic's checks ([`LandingConfig::validate_landing`]), in their order.
    fn landing_faults() -> Vec<Fault> {
        use ConfigError::NonFinite;
        vec![
            (|c| c.bin_factor = 0.0, nonpos("bin_factor", 0.0)),
            (
                |c| c.bin_factor = 1.5,
                bad("bin_factor", "d_bin must not exceed d_safe"),
            ),
            (
                |c| c.cut_height = f64::NAN,
                NonFinite {
                    field: "cut_height",
                },
            ),
            (
                |c| c.touchdown_margin_mps = -1.0,
                neg("touchdown_margin_mps", -1.0),
            ),
            (|c| c.region_margin_m = -1.0, neg("region_margin_m", -1.0)),
            (
                |c| c.uncertainty_factor = f64::INFINITY,
                NonFinite {
                    field: "uncertainty_factor",
                },
            ),
            (|c| c.start_distance = 0.0, nonpos("start_distance", 0.0)),
            (
                |c| c.start_relative_speed = -1.0,
                nonpos("start_relative_speed", -1.0),
            ),
            (|c| c.abort_distance = 0.0, nonpos("abort_distance", 0.0)),
            (
                |c| c.abort_relative_speed = 0.0,
                nonpos("abort_relative_speed", 0.0),
            ),
            (
                |c| c.abort_height_margin = -1.0,
                neg("abort_height_margin", -1.0),
            ),
            (
                |c| c.abort_distance = 2.0,
                bad("abort_distance", "must be at least start_distance"),
            ),
            (
                |c| c.abort_relative_speed = 1.0,
                bad(
                    "abort_relative_speed",
                    "must be at least start_relative_speed",
                ),
            ),
        ]
    }

    /// The go-around's and the relative lock's checks ([`LandingConfig::validate_go_around`]), in their order.
    fn go_around_faults() -> Vec<Fault> {
        use ConfigError::NonFinite;
        vec![
            (
                |c| c.go_around_height = 0.0,
                nonpos("go_around_height", 0.0),
            ),
            (
                |c| c.go_around_height = 1.0,
                bad("go_around_height", "must be at least h_safe"),
            ),
            (
                |c| c.go_around_climb_rate = 0.0,
                nonpos("go_around_climb_rate", 0.0),
            ),
            (
                |c| c.go_around_gain = f64::NAN,
                NonFinite {
                    field: "go_around_gain",
                },
            ),
            (|c| c.retry_delay_s = -1.0, neg("retry_delay_s", -1.0)),
            (
                |c| c.relative_lock_timeout_s = 0.0,
                nonpos("relative_lock_timeout_s", 0.0),
            ),
            (
                |c| c.relative_lock_hold_s = -1.0,
                neg("relative_lock_hold_s", -1.0),
            ),
            (
                |c| c.lost_lock_margin_m = -1.0,
                neg("lost_lock_margin_m", -1.0),
            ),
            (
                |c| c.lost_lock_margin_mps = -1.0,
                neg("lost_lock_margin_mps", -1.0),
            ),
            (
                |c| c.nominal_deck_height = f64::INFINITY,
                NonFinite {
                    field: "nominal_deck_height",
                },
            ),
        ]
    }

    /// The limits' checks ([`LandingConfig::validate_limits`]), in their order.
    fn limits_faults() -> Vec<Fault> {
        vec![
            (|c| c.limits.tilt_max = 0.0, nonpos("limits.tilt_max", 0.0)),
            (
                |c| c.limits.yaw_rate_max = 0.0,
                nonpos("limits.yaw_rate_max", 0.0),
            ),
            (
                |c| c.limits.w_cmd_max = 0.0,
                nonpos("limits.w_cmd_max", 0.0),
            ),
            (
                |c| c.limits.boat_thrust_max = 0.0,
                nonpos("limits.boat_thrust_max", 0.0),
            ),
            (
                |c| c.limits.boat_yaw_rate_max = 0.0,
                nonpos("limits.boat_yaw_rate_max", 0.0),
            ),
            (
                |c| c.limits.w_cmd_min = 0.0,
                bad("limits.w_cmd_min", NEGATIVE),
            ),
            (
                |c| c.limits.boat_thrust_min = 0.5,
                bad("limits.boat_thrust_min", NOT_POSITIVE),
            ),
            (
                |c| c.go_around_climb_rate = 6.0,
                bad("go_around_climb_rate", "must not exceed limits.w_cmd_max"),
            ),
        ]
    }

    #[test]
    fn every_check_names_its_field_and_the_first_broken_one_is_reported() {
        // each fault alone
        for (i, (break_it, expected)) in faults_in_check_order().into_iter().enumerate() {
            let mut c = LandingConfig::default();
            break_it(&mut c);
            assert_eq!(c.validate(), Err(expected), "fault {i}");
        }
        // the faults added from the last check to the first: each time the one just added,
        // the earliest, is the one reported
        let mut c = LandingConfig::default();
        for (i, (break_it, expected)) in faults_in_check_order().into_iter().enumerate().rev() {
            break_it(&mut c);
            assert_eq!(c.validate(), Err(expected), "fault {i} with the later ones");
        }
        let c = LandingConfig {
            bin_factor: 1.5,
            ..Default::default()
        };
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "configuration field `bin_factor` is inconsistent: d_bin must not exceed d_safe"
        );
    }

    #[test]
    fn the_limits_of_the_relations_are_allowed() {
        let mut c = LandingConfig::default();
        c.region.d_land = 0.0;
        c.touchdown.k1 = 0.0;
        c.touchdown.w_min_land = 0.0;
        c.bin_factor = 1.0;
        c.abort_distance = c.start_distance;
        c.abort_relative_speed = c.start_relative_speed;
        c.go_around_height = c.region.h_safe;
        c.retry_delay_s = 0.0;
        c.limits.boat_thrust_min = 0.0;
        c.go_around_climb_rate = c.limits.w_cmd_max;
        c.nominal_deck_height = -3.0;
        assert_eq!(c.validate(), Ok(()));
    }
}
