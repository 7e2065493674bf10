//! The estimator one vehicle runs (paper Fig. 5): a filter of the drone, a filter of the boat
//! and the boat's heave, combined into a synchronised relative state for the MPCs.
//!
//! On the drone, the drone filter gets local sensor data and the boat filter gets the boat's
//! measurements relayed over the link (late); on the boat it is the other way round. Both
//! filters run on the same prediction grid, so their estimates refer to the same time. When
//! either has had no data for its staleness time, the combined state is not produced (see
//! [`CooperativeEstimator::combined`]).

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector3};

use super::boat_model::{BOAT_NU, BOAT_NX, BoatModel, boat_idx};
use super::drone_model::{DRONE_NU, DRONE_NX, DroneModel, drone_idx};
use super::error::{ConfigError, HeaveError, MeasurementError, StepError};
use super::heave::{
    DeckHeightFix, DeckPoint, HeaveConfig, HeaveEstimate, HeaveEstimator, HeaveSample,
};
use super::sensors::{
    BoatMeasurement, BoatPositionFix, BoatRange, DroneMeasurement, MarkerObservation, UwbRange,
    all_finite,
};
use super::vehicle_filter::{FilterConfig, VehicleFilter};

/// The drone's filter.
pub type DroneFilter = VehicleFilter<DroneModel, DRONE_NX, DRONE_NU>;
/// A boat filter.
pub type BoatFilter = VehicleFilter<BoatModel, BOAT_NX, BOAT_NU>;

/// Which vehicle the estimator runs on, i.e. which filter is "own" and which is "other".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Runs on the drone: the boat's data comes over the link.
    OnDrone,
    /// Runs on the boat: the drone's data comes over the link.
    OnBoat,
}

/// Everything a [`CooperativeEstimator`] is configured with. The default has both filters on
/// the default 200 Hz grid; the boat's GNSS comes at 1 Hz, but its IMU at 20 Hz keeps the link
/// from going stale.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EstimatorConfig {
    /// Drone model, process noise and sensors.
    pub drone_model: DroneModel,
    /// Boat model, process noise and sensors.
    pub boat_model: BoatModel,
    /// Timing of the drone filter.
    pub drone_filter: FilterConfig,
    /// Timing of the boat filter; `dt` must equal the drone filter's.
    pub boat_filter: FilterConfig,
    /// Heave estimator.
    pub heave: HeaveConfig,
}

/// The disturbance estimates handed to the MPCs as online parameters (offset-free MPC).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceParameters {
    /// External acceleration on the drone `a_ext` (m/s²), added to its velocity dynamics.
    pub drone_external_accel: Vector3<f64>,
    /// Drift acceleration on the boat (m/s²), added to its velocity dynamics.
    pub boat_drift: Vector2<f64>,
}

/// The synchronised estimate of both vehicles and their relative state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CombinedState {
    /// Time of the estimate (s).
    pub t: f64,
    /// Horizontal position of the drone relative to the boat, `p − p_b` (m).
    pub relative_position: Vector2<f64>,
    /// Horizontal velocity of the drone relative to the boat (m/s).
    pub relative_velocity: Vector2<f64>,
    /// Covariance of `relative_position` (the two filters are independent, so it is the sum of
    /// the marginals).
    pub relative_position_covariance: Matrix2<f64>,
    /// Drone height above the deck, if a heave estimate exists (m).
    pub height_above_deck: Option<f64>,
    /// Drone vertical velocity relative to the deck, if a heave estimate exists (m/s).
    pub relative_vertical_velocity: Option<f64>,
    /// Drone position (m).
    pub drone_position: Vector3<f64>,
    /// Drone velocity (m/s).
    pub drone_velocity: Vector3<f64>,
    /// Drone attitude φ, θ, ψ (rad).
    pub drone_attitude: Vector3<f64>,
    /// Boat position (m).
    pub boat_position: Vector2<f64>,
    /// Boat velocity (m/s).
    pub boat_velocity: Vector2<f64>,
    /// Boat heading (rad).
    pub boat_heading: f64,
    /// Drone external acceleration (wind) estimate (m/s²).
    pub drone_wind: Vector3<f64>,
    /// Boat drift estimate (m/s²).
    pub boat_drift: Vector2<f64>,
    /// Whether both vehicles' estimates are reliable (data fresher than the staleness time).
    pub reliable: bool,
}

/// Why [`CooperativeEstimator::combined`] produced no combined state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unreliable {
    /// Whether the drone estimate is stale.
    pub drone_stale: bool,
    /// Whether the boat estimate is stale.
    pub boat_stale: bool,
    /// Age of the newest drone data (s, ∞ if none).
    pub drone_data_age: f64,
    /// Age of the newest boat data (s, ∞ if none).
    pub boat_data_age: f64,
}

impl core::fmt::Display for Unreliable {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "combined state unreliable: drone data {:.3} s old{}, boat data {:.3} s old{}",
            self.drone_data_age,
            if self.drone_stale { " (stale)" } else { "" },
            self.boat_data_age,
            if self.boat_stale { " (stale)" } else { "" },
        )
    }
}

impl std::error::Error for Unreliable {}

/// A vehicle's estimator of both vehicles (paper Fig. 5).
#[derive(Debug)]
pub struct CooperativeEstimator {
    role: Role,
    drone: DroneFilter,
    boat: BoatFilter,
    heave: HeaveEstimator,
    /// Time of the newest relative deck height fix taken into the heave fit (s; −∞ before
    /// one).
    last_relative_fix: f64,
}

impl CooperativeEstimator {
    /// Creates the estimator at time `t0` from initial estimates and covariances of both
    /// vehicles. Fails on any invalid configuration.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        role: Role,
        config: EstimatorConfig,
        t0: f64,
        drone_x0: SVector<f64, DRONE_NX>,
        drone_p0: SMatrix<f64, DRONE_NX, DRONE_NX>,
        boat_x0: SVector<f64, BOAT_NX>,
        boat_p0: SMatrix<f64, BOAT_NX, BOAT_NX>,
    ) -> Result<Self, ConfigError> {
        if config.drone_filter.dt != config.boat_filter.dt {
            return Err(ConfigError::Inconsistent {
                field: "boat_filter.dt",
                reason: "both filters must run on the same prediction grid",
            });
        }
        Ok(Self {
            role,
            drone: VehicleFilter::new(
                config.drone_model,
                config.drone_filter,
                t0,
                drone_x0,
                drone_p0,
            )?,
            boat: VehicleFilter::new(config.boat_model, config.boat_filter, t0, boat_x0, boat_p0)?,
            heave: HeaveEstimator::new(config.heave)?,
            last_relative_fix: f64::NEG_INFINITY,
        })
    }

    /// Which vehicle this estimator runs on.
    pub fn role(&self) -> Role {
        self.role
    }

    /// The drone filter.
    pub fn drone(&self) -> &DroneFilter {
        &self.drone
    }

    /// The boat filter.
    pub fn boat(&self) -> &BoatFilter {
        &self.boat
    }

    /// The heave estimator.
    pub fn heave(&self) -> &HeaveEstimator {
        &self.heave
    }

    /// Hands a drone measurement (local or relayed) to the drone filter.
    pub fn push_drone(&mut self, m: DroneMeasurement) -> Result<(), MeasurementError> {
        self.drone.push(m)
    }

    /// Hands a boat measurement (local or relayed) to the boat filter.
    pub fn push_boat(&mut self, m: BoatMeasurement) -> Result<(), MeasurementError> {
        self.boat.push(m)
    }

    /// Hands the drone's observation of the deck marker (the platform centre relative to the
    /// drone, in the drone's body frame) to the boat filter, on the drone: the drone's own
    /// estimate at the observation's time (attitude and position moved back along the estimated
    /// rates and velocity) turns it into a fix of the boat's position, with the marker's σ and
    /// the drone position's combined. The boat filter gates it like any measurement and
    /// re-propagates when it is older than data already applied (late-data replay), so the
    /// relative fixes and the link-delayed boat GNSS are fused consistently in time order.
    ///
    /// The marker's height below the drone, on the drone's estimated altitude at the frame's
    /// time, is also a fix of the deck height for the heave fit ([`Self::push_deck_fix`]),
    /// with the marker's σ and the drone altitude's combined: near the deck it is centimetres,
    /// where the boat's GNSS heights are decimetres to a metre.
    ///
    /// Refused (`MeasurementError::NonFinite`) for non-finite data, and
    /// ([`MeasurementError::WrongRole`]) on the boat, which has no marker camera.
    pub fn push_marker(&mut self, m: &MarkerObservation) -> Result<(), MeasurementError> {
        if self.role != Role::OnDrone {
            return Err(MeasurementError::WrongRole);
        }
        let finite = m.t.is_finite() && all_finite(m.offset_body.as_slice()) && m.sigma > 0.0;
        if !finite || !m.sigma.is_finite() {
            return Err(MeasurementError::NonFinite);
        }
        let x = self.drone.state();
        let p = self.drone.covariance();
        let back = self.drone.time() - m.t;
        // the attitude at the frame's time, back along the estimated rates
        let attitude = nalgebra::Rotation3::from_euler_angles(
            x[drone_idx::PHI] - x[drone_idx::PHI_RATE] * back,
            x[drone_idx::THETA] - x[drone_idx::THETA_RATE] * back,
            x[drone_idx::PSI] - x[drone_idx::PSI_RATE] * back,
        );
        let offset = attitude * m.offset_body;
        let position = Vector2::new(
            x[drone_idx::X] - x[drone_idx::VX] * back + offset.x,
            x[drone_idx::Y] - x[drone_idx::VY] * back + offset.y,
        );
        let drone_var = 0.5 * (p[(drone_idx::X, drone_idx::X)] + p[(drone_idx::Y, drone_idx::Y)]);
        let sigma = (m.sigma * m.sigma + drone_var.max(0.0)).sqrt();
        let altitude = x[drone_idx::Z] - x[drone_idx::W] * back;
        let altitude_var = p[(drone_idx::Z, drone_idx::Z)].max(0.0);
        let _ = self.push_deck_fix(DeckHeightFix {
            t: m.t,
            height: altitude + offset.z,
            sigma: (m.sigma * m.sigma + altitude_var).sqrt(),
        });
        self.boat.push(BoatMeasurement::Relative(BoatPositionFix {
            t: m.t,
            position,
            sigma,
        }))
    }

    /// Hands a deck height fix of a relative sensor to the heave estimator, gated against its
    /// prediction ([`HeaveEstimator::push_fix`]); a fix taken counts for the relative lock
    /// ([`Self::relative_fix_age`]).
    pub fn push_deck_fix(&mut self, f: DeckHeightFix) -> Result<(), HeaveError> {
        self.heave.push_fix(f)?;
        self.last_relative_fix = self.last_relative_fix.max(f.t);
        Ok(())
    }

    /// Time since the newest relative deck height fix taken into the heave fit (s, at the
    /// filters' time; ∞ before one): how long ago the relative sensor last saw the deck.
    pub fn relative_fix_age(&self) -> f64 {
        self.drone.time() - self.last_relative_fix
    }

    /// Hands a UWB range from the drone's tag to an anchor on the boat to the boat filter, on
    /// the drone, with the drone's estimated position at the range's time and the anchor's
    /// height above the drone from the deck estimate (the nominal deck height
    /// `nominal_deck_height` before one exists); the drone position's σ is added to the range's.
    /// Gated and time-ordered like the other boat measurements.
    ///
    /// When the drone is higher above the anchor than it is away from it horizontally (by
    /// the boat's estimate), the range is also a fix of the deck height
    /// ([`Self::push_deck_fix`]): `z − √(r² − ρ²) − z_anchor`, with σ from the range's, the
    /// horizontal distance's (`ρ/√(r² − ρ²)` times the relative position's σ) and the
    /// drone altitude's.
    pub fn push_uwb(
        &mut self,
        m: &UwbRange,
        nominal_deck_height: f64,
    ) -> Result<(), MeasurementError> {
        if self.role != Role::OnDrone {
            return Err(MeasurementError::WrongRole);
        }
        let ok = all_finite(&[m.t, m.range, m.sigma, nominal_deck_height])
            && all_finite(m.anchor.as_slice());
        if !ok || m.sigma <= 0.0 {
            return Err(MeasurementError::NonFinite);
        }
        let x = self.drone.state();
        let p = self.drone.covariance();
        let back = self.drone.time() - m.t;
        let drone_position = Vector2::new(
            x[drone_idx::X] - x[drone_idx::VX] * back,
            x[drone_idx::Y] - x[drone_idx::VY] * back,
        );
        let deck = self
            .heave
            .estimate()
            .map_or(nominal_deck_height, |e| e.deck_at(m.t).height);
        let vertical_offset = deck + m.anchor.z - (x[drone_idx::Z] - x[drone_idx::W] * back);
        let drone_var = 0.5 * (p[(drone_idx::X, drone_idx::X)] + p[(drone_idx::Y, drone_idx::Y)]);
        if let Some(f) =
            self.uwb_deck_fix(m, drone_position, x[drone_idx::Z] - x[drone_idx::W] * back)
        {
            let _ = self.push_deck_fix(f);
        }
        self.boat.push(BoatMeasurement::Range(BoatRange {
            t: m.t,
            anchor: m.anchor.xy(),
            drone_position,
            vertical_offset,
            range: m.range,
            sigma: (m.sigma * m.sigma + drone_var.max(0.0)).sqrt(),
        }))
    }

    /// The deck height a UWB range implies, when the geometry is steep enough (the vertical
    /// leg at least the horizontal one): see [`Self::push_uwb`].
    fn uwb_deck_fix(
        &self,
        m: &UwbRange,
        drone_position: Vector2<f64>,
        altitude: f64,
    ) -> Option<DeckHeightFix> {
        let xb = self.boat.state();
        let (s, c) = xb[boat_idx::PSI].sin_cos();
        let anchor = Vector2::new(
            xb[boat_idx::X] + c * m.anchor.x - s * m.anchor.y,
            xb[boat_idx::Y] + s * m.anchor.x + c * m.anchor.y,
        );
        let rho = (drone_position - anchor).norm();
        let vertical = (m.range * m.range - rho * rho).max(0.0).sqrt();
        if vertical < rho.max(1e-3) {
            return None;
        }
        let pd = self.drone.covariance();
        let pb = self.boat.covariance();
        let horizontal_var = 0.5
            * (pd[(drone_idx::X, drone_idx::X)]
                + pd[(drone_idx::Y, drone_idx::Y)]
                + pb[(boat_idx::X, boat_idx::X)]
                + pb[(boat_idx::Y, boat_idx::Y)]);
        let slope = rho / vertical;
        let range_gain = m.range / vertical;
        let var = (range_gain * m.sigma).powi(2)
            + slope * slope * horizontal_var.max(0.0)
            + pd[(drone_idx::Z, drone_idx::Z)].max(0.0);
        Some(DeckHeightFix {
            t: m.t,
            height: altitude - vertical - m.anchor.z,
            sigma: var.sqrt(),
        })
    }

    /// Hands a deck height / vertical acceleration sample to the heave estimator.
    pub fn push_heave(&mut self, s: HeaveSample) -> Result<(), HeaveError> {
        self.heave.push(s)
    }

    /// Re-runs the heave estimation on the buffered samples.
    pub fn update_heave(&mut self) -> Result<&HeaveEstimate, HeaveError> {
        self.heave.update()
    }

    /// Advances both filters to `t` with the inputs applied to each vehicle (the commands of
    /// the cooperative MPC, known on both vehicles).
    pub fn predict_to(
        &mut self,
        t: f64,
        u_drone: &SVector<f64, DRONE_NU>,
        u_boat: &SVector<f64, BOAT_NU>,
    ) -> Result<(), StepError> {
        self.drone.predict_to(t, u_drone)?;
        self.boat.predict_to(t, u_boat)?;
        Ok(())
    }

    /// Whether this vehicle's own estimate is reliable.
    pub fn own_reliable(&self) -> bool {
        match self.role {
            Role::OnDrone => self.drone.is_reliable(),
            Role::OnBoat => self.boat.is_reliable(),
        }
    }

    /// Whether the other vehicle's estimate is reliable.
    pub fn other_reliable(&self) -> bool {
        match self.role {
            Role::OnDrone => self.boat.is_reliable(),
            Role::OnBoat => self.drone.is_reliable(),
        }
    }

    /// The disturbance estimates for the MPCs' online parameters.
    pub fn disturbance_parameters(&self) -> DisturbanceParameters {
        DisturbanceParameters {
            drone_external_accel: DroneModel::disturbance(self.drone.state()),
            boat_drift: BoatModel::drift(self.boat.state()),
        }
    }

    /// Predicted deck height and vertical velocity at `t0 + i·dt` (see
    /// [`HeaveEstimator::predict`]).
    pub fn predict_deck(&self, t0: f64, dt: f64, out: &mut [DeckPoint]) -> Result<(), HeaveError> {
        self.heave.predict(t0, dt, out)
    }

    /// The largest standard deviations of the predicted deck height (m) and vertical velocity
    /// (m/s) at the times of `deck` (a prediction from [`Self::predict_deck`]); `None` before a
    /// heave estimate exists.
    pub fn deck_sigma(&self, deck: &[DeckPoint]) -> Option<[f64; 2]> {
        let e = self.heave.estimate()?;
        Some(deck.iter().fold([0.0f64; 2], |m, p| {
            let s = e.deck_sigma_at(p.t);
            [m[0].max(s[0]), m[1].max(s[1])]
        }))
    }

    /// The combined state, whatever the reliability (for logging); check `reliable`.
    pub fn snapshot(&self) -> CombinedState {
        let xd = self.drone.state();
        let xb = self.boat.state();
        let pd = self.drone.covariance();
        let pb = self.boat.covariance();
        let drone_position = DroneModel::position(xd);
        let drone_velocity = DroneModel::velocity(xd);
        let boat_position = BoatModel::position(xb);
        let boat_velocity = BoatModel::velocity(xb);
        let cov = pd
            .fixed_view::<2, 2>(drone_idx::X, drone_idx::X)
            .into_owned()
            + pb.fixed_view::<2, 2>(boat_idx::X, boat_idx::X).into_owned();
        let t = self.drone.time();
        let deck = self.heave.estimate().map(|e| e.deck_at(t));
        CombinedState {
            t,
            relative_position: drone_position.xy() - boat_position,
            relative_velocity: drone_velocity.xy() - boat_velocity,
            relative_position_covariance: cov,
            height_above_deck: deck.map(|d| drone_position.z - d.height),
            relative_vertical_velocity: deck.map(|d| drone_velocity.z - d.vertical_velocity),
            drone_position,
            drone_velocity,
            drone_attitude: Vector3::new(
                xd[drone_idx::PHI],
                xd[drone_idx::THETA],
                xd[drone_idx::PSI],
            ),
            boat_position,
            boat_velocity,
            boat_heading: xb[boat_idx::PSI],
            drone_wind: DroneModel::disturbance(xd),
            boat_drift: BoatModel::drift(xb),
            reliable: self.drone.is_reliable() && self.boat.is_reliable(),
        }
    }

    /// The combined relative state, produced only while both vehicles' estimates are reliable;
    /// otherwise says which one is stale.
    pub fn combined(&self) -> Result<CombinedState, Unreliable> {
        let s = self.snapshot();
        if s.reliable {
            Ok(s)
        } else {
            Err(Unreliable {
                drone_stale: !self.drone.is_reliable(),
                boat_stale: !self.boat.is_reliable(),
                drone_data_age: self.drone.data_age(),
                boat_data_age: self.boat.data_age(),
            })
        }
    }
}
