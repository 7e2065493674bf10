//! Full SQP's curvature beyond Gauss–Newton: each stage's Hessian of the Lagrangian, by central
//! differences of its exact gradient.
//!
//! Gauss–Newton keeps only JᵀWJ of a least-squares cost. Where the residuals stay large at the
//! solution, or the costates weigh a strongly curved model (a quadrotor's attitude, a tyre's
//! saturation), the curvature it leaves out — Σ (We)ᵢ∇²eᵢ, Σ πᵢ∇²Fᵢ, Σ μᵣ∇²gᵣ — is what
//! decides the rate: damped Gauss–Newton then converges only linearly (a 12-state quadrotor at
//! 0.99 an iteration, 1 500 iterations not enough). With the QP's multipliers as estimates of
//! the problem's, the Hessian of stage k's Lagrangian
//!
//! ```text
//! L_k(x, u) = ℓ_k(x, u) + π_{k+1}ᵀ F(x, u) + Σ_r μ_{k,r} g_{k,r}(x, u)
//! ```
//!
//! is the derivative of its gradient, which the problem gives exactly (the cost's gradient and
//! the rows' Jacobians of [`Shooting::stage`], the integrator's sensitivities of
//! [`Shooting::step_jacobian`]); central differences of that gradient give the Hessian to about
//! 1e-10 of its scale. Only the rate depends on this matrix: the QP's gradient and constraints
//! stay exact, so the solution full SQP converges to does not.
//!
//! The stage blocks of such a Hessian are often indefinite where the QP is convex on the
//! dynamics and its active rows (the quadrotor: costates times its attitude's curvature, in
//! directions that its input bounds hold), and the interior point solves such QPs as they are:
//! the Riccati recursion needs only its reduced Hessians, barrier weights included, positive
//! definite. Where it fails, [`project`] makes each block positive definite (as acados'
//! `PROJECT` does). Projected always, the model was up to 8 times too curved along the step, and
//! full SQP converged at 0.87 an iteration (120 iterations on one quadrotor case; 25 unprojected
//! first, quadratically).

use super::data::StageQp;
use super::ipm::Ipm;
use super::kernels::{all_finite, dot};
use super::sqp::Shooting;

/// The relative step of the central differences: about the cube root of the rounding unit,
/// which balances the differences' truncation (∝ h²) against the gradient's rounding (∝ 1/h).
const DIFFERENCE_STEP: f64 = 6e-6;

/// The least eigenvalue of a stage block after [`project`], and of a reduced Hessian that
/// [`convex_where_free`] accepts, relative to the Hessian's scale.
pub(crate) const PROJECTION_FLOOR: f64 = 1e-8;

/// The weight, relative to the Hessian's scale, by which [`convex_where_free`] holds the
/// directions of the active rows: far above the curvature (the quadrotor's costate terms reach
/// 5 times the scale), while the rounding it brings to the reduced Hessians' eigenvalues (1e-12
/// of the scale) stays far below the floor.
pub(crate) const ACTIVE_HOLD: f64 = 1e4;

/// Sweeps of the Jacobi decomposition at most (it converges quadratically; a few suffice).
const JACOBI_SWEEPS: usize = 30;

/// The multipliers of a QP's solution, as estimates of the problem's: the costates of the
/// dynamics and each row's signed multiplier.
#[derive(Clone, Copy)]
pub(crate) struct Multipliers<const NX: usize, const NC: usize, const N1: usize> {
    /// π_k, the multiplier of the equation of x_k (k = 1 … N; π_0 unused, zero).
    pub(crate) costates: [[f64; NX]; N1],
    /// Σ sign·λ of each row's sides, stages 0 … N−1 and the terminal rows at N.
    pub(crate) rows: [[f64; NC]; N1],
    /// Whether a side of the row was active at the solution (its multiplier above its slack,
    /// or an equality): the directions such rows hold ([`convex_where_free`]).
    pub(crate) active: [[bool; NC]; N1],
}

impl<const NX: usize, const NC: usize, const N1: usize> Multipliers<NX, NC, N1> {
    /// All zero: the Lagrangian is the objective alone.
    pub(crate) fn new() -> Self {
        Self {
            costates: [[0.0; NX]; N1],
            rows: [[0.0; NC]; N1],
            active: [[false; NC]; N1],
        }
    }

    /// Reads the multipliers of `ipm`'s solution of `qp`: the rows' from its sides, the
    /// costates by the adjoint recursion from the terminal stage, π_N = ∇_{x_N} and
    /// π_k = ∇_{x_k} + A_kᵀπ_{k+1}, over the gradients of the QP's cost and rows at the
    /// solution. Returns the largest costate in magnitude (zero if any is not finite).
    pub(crate) fn read<const NU: usize, const N: usize, const NZ: usize, const MS: usize>(
        &mut self,
        qp: &StageQp<NX, NU, NC, N>,
        ipm: &Ipm<NX, NU, NC, N, NZ, MS>,
    ) -> f64 {
        self.rows = [[0.0; NC]; N1];
        self.active = [[false; NC]; N1];
        for side in ipm.active() {
            self.rows[side.k][side.r] += side.sign * side.lambda;
            self.active[side.k][side.r] |= side.equality || side.lambda > side.t;
        }
        // costates[k]: first the gradient in x_k (k = 1 … N) of the cost and the rows' terms.
        self.costates[0] = [0.0; NX];
        for k in 1..N {
            let (x, u) = (&ipm.x[k - 1], &ipm.u[k]);
            for i in 0..NX {
                let cross: f64 = (0..NU).map(|j| qp.qux[k][j][i] * u[j]).sum();
                let rows: f64 = (0..NC).map(|r| self.rows[k][r] * qp.cx[k][r][i]).sum();
                self.costates[k][i] = dot(&qp.qxx[k][i], x) + cross + qp.qx[k][i] + rows;
            }
        }
        for i in 0..NX {
            let rows: f64 = (0..NC).map(|r| self.rows[N][r] * qp.cxn[r][i]).sum();
            self.costates[N][i] = dot(&qp.qnn[i], &ipm.x[N - 1]) + qp.qn[i] + rows;
        }
        let mut largest = self.costates[N].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in (1..N).rev() {
            let next = self.costates[k + 1];
            for j in 0..NX {
                self.costates[k][j] += (0..NX).map(|i| qp.a[k][i][j] * next[i]).sum::<f64>();
            }
            largest = self.costates[k].iter().fold(largest, |m, v| m.max(v.abs()));
        }
        if largest.is_finite() { largest } else { 0.0 }
    }
}

/// The exact gradient of stage `k`'s Lagrangian at `(x, u)` (the terminal stage's, in the
/// states, for `k == N`), with the multipliers `m`. Uses stage `k` of `qp` as scratch: the
/// caller linearises that stage again afterwards.
fn gradient<
    M,
    const NX: usize,
    const NU: usize,
    const NP: usize,
    const NC: usize,
    const N: usize,
    const N1: usize,
>(
    qp: &mut StageQp<NX, NU, NC, N>,
    k: usize,
    (x, u): (&[f64; NX], &[f64; NU]),
    p: &[f64; NP],
    m: &Multipliers<NX, NC, N1>,
) -> ([f64; NX], [f64; NU])
where
    M: Shooting<NX, NU, NP, NC, N>,
{
    if k == N {
        M::terminal(qp, x, p, 0.0);
        let gx = core::array::from_fn(|i| {
            qp.qn[i] + (0..NC).map(|r| m.rows[N][r] * qp.cxn[r][i]).sum::<f64>()
        });
        return (gx, [0.0; NU]);
    }
    let (_, a, b) = M::step_jacobian(x, u, p);
    M::stage(qp, k, x, u, p, 0.0);
    let pi = &m.costates[k + 1];
    let rows = &m.rows[k];
    let gx = core::array::from_fn(|i| {
        qp.qx[k][i]
            + (0..NX).map(|l| a[l][i] * pi[l]).sum::<f64>()
            + (0..NC).map(|r| rows[r] * qp.cx[k][r][i]).sum::<f64>()
    });
    let gu = core::array::from_fn(|i| {
        qp.qu[k][i]
            + (0..NX).map(|l| b[l][i] * pi[l]).sum::<f64>()
            + (0..NC).map(|r| rows[r] * qp.cu[k][r][i]).sum::<f64>()
    });
    (gx, gu)
}

/// The Hessian of stage `k`'s Lagrangian at `(x, u)` in the variables (x, u) (for `k == N`,
/// the terminal stage's in x; its input rows and columns zero), by central differences of
/// [`gradient`], made symmetric. `NV` must be `NX + NU`.
pub(crate) fn stage_hessian<
    M,
    const NX: usize,
    const NU: usize,
    const NP: usize,
    const NC: usize,
    const N: usize,
    const N1: usize,
    const NV: usize,
>(
    qp: &mut StageQp<NX, NU, NC, N>,
    k: usize,
    (x, u): (&[f64; NX], &[f64; NU]),
    p: &[f64; NP],
    m: &Multipliers<NX, NC, N1>,
) -> [[f64; NV]; NV]
where
    M: Shooting<NX, NU, NP, NC, N>,
{
    let mut h = [[0.0; NV]; NV];
    let columns = if k == N { NX } else { NV };
    for j in 0..columns {
        let (mut xp, mut up, mut xm, mut um) = (*x, *u, *x, *u);
        let (plus, minus) = if j < NX {
            let d = DIFFERENCE_STEP * (1.0 + x[j].abs());
            xp[j] += d;
            xm[j] -= d;
            (xp[j], xm[j])
        } else {
            let d = DIFFERENCE_STEP * (1.0 + u[j - NX].abs());
            up[j - NX] += d;
            um[j - NX] -= d;
            (up[j - NX], um[j - NX])
        };
        let (gxp, gup) = gradient::<M, NX, NU, NP, NC, N, N1>(qp, k, (&xp, &up), p, m);
        let (gxm, gum) = gradient::<M, NX, NU, NP, NC, N, N1>(qp, k, (&xm, &um), p, m);
        let width = plus - minus;
        for i in 0..NX {
            h[i][j] = (gxp[i] - gxm[i]) / width;
        }
        for i in 0..NU {
            h[NX + i][j] = (gup[i] - gum[i]) / width;
        }
    }
    symmetrise(&mut h);
    h
}

/// Projects the symmetric `h` onto the matrices whose eigenvalues are at least `floor` (as
/// acados' `PROJECT` does for each stage block): kept where it already is one, else its
/// eigenvalues below `floor` raised to it. False, with `h` untouched, if `h` is not finite or
/// its decomposition did not converge.
pub(crate) fn project<const NV: usize>(h: &mut [[f64; NV]; NV], floor: f64) -> bool {
    let Some((d, v)) = eigen(h) else {
        return false;
    };
    if d.iter().all(|&e| e >= floor) {
        return true;
    }
    let d = d.map(|e| e.max(floor));
    for i in 0..NV {
        for j in 0..=i {
            let s: f64 = (0..NV).map(|l| v[i][l] * d[l] * v[j][l]).sum();
            (h[i][j], h[j][i]) = (s, s);
        }
    }
    true
}

/// Whether `qp` is strictly convex in the directions that the rows `active` leave free: the
/// Riccati recursion over the stages, from P_N = Q_N, with `hold`·ccᵀ added for each active
/// row (c: its coefficients in (x_k, u_k); standing in for the interior point's barrier
/// weights on the rows it will find active), meets only reduced Hessians
/// R̃_k = R_k + B_kᵀP_{k+1}B_k with every eigenvalue at least `floor`. Where this fails, the
/// interior point may still solve the QP, to a saddle point (a Furuta pendulum: steps of 7 to
/// 20 that the merit cut to 1/512).
pub(crate) fn convex_where_free<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const N1: usize,
>(
    qp: &StageQp<NX, NU, NC, N>,
    active: &[[bool; NC]; N1],
    floor: f64,
    hold: f64,
) -> bool {
    let mut p = qp.qnn;
    for r in (0..NC).filter(|&r| active[N][r]) {
        add_outer(&mut p, &qp.cxn[r], &qp.cxn[r], hold);
    }
    for k in (0..N).rev() {
        let (a, b) = (&qp.a[k], &qp.b[k]);
        let (mut q, mut sux, mut ruu) = (qp.qxx[k], qp.qux[k], qp.quu[k]);
        for r in (0..NC).filter(|&r| active[k][r]) {
            let (cx, cu) = (&qp.cx[k][r], &qp.cu[k][r]);
            add_outer(&mut q, cx, cx, hold);
            add_outer(&mut sux, cu, cx, hold);
            add_outer(&mut ruu, cu, cu, hold);
        }
        // R̃ = R + BᵀPB and S̃ = S + BᵀPA, through PB and PA.
        let pa: [[f64; NX]; NX] = core::array::from_fn(|i| {
            core::array::from_fn(|j| (0..NX).map(|l| p[i][l] * a[l][j]).sum())
        });
        let pb: [[f64; NU]; NX] = core::array::from_fn(|i| {
            core::array::from_fn(|j| (0..NX).map(|l| p[i][l] * b[l][j]).sum())
        });
        let mut re: [[f64; NU]; NU] = core::array::from_fn(|i| {
            core::array::from_fn(|j| ruu[i][j] + (0..NX).map(|l| b[l][i] * pb[l][j]).sum::<f64>())
        });
        symmetrise(&mut re);
        let se: [[f64; NX]; NU] = core::array::from_fn(|i| {
            core::array::from_fn(|j| sux[i][j] + (0..NX).map(|l| b[l][i] * pa[l][j]).sum::<f64>())
        });
        let Some((d, v)) = eigen(&re) else {
            return false;
        };
        if d.iter().any(|&e| e < floor) {
            return false;
        }
        // P ← Q + AᵀPA − S̃ᵀR̃⁻¹S̃, with R̃⁻¹ = V·diag(1/d)·Vᵀ.
        let w: [[f64; NX]; NU] = core::array::from_fn(|l| {
            core::array::from_fn(|j| (0..NU).map(|i| v[i][l] * se[i][j]).sum())
        });
        p = core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                q[i][j] + (0..NX).map(|l| a[l][i] * pa[l][j]).sum::<f64>()
                    - (0..NU).map(|l| w[l][i] * w[l][j] / d[l]).sum::<f64>()
            })
        });
        symmetrise(&mut p);
        if !all_finite(p.as_flattened()) {
            return false;
        }
    }
    true
}

/// `m += weight·a·bᵀ`.
fn add_outer<const R: usize, const C: usize>(
    m: &mut [[f64; C]; R],
    a: &[f64; R],
    b: &[f64; C],
    weight: f64,
) {
    for i in 0..R {
        for j in 0..C {
            m[i][j] += weight * a[i] * b[j];
        }
    }
}

/// Makes the square `m` exactly symmetric: each pair of entries replaced by their mean.
fn symmetrise<const M: usize>(m: &mut [[f64; M]; M]) {
    for i in 0..M {
        for j in 0..i {
            let s = 0.5 * (m[i][j] + m[j][i]);
            (m[i][j], m[j][i]) = (s, s);
        }
    }
}

/// The eigenvalues d and eigenvectors V (columns) of the symmetric `m`, m = V·diag(d)·Vᵀ, by
/// cyclic Jacobi rotations; `None` if `m` is not finite or the rotations did not converge.
fn eigen<const M: usize>(m: &[[f64; M]; M]) -> Option<([f64; M], [[f64; M]; M])> {
    if !all_finite(m.as_flattened()) {
        return None;
    }
    let mut a = *m;
    let mut v = [[0.0; M]; M];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    jacobi(&mut a, &mut v).then(|| (core::array::from_fn(|i| a[i][i]), v))
}

/// Diagonalises the symmetric `a` by Jacobi rotations, accumulating them into `v` (so that the
/// original a = V·diag(a)·Vᵀ after the call). False if it did not converge in
/// [`JACOBI_SWEEPS`] sweeps.
fn jacobi<const NV: usize>(a: &mut [[f64; NV]; NV], v: &mut [[f64; NV]; NV]) -> bool {
    let scale: f64 = a.as_flattened().iter().map(|e| e * e).sum();
    for _ in 0..JACOBI_SWEEPS {
        let off: f64 = (0..NV)
            .flat_map(|p| (p + 1..NV).map(move |q| (p, q)))
            .map(|(p, q)| a[p][q] * a[p][q])
            .sum();
        if off <= 1e-30 * scale {
            return true;
        }
        for p in 0..NV {
            for q in p + 1..NV {
                if a[p][q] != 0.0 {
                    rotate(a, v, p, q);
                }
            }
        }
    }
    false
}

/// One Jacobi rotation in the plane (p, q) that zeroes a[p][q]: a ← JᵀaJ, v ← vJ.
fn rotate<const NV: usize>(a: &mut [[f64; NV]; NV], v: &mut [[f64; NV]; NV], p: usize, q: usize) {
    let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
    let c = 1.0 / (t * t + 1.0).sqrt();
    let s = t * c;
    for row in a.iter_mut() {
        let (kp, kq) = (row[p], row[q]);
        row[p] = c * kp - s * kq;
        row[q] = s * kp + c * kq;
    }
    let (rp, rq) = (a[p], a[q]);
    for k in 0..NV {
        a[p][k] = c * rp[k] - s * rq[k];
        a[q][k] = s * rp[k] + c * rq[k];
    }
    for row in v.iter_mut() {
        let (kp, kq) = (row[p], row[q]);
        row[p] = c * kp - s * kq;
        row[q] = s * kp + c * kq;
    }
}

/// Writes the symmetric `h` (in (x, u)) into stage `k`'s Hessian blocks of `qp` with `lm` added
/// to the diagonal (the terminal block Q_N for `k == N`).
pub(crate) fn write_blocks<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NV: usize,
>(
    qp: &mut StageQp<NX, NU, NC, N>,
    k: usize,
    h: &[[f64; NV]; NV],
    lm: f64,
) {
    if k == N {
        for i in 0..NX {
            for j in 0..NX {
                qp.qnn[i][j] = h[i][j];
            }
            qp.qnn[i][i] += lm;
        }
        return;
    }
    for i in 0..NX {
        for j in 0..NX {
            qp.qxx[k][i][j] = h[i][j];
        }
        qp.qxx[k][i][i] += lm;
    }
    for i in 0..NU {
        for j in 0..NX {
            qp.qux[k][i][j] = h[NX + i][j];
        }
        for j in 0..NU {
            qp.quu[k][i][j] = h[NX + i][NX + j];
        }
        qp.quu[k][i][i] += lm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pendulum by one explicit Euler step, F = (θ + h·ω, ω + h·(τ − sin θ)), the stage cost
    /// ½·w·sin²θ + ½·r·τ² and one row, θ²: the Hessian of its Lagrangian is known in closed form.
    struct Euler;

    const H: f64 = 0.1;
    const W: f64 = 3.0;
    const R: f64 = 0.5;

    impl Shooting<2, 1, 0, 1, 1> for Euler {
        fn step(x: &[f64; 2], u: &[f64; 1], _: &[f64; 0]) -> [f64; 2] {
            [x[0] + H * x[1], x[1] + H * (u[0] - x[0].sin())]
        }

        fn step_jacobian(
            x: &[f64; 2],
            u: &[f64; 1],
            p: &[f64; 0],
        ) -> ([f64; 2], [[f64; 2]; 2], [[f64; 1]; 2]) {
            let a = [[1.0, H], [-H * x[0].cos(), 1.0]];
            (Self::step(x, u, p), a, [[0.0], [H]])
        }

        fn input_bounds(_: &[f64; 0]) -> [(f64, f64); 1] {
            [(-1.0, 1.0)]
        }

        fn state_bounds(_: &[f64; 0]) -> [(f64, f64); 2] {
            [(f64::NEG_INFINITY, f64::INFINITY); 2]
        }

        fn stage(
            qp: &mut StageQp<2, 1, 1, 1>,
            k: usize,
            x: &[f64; 2],
            u: &[f64; 1],
            _: &[f64; 0],
            lm: f64,
        ) -> f64 {
            let (s, c) = x[0].sin_cos();
            qp.qxx[k] = [[W * c * c + lm, 0.0], [0.0, lm]];
            qp.quu[k] = [[R + lm]];
            qp.qx[k] = [W * s * c, 0.0];
            qp.qu[k] = [R * u[0]];
            qp.cx[k] = [[2.0 * x[0], 0.0]];
            qp.cu[k] = [[0.0]];
            0.5 * (W * s * s + R * u[0] * u[0])
        }

        fn terminal(qp: &mut StageQp<2, 1, 1, 1>, x: &[f64; 2], _: &[f64; 0], lm: f64) -> f64 {
            qp.qnn = [[1.0 + lm, 0.0], [0.0, 1.0 + lm]];
            qp.qn = *x;
            qp.cxn = [[0.0, x[1].exp()]];
            0.5 * (x[0] * x[0] + x[1] * x[1])
        }

        fn stage_objective(x: &[f64; 2], u: &[f64; 1], _: &[f64; 0]) -> f64 {
            0.5 * (W * x[0].sin().powi(2) + R * u[0] * u[0])
        }

        fn terminal_objective(x: &[f64; 2], _: &[f64; 0]) -> f64 {
            0.5 * (x[0] * x[0] + x[1] * x[1])
        }
    }

    #[test]
    fn the_stage_hessian_is_the_lagrangians() {
        let mut qp = StageQp::<2, 1, 1, 1>::new();
        let mut m = Multipliers::<2, 1, 2>::new();
        (m.costates[1], m.rows[0], m.rows[1]) = ([0.7, -2.5], [1.5], [0.25]);
        let (x, u) = ([0.9, -0.4], [0.3]);
        let h = stage_hessian::<Euler, 2, 1, 0, 1, 1, 2, 3>(&mut qp, 0, (&x, &u), &[], &m);
        // ∂²/∂θ²: W·cos 2θ (the cost), π₂·h·sin θ (the dynamics), 2·μ (the row θ²).
        let theta = W * (2.0 * x[0]).cos() + m.costates[1][1] * H * x[0].sin() + 2.0 * m.rows[0][0];
        let expected = [[theta, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, R]];
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (h[i][j] - expected[i][j]).abs() < 1e-8,
                    "({i}, {j}): {} against {}",
                    h[i][j],
                    expected[i][j]
                );
            }
        }
        // The terminal stage: Q_N = I and μ_N·∂²(e^ω)/∂ω² in the states, zero in the input.
        let h = stage_hessian::<Euler, 2, 1, 0, 1, 1, 2, 3>(&mut qp, 1, (&x, &[0.0]), &[], &m);
        let expected = [
            [1.0, 0.0, 0.0],
            [0.0, 1.0 + 0.25 * x[1].exp(), 0.0],
            [0.0, 0.0, 0.0],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (h[i][j] - expected[i][j]).abs() < 1e-8,
                    "terminal ({i}, {j}): {}",
                    h[i][j]
                );
            }
        }
    }

    #[test]
    fn convexity_is_judged_where_the_active_rows_leave_the_inputs_free() {
        // One stage, two inputs: R = diag(−1, 2) is indefinite in u₀, which row 0 (u₀'s bound)
        // holds when it is active.
        let mut qp = StageQp::<1, 2, 1, 1>::new();
        qp.a[0] = [[1.0]];
        qp.b[0] = [[0.0, 0.0]];
        qp.quu[0] = [[-1.0, 0.0], [0.0, 2.0]];
        qp.qnn = [[1.0]];
        qp.cu[0] = [[1.0, 0.0]];
        let held = [[true], [false]];
        let free = [[false], [false]];
        assert!(convex_where_free(&qp, &held, 1e-8, 1e4));
        assert!(!convex_where_free(&qp, &free, 1e-8, 1e4));
        // Indefinite in u₁, which no row holds.
        qp.quu[0] = [[1.0, 0.0], [0.0, -2.0]];
        assert!(!convex_where_free(&qp, &held, 1e-8, 1e4));
    }

    #[test]
    fn projection_keeps_a_positive_definite_matrix_and_raises_negative_eigenvalues() {
        let mut h = [[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]];
        let kept = h;
        assert!(project(&mut h, 1e-3));
        assert_eq!(h, kept);
        // Eigenvalues 3 and −1 (vectors (1, 1)/√2 and (1, −1)/√2): −1 raised to 0.5.
        let mut h = [[1.0, 2.0], [2.0, 1.0]];
        assert!(project(&mut h, 0.5));
        let expected = [[1.75, 1.25], [1.25, 1.75]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((h[i][j] - expected[i][j]).abs() < 1e-14, "{h:?}");
            }
        }
        let mut bad = [[f64::NAN, 0.0], [0.0, 1.0]];
        assert!(!project(&mut bad, 0.5));
    }

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let a0 = [
            [2.0, -1.0, 0.3, 0.0],
            [-1.0, 2.0, -1.0, 0.7],
            [0.3, -1.0, 2.0, -1.0],
            [0.0, 0.7, -1.0, -3.0],
        ];
        let mut a = a0;
        let mut v = [[0.0; 4]; 4];
        for (i, row) in v.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        assert!(jacobi(&mut a, &mut v));
        for i in 0..4 {
            for j in 0..4 {
                let s: f64 = (0..4).map(|l| v[i][l] * a[l][l] * v[j][l]).sum();
                assert!(
                    (s - a0[i][j]).abs() < 1e-13,
                    "({i}, {j}): {s} against {}",
                    a0[i][j]
                );
            }
        }
    }
}
