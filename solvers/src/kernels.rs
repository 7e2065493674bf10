//! Dense kernels on fixed-size rows and matrices: dot products, the Cholesky factorisation and
//! its solve.

/// The larger of two numbers, without `f64::max`'s NaN handling (NaN residuals are caught
/// separately, by the finiteness test of the iteration).
#[inline(always)]
pub(crate) fn larger(a: f64, b: f64) -> f64 {
    if b > a { b } else { a }
}

/// The smaller of two numbers (see [`larger`]).
#[inline(always)]
pub(crate) fn smaller(a: f64, b: f64) -> f64 {
    if b < a { b } else { a }
}

/// In-place Cholesky factorisation into the lower triangle; the strict upper triangle keeps the
/// matrix and `diag` receives its diagonal, for iterative refinement. A pivot that rounding has
/// pushed below a small floor (relative to its own diagonal entry: all its digits cancelled) is
/// raised to the floor (dynamic regularisation); false if the matrix is not finite.
#[inline]
pub(crate) fn cholesky<const NZ: usize>(
    h: &mut [[f64; NZ]; NZ],
    diag: &mut [f64; NZ],
) -> Option<bool> {
    cholesky_in::<false, NZ>(h, diag)
}

/// [`cholesky`] with its multiply–adds fused where `FMA` says ([`fused_in`]); inlined, so
/// that a clone for a CPU with the instruction compiles it with it.
#[inline(always)]
pub(crate) fn cholesky_in<const FMA: bool, const NZ: usize>(
    h: &mut [[f64; NZ]; NZ],
    diag: &mut [f64; NZ],
) -> Option<bool> {
    let mut floored = false;
    for j in 0..NZ {
        diag[j] = h[j][j];
    }
    for j in 0..NZ {
        let floor = PIVOT_FLOOR * diag[j].abs().max(f64::MIN_POSITIVE);
        let row_j = &mut h[j];
        let d = row_j[j] - dot_slices::<FMA>(&row_j[..j], &row_j[..j]);
        if !d.is_finite() {
            return None;
        }
        floored |= d < floor;
        let d = d.max(floor).sqrt();
        row_j[j] = d;
        let inv = 1.0 / d;
        let (upper, lower) = h.split_at_mut(j + 1);
        let lj = &upper[j][..j];
        for row_i in lower.iter_mut() {
            let v = row_i[j] - dot_slices::<FMA>(&row_i[..j], lj);
            row_i[j] = v * inv;
        }
    }
    Some(floored)
}

/// [`cholesky_in`] for a small matrix (the R̃_k of the Riccati recursion, NU × NU): the same
/// factor, pivot floor and result (without the copy of the diagonal, which only the
/// refinement of the condensed normal matrix reads), its sums taken term by term in loops of
/// fixed length that the compiler unrolls completely (the general factorisation's dot products
/// over slices cost more in loop control than in arithmetic on rows of a few entries: ~520
/// instructions for a 5 × 5 matrix). The reciprocals of the factor's diagonal, which it
/// computes on the way, go to `inv` (the Riccati solve multiplies by them).
#[inline(always)]
pub(crate) fn cholesky_small_in<const FMA: bool, const M: usize>(
    h: &mut [[f64; M]; M],
    inv: &mut [f64; M],
) -> Option<bool> {
    let mut floored = false;
    for j in 0..M {
        // h[j][j] is still the matrix's own diagonal entry here (the floor's reference).
        let floor = PIVOT_FLOOR * h[j][j].abs().max(f64::MIN_POSITIVE);
        let mut d = h[j][j];
        for c in 0..j {
            d = fused_in::<FMA>(-h[j][c], h[j][c], d);
        }
        if !d.is_finite() {
            return None;
        }
        floored |= d < floor;
        let d = d.max(floor).sqrt();
        h[j][j] = d;
        inv[j] = 1.0 / d;
        for i in j + 1..M {
            let mut v = h[i][j];
            for c in 0..j {
                v = fused_in::<FMA>(-h[i][c], h[j][c], v);
            }
            h[i][j] = v * inv[j];
        }
    }
    Some(floored)
}

/// Relative floor of the pivots of the Cholesky factorisation.
const PIVOT_FLOOR: f64 = 1e-14;

/// Solves L Lᵀ z = b in place (`z` holds b, then z) for the factor in the lower triangle of
/// `l`: forward by dot products along the rows of L, backward by updates along them (both
/// contiguous).
#[inline]
pub(crate) fn cholesky_solve<const M: usize>(l: &[[f64; M]; M], z: &mut [f64]) {
    for i in 0..M {
        let v = z[i] - dot_slices::<false>(&l[i][..i], &z[..i]);
        z[i] = v / l[i][i];
    }
    for i in (0..M).rev() {
        let xi = z[i] / l[i][i];
        z[i] = xi;
        for (zk, lik) in z[..i].iter_mut().zip(&l[i][..i]) {
            *zk -= lik * xi;
        }
    }
}

/// y ← y + α·x on whole rows (a loop of fixed length, which the compiler unrolls and
/// vectorises).
#[inline(always)]
pub(crate) fn axpy<const M: usize>(y: &mut [f64; M], alpha: f64, x: &[f64; M]) {
    axpy_in::<false, M>(y, alpha, x);
}

/// [`axpy`] with its multiply–adds fused where `FMA` says ([`fused_in`]).
#[inline(always)]
pub(crate) fn axpy_in<const FMA: bool, const M: usize>(y: &mut [f64; M], alpha: f64, x: &[f64; M]) {
    // In groups of four lanes, each one vector instruction, then the lanes left one by one: on
    // one loop over M lanes the compiler may split a group into single lanes (rows of an odd
    // width, or the last group of a row whose store it merges with another's).
    let (groups, rest) = y.as_chunks_mut::<4>();
    let (x_groups, x_rest) = x.as_chunks::<4>();
    for (g, xg) in groups.iter_mut().zip(x_groups) {
        for i in 0..4 {
            g[i] = fused_in::<FMA>(alpha, xg[i], g[i]);
        }
    }
    for (v, xv) in rest.iter_mut().zip(x_rest) {
        *v = fused_in::<FMA>(alpha, *xv, *v);
    }
}

/// a·b + c: one fused multiply–add where the build targets a CPU that has it (every ARM64;
/// on x86-64 e.g. `-C target-cpu=x86-64-v3`, see docs/generated-crates.md), else a product and
/// a sum (the compiler never fuses them on its own, and `f64::mul_add` without the instruction
/// is a slow library call).
#[inline(always)]
pub(crate) fn fused(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(any(target_feature = "fma", target_arch = "aarch64"))]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(any(target_feature = "fma", target_arch = "aarch64")))]
    {
        a * b + c
    }
}

/// a·b + c as [`fused`], or one fused multiply–add whatever the build targets if `FMA`: only
/// for code that runs on a CPU with the instruction and is compiled for it, i.e. inlined into
/// a function that enables the feature (the clones of [`super::vector_unit`]); elsewhere
/// `f64::mul_add` is a library call.
#[inline(always)]
pub(crate) fn fused_in<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { fused(a, b, c) }
}

/// The dot product of two rows, with four independent accumulators so that the additions
/// pipeline (and vectorise) instead of waiting on one another.
#[inline(always)]
pub(crate) fn dot<const M: usize>(a: &[f64; M], b: &[f64; M]) -> f64 {
    dot_in::<false, M>(a, b)
}

/// [`dot`] with its multiply–adds fused where `FMA` says ([`fused_in`]).
#[inline(always)]
pub(crate) fn dot_in<const FMA: bool, const M: usize>(a: &[f64; M], b: &[f64; M]) -> f64 {
    if M < 8 {
        // Short rows: a plain loop the compiler unrolls completely.
        let mut s = 0.0;
        for i in 0..M {
            s = fused_in::<FMA>(a[i], b[i], s);
        }
        return s;
    }
    // The same sums as `dot_slices` (lane i of the accumulator takes the entries i mod 4), on
    // chunks of fixed size: the compiler packs the four lanes into vector registers, which it
    // does not for the slices' chunks.
    let (ca, ra) = a.as_chunks::<4>();
    let (cb, rb) = b.as_chunks::<4>();
    let mut acc = [0.0; 4];
    for (x, y) in ca.iter().zip(cb) {
        for i in 0..4 {
            acc[i] = fused_in::<FMA>(x[i], y[i], acc[i]);
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// The dot product of two slices of equal length (see [`dot`]).
#[inline(always)]
fn dot_slices<const FMA: bool>(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] = fused_in::<FMA>(x[0], y[0], acc[0]);
        acc[1] = fused_in::<FMA>(x[1], y[1], acc[1]);
        acc[2] = fused_in::<FMA>(x[2], y[2], acc[2]);
        acc[3] = fused_in::<FMA>(x[3], y[3], acc[3]);
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// Whether every value is finite: one pass without a branch per value (an infinity's or a
/// NaN's exponent bits are all ones), for the checks of a solve's input and output.
#[inline]
pub fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    !values
        .iter()
        .fold(false, |any, v| any | (v.to_bits() & EXPONENT == EXPONENT))
}
