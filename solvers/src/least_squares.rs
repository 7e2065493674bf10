//! Linearising least-squares costs and constraint rows at a point: value and Jacobian of a
//! function of (x, u) by forward-mode dual numbers, the Gauss–Newton terms of a weighted
//! least-squares cost, and the exact objective terms (the weighted square, a soft row's
//! penalty) that the solvers report.

use num_dual::Dual64;

/// Value and Jacobian (with respect to states and inputs) of `f` at `(x, u)`.
#[inline]
#[allow(clippy::type_complexity)]
pub fn jacobian<const NX: usize, const NU: usize, const M: usize>(
    f: impl Fn(&[Dual64; NX], &[Dual64; NU]) -> [Dual64; M],
    x: &[f64; NX],
    u: &[f64; NU],
) -> ([f64; M], [[f64; NX]; M], [[f64; NU]; M]) {
    let mut value = [0.0; M];
    let mut jx = [[0.0; NX]; M];
    let mut ju = [[0.0; NU]; M];
    let xd = x.map(Dual64::from);
    let ud = u.map(Dual64::from);
    for j in 0..NX {
        let mut xs = xd;
        xs[j].eps = 1.0;
        let r = f(&xs, &ud);
        for (i, ri) in r.iter().enumerate() {
            value[i] = ri.re;
            jx[i][j] = ri.eps;
        }
    }
    for j in 0..NU {
        let mut us = ud;
        us[j].eps = 1.0;
        let r = f(&xd, &us);
        for (i, ri) in r.iter().enumerate() {
            value[i] = ri.re;
            ju[i][j] = ri.eps;
        }
    }
    if NX + NU == 0 {
        value = f(&xd, &ud).map(|v| v.re);
    }
    (value, jx, ju)
}

/// Adds the Gauss–Newton terms of `(r − ref)ᵀ W (r − ref)`, linearised at the point, to the
/// Hessian blocks and gradients (deviation coordinates); returns the cost at the point.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn least_squares<const NX: usize, const NU: usize, const M: usize>(
    e: &[f64; M],
    jx: &[[f64; NX]; M],
    ju: &[[f64; NU]; M],
    w: &[[f64; M]; M],
    qxx: &mut [[f64; NX]; NX],
    qux: &mut [[f64; NX]; NU],
    quu: &mut [[f64; NU]; NU],
    qx: &mut [f64; NX],
    qu: &mut [f64; NU],
) -> f64 {
    // WJ and We, then the blocks 2 JᵀWJ and 2 JᵀWe.
    let mut wjx = [[0.0; NX]; M];
    let mut wju = [[0.0; NU]; M];
    let mut we = [0.0; M];
    let mut cost = 0.0;
    for i in 0..M {
        for l in 0..M {
            let wil = w[i][l];
            if wil == 0.0 {
                continue;
            }
            for j in 0..NX {
                wjx[i][j] += wil * jx[l][j];
            }
            for j in 0..NU {
                wju[i][j] += wil * ju[l][j];
            }
            we[i] += wil * e[l];
        }
        cost += e[i] * we[i];
    }
    for l in 0..M {
        for i in 0..NX {
            if jx[l][i] == 0.0 {
                continue;
            }
            for j in 0..NX {
                qxx[i][j] += 2.0 * jx[l][i] * wjx[l][j];
            }
            qx[i] += 2.0 * jx[l][i] * we[l];
        }
        for i in 0..NU {
            if ju[l][i] == 0.0 {
                continue;
            }
            for j in 0..NX {
                qux[i][j] += 2.0 * ju[l][i] * wjx[l][j];
            }
            for j in 0..NU {
                quu[i][j] += 2.0 * ju[l][i] * wju[l][j];
            }
            qu[i] += 2.0 * ju[l][i] * we[l];
        }
    }
    cost
}

/// (r − ref)ᵀ W (r − ref).
#[inline]
pub fn quadratic<const M: usize>(r: &[f64; M], reference: &[f64; M], w: &[[f64; M]; M]) -> f64 {
    let mut f = 0.0;
    for i in 0..M {
        for j in 0..M {
            f += (r[i] - reference[i]) * w[i][j] * (r[j] - reference[j]);
        }
    }
    f
}

/// The penalty l1·s + l2·s² of a soft row with value `v`, s its violation of `(lo, hi)`.
#[inline]
pub fn penalty(v: f64, (lo, hi): (f64, f64), (l1, l2): (f64, f64)) -> f64 {
    if l1 == 0.0 && l2 == 0.0 {
        return 0.0;
    }
    let s = (lo - v).max(v - hi).max(0.0);
    l1 * s + l2 * s * s
}
