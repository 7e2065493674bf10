//! The condensed Hessian H of the dual active-set method, held as its Riccati factorisation
//! (never formed): the backward recursion over the dynamics, run once per solve (and not even
//! that while the dynamics and cost Hessians are unchanged), and solves y = H⁻¹r with it for a
//! condensed gradient r given stage by stage, in O(N·nx·(nx + nu)) each instead of the O(n²)
//! of a dense factor. It gives the unconstrained minimiser and the response H⁻¹nⱼ of every
//! constraint that joins the working set.
//!
//! The recursion is the block elimination of H from the last stage (P_N = Q_N; per stage
//! R̃ = R + BᵀPB, S̃ = S + BᵀPA, K = −R̃⁻¹S̃, P ← Q + AᵀPA + S̃ᵀK): H is positive definite if and
//! only if every R̃_k is, which is what the dual method needs.

use super::active_set::ActiveSet;
use super::data::StageQp;
use super::kernels::{cholesky, cholesky_solve, dot};

/// A trajectory of the homogeneous dynamics (x_0 = 0): inputs u_0 … u_{N−1}, states
/// x_1 … x_N (x[k] is x_{k+1}), filled up to stage `last` (u_last and x_last are there; N:
/// the whole trajectory, x_N included).
#[derive(Clone, Copy)]
pub(crate) struct Response<const NX: usize, const NU: usize, const N: usize> {
    pub(crate) u: [[f64; NU]; N],
    pub(crate) x: [[f64; NX]; N],
    pub(crate) last: usize,
}

/// A condensed gradient given stage by stage: r = ∂/∂z of Σ gx_kᵀx_k + gu_kᵀu_k + gnᵀx_N along
/// the homogeneous dynamics (gx_0 plays no part: x_0 is given). `last` is the last stage
/// (N: the terminal one) with a nonzero entry, where the backward pass starts.
pub(crate) struct Gradient<const NX: usize, const NU: usize, const N: usize> {
    pub(crate) gx: [[f64; NX]; N],
    pub(crate) gu: [[f64; NU]; N],
    pub(crate) gn: [f64; NX],
    pub(crate) last: usize,
}

impl<const NX: usize, const NU: usize, const N: usize> Gradient<NX, NU, N> {
    /// The zero gradient.
    pub(crate) fn zero() -> Self {
        Self {
            gx: [[0.0; NX]; N],
            gu: [[0.0; NU]; N],
            gn: [0.0; NX],
            last: 0,
        }
    }
}

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const N: usize,
    const NZ: usize,
    const MC: usize,
    const NW: usize,
> ActiveSet<NX, NU, NC, N, NZ, MC, NW>
{
    /// The Riccati factorisation of the condensed Hessian of `qp`, run unless the data that
    /// shape it are those of the last one. False if H is not positive definite (a pivot of
    /// some R̃_k had to be raised: an input without weight) or not finite.
    pub(crate) fn factor_hessian(&mut self, qp: &StageQp<NX, NU, NC, N>) -> bool {
        self.reused_factor = self.factored && self.shape.holds(qp);
        if self.reused_factor {
            return true;
        }
        self.shape.keep(qp);
        self.gram_ready = false;
        self.factored = self.riccati(qp);
        self.factored
    }

    /// The backward recursion: per stage the Cholesky factor of R̃_k and the gain K_k.
    fn riccati(&mut self, qp: &StageQp<NX, NU, NC, N>) -> bool {
        let mut p = qp.qnn;
        for k in (0..N).rev() {
            let (a, b) = (&qp.a[k], &qp.b[k]);
            // bp = BᵀP, R̃ = R + bp·B, S̃ = S + bp·A.
            let mut bp = [[0.0; NX]; NU];
            for i in 0..NU {
                for m in 0..NX {
                    let bmi = b[m][i];
                    for l in 0..NX {
                        bp[i][l] += bmi * p[m][l];
                    }
                }
            }
            let mut rt = qp.quu[k];
            let mut st = qp.qux[k];
            for i in 0..NU {
                for l in 0..NX {
                    for j in 0..NU {
                        rt[i][j] += bp[i][l] * b[l][j];
                    }
                    for j in 0..NX {
                        st[i][j] += bp[i][l] * a[l][j];
                    }
                }
            }
            let mut diag = [0.0; NU];
            if cholesky(&mut rt, &mut diag) != Some(false) {
                return false;
            }
            self.rinv[k] = Self::inverse(&rt);
            self.gain[k] = self.gain_of(k, &st);
            if k > 0 {
                p = Self::cost_to_go(qp, k, &p, &st, &self.gain[k]);
            }
        }
        true
    }

    /// R̃⁻¹ from the Cholesky factor of R̃ (its lower triangle), column by column.
    fn inverse(chol: &[[f64; NU]; NU]) -> [[f64; NU]; NU] {
        let mut inv = [[0.0; NU]; NU];
        for j in 0..NU {
            let mut col = [0.0; NU];
            col[j] = 1.0;
            cholesky_solve(chol, &mut col);
            for i in 0..NU {
                inv[i][j] = col[i];
            }
        }
        inv
    }

    /// K_k = −R̃_k⁻¹S̃_k.
    fn gain_of(&self, k: usize, st: &[[f64; NX]; NU]) -> [[f64; NX]; NU] {
        let mut gain = [[0.0; NX]; NU];
        for i in 0..NU {
            for m in 0..NU {
                let r = self.rinv[k][i][m];
                for j in 0..NX {
                    gain[i][j] -= r * st[m][j];
                }
            }
        }
        gain
    }

    /// P_k = Q_k + A_kᵀP_{k+1}A_k + S̃_kᵀK_k, symmetrised.
    fn cost_to_go(
        qp: &StageQp<NX, NU, NC, N>,
        k: usize,
        p: &[[f64; NX]; NX],
        st: &[[f64; NX]; NU],
        gain: &[[f64; NX]; NU],
    ) -> [[f64; NX]; NX] {
        let a = &qp.a[k];
        let mut pa = [[0.0; NX]; NX];
        for m in 0..NX {
            for l in 0..NX {
                let pml = p[m][l];
                for j in 0..NX {
                    pa[m][j] += pml * a[l][j];
                }
            }
        }
        let mut next = qp.qxx[k];
        for i in 0..NX {
            for j in 0..NX {
                let mut v = 0.0;
                for m in 0..NX {
                    v += a[m][i] * pa[m][j];
                }
                for m in 0..NU {
                    v += st[m][i] * gain[m][j];
                }
                next[i][j] += v;
            }
        }
        for i in 0..NX {
            for j in 0..i {
                let v = 0.5 * (next[i][j] + next[j][i]);
                next[i][j] = v;
                next[j][i] = v;
            }
        }
        next
    }

    /// y = H⁻¹r for the condensed gradient `g`, as the trajectory it gives: the backward pass
    /// s_N = gn, r̃_k = gu_k + B_kᵀs_{k+1}, e_k = R̃_k⁻¹r̃_k, s_k = gx_k + A_kᵀs_{k+1} + K_kᵀr̃_k
    /// from `g.last` down, then u_k = K_k x_k + e_k forward from x_0 = 0 up to stage `upto`
    /// (N: the whole trajectory).
    pub(crate) fn respond(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        g: &Gradient<NX, NU, N>,
        upto: usize,
    ) -> Response<NX, NU, N> {
        let mut e = [[0.0; NU]; N];
        let mut s = if g.last == N { g.gn } else { [0.0; NX] };
        for k in (0..g.last.min(N - 1) + 1).rev() {
            let (a, b, gain) = (&qp.a[k], &qp.b[k], &self.gain[k]);
            let mut rt = g.gu[k];
            for i in 0..NU {
                for l in 0..NX {
                    rt[i] += b[l][i] * s[l];
                }
            }
            let rinv = &self.rinv[k];
            for i in 0..NU {
                let mut v = 0.0;
                for m in 0..NU {
                    v += rinv[i][m] * rt[m];
                }
                e[k][i] = v;
            }
            if k > 0 {
                let mut next = g.gx[k];
                for i in 0..NX {
                    let mut v = 0.0;
                    for l in 0..NX {
                        v += a[l][i] * s[l];
                    }
                    for m in 0..NU {
                        v += gain[m][i] * rt[m];
                    }
                    next[i] += v;
                }
                s = next;
            }
        }
        self.forward_pass(qp, &e, upto)
    }

    /// The closed-loop trajectory u_k = K_k x_k + e_k, x_{k+1} = A_k x_k + B_k u_k from 0, up
    /// to stage `upto` (u_upto and x_upto, or everything for N).
    fn forward_pass(
        &self,
        qp: &StageQp<NX, NU, NC, N>,
        e: &[[f64; NU]; N],
        upto: usize,
    ) -> Response<NX, NU, N> {
        let mut out = Response {
            u: [[0.0; NU]; N],
            x: [[0.0; NX]; N],
            last: upto.min(N),
        };
        let mut x = [0.0; NX];
        for k in 0..(upto + 1).min(N) {
            let (a, b, gain) = (&qp.a[k], &qp.b[k], &self.gain[k]);
            let mut u = e[k];
            for i in 0..NU {
                for j in 0..NX {
                    u[i] += gain[i][j] * x[j];
                }
            }
            let mut next = [0.0; NX];
            for i in 0..NX {
                let mut v = 0.0;
                for j in 0..NX {
                    v += a[i][j] * x[j];
                }
                for j in 0..NU {
                    v += b[i][j] * u[j];
                }
                next[i] = v;
            }
            out.u[k] = u;
            out.x[k] = next;
            x = next;
        }
        out
    }

    /// The Gramians G_1 … G_N of the factor and its closed loops, unless they are those of the
    /// current one: with G_0 = 0, G_{k+1} = A_cl G_k A_clᵀ + B R̃_k⁻¹Bᵀ (A_cl = A_k + B_k K_k,
    /// the closed loop).
    /// A gradient held at stage k alone has costate s_{t−1} = A_clᵀs_t below k, so its
    /// response's forward pass x_{t+1} = A_cl x_t + B R̃⁻¹Bᵀs_{t+1} from x_0 = 0 is x_t = G_t s_t
    /// up to stage k: the response there without either pass.
    pub(crate) fn gramian(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        if self.gram_ready {
            return;
        }
        let mut g = [[0.0; NX]; NX];
        for k in 0..N {
            let (a, b, gain, rinv) = (&qp.a[k], &qp.b[k], &self.gain[k], &self.rinv[k]);
            let mut acl = *a;
            let mut br = [[0.0; NU]; NX];
            for i in 0..NX {
                for m in 0..NU {
                    let bim = b[i][m];
                    for j in 0..NX {
                        acl[i][j] += bim * gain[m][j];
                    }
                    for j in 0..NU {
                        br[i][j] += bim * rinv[m][j];
                    }
                }
            }
            let mut ag = [[0.0; NX]; NX];
            for i in 0..NX {
                for l in 0..NX {
                    let ail = acl[i][l];
                    for j in 0..NX {
                        ag[i][j] += ail * g[l][j];
                    }
                }
            }
            let mut next = [[0.0; NX]; NX];
            for i in 0..NX {
                for j in 0..=i {
                    let mut v = 0.0;
                    for l in 0..NX {
                        v += ag[i][l] * acl[j][l];
                    }
                    for m in 0..NU {
                        v += br[i][m] * b[j][m];
                    }
                    next[i][j] = v;
                    next[j][i] = v;
                }
            }
            self.gram[k] = next;
            self.acl[k] = acl;
            g = next;
        }
        self.gram_ready = true;
    }

    /// The response H⁻¹n of a constraint at stage `k` (its row's gradient `gx` on x_k, `gu`
    /// on u_k, signed; `gu` unused at the terminal stage) at that stage, by the Gramians
    /// ([`Self::gramian`]: they must be current): its costate s_k = gx + K_kᵀgu there (gx at
    /// the terminal stage), which is also the row on a state followed by the closed loop
    /// (nᵀ(x, Kx) = sᵀx); its state x_k = G_k s_k; and its input's part e = u_k − K_k x_k =
    /// R̃_k⁻¹gu that is not the closed loop's (zero at the terminal stage).
    pub(crate) fn own_response(
        &self,
        k: usize,
        gx: &[f64; NX],
        gu: &[f64; NU],
    ) -> ([f64; NX], [f64; NX], [f64; NU]) {
        let mut x = [0.0; NX];
        let mut e = [0.0; NU];
        if k == N {
            let g = &self.gram[N - 1];
            for i in 0..NX {
                x[i] = dot(&g[i], gx);
            }
            return (*gx, x, e);
        }
        let (gain, rinv) = (&self.gain[k], &self.rinv[k]);
        let mut s = *gx;
        for m in 0..NU {
            for i in 0..NX {
                s[i] += gain[m][i] * gu[m];
            }
        }
        if k > 0 {
            let g = &self.gram[k - 1];
            for i in 0..NX {
                x[i] = dot(&g[i], &s);
            }
        }
        for i in 0..NU {
            e[i] = dot(&rinv[i], gu);
        }
        (s, x, e)
    }

    /// The unconstrained minimiser z0 = −H⁻¹f, with f the condensed gradient at z = 0 (the
    /// stage gradients along the free response).
    pub(crate) fn unconstrained(&mut self, qp: &StageQp<NX, NU, NC, N>) {
        let zero = [[0.0; NU]; N];
        let mut xf = [[0.0; NX]; N];
        qp.simulate(&zero, &mut xf);
        let mut g = Gradient::zero();
        g.last = N;
        for k in 0..N {
            let xk = if k == 0 { qp.x0 } else { xf[k - 1] };
            for i in 0..NX {
                g.gx[k][i] = qp.qx[k][i];
                for j in 0..NX {
                    g.gx[k][i] += qp.qxx[k][i][j] * xk[j];
                }
            }
            for i in 0..NU {
                g.gu[k][i] = qp.qu[k][i];
                for j in 0..NX {
                    g.gu[k][i] += qp.qux[k][i][j] * xk[j];
                }
            }
        }
        g.gn = qp.qn;
        for i in 0..NX {
            for j in 0..NX {
                g.gn[i] += qp.qnn[i][j] * xf[N - 1][j];
            }
        }
        let y = self.respond(qp, &g, N);
        let y = y.u.as_flattened();
        for i in 0..NZ {
            self.z0[i] = -y[i];
        }
    }
}
