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

/// `erfc(s)·e^{s²}` (the scaled complementary error function) for `s ≥ 0`, without overflow.
fn erfcx(s: f64) -> f64 {
    if s < 20.0 {
        libm::erfc(s) * (s * s).exp()
    } else {
        // Asymptotic series 1/(s√π) Σ (−1)ⁿ (2n−1)!!/(2s²)ⁿ; six terms are exact to ~1e-14
        // for s ≥ 20.
        let t = 1.0 / (2.0 * s * s);
        let mut term = 1.0;
        let mut sum = 1.0;
        for n in 1..6 {
            term *= -((2 * n - 1) as f64) * t;
            sum += term;
        }
        sum / (s * std::f64::consts::PI.sqrt())
    }
}

/// `ln Q(x)`, the log of the chi-square survival function with `m ≥ 1` (integer) degrees of
/// freedom, from the closed forms for integer `m`:
/// even `m = 2k`: `Q = e^{−y} Σ_{j<k} y^j/j!`; odd `m = 2k+1`:
/// `Q = erfc(√y) + e^{−y} Σ_{j<k} y^{j+½}/Γ(j+3/2)`, with `y = x/2`.
fn ln_chi2_survival(m: usize, x: f64) -> f64 {
    let y = 0.5 * x;
    let k = m / 2;
    let mut sum = 0.0;
    if m.is_multiple_of(2) {
        let mut term = 1.0;
        for j in 0..k {
            if j > 0 {
                term *= y / j as f64;
            }
            sum += term;
        }
    } else {
        // Γ(3/2) = √π/2, Γ(j+5/2) = (j+3/2) Γ(j+3/2).
        let mut term = y.sqrt() / (0.5 * std::f64::consts::PI.sqrt());
        for j in 0..k {
            if j > 0 {
                term *= y / (j as f64 + 0.5);
            }
            sum += term;
        }
        sum += erfcx(y.sqrt());
    }
    -y + sum.ln()
}

/// `ln f(x)`, the log of the chi-square density with `m` degrees of freedom.
fn ln_chi2_density(m: usize, x: f64) -> f64 {
    let half = 0.5 * m as f64;
    // ln Γ(m/2) for integer m by the recurrence from Γ(1) = 1 or Γ(½) = √π.
    let mut ln_gamma = if m.is_multiple_of(2) {
        0.0
    } else {
        0.5 * std::f64::consts::PI.ln()
    };
    let mut a = if m.is_multiple_of(2) { 1.0 } else { 0.5 };
    while a < half - 0.25 {
        ln_gamma += a.ln();
        a += 1.0;
    }
    (half - 1.0) * x.ln() - 0.5 * x - half * std::f64::consts::LN_2 - ln_gamma
}

/// Chi-square gate threshold for an `m`-dimensional innovation (`m ≥ 1`).
///
/// `sigma` is the gate expressed as a one-dimensional normal quantile ("5 σ"): the threshold is
/// the exact chi-square quantile with `m` degrees of freedom of the same tail probability as
/// `|Z| > sigma` for a standard normal `Z`, `p = erfc(sigma/√2)`. For `m = 1` it is therefore
/// `sigma²`. Solved by Newton's method on `ln Q(x) = ln p` (the chi-square survival function
/// is log-concave for `m ≥ 2`, so the iteration converges monotonically after one step); this
/// costs a few microseconds, so filters compute their thresholds once, in an
/// [`InnovationGate`]. An infinite `sigma` disables the gate; a NaN or non-positive one gives
/// 0, which rejects every measurement ([`FilterConfig`](super::FilterConfig) refuses both).
pub fn chi_square_gate(m: usize, sigma: f64) -> f64 {
    if sigma.is_infinite() && sigma > 0.0 {
        return f64::INFINITY;
    }
    if sigma.is_nan() || sigma <= 0.0 || m == 0 {
        return 0.0;
    }
    if m == 1 {
        return sigma * sigma;
    }
    let s = sigma / std::f64::consts::SQRT_2;
    let ln_p = erfcx(s).ln() - s * s;
    let mut x = sigma * sigma + (m - 1) as f64;
    for _ in 0..100 {
        let h = ln_chi2_survival(m, x) - ln_p;
        // d ln Q / dx = −f(x)/Q(x).
        let slope = -(ln_chi2_density(m, x) - ln_chi2_survival(m, x)).exp();
        let mut next = x - h / slope;
        if next.is_nan() || next <= 0.0 {
            next = 0.5 * x;
        }
        let done = (next - x).abs() <= 1e-13 * x;
        x = next;
        if done {
            break;
        }
    }
    x
}

/// Largest measurement dimension an [`InnovationGate`] holds a threshold for.
pub const MAX_GATE_DIM: usize = 12;

/// Chi-square gate thresholds for innovation dimensions `1..=MAX_GATE_DIM`, computed once from
/// a gate in "sigmas" (see [`chi_square_gate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnovationGate {
    sigma: f64,
    thresholds: [f64; MAX_GATE_DIM],
}

impl InnovationGate {
    /// Thresholds for a gate of `sigma` (a positive number or `f64::INFINITY`).
    pub fn new(sigma: f64) -> Self {
        let mut thresholds = [0.0; MAX_GATE_DIM];
        for (i, t) in thresholds.iter_mut().enumerate() {
            *t = chi_square_gate(i + 1, sigma);
        }
        Self { sigma, thresholds }
    }

    /// A gate that accepts every innovation.
    pub fn disabled() -> Self {
        Self::new(f64::INFINITY)
    }

    /// The gate in sigmas.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The NIS threshold for an `m`-dimensional innovation.
    pub fn threshold(&self, m: usize) -> f64 {
        if (1..=MAX_GATE_DIM).contains(&m) {
            self.thresholds[m - 1]
        } else {
            chi_square_gate(m, self.sigma)
        }
    }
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
    /// threshold (see [`chi_square_gate`]); an innovation whose NIS overflows to infinity is
    /// gated even when `gate` is infinite. On a gated innovation, or on any numerical failure,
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
        let mut nis = innovation.dot(&s_inv_y);
        if nis.is_nan() {
            if !innovation.iter().all(|v| v.is_finite()) {
                return Err(NumericalError::NonFiniteResult);
            }
            // A finite innovation whose NIS is NaN overflowed (∞ − ∞ in the products).
            nis = f64::INFINITY;
        }
        // An innovation so large that its NIS overflows is absurd whatever the gate (even a
        // disabled one): applying it would wreck the state.
        if nis > gate || nis == f64::INFINITY {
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
    fn gate_is_sigma_squared_in_one_dimension() {
        for sigma in [1.0, 3.0, 5.0, 12.0] {
            let g = chi_square_gate(1, sigma);
            assert!(
                (g - sigma * sigma).abs() < 1e-12 * sigma * sigma,
                "gate {g}"
            );
        }
    }

    #[test]
    fn gate_has_the_one_dimensional_tail_probability() {
        // Two degrees of freedom: Q(x) = e^{−x/2}, so the threshold is −2 ln p with
        // p = erfc(σ/√2) = 0.0026998 for σ = 3: 11.829.
        let g2 = chi_square_gate(2, 3.0);
        let p3 = libm::erfc(3.0 / std::f64::consts::SQRT_2);
        assert!((g2 + 2.0 * p3.ln()).abs() < 1e-9, "gate {g2}");
        assert!((g2 - 11.829).abs() < 1e-3, "gate {g2}");
        // Six degrees of freedom: Q(x) = e^{−y}(1 + y + y²/2), y = x/2; at σ = 3 the quantile
        // is 20.062 (tables: χ²₆ at upper tail 0.0027).
        let g6 = chi_square_gate(6, 3.0);
        let y = 0.5 * g6;
        let q = (-y).exp() * (1.0 + y + 0.5 * y * y);
        assert!((q / p3 - 1.0).abs() < 1e-9, "tail {q} vs {p3}");
        assert!((g6 - 20.062).abs() < 0.01, "gate {g6}");
        // Odd dimension, 3 dof: Q(x) = erfc(√y) + √(2x/π) e^{−y}.
        let g3 = chi_square_gate(3, 5.0);
        let p5 = libm::erfc(5.0 / std::f64::consts::SQRT_2);
        let q3 = libm::erfc((0.5 * g3).sqrt())
            + (2.0 * g3 / std::f64::consts::PI).sqrt() * (-0.5 * g3).exp();
        assert!((q3 / p5 - 1.0).abs() < 1e-8, "tail {q3} vs {p5}");
        // Thresholds grow with the dimension and the sigma; a huge sigma stays finite.
        let gate = InnovationGate::new(5.0);
        for m in 1..MAX_GATE_DIM {
            assert!(gate.threshold(m + 1) > gate.threshold(m));
        }
        assert!(chi_square_gate(4, 40.0).is_finite() && chi_square_gate(4, 40.0) > 1600.0);
        assert_eq!(InnovationGate::disabled().threshold(6), f64::INFINITY);
    }

    #[test]
    fn overflowing_innovations_are_gated_even_without_a_gate() {
        let mut ekf = Ekf::<2>::new(SVector::zeros(), SMatrix::identity()).unwrap();
        let h = SMatrix::<f64, 2, 2>::identity();
        let r = SMatrix::<f64, 2, 2>::identity() * 1e-300;
        for y in [[1e300, 0.0], [1e300, -1e300], [1e200, 1e200]] {
            let out = ekf.update(&SVector::from(y), &h, &r, f64::INFINITY);
            assert!(matches!(out, Ok(UpdateOutcome::Gated { .. })), "{out:?}");
        }
        let nan = ekf.update(&SVector::from([f64::NAN, 0.0]), &h, &r, f64::INFINITY);
        assert_eq!(nan, Err(NumericalError::NonFiniteResult));
        assert_eq!(ekf.state(), &SVector::<f64, 2>::zeros());
        assert_eq!(ekf.covariance(), &SMatrix::<f64, 2, 2>::identity());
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
