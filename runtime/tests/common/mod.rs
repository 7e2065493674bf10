//! Synthetic truth for the estimator tests: seeded, deterministic simulations of both vehicles
//! and their sensors. The truth integrates the same models as the filters (RK4 at 1 kHz, five
//! times finer than the filter's 200 Hz grid) with Euler–Maruyama process noise of the
//! densities the filters assume, and samples sensors with the configured noise.
#![allow(dead_code)]

use mpcgen_runtime::estimation::*;
use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

/// Truth integration step (s).
pub const TICK: f64 = 0.001;
/// Truth ticks per filter step.
pub const TICKS_PER_STEP: u64 = 5;
/// Filter prediction period (s).
pub const DT: f64 = TICK * TICKS_PER_STEP as f64;

/// Seeded Gaussian noise source.
pub struct Noise(StdRng);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(StdRng::seed_from_u64(seed))
    }
    pub fn gauss(&mut self, sigma: f64) -> f64 {
        let n: f64 = self.0.sample(StandardNormal);
        sigma * n
    }
    pub fn uniform(&mut self) -> f64 {
        self.0.random::<f64>()
    }
}

/// Ticks between samples of a sensor at `rate_hz`.
pub fn period_ticks(rate_hz: f64) -> u64 {
    (1.0 / (rate_hz * TICK)).round() as u64
}

/// Commands flown in the drone scenarios: gentle, persistent excitation.
pub fn drone_input(t: f64) -> SVector<f64, DRONE_NU> {
    SVector::<f64, DRONE_NU>::new(
        0.10 * (0.5 * t).sin(),
        0.08 * (0.3 * t + 1.0).sin(),
        0.20 * (0.2 * t).sin(),
        0.5 * (0.25 * t).sin(),
    )
}

/// Commands of the boat in the scenarios: cruising at ~8 m/s with slow turns.
pub fn boat_input(t: f64) -> SVector<f64, BOAT_NU> {
    SVector::<f64, BOAT_NU>::new(0.8 + 0.3 * (0.1 * t).sin(), 0.05 * (0.05 * t).sin())
}

/// One filter step of a scenario: truth at the step's end, the input held over it and the
/// measurements taken during it (timestamps in `(t − DT, t]`).
#[derive(Clone)]
pub struct Step<const N: usize, const U: usize, M> {
    pub t: f64,
    pub truth: SVector<f64, N>,
    pub u: SVector<f64, U>,
    pub measurements: Vec<M>,
}

/// A simulated run of one vehicle.
pub struct Scenario<const N: usize, const U: usize, M> {
    pub x0: SVector<f64, N>,
    pub steps: Vec<Step<N, U, M>>,
}

/// Options of a drone scenario.
pub struct DroneScenario<'a> {
    pub model: DroneModel,
    pub duration: f64,
    pub seed: u64,
    /// Process noise in the truth (velocities, angle rates, disturbance random walk).
    pub process_noise: bool,
    /// If given, the truth's external acceleration is set to this function of time.
    pub disturbance: Option<&'a dyn Fn(f64) -> Vector3<f64>>,
    pub x0: SVector<f64, DRONE_NX>,
}

pub fn drone_x0() -> SVector<f64, DRONE_NX> {
    let mut x = SVector::<f64, DRONE_NX>::zeros();
    x[drone_idx::Z] = 10.0;
    x[drone_idx::VX] = 1.0;
    x
}

pub fn drone_p0() -> SMatrix<f64, DRONE_NX, DRONE_NX> {
    let mut d = SVector::<f64, DRONE_NX>::from_element(0.0);
    for i in 0..3 {
        d[i] = 0.5f64.powi(2);
        d[3 + i] = 0.3f64.powi(2);
    }
    for i in [drone_idx::PHI, drone_idx::THETA, drone_idx::PSI] {
        d[i] = 0.05f64.powi(2);
    }
    for i in [
        drone_idx::PHI_RATE,
        drone_idx::THETA_RATE,
        drone_idx::PSI_RATE,
    ] {
        d[i] = 0.05f64.powi(2);
    }
    for i in [drone_idx::AX, drone_idx::AY, drone_idx::AZ] {
        d[i] = 0.3f64.powi(2);
    }
    SMatrix::from_diagonal(&d)
}

/// Draws an initial truth around the filter's initial estimate with covariance `p0` (diagonal).
pub fn sample_around<const N: usize>(
    x: &SVector<f64, N>,
    p0: &SMatrix<f64, N, N>,
    noise: &mut Noise,
) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|i, _| x[i] + noise.gauss(p0[(i, i)].sqrt()))
}

pub fn simulate_drone(sc: &DroneScenario) -> Scenario<DRONE_NX, DRONE_NU, DroneMeasurement> {
    let model = &sc.model;
    let s = model.sensors;
    let mut proc = Noise::new(sc.seed.wrapping_mul(7919).wrapping_add(1));
    let mut meas = Noise::new(sc.seed.wrapping_mul(104729).wrapping_add(2));
    let q = model.noise.diagonal();
    let imu_p = period_ticks(s.imu_rate_hz);
    let gnss_p = period_ticks(s.gnss_rate_hz);
    let baro_p = period_ticks(s.baro_rate_hz);
    // GNSS and barometer are not aligned with the filter grid: they exercise the sub-steps.
    let gnss_off = 3 % gnss_p;
    let baro_off = 7 % baro_p;
    let mut x = sc.x0;
    let n_steps = (sc.duration / DT).round() as u64;
    let mut steps = Vec::with_capacity(n_steps as usize);
    let mut tick = 0u64;
    for _ in 0..n_steps {
        let t_start = tick as f64 * TICK;
        let u = drone_input(t_start);
        let mut ms = Vec::new();
        for _ in 0..TICKS_PER_STEP {
            x = propagate(model, &x, &u, TICK);
            if sc.process_noise {
                for i in 0..DRONE_NX {
                    x[i] += proc.gauss((q[i] * TICK).sqrt());
                }
            }
            tick += 1;
            let t = tick as f64 * TICK;
            if let Some(d) = sc.disturbance {
                let a = d(t);
                x[drone_idx::AX] = a.x;
                x[drone_idx::AY] = a.y;
                x[drone_idx::AZ] = a.z;
            }
            if tick.is_multiple_of(imu_p) {
                let sa = s.imu_sigma_attitude;
                let sr = s.imu_sigma_rate;
                ms.push(DroneMeasurement::Imu(DroneImu {
                    t,
                    attitude: Vector3::new(
                        x[drone_idx::PHI] + meas.gauss(sa),
                        x[drone_idx::THETA] + meas.gauss(sa),
                        x[drone_idx::PSI] + meas.gauss(sa),
                    ),
                    rates: Vector3::new(
                        x[drone_idx::PHI_RATE] + meas.gauss(sr),
                        x[drone_idx::THETA_RATE] + meas.gauss(sr),
                        x[drone_idx::PSI_RATE] + meas.gauss(sr),
                    ),
                }));
            }
            if tick % gnss_p == gnss_off {
                let sp = s.gnss_sigma_position_xy;
                let sz = s.gnss_sigma_position_z;
                let sv = s.gnss_sigma_velocity;
                ms.push(DroneMeasurement::Gnss(DroneGnss {
                    t,
                    position: Vector3::new(
                        x[drone_idx::X] + meas.gauss(sp),
                        x[drone_idx::Y] + meas.gauss(sp),
                        x[drone_idx::Z] + meas.gauss(sz),
                    ),
                    velocity: Vector3::new(
                        x[drone_idx::VX] + meas.gauss(sv),
                        x[drone_idx::VY] + meas.gauss(sv),
                        x[drone_idx::W] + meas.gauss(sv),
                    ),
                }));
            }
            if tick % baro_p == baro_off {
                ms.push(DroneMeasurement::Baro(DroneBaro {
                    t,
                    altitude: x[drone_idx::Z] + meas.gauss(s.baro_sigma),
                }));
            }
        }
        steps.push(Step {
            t: tick as f64 * TICK,
            truth: x,
            u,
            measurements: ms,
        });
    }
    Scenario { x0: sc.x0, steps }
}

/// Options of a boat scenario.
pub struct BoatScenario<'a> {
    pub model: BoatModel,
    pub duration: f64,
    pub seed: u64,
    pub process_noise: bool,
    /// If given, the truth's drift is set to this function of time.
    pub drift: Option<&'a dyn Fn(f64) -> Vector2<f64>>,
    pub x0: SVector<f64, BOAT_NX>,
}

pub fn boat_x0() -> SVector<f64, BOAT_NX> {
    let mut x = SVector::<f64, BOAT_NX>::zeros();
    x[boat_idx::VX] = 6.0;
    x[boat_idx::PSI] = 0.3;
    x
}

pub fn boat_p0() -> SMatrix<f64, BOAT_NX, BOAT_NX> {
    SMatrix::from_diagonal(&SVector::<f64, BOAT_NX>::from_column_slice(&[
        1.0, 1.0, 0.25, 0.25, 0.01, 0.0025, 0.01, 0.01,
    ]))
}

pub fn simulate_boat(sc: &BoatScenario) -> Scenario<BOAT_NX, BOAT_NU, BoatMeasurement> {
    let model = &sc.model;
    let s = model.sensors;
    let mut proc = Noise::new(sc.seed.wrapping_mul(7919).wrapping_add(3));
    let mut meas = Noise::new(sc.seed.wrapping_mul(104729).wrapping_add(4));
    let q = model.noise.diagonal();
    let gnss_p = period_ticks(s.gnss_rate_hz);
    let imu_p = period_ticks(s.imu_rate_hz);
    let gnss_off = 2 % gnss_p;
    let mut x = sc.x0;
    let n_steps = (sc.duration / DT).round() as u64;
    let mut steps = Vec::with_capacity(n_steps as usize);
    let mut tick = 0u64;
    for _ in 0..n_steps {
        let u = boat_input(tick as f64 * TICK);
        let mut ms = Vec::new();
        for _ in 0..TICKS_PER_STEP {
            x = propagate(model, &x, &u, TICK);
            if sc.process_noise {
                for i in 0..BOAT_NX {
                    x[i] += proc.gauss((q[i] * TICK).sqrt());
                }
            }
            tick += 1;
            let t = tick as f64 * TICK;
            if let Some(d) = sc.drift {
                let a = d(t);
                x[boat_idx::DX] = a.x;
                x[boat_idx::DY] = a.y;
            }
            if tick % gnss_p == gnss_off {
                let sp = s.gnss_sigma_position;
                let sv = s.gnss_sigma_velocity;
                ms.push(BoatMeasurement::Gnss(BoatGnss {
                    t,
                    position: Vector2::new(
                        x[boat_idx::X] + meas.gauss(sp),
                        x[boat_idx::Y] + meas.gauss(sp),
                    ),
                    velocity: Vector2::new(
                        x[boat_idx::VX] + meas.gauss(sv),
                        x[boat_idx::VY] + meas.gauss(sv),
                    ),
                }));
            }
            if tick.is_multiple_of(imu_p) {
                // The accelerometer reads the model acceleration (the white process noise is
                // what the model leaves out, as the filter assumes).
                let a = model.acceleration(&x, &u);
                let sa = s.imu_sigma_accel;
                ms.push(BoatMeasurement::Imu(BoatImu {
                    t,
                    heading: x[boat_idx::PSI] + meas.gauss(s.imu_sigma_heading),
                    yaw_rate: x[boat_idx::PSI_RATE] + meas.gauss(s.imu_sigma_yaw_rate),
                    accel: Vector2::new(a.x + meas.gauss(sa), a.y + meas.gauss(sa)),
                }));
            }
        }
        steps.push(Step {
            t: tick as f64 * TICK,
            truth: x,
            u,
            measurements: ms,
        });
    }
    Scenario { x0: sc.x0, steps }
}

/// Runs a filter over a scenario with on-time delivery, calling `observe` after every step.
pub fn run_on_time<Mo, const N: usize, const U: usize>(
    filter: &mut VehicleFilter<Mo, N, U>,
    sc: &Scenario<N, U, Mo::Measurement>,
    mut observe: impl FnMut(&Step<N, U, Mo::Measurement>, &VehicleFilter<Mo, N, U>),
) where
    Mo: VehicleModel<N, U>,
{
    for st in &sc.steps {
        for m in &st.measurements {
            filter.push(*m).expect("on-time measurement accepted");
        }
        filter.predict_to(st.t, &st.u).expect("finite input");
        observe(st, filter);
    }
}

/// Normalised estimation error squared, with the angle components in `angles` wrapped.
pub fn nees<const N: usize>(
    truth: &SVector<f64, N>,
    est: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
    angles: &[usize],
) -> f64 {
    let mut e = truth - est;
    for &i in angles {
        e[i] =
            (e[i] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    }
    let chol = p.cholesky().expect("covariance positive definite");
    e.dot(&chol.solve(&e))
}

/// Chi-square quantile by the Wilson–Hilferty approximation (`z` a standard normal quantile).
pub fn chi2_quantile(dof: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * dof);
    dof * (1.0 - a + z * a.sqrt()).powi(3)
}

/// Root mean square.
pub fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}
