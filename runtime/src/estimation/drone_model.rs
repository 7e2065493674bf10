//! Quadcopter model of Eq. 2–8 with Table 1's parameters, augmented with an external
//! acceleration (wind) disturbance for offset-free MPC.
//!
//! State (15), see [`drone_idx`]: position `x, y, z`, velocity `vx, vy, w`, roll `φ, φ̇`, pitch
//! `θ, θ̇`, yaw `ψ, ψ̇`, and the external acceleration `a_ext = (ax, ay, az)`, modelled as a
//! random walk. Inputs (4, known to the estimator as the commands sent to the autopilot):
//! `φ_cmd, θ_cmd, ψ̇_cmd, w_cmd`.
//!
//! ```text
//! ẇ_cmd = (k_w w_cmd − w)/τ_w                       (vertical velocity loop, Eq. 2)
//! ẇ     = ẇ_cmd + az
//! [v̇x, v̇y] = (g + ẇ_cmd)·[cosψ tanθ + sinψ tanφ / cosθ,
//!                          sinψ tanθ − cosψ tanφ / cosθ] − D [vx, vy] + [ax, ay]
//! φ̈ = k_φ ω_φ² φ_cmd − 2 ξ_φ ω_φ φ̇ − ω_φ² φ                       (Eq. 4)
//! θ̈ = k_θ ω_θ² θ_cmd − 2 ξ_θ ω_θ θ̇ − ω_θ² θ                       (Eq. 5)
//! ψ̈ = (k_ψ ψ̇_cmd − ψ̇)/τ_ψ                                          (Eq. 6)
//! ȧ_ext = white noise
//! ```
//!
//! With wind of air velocity `v_w` acting through linear drag, `D (v − v_w) = D v − D v_w`, so
//! `a_ext = D v_w` captures a steady wind.

use nalgebra::{SMatrix, SVector, Vector3};
use num_dual::DualNum;

use super::ekf::{Ekf, InnovationGate, ProcessModel, UpdateOutcome, wrap_angle};
use super::error::{ConfigError, NumericalError, check_non_negative, check_positive};
use super::sensors::{DroneMeasurement, DroneSensorConfig};
use super::vehicle_filter::VehicleModel;

/// Number of drone states.
pub const DRONE_NX: usize = 15;
/// Number of drone inputs.
pub const DRONE_NU: usize = 4;

/// Indices into the drone state vector.
pub mod drone_idx {
    /// East position (m).
    pub const X: usize = 0;
    /// North position (m).
    pub const Y: usize = 1;
    /// Up position (m).
    pub const Z: usize = 2;
    /// East velocity (m/s).
    pub const VX: usize = 3;
    /// North velocity (m/s).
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
    /// Yaw ψ (rad).
    pub const PSI: usize = 10;
    /// Yaw rate ψ̇ (rad/s).
    pub const PSI_RATE: usize = 11;
    /// External acceleration, east (m/s²).
    pub const AX: usize = 12;
    /// External acceleration, north (m/s²).
    pub const AY: usize = 13;
    /// External acceleration, up (m/s²).
    pub const AZ: usize = 14;
}

/// Physical parameters of the drone (Table 1 and landing-problem.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneParams {
    /// Gravity (m/s²).
    pub g: f64,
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
    /// Linear horizontal drag D = diag(dx, dy) (1/s).
    pub drag: [f64; 2],
}

impl Default for DroneParams {
    fn default() -> Self {
        Self {
            g: 9.81,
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
            drag: [0.1, 0.1],
        }
    }
}

impl DroneParams {
    /// Checks that every parameter is finite, time constants and frequencies positive and the
    /// drag non-negative.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("g", self.g)?;
        check_positive("k_phi", self.k_phi)?;
        check_positive("omega_phi", self.omega_phi)?;
        check_positive("xi_phi", self.xi_phi)?;
        check_positive("k_theta", self.k_theta)?;
        check_positive("omega_theta", self.omega_theta)?;
        check_positive("xi_theta", self.xi_theta)?;
        check_positive("k_psi", self.k_psi)?;
        check_positive("tau_psi", self.tau_psi)?;
        check_positive("k_w", self.k_w)?;
        check_positive("tau_w", self.tau_w)?;
        check_non_negative("drag[0]", self.drag[0])?;
        check_non_negative("drag[1]", self.drag[1])?;
        Ok(())
    }
}

/// Continuous-time process noise densities of the drone filter (units: state unit² per second).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneProcessNoise {
    /// On positions (m²/s); small, keeps the model honest about integration error.
    pub position: f64,
    /// On the horizontal velocities: unmodelled acceleration (m²/s³).
    pub velocity: f64,
    /// On the vertical velocity: unmodelled vertical acceleration (m²/s³). The default equals
    /// the horizontal density (a filter that trusts its vertical model). When the vertical
    /// loop's numbers (k_w, τ_w of Table 1) are uncertain, a gain error ε turns every change
    /// Δw_cmd of the command into an unmodelled acceleration of about ε·Δw_cmd/τ_w, which the
    /// filter must follow from the GNSS velocity rather than its model:
    /// [`DroneProcessNoise::for_uncertain_vertical_loop`]. The price is a slower estimate of a
    /// constant `a_z`, which a velocity error then explains for longer.
    pub velocity_z: f64,
    /// On the angles (rad²/s).
    pub angle: f64,
    /// On the angle rates: unmodelled angular acceleration (rad²/s³).
    pub angle_rate: f64,
    /// Random walk of the horizontal external acceleration (m²/s⁵).
    pub disturbance_xy: f64,
    /// Random walk of the vertical external acceleration (m²/s⁵). Smaller than the horizontal
    /// one: vertical disturbances (thrust model error, battery sag, slow updrafts) change slowly,
    /// and the vertical-velocity loop absorbs them (a constant `az` only shifts `w` by `τ_w·az`),
    /// so they are weakly observable and a large density would leave the estimate noisy.
    pub disturbance_z: f64,
}

impl Default for DroneProcessNoise {
    fn default() -> Self {
        Self {
            position: 1e-6,
            velocity: 1e-4,
            velocity_z: 1e-4,
            angle: 1e-6,
            angle_rate: 0.01,
            disturbance_xy: 1e-3,
            disturbance_z: 3e-5,
        }
    }
}

impl DroneProcessNoise {
    /// Vertical-velocity density for a vertical loop whose k_w and τ_w are known to about
    /// ±15 %: 0.05 m²/s³ (with GNSS velocity σ = 0.05 m/s at 10 Hz, the filter follows the
    /// measured w with a bandwidth of about 14 rad/s and σ_w ≈ 0.03 m/s). In closed-loop
    /// landings with the plant's Table 1 numbers drawn ±15 % around the model's (drag ±30 %)
    /// it cut the runs that were not clean (sink-rate violations, touchdowns with the motors
    /// on) from 26 of 100 with the default density to 0 of 300, with the same back-off;
    /// 0.005–0.02 left 1–2 of 100.
    pub const UNCERTAIN_VERTICAL_LOOP: f64 = 0.05;

    /// The defaults with [`Self::UNCERTAIN_VERTICAL_LOOP`] on the vertical velocity: the tuning
    /// for flight, where the drone is never exactly its model.
    pub fn for_uncertain_vertical_loop() -> Self {
        Self {
            velocity_z: Self::UNCERTAIN_VERTICAL_LOOP,
            ..Self::default()
        }
    }

    /// Checks that every density is finite and non-negative.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_non_negative("position", self.position)?;
        check_non_negative("velocity", self.velocity)?;
        check_non_negative("velocity_z", self.velocity_z)?;
        check_non_negative("angle", self.angle)?;
        check_non_negative("angle_rate", self.angle_rate)?;
        check_non_negative("disturbance_xy", self.disturbance_xy)?;
        check_non_negative("disturbance_z", self.disturbance_z)?;
        Ok(())
    }

    /// The densities as the diagonal of `Q_c`, in state order.
    pub fn diagonal(&self) -> SVector<f64, DRONE_NX> {
        let mut q = SVector::<f64, DRONE_NX>::zeros();
        for i in [drone_idx::X, drone_idx::Y, drone_idx::Z] {
            q[i] = self.position;
        }
        q[drone_idx::VX] = self.velocity;
        q[drone_idx::VY] = self.velocity;
        q[drone_idx::W] = self.velocity_z;
        for i in [drone_idx::PHI, drone_idx::THETA, drone_idx::PSI] {
            q[i] = self.angle;
        }
        for i in [
            drone_idx::PHI_RATE,
            drone_idx::THETA_RATE,
            drone_idx::PSI_RATE,
        ] {
            q[i] = self.angle_rate;
        }
        q[drone_idx::AX] = self.disturbance_xy;
        q[drone_idx::AY] = self.disturbance_xy;
        q[drone_idx::AZ] = self.disturbance_z;
        q
    }
}

/// The drone model and measurement functions used by the drone's filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneModel {
    /// Physical parameters.
    pub params: DroneParams,
    /// Process noise densities.
    pub noise: DroneProcessNoise,
    /// Sensor rates and noise.
    pub sensors: DroneSensorConfig,
    q_diag: SVector<f64, DRONE_NX>,
}

impl DroneModel {
    /// Builds a validated model.
    pub fn new(
        params: DroneParams,
        noise: DroneProcessNoise,
        sensors: DroneSensorConfig,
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

    /// Position (x, y, z) of a state vector.
    pub fn position(x: &SVector<f64, DRONE_NX>) -> Vector3<f64> {
        Vector3::new(x[drone_idx::X], x[drone_idx::Y], x[drone_idx::Z])
    }

    /// Velocity (vx, vy, w) of a state vector.
    pub fn velocity(x: &SVector<f64, DRONE_NX>) -> Vector3<f64> {
        Vector3::new(x[drone_idx::VX], x[drone_idx::VY], x[drone_idx::W])
    }

    /// External acceleration estimate (ax, ay, az) of a state vector.
    pub fn disturbance(x: &SVector<f64, DRONE_NX>) -> Vector3<f64> {
        Vector3::new(x[drone_idx::AX], x[drone_idx::AY], x[drone_idx::AZ])
    }
}

impl Default for DroneModel {
    fn default() -> Self {
        Self::new(
            DroneParams::default(),
            DroneProcessNoise::default(),
            DroneSensorConfig::default(),
        )
        .expect("default drone configuration is valid")
    }
}

impl ProcessModel<DRONE_NX, DRONE_NU> for DroneModel {
    fn derivative<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, DRONE_NX>,
        u: &SVector<f64, DRONE_NU>,
    ) -> SVector<D, DRONE_NX> {
        use drone_idx::*;
        let p = &self.params;
        let (sphi, cphi) = x[PHI].sin_cos();
        let (stheta, ctheta) = x[THETA].sin_cos();
        let (spsi, cpsi) = x[PSI].sin_cos();
        let tan_theta = stheta / ctheta;
        let tan_phi = sphi / cphi;
        let wdot_cmd = (-x[W] + p.k_w * u[3]) * (1.0 / p.tau_w);
        let thrust = wdot_cmd + p.g;
        let mut dx = SVector::<D, DRONE_NX>::from_element(D::from(0.0));
        dx[X] = x[VX];
        dx[Y] = x[VY];
        dx[Z] = x[W];
        dx[VX] = thrust * (cpsi * tan_theta + spsi * tan_phi / ctheta) - x[VX] * p.drag[0] + x[AX];
        dx[VY] = thrust * (spsi * tan_theta - cpsi * tan_phi / ctheta) - x[VY] * p.drag[1] + x[AY];
        dx[W] = wdot_cmd + x[AZ];
        let wp2 = p.omega_phi * p.omega_phi;
        dx[PHI] = x[PHI_RATE];
        dx[PHI_RATE] =
            -x[PHI] * wp2 - x[PHI_RATE] * (2.0 * p.xi_phi * p.omega_phi) + p.k_phi * wp2 * u[0];
        let wt2 = p.omega_theta * p.omega_theta;
        dx[THETA] = x[THETA_RATE];
        dx[THETA_RATE] = -x[THETA] * wt2 - x[THETA_RATE] * (2.0 * p.xi_theta * p.omega_theta)
            + p.k_theta * wt2 * u[1];
        dx[PSI] = x[PSI_RATE];
        dx[PSI_RATE] = (-x[PSI_RATE] + p.k_psi * u[2]) * (1.0 / p.tau_psi);
        dx
    }

    fn process_noise_density(&self) -> SVector<f64, DRONE_NX> {
        self.q_diag
    }
}

/// Update with a measurement that observes states `idx` directly (`H` is a selection matrix),
/// with independent noise of standard deviations `sigma`; components flagged in `angle` have
/// their innovation wrapped to (−π, π].
pub(crate) fn selection_update<const N: usize, const M: usize>(
    ekf: &mut Ekf<N>,
    z: &SVector<f64, M>,
    idx: [usize; M],
    sigma: [f64; M],
    angle: [bool; M],
    gate: &InnovationGate,
) -> Result<UpdateOutcome, NumericalError> {
    let x = ekf.state();
    let mut h = SMatrix::<f64, M, N>::zeros();
    let mut r = SMatrix::<f64, M, M>::zeros();
    let mut y = SVector::<f64, M>::zeros();
    for j in 0..M {
        h[(j, idx[j])] = 1.0;
        r[(j, j)] = sigma[j] * sigma[j];
        let e = z[j] - x[idx[j]];
        y[j] = if angle[j] { wrap_angle(e) } else { e };
    }
    ekf.update(&y, &h, &r, gate.threshold(M))
}

impl VehicleModel<DRONE_NX, DRONE_NU> for DroneModel {
    type Measurement = DroneMeasurement;

    fn apply_measurement(
        &self,
        ekf: &mut Ekf<DRONE_NX>,
        m: &DroneMeasurement,
        _u: &SVector<f64, DRONE_NU>,
        gate: &InnovationGate,
    ) -> Result<UpdateOutcome, NumericalError> {
        use drone_idx::*;
        let s = &self.sensors;
        match m {
            DroneMeasurement::Imu(imu) => {
                let z = SVector::<f64, 6>::from_column_slice(&[
                    imu.attitude.x,
                    imu.attitude.y,
                    imu.attitude.z,
                    imu.rates.x,
                    imu.rates.y,
                    imu.rates.z,
                ]);
                let sa = s.imu_sigma_attitude;
                let sr = s.imu_sigma_rate;
                selection_update(
                    ekf,
                    &z,
                    [PHI, THETA, PSI, PHI_RATE, THETA_RATE, PSI_RATE],
                    [sa, sa, sa, sr, sr, sr],
                    [false, false, true, false, false, false],
                    gate,
                )
            }
            DroneMeasurement::Gnss(g) => {
                let z = SVector::<f64, 6>::from_column_slice(&[
                    g.position.x,
                    g.position.y,
                    g.position.z,
                    g.velocity.x,
                    g.velocity.y,
                    g.velocity.z,
                ]);
                let sp = s.gnss_sigma_position_xy;
                let sz = s.gnss_sigma_position_z;
                let sv = s.gnss_sigma_velocity;
                selection_update(
                    ekf,
                    &z,
                    [X, Y, Z, VX, VY, W],
                    [sp, sp, sz, sv, sv, sv],
                    [false; 6],
                    gate,
                )
            }
            DroneMeasurement::Baro(b) => selection_update(
                ekf,
                &SVector::<f64, 1>::new(b.altitude),
                [Z],
                [s.baro_sigma],
                [false],
                gate,
            ),
        }
    }

    fn fastest_sensor_rate_hz(&self) -> f64 {
        self.sensors.fastest_rate_hz()
    }

    fn total_sensor_rate_hz(&self) -> f64 {
        self.sensors.total_rate_hz()
    }
}
