//! The closed-loop right-hand side of W runs at once: the batched twin of the fixed-size
//! kernel of `closed_loop/fixed.rs`, with every per-run `f64` of that kernel a lane array
//! `[f64; W]` and every signal component-major (`X[j][l]` = state `j` of lane `l`).
//!
//! The lanes share the design (K, L, the plant, the observer's matrices) and the time grid, so
//! the reference, the feed-forward u_e and every matrix entry are computed or loaded once and
//! applied to all lanes; only the disturbance O(t) (each run's own draw) and the state differ.
//! The plant side (Ẋ, the truth) is [`PlantLanes`], which the batched sampled loop shares.
//! Each lane performs the scalar kernel's operations in the scalar kernel's order (no fused
//! multiply-add, no reassociation), which makes every lane bit-identical to a scalar run.

use dobc::FixedObserver;

use super::plant::{AtTime, PlantLanes};
use crate::kernel::{law, modelled_input, mul_rows};
use crate::runner::code::{ORACLE, TDOBC};

/// Outputs of one evaluation that the sample needs.
#[derive(Clone, Copy)]
pub(super) struct Signals<const N: usize, const W: usize> {
    pub(super) e: [[f64; W]; N],
    pub(super) power: [f64; W],
}

/// The batch's constants as arrays.
pub(in crate::runner) struct Kernel<'a, const N: usize, const NX: usize, const W: usize> {
    pub(super) plant: PlantLanes<'a, N, NX, W>,
    pub(super) obs: FixedObserver<N, NX>,
    pub(super) K: [[f64; NX]; N],
    pub(super) inv_rho_hat: [f64; N],
    pub(super) rho_hat: [f64; N],
}

impl<const N: usize, const NX: usize, const W: usize> Kernel<'_, N, NX, W> {
    /// dy/dt of every lane; `TRUTH`: also e and power (samples, and every stage for the oracle).
    #[inline(always)]
    pub(super) fn rhs<const D: usize, const S: u8, const TRUTH: bool>(
        &self,
        at: &AtTime<N, W>,
        y: &[[f64; W]; D],
        dy: &mut [[f64; W]; D],
    ) -> Signals<N, W> {
        // Read from y and written into dy in place, as the scalar fixed-size loop does (the
        // copies cost 1.5 % of a batched paper run's instructions).
        let X: &[[f64; W]; NX] = y[..NX].try_into().unwrap();
        let P: &[[f64; W]; N] = y[NX..NX + N].try_into().unwrap();
        let d_hat = self.obs.d_hat(P, X);
        let u = law(&at.u_e, &d_hat, &self.inv_rho_hat, &mul_rows(&self.K, X));
        let ev = self.plant.eval(at, X, &u);
        let w_m = modelled_input(&self.rho_hat, &u, &at.u_e);
        let (e, power) = if TRUTH || S == ORACLE {
            let (_, e, power) = self.plant.truth(X, &ev, &u, &w_m, &d_hat);
            (e, power)
        } else {
            ([[0.0; W]; N], [0.0; W])
        };
        let (dX, dz) = dy.split_at_mut(NX);
        dX.copy_from_slice(&ev.dX);
        let (dP, dzeta) = dz.split_at_mut(N);
        let dP: &mut [[f64; W]; N] = dP.try_into().unwrap();
        match S {
            TDOBC => self.obs.derivative_tdobc(P, X, &w_m, dP),
            ORACLE => self.obs.derivative_oracle(P, X, &w_m, &e, dP),
            _ => {
                let zeta: &[[f64; W]; N] = y[NX + N..NX + 2 * N].try_into().unwrap();
                let dzeta: &mut [[f64; W]; N] = (&mut dzeta[..N]).try_into().unwrap();
                self.obs.derivative_causal(P, zeta, X, &w_m, dP, dzeta);
            }
        }
        Signals { e, power }
    }
}
