//! The closed-loop right-hand side of W runs at once: the batched twin of the fixed-size
//! kernel of `closed_loop/fixed.rs`, with every per-run `f64` of that kernel a lane array
//! `[f64; W]` and every signal component-major (`X[j][l]` = state `j` of lane `l`).
//!
//! The lanes share the design (K, L, the plant, the observer's matrices) and the time grid, so
//! the reference, the feed-forward u_e and every matrix entry are computed or loaded once and
//! applied to all lanes; only the disturbance O(t) (each run's own draw) and the state differ.
//! Each lane performs the scalar kernel's operations in the scalar kernel's order (no fused
//! multiply-add, no reassociation), which makes every lane bit-identical to a scalar run.

use dobc::FixedObserver;
use train_model::model::FixedPlant;
use train_model::{Profile, Reference};

use crate::disturbance::lanes::DisturbanceLanes;

/// Strategy codes for the `S` parameter (as the scalar fixed kernel's).
pub(super) const TDOBC: u8 = 0;
pub(super) const ORACLE: u8 = 1;
pub(super) const CAUSAL: u8 = 2;

/// Per-time inputs: the reference and u_e (shared by the lanes) and O (per lane).
#[derive(Clone, Copy)]
pub(super) struct AtTime<const N: usize, const W: usize> {
    pub(super) r: Reference,
    pub(super) u_e: [f64; N],
    pub(super) o: [[f64; W]; N],
}

/// Outputs of one evaluation that the sample needs.
#[derive(Clone, Copy)]
pub(super) struct Signals<const N: usize, const W: usize> {
    pub(super) e: [[f64; W]; N],
    pub(super) power: [f64; W],
}

/// The batch's constants as arrays.
pub(super) struct Kernel<'a, const N: usize, const NX: usize, const W: usize> {
    pub(super) profile: &'a Profile,
    pub(super) accel: bool,
    pub(super) dist: DisturbanceLanes<'a, W>,
    pub(super) plant: FixedPlant<'a, N>,
    pub(super) obs: FixedObserver<N, NX>,
    pub(super) K: [[f64; NX]; N],
    pub(super) a_v: [[f64; NX]; N],
    pub(super) inv_rho_hat: [f64; N],
    pub(super) rho_hat: [f64; N],
    pub(super) rho: [f64; N],
    pub(super) masses: [f64; N],
    pub(super) offset: [f64; N],
}

impl<const N: usize, const NX: usize, const W: usize> Kernel<'_, N, NX, W> {
    /// Reference, u_e and O at t.
    #[inline(always)]
    pub(super) fn at(&self, t: f64) -> AtTime<N, W> {
        let r = self.profile.sample(t);
        let u_e = self.plant.feedforward(r.v, r.a, self.accel);
        let mut o = [[0.0; W]; N];
        self.dist.eval(t, &mut o);
        AtTime { r, u_e, o }
    }

    /// dy/dt of every lane; `TRUTH`: also e and power (samples, and every stage for the oracle).
    #[inline(always)]
    pub(super) fn rhs<const D: usize, const S: u8, const TRUTH: bool>(
        &self,
        at: &AtTime<N, W>,
        y: &[[f64; W]; D],
        dy: &mut [[f64; W]; D],
    ) -> Signals<N, W> {
        let r = at.r;
        let mut X = [[0.0; W]; NX];
        X.copy_from_slice(&y[..NX]);
        let mut P = [[0.0; W]; N];
        P.copy_from_slice(&y[NX..NX + N]);
        let (mut sx, mut sv) = ([[0.0; W]; N], [[0.0; W]; N]);
        for i in 0..N {
            for l in 0..W {
                sx[i][l] = X[i][l] + r.x - self.offset[i];
                sv[i][l] = X[N + i][l] + r.v;
            }
        }
        let d_hat = self.obs.d_hat_lanes(&P, &X);
        let mut u = [[0.0; W]; N];
        for i in 0..N {
            let mut kx = [0.0; W];
            for j in 0..NX {
                for l in 0..W {
                    kx[l] += self.K[i][j] * X[j][l];
                }
            }
            for l in 0..W {
                u[i][l] = (at.u_e[i] - d_hat[i][l]) * self.inv_rho_hat[i] + kx[l];
            }
        }
        let dv = self.plant.acceleration_lanes(&sx, &sv, &u, &at.o);
        let mut dX = [[0.0; W]; NX];
        for i in 0..N {
            for l in 0..W {
                dX[i][l] = sv[i][l] - r.v;
                dX[N + i][l] = dv[i][l] - r.a;
            }
        }
        let mut w_m = [[0.0; W]; N];
        for i in 0..N {
            for l in 0..W {
                w_m[i][l] = self.rho_hat[i] * u[i][l] - at.u_e[i];
            }
        }
        let (mut e, mut power) = ([[0.0; W]; N], [0.0; W]);
        if TRUTH || S == ORACLE {
            for i in 0..N {
                let mut ax = [0.0; W];
                for j in 0..NX {
                    for l in 0..W {
                        ax[l] += self.a_v[i][j] * X[j][l];
                    }
                }
                for l in 0..W {
                    let d = self.masses[i] * (dX[N + i][l] - ax[l]) - w_m[i][l];
                    e[i][l] = d_hat[i][l] - d;
                    power[l] += self.rho[i] * u[i][l] * sv[i][l];
                }
            }
        }
        dy[..NX].copy_from_slice(&dX);
        let mut dP = [[0.0; W]; N];
        match S {
            TDOBC => self.obs.derivative_tdobc_lanes(&P, &X, &w_m, &mut dP),
            ORACLE => self.obs.derivative_oracle_lanes(&P, &X, &w_m, &e, &mut dP),
            _ => {
                let mut zeta = [[0.0; W]; N];
                zeta.copy_from_slice(&y[NX + N..NX + 2 * N]);
                let mut dzeta = [[0.0; W]; N];
                self.obs
                    .derivative_causal_lanes(&P, &zeta, &X, &w_m, &mut dP, &mut dzeta);
                dy[NX + N..NX + 2 * N].copy_from_slice(&dzeta);
            }
        }
        dy[NX..NX + N].copy_from_slice(&dP);
        Signals { e, power }
    }
}
