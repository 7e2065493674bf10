//! Boat model of Eq. 9 (planar motion driven by forward thrust and a first-order yaw-rate loop)
//! augmented with a horizontal drift disturbance (current, wind on the hull) for offset-free
//! MPC. The heave (vertical motion) is handled by the [`HeaveEstimator`](super::HeaveEstimator).
//!
//! State (8), see [`boat_idx`]: `x_b, y_b, vx_b, vy_b, ψ_b, ψ̇_b, dx, dy`. Inputs (2): forward
//! thrust acceleration `T_b` (m/s²) and yaw-rate command `ψ̇_cmd,b` (rad/s).
//!
//! ```text
//! [v̇x, v̇y] = T_b [cosψ_b, sinψ_b] − D_b [vx, vy] + [dx, dy]
//! ψ̈_b = (k ψ̇_cmd,b − ψ̇_b)/τ
//! ḋ = white noise
//! ```

use nalgebra::{SMatrix, SVector, Vector2};
use num_dual::DualNum;

use super::drone_model::selection_update;
use super::ekf::{Ekf, InnovationGate, ProcessModel, UpdateOutcome, wrap_angle};
use super::error::{ConfigError, NumericalError, check_non_negative, check_positive};
use super::sensors::{BoatMeasurement, BoatSensorConfig};
use super::vehicle_filter::VehicleModel;

/// Number of boat states.
pub const BOAT_NX: usize = 8;
/// Number of boat inputs.
pub const BOAT_NU: usize = 2;

/// Indices into the boat state vector.
pub mod boat_idx {
    /// East position (m).
    pub const X: usize = 0;
    /// North position (m).
    pub const Y: usize = 1;
    /// East velocity (m/s).
    pub const VX: usize = 2;
    /// North velocity (m/s).
    pub const VY: usize = 3;
    /// Heading ψ_b (rad).
    pub const PSI: usize = 4;
    /// Yaw rate ψ̇_b (rad/s).
    pub const PSI_RATE: usize = 5;
    /// Drift acceleration, east (m/s²).
    pub const DX: usize = 6;
    /// Drift acceleration, north (m/s²).
    pub const DY: usize = 7;
}

/// Physical parameters of the boat (landing-problem.md, CB90 class).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatParams {
    /// Yaw-rate gain k.
    pub k_psi: f64,
    /// Yaw-rate time constant τ (s).
    pub tau_psi: f64,
    /// Linear drag D_b = diag(dx, dy) (1/s).
    pub drag: [f64; 2],
}

impl Default for BoatParams {
    fn default() -> Self {
        Self {
            k_psi: 1.0,
            tau_psi: 1.5,
            drag: [0.1, 0.1],
        }
    }
}

impl BoatParams {
    /// Checks that the parameters are finite, the time constant positive, the drag non-negative.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("k_psi", self.k_psi)?;
        check_positive("tau_psi", self.tau_psi)?;
        check_non_negative("drag[0]", self.drag[0])?;
        check_non_negative("drag[1]", self.drag[1])?;
        Ok(())
    }
}

/// Continuous-time process noise densities of the boat filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatProcessNoise {
    /// On positions (m²/s).
    pub position: f64,
    /// On velocities (m²/s³).
    pub velocity: f64,
    /// On the heading (rad²/s).
    pub heading: f64,
    /// On the yaw rate (rad²/s³).
    pub yaw_rate: f64,
    /// Random walk of the drift acceleration (m²/s⁵). Currents and the wind on the hull change
    /// slowly (the default lets the drift wander by ~0.03 m/s² in 100 s).
    pub drift: f64,
}

impl Default for BoatProcessNoise {
    fn default() -> Self {
        Self {
            position: 1e-4,
            velocity: 1e-3,
            heading: 1e-6,
            yaw_rate: 1e-4,
            drift: 1e-5,
        }
    }
}

impl BoatProcessNoise {
    /// Checks that every density is finite and non-negative.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_non_negative("position", self.position)?;
        check_non_negative("velocity", self.velocity)?;
        check_non_negative("heading", self.heading)?;
        check_non_negative("yaw_rate", self.yaw_rate)?;
        check_non_negative("drift", self.drift)?;
        Ok(())
    }

    /// The densities as the diagonal of `Q_c`, in state order.
    pub fn diagonal(&self) -> SVector<f64, BOAT_NX> {
        SVector::<f64, BOAT_NX>::from_column_slice(&[
            self.position,
            self.position,
            self.velocity,
            self.velocity,
            self.heading,
            self.yaw_rate,
            self.drift,
            self.drift,
        ])
    }
}

/// The boat model and measurement functions used by a boat filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoatModel {
    /// Physical parameters.
    pub params: BoatParams,
    /// Process noise densities.
    pub noise: BoatProcessNoise,
    /// Sensor rates and noise.
    pub sensors: BoatSensorConfig,
    q_diag: SVector<f64, BOAT_NX>,
}

impl BoatModel {
    /// Builds a validated model.
    pub fn new(
        params: BoatParams,
        noise: BoatProcessNoise,
        sensors: BoatSensorConfig,
    ) -> Result<Self, ConfigError> {
        params.validate()?;
        noise.validate()?;
        sensors.validate()?;
        Ok(Self {
            params,
            noise,
            sensors,
            q_diag: noise.diagonal(),
        })
    }

    /// Position (x, y) of a state vector.
    pub fn position(x: &SVector<f64, BOAT_NX>) -> Vector2<f64> {
        Vector2::new(x[boat_idx::X], x[boat_idx::Y])
    }

    /// Velocity (vx, vy) of a state vector.
    pub fn velocity(x: &SVector<f64, BOAT_NX>) -> Vector2<f64> {
        Vector2::new(x[boat_idx::VX], x[boat_idx::VY])
    }

    /// Drift acceleration estimate (dx, dy) of a state vector.
    pub fn drift(x: &SVector<f64, BOAT_NX>) -> Vector2<f64> {
        Vector2::new(x[boat_idx::DX], x[boat_idx::DY])
    }

    /// Horizontal acceleration the model predicts for state `x` and inputs `u`, i.e. what the
    /// IMU's (rotated, gravity-free) accelerometer should read.
    pub fn acceleration(
        &self,
        x: &SVector<f64, BOAT_NX>,
        u: &SVector<f64, BOAT_NU>,
    ) -> Vector2<f64> {
        use boat_idx::*;
        let (s, c) = x[PSI].sin_cos();
        Vector2::new(
            c * u[0] - self.params.drag[0] * x[VX] + x[DX],
            s * u[0] - self.params.drag[1] * x[VY] + x[DY],
        )
    }
}

impl BoatModel {
    /// What the IMU should read for state `x` and inputs `u`: `[ψ, ψ̇, ax, ay]`.
    pub fn imu_prediction(
        &self,
        x: &SVector<f64, BOAT_NX>,
        u: &SVector<f64, BOAT_NU>,
    ) -> SVector<f64, 4> {
        let a = self.acceleration(x, u);
        SVector::<f64, 4>::new(x[boat_idx::PSI], x[boat_idx::PSI_RATE], a.x, a.y)
    }

    /// Jacobian of [`imu_prediction`](Self::imu_prediction) with respect to the state.
    pub fn imu_jacobian(
        &self,
        x: &SVector<f64, BOAT_NX>,
        u: &SVector<f64, BOAT_NU>,
    ) -> SMatrix<f64, 4, BOAT_NX> {
        use boat_idx::*;
        let (sn, cs) = x[PSI].sin_cos();
        let mut h = SMatrix::<f64, 4, BOAT_NX>::zeros();
        h[(0, PSI)] = 1.0;
        h[(1, PSI_RATE)] = 1.0;
        h[(2, PSI)] = -sn * u[0];
        h[(2, VX)] = -self.params.drag[0];
        h[(2, DX)] = 1.0;
        h[(3, PSI)] = cs * u[0];
        h[(3, VY)] = -self.params.drag[1];
        h[(3, DY)] = 1.0;
        h
    }
}

impl Default for BoatModel {
    fn default() -> Self {
        Self::new(
            BoatParams::default(),
            BoatProcessNoise::default(),
            BoatSensorConfig::default(),
        )
        .expect("default boat configuration is valid")
    }
}

impl ProcessModel<BOAT_NX, BOAT_NU> for BoatModel {
    fn derivative<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, BOAT_NX>,
        u: &SVector<f64, BOAT_NU>,
    ) -> SVector<D, BOAT_NX> {
        use boat_idx::*;
        let p = &self.params;
        let (s, c) = x[PSI].sin_cos();
        let mut dx = SVector::<D, BOAT_NX>::from_element(D::from(0.0));
        dx[X] = x[VX];
        dx[Y] = x[VY];
        dx[VX] = c * u[0] - x[VX] * p.drag[0] + x[DX];
        dx[VY] = s * u[0] - x[VY] * p.drag[1] + x[DY];
        dx[PSI] = x[PSI_RATE];
        dx[PSI_RATE] = (-x[PSI_RATE] + p.k_psi * u[1]) * (1.0 / p.tau_psi);
        dx
    }

    fn process_noise_density(&self) -> SVector<f64, BOAT_NX> {
        self.q_diag
    }
}

/// The EKF update of a UWB range: `r = |p_b + R(ψ_b) a − p_d, Δz|`, linearised in the boat's
/// position and heading (the drone's position is the measurement's, its σ already in `sigma`).
fn range_update(
    ekf: &mut Ekf<BOAT_NX>,
    m: &super::sensors::BoatRange,
    gate: &InnovationGate,
) -> Result<UpdateOutcome, NumericalError> {
    use boat_idx::*;
    let x = ekf.state();
    let (s, c) = x[PSI].sin_cos();
    let (ax, ay) = (m.anchor.x, m.anchor.y);
    let dx = x[X] + c * ax - s * ay - m.drone_position.x;
    let dy = x[Y] + s * ax + c * ay - m.drone_position.y;
    let predicted = (dx * dx + dy * dy + m.vertical_offset * m.vertical_offset).sqrt();
    if predicted < 1e-3 {
        return Err(NumericalError::InnovationNotPositiveDefinite);
    }
    let mut h = SMatrix::<f64, 1, BOAT_NX>::zeros();
    h[(0, X)] = dx / predicted;
    h[(0, Y)] = dy / predicted;
    h[(0, PSI)] = (dx * (-s * ax - c * ay) + dy * (c * ax - s * ay)) / predicted;
    let y = SVector::<f64, 1>::new(m.range - predicted);
    let r = SMatrix::<f64, 1, 1>::new(m.sigma * m.sigma);
    ekf.update(&y, &h, &r, gate.threshold(1))
}

impl VehicleModel<BOAT_NX, BOAT_NU> for BoatModel {
    type Measurement = BoatMeasurement;

    fn apply_measurement(
        &self,
        ekf: &mut Ekf<BOAT_NX>,
        m: &BoatMeasurement,
        u: &SVector<f64, BOAT_NU>,
        gate: &InnovationGate,
    ) -> Result<UpdateOutcome, NumericalError> {
        use boat_idx::*;
        let s = &self.sensors;
        match m {
            BoatMeasurement::Gnss(g) => {
                let z =
                    SVector::<f64, 4>::new(g.position.x, g.position.y, g.velocity.x, g.velocity.y);
                let sp = s.gnss_sigma_position;
                let sv = s.gnss_sigma_velocity;
                selection_update(ekf, &z, [X, Y, VX, VY], [sp, sp, sv, sv], [false; 4], gate)
            }
            BoatMeasurement::Imu(imu) => {
                // z = [ψ, ψ̇, ax, ay]; the accelerometer rows are nonlinear in ψ.
                let x = *ekf.state();
                let zp = self.imu_prediction(&x, u);
                let y = SVector::<f64, 4>::new(
                    wrap_angle(imu.heading - zp[0]),
                    imu.yaw_rate - zp[1],
                    imu.accel.x - zp[2],
                    imu.accel.y - zp[3],
                );
                let h = self.imu_jacobian(&x, u);
                let r = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::<f64, 4>::new(
                    s.imu_sigma_heading.powi(2),
                    s.imu_sigma_yaw_rate.powi(2),
                    s.imu_sigma_accel.powi(2),
                    s.imu_sigma_accel.powi(2),
                ));
                ekf.update(&y, &h, &r, gate.threshold(4))
            }
            BoatMeasurement::Relative(f) => {
                let z = SVector::<f64, 2>::new(f.position.x, f.position.y);
                selection_update(ekf, &z, [X, Y], [f.sigma, f.sigma], [false; 2], gate)
            }
            BoatMeasurement::Range(m) => range_update(ekf, m, gate),
        }
    }

    fn fastest_sensor_rate_hz(&self) -> f64 {
        self.sensors.fastest_rate_hz()
    }

    fn total_sensor_rate_hz(&self) -> f64 {
        self.sensors.total_rate_hz()
    }
}
