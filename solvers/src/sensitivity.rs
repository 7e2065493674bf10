//! The classical RK4 step and its exact sensitivities over a structural sparsity pattern the
//! compiler computed ([`rk4_jacobian`]): the dynamics' Jacobian at every RK4 stage (flat code
//! the compiler derived at generation time, over the dynamics' pattern) propagated in plain
//! `f64` through the stages, the sensitivity of the state held compressed by a colouring of the
//! step's pattern: columns (states, then inputs) that share no row share a slot (a
//! Curtis–Powell–Reid colouring), so the structural zeros are never carried. It is the
//! derivative of the same RK4 map, so it equals differentiating the integrator with dual
//! numbers up to rounding.

use super::vector_unit::dispatch;

/// The generation-time structure of one Jacobian with `NX` state and `NU` input columns: the
/// slot (colour) of every column and where the structural non-zeros are.
#[derive(Clone, Copy, Debug)]
pub struct Colouring<'a, const NX: usize, const NU: usize> {
    /// Colour of every state column ([`UNCOLOURED`]: no row depends on it).
    pub x: [usize; NX],
    /// Colour of every input column ([`UNCOLOURED`]: no row depends on it).
    pub u: [usize; NU],
    /// Number of colours.
    pub colours: usize,
    /// The structural non-zeros `(row, column)`, columns numbered states then inputs.
    pub nonzeros: &'a [(usize, usize)],
}

/// The colour of a column no row depends on: it is never seeded.
pub const UNCOLOURED: usize = usize::MAX;

impl<const NX: usize, const NU: usize> Colouring<'_, NX, NU> {
    /// The colour of column `j` (states, then inputs).
    #[inline]
    fn of(&self, j: usize) -> usize {
        if j < NX { self.x[j] } else { self.u[j - NX] }
    }
}

/// The sensitivity of an RK4 stage's state, compressed by the step's colouring: row `i`,
/// direction `l` is the sum of ∂s_i/∂z_j over the columns `j` of colour `l`.
pub type Compressed<const NX: usize, const C: usize> = [[f64; C]; NX];

/// The Jacobian of the dynamics at one point: ∂f/∂x and ∂f/∂u (only the structural
/// non-zeros are ever written or read).
pub type DynamicsJacobian<const NX: usize, const NU: usize> = ([[f64; NX]; NX], [[f64; NU]; NX]);

/// `a·s`, entry by entry: the first term of a row of `F_x·σ`.
#[inline(always)]
pub fn scaled<const C: usize>(a: f64, s: &[f64; C]) -> [f64; C] {
    s.map(|v| a * v)
}

/// `d += a·s`, entry by entry: a further term of a row of `F_x·σ`.
#[inline(always)]
pub fn add_scaled<const C: usize>(d: &mut [f64; C], a: f64, s: &[f64; C]) {
    for (d, s) in d.iter_mut().zip(s) {
        *d += a * s;
    }
}

/// The dynamics' value at one point and its Jacobian into `jf` (by the generated flat code
/// `jacobian`), and `dk = F_x·σ + F_u·E` (`E`: the inputs' seeds) by the generated flat code
/// `propagate`.
#[inline(always)]
fn stage_derivative<const NX: usize, const NU: usize, const C: usize>(
    jacobian: &impl Fn(&[f64; NX], &[f64; NU], &mut [f64; NX], &mut DynamicsJacobian<NX, NU>),
    propagate: &impl Fn(&DynamicsJacobian<NX, NU>, &Compressed<NX, C>, &mut Compressed<NX, C>),
    s: &[f64; NX],
    u: &[f64; NU],
    sigma: &Compressed<NX, C>,
    jf: &mut DynamicsJacobian<NX, NU>,
    dk: &mut Compressed<NX, C>,
) -> [f64; NX] {
    let mut k = [0.0; NX];
    jacobian(s, u, &mut k, jf);
    propagate(jf, sigma, dk);
    k
}

/// `t = s + a·k` and `ts = σ + a·dk`: the point and the sensitivity of the next RK4 stage,
/// written in place (no copies of the compressed sensitivities).
#[inline(always)]
fn advance<const NX: usize, const C: usize>(
    (s, sigma): (&[f64; NX], &Compressed<NX, C>),
    a: f64,
    (k, dk): (&[f64; NX], &Compressed<NX, C>),
    (t, ts): (&mut [f64; NX], &mut Compressed<NX, C>),
) {
    for ((t, s), k) in t.iter_mut().zip(s).zip(k) {
        *t = s + k * a;
    }
    for ((ts, sigma), dk) in ts.iter_mut().zip(sigma).zip(dk) {
        for ((v, s), d) in ts.iter_mut().zip(sigma).zip(dk) {
            *v = s + a * d;
        }
    }
}

/// `sum ← sum + w·dk` entry by entry (`w` = 2, the weight of the middle stages): the RK4 weights of the stages'
/// sensitivities, summed in the order `k₁ + 2k₂ + 2k₃ + k₄` so the result is the same number
/// for number as the sum written out.
#[inline(always)]
fn accumulate<const NX: usize, const C: usize>(
    sum: &mut Compressed<NX, C>,
    w: f64,
    dk: &Compressed<NX, C>,
) {
    for (sum, dk) in sum.iter_mut().zip(dk) {
        for (v, d) in sum.iter_mut().zip(dk) {
            *v += d * w;
        }
    }
}

dispatch! {
    /// One sample interval `dt` of the dynamics by classical RK4 in `substeps` substeps, the
    /// input held constant, with the exact Jacobians ∂x⁺/∂x and ∂x⁺/∂u at the non-zeros of
    /// `step`. `jacobian` writes the dynamics' value and its Jacobian `F` at one point (the
    /// generated crate's flat code; only the structural non-zeros of `F` are written, the rest of
    /// `jf` stays zero); `step` is the colouring of the step's pattern (the fill of the dynamics'
    /// pattern through the stages), with `C` at least its colours (the slots past them stay zero). `propagate` writes `dk = F_x·σ + F_u·E`
    /// for a compressed sensitivity `σ`: the generated crate's flat code over the non-zeros of
    /// `F`. On AVX2 in its clone for it ([`super::vector_unit`]).
    #[allow(clippy::type_complexity)]
    pub fn rk4_jacobian / rk4_jacobian_avx2 => rk4_stages
        <const NX: usize, const NU: usize, const C: usize>
        (
            jacobian: impl Fn(&[f64; NX], &[f64; NU], &mut [f64; NX], &mut DynamicsJacobian<NX, NU>),
            propagate: impl Fn(&DynamicsJacobian<NX, NU>, &Compressed<NX, C>, &mut Compressed<NX, C>),
            x: &[f64; NX],
            u: &[f64; NU],
            dt: f64,
            substeps: usize,
            step: &Colouring<'_, NX, NU>,
        ) -> ([f64; NX], [[f64; NX]; NX], [[f64; NU]; NX])
}

/// The substeps of [`rk4_jacobian`], inlined into each of its clones. No multiply–add is fused
/// in either clone (`FMA` is the dispatch's and unused here): the sums keep the order and the
/// roundings of the RK4 map written out, so both clones give the same sensitivities to the bit.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn rk4_stages<const FMA: bool, const NX: usize, const NU: usize, const C: usize>(
    jacobian: impl Fn(&[f64; NX], &[f64; NU], &mut [f64; NX], &mut DynamicsJacobian<NX, NU>),
    propagate: impl Fn(&DynamicsJacobian<NX, NU>, &Compressed<NX, C>, &mut Compressed<NX, C>),
    x: &[f64; NX],
    u: &[f64; NU],
    dt: f64,
    substeps: usize,
    step: &Colouring<'_, NX, NU>,
) -> ([f64; NX], [[f64; NX]; NX], [[f64; NU]; NX]) {
    let h = dt / substeps as f64;
    let mut s = *x;
    let mut sigma: Compressed<NX, C> = [[0.0; C]; NX];
    for i in 0..NX {
        if step.x[i] < C {
            sigma[i][step.x[i]] = 1.0;
        }
    }
    // Entries off the dynamics' pattern stay zero from here on. One buffer for every stage's
    // sensitivity `dk` (`propagate` writes all of it), and one for the next stage's
    // sensitivity `ts`.
    let mut jf: DynamicsJacobian<NX, NU> = ([[0.0; NX]; NX], [[0.0; NU]; NX]);
    let mut dk = [[0.0; C]; NX];
    let mut ts = [[0.0; C]; NX];
    let mut t = [0.0; NX];
    for _ in 0..substeps {
        let k1 = stage_derivative(&jacobian, &propagate, &s, u, &sigma, &mut jf, &mut dk);
        let mut sum = dk;
        advance((&s, &sigma), h * 0.5, (&k1, &dk), (&mut t, &mut ts));
        let k2 = stage_derivative(&jacobian, &propagate, &t, u, &ts, &mut jf, &mut dk);
        accumulate(&mut sum, 2.0, &dk);
        advance((&s, &sigma), h * 0.5, (&k2, &dk), (&mut t, &mut ts));
        let k3 = stage_derivative(&jacobian, &propagate, &t, u, &ts, &mut jf, &mut dk);
        accumulate(&mut sum, 2.0, &dk);
        advance((&s, &sigma), h, (&k3, &dk), (&mut t, &mut ts));
        let k4 = stage_derivative(&jacobian, &propagate, &t, u, &ts, &mut jf, &mut dk);
        for i in 0..NX {
            s[i] += (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (h / 6.0);
        }
        for ((sigma, sum), d) in sigma.iter_mut().zip(&sum).zip(&dk) {
            for ((v, w), d) in sigma.iter_mut().zip(sum).zip(d) {
                *v += (w + d) * (h / 6.0);
            }
        }
    }
    let (mut a, mut b) = ([[0.0; NX]; NX], [[0.0; NU]; NX]);
    for &(i, j) in step.nonzeros {
        let l = step.of(j);
        if l >= C {
            continue;
        }
        if j < NX {
            a[i][j] = sigma[i][l];
        } else {
            b[i][j - NX] = sigma[i][l];
        }
    }
    (s, a, b)
}
