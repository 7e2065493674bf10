//! Generic extended Kalman filter core with partial updates.
//!
//! The core knows nothing about vehicles: it holds a state `x` and covariance `P` of static size
//! `N`, propagates them with a caller-supplied discrete transition and Jacobian, and corrects
//! them with measurements of any static size `M`, i.e. with whichever subset of the state a
//! sensor observes ("partial update"). The covariance update is in Joseph form,
//! `P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ`, which stays symmetric positive semi-definite for any
//! gain, and `P` is re-symmetrised after every step. Innovations whose normalised squared size
//! (NIS) exceeds a chi-square gate are rejected and counted.
//!
//! Everything is stack allocated (`SMatrix`), so no call allocates.

use nalgebra::{SMatrix, SVector};
use num_dual::{DualNum, DualSVec64, jacobian};

use super::error::NumericalError;

/// What happened to one measurement passed to [`Ekf::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// The measurement corrected the state. `nis` is `yᵀ S⁻¹ y`.
    Accepted {
        /// Normalised innovation squared.
        nis: f64,
    },
    /// The innovation was beyond the gate; state and covariance are unchanged.
    Gated {
        /// Normalised innovation squared.
        nis: f64,
    },
}

/// Chi-square gate threshold for an `m`-dimensional innovation.
///
/// `sigma` is the gate expressed as a one-dimensional normal quantile (e.g. 5 for "5 σ"); the
/// threshold is the chi-square quantile of the same tail probability with `m` degrees of
/// freedom, by the Wilson–Hilferty approximation (exact to a few percent for m ≥ 1). For
/// `m = 1` it is close to `sigma²`. An infinite `sigma` disables the gate.
pub fn chi_square_gate(m: usize, sigma: f64) -> f64 {
    if sigma.is_infinite() {
        return f64::INFINITY;
    }
    let m = m as f64;
    let a = 2.0 / (9.0 * m);
    let c = 1.0 - a + sigma * a.sqrt();
    m * c * c * c
}

/// Extended Kalman filter state of dimension `N`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ekf<const N: usize> {
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
}

impl<const N: usize> Ekf<N> {
    /// Creates a filter from an initial state and covariance.
    ///
    /// Fails if either holds a non-finite value or `p0` is not symmetric positive definite.
    pub fn new(x0: SVector<f64, N>, p0: SMatrix<f64, N, N>) -> Result<Self, NumericalError> {
        if !x0.iter().all(|v| v.is_finite()) || !p0.iter().all(|v| v.is_finite()) {
            return Err(NumericalError::NonFiniteResult);
        }
        let asym = (p0 - p0.transpose()).abs().max();
        if asym > 1e-9 * (1.0 + p0.abs().max()) || p0.cholesky().is_none() {
            return Err(NumericalError::CovarianceNotPositiveDefinite);
        }
        Ok(Self { x: x0, p: p0 })
    }

    /// The state estimate.
    pub fn state(&self) -> &SVector<f64, N> {
        &self.x
    }

    /// The estimate's covariance.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.p
    }

    /// Prediction: replaces the state by `x_next` (the transition of the old state) and the
    /// covariance by `F P Fᵀ + Q`, then re-symmetrises it.
    pub fn predict(
        &mut self,
        x_next: SVector<f64, N>,
        f: &SMatrix<f64, N, N>,
        q: &SMatrix<f64, N, N>,
    ) {
        self.x = x_next;
        let p = f * self.p * f.transpose() + q;
        self.p = (p + p.transpose()) * 0.5;
    }

    /// Partial update with an `M`-dimensional measurement.
    ///
    /// `innovation` is `z − h(x)` (with angles already wrapped), `h` the measurement Jacobian
    /// `∂h/∂x` at the current state and `r` the measurement noise covariance. `gate` is the NIS
    /// threshold (see [`chi_square_gate`]). On a gated innovation, or on any numerical failure,
    /// the filter is left untouched.
    pub fn update<const M: usize>(
        &mut self,
        innovation: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        gate: f64,
    ) -> Result<UpdateOutcome, NumericalError> {
        let ph_t = self.p * h.transpose();
        let s = h * ph_t + r;
        let s = (s + s.transpose()) * 0.5;
        let chol = s
            .cholesky()
            .ok_or(NumericalError::InnovationNotPositiveDefinite)?;
        let s_inv_y = chol.solve(innovation);
        let nis = innovation.dot(&s_inv_y);
        if !nis.is_finite() {
            return Err(NumericalError::NonFiniteResult);
        }
        if nis > gate {
            return Ok(UpdateOutcome::Gated { nis });
        }
        // K = P Hᵀ S⁻¹, computed as (S⁻¹ H P)ᵀ to use the Cholesky factor.
        let k: SMatrix<f64, N, M> = chol.solve(&ph_t.transpose()).transpose();
        let x = self.x + k * innovation;
        let i_kh = SMatrix::<f64, N, N>::identity() - k * h;
        let p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
        let p = (p + p.transpose()) * 0.5;
        if !x.iter().all(|v| v.is_finite()) || !p.iter().all(|v| v.is_finite()) {
            return Err(NumericalError::NonFiniteResult);
        }
        self.x = x;
        self.p = p;
        Ok(UpdateOutcome::Accepted { nis })
    }
}

/// One classical fourth-order Runge–Kutta step of `ẋ = f(x)` with step `dt`, generic over the
/// number type so that the same code yields values (`f64`) and Jacobians (dual numbers).
pub fn rk4_step<D, const N: usize>(
    f: impl Fn(&SVector<D, N>) -> SVector<D, N>,
    x: &SVector<D, N>,
    dt: f64,
) -> SVector<D, N>
where
    D: DualNum<Primitive = f64> + Copy,
{
    let axpy = |a: &SVector<D, N>, b: &SVector<D, N>, s: f64| {
        SVector::<D, N>::from_fn(|i, _| a[i] + b[i] * s)
    };
    let k1 = f(x);
    let k2 = f(&axpy(x, &k1, 0.5 * dt));
    let k3 = f(&axpy(x, &k2, 0.5 * dt));
    let k4 = f(&axpy(x, &k3, dt));
    SVector::<D, N>::from_fn(|i, _| x[i] + (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (dt / 6.0))
}

/// A continuous-time process model `ẋ = f(x, u)` with `N` states and `U` known inputs.
pub trait ProcessModel<const N: usize, const U: usize> {
    /// The state derivative, generic over dual numbers for automatic Jacobians.
    fn derivative<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, N>,
        u: &SVector<f64, U>,
    ) -> SVector<D, N>;

    /// Continuous-time white process noise spectral densities (diagonal of `Q_c`).
    fn process_noise_density(&self) -> SVector<f64, N>;
}

/// Discrete transition of a [`ProcessModel`] over `dt`: the propagated state, its Jacobian
/// `F = ∂x⁺/∂x` (exact for the RK4 map, by forward-mode automatic differentiation) and the
/// discrete process noise `Q ≈ ½ (F Q_c Fᵀ + Q_c) dt`.
pub fn discretize<P, const N: usize, const U: usize>(
    model: &P,
    x: &SVector<f64, N>,
    u: &SVector<f64, U>,
    dt: f64,
) -> (SVector<f64, N>, SMatrix<f64, N, N>, SMatrix<f64, N, N>)
where
    P: ProcessModel<N, U>,
{
    let (x_next, f) = jacobian(
        |xd: SVector<DualSVec64<N>, N>| rk4_step(|s| model.derivative(s, u), &xd, dt),
        x,
    );
    let qc = SMatrix::<f64, N, N>::from_diagonal(&model.process_noise_density());
    let q = (f * qc * f.transpose() + qc) * (0.5 * dt);
    (x_next, f, q)
}

/// Propagates a state (no covariance) over `dt` with one RK4 step; used by simulators and
/// for cheap look-ahead.
pub fn propagate<P, const N: usize, const U: usize>(
    model: &P,
    x: &SVector<f64, N>,
    u: &SVector<f64, U>,
    dt: f64,
) -> SVector<f64, N>
where
    P: ProcessModel<N, U>,
{
    rk4_step(|s| model.derivative(s, u), x, dt)
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a % two_pi;
    if w > std::f64::consts::PI {
        w -= two_pi;
    } else if w <= -std::f64::consts::PI {
        w += two_pi;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gate_is_close_to_sigma_squared_in_one_dimension() {
        let g = chi_square_gate(1, 3.0);
        assert!((g - 9.0).abs() < 0.6, "gate {g}");
        // The chi-square quantile with 6 dof at the 3-sigma tail probability (0.00135) is
        // 21.74 (closed form for even dof); Wilson-Hilferty gives 21.93.
        let g6 = chi_square_gate(6, 3.0);
        assert!((g6 - 21.74).abs() < 0.3, "gate {g6}");
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for k in -20..20 {
            let a = 0.3 + k as f64 * std::f64::consts::TAU;
            assert!((wrap_angle(a) - 0.3).abs() < 1e-9);
        }
        assert!((wrap_angle(3.5) - (3.5 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
