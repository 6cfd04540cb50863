//! The closed-loop right-hand side of W runs at once (W = 1: a single run), with every per-run
//! `f64` a lane array `[f64; W]` and every signal component-major (`X[j][l]` = state `j` of
//! lane `l`).
//!
//! The lanes share the design (K, L, the plant, the observer's matrices) and the time grid, so
//! the reference, the feed-forward u_e and every matrix entry are computed or loaded once and
//! applied to all lanes; only the disturbance O(t) (each run's own draw) and the state differ.
//! The plant side (Ẋ, the truth) is [`PlantLanes`], which the batched sampled loop shares.
//! Each lane performs the slice loop's operations in its order (no fused multiply-add, no
//! reassociation), which makes every lane bit-identical to the slice loop
//! (`runner/closed_loop.rs`). A single run of a long train on an AVX CPU takes the blocked
//! form of `avx.rs` instead, four units per register, with the same bits.

use dobc::FixedObserver;

use super::plant::{AtTime, PlantLanes};
use crate::kernel::{
    COLUMNS_MIN_N, as_lanes, flat, flat_mut, flat_rows, flat_rows_mut, law, modelled_input,
    mul_columns, mul_rows,
};
use crate::runner::code::{ORACLE, TDOBC};

/// Outputs of one evaluation that the sample needs: e and the power for the metrics, d̂, u and
/// d for a single run's traces.
#[derive(Clone, Copy)]
pub(in crate::runner) struct Signals<const N: usize, const W: usize> {
    pub(in crate::runner) d_hat: [[f64; W]; N],
    pub(in crate::runner) u: [[f64; W]; N],
    pub(in crate::runner) d: [[f64; W]; N],
    pub(in crate::runner) e: [[f64; W]; N],
    pub(in crate::runner) power: [f64; W],
}

impl<const N: usize, const W: usize> Signals<N, W> {
    pub(super) const ZERO: Self = Self {
        d_hat: [[0.0; W]; N],
        u: [[0.0; W]; N],
        d: [[0.0; W]; N],
        e: [[0.0; W]; N],
        power: [0.0; W],
    };
}

/// Rows of the blocked AVX forms (`avx.rs`) up to 4 × this.
#[cfg(target_arch = "x86_64")]
pub(super) const MAX_REGISTERS: usize = 12;

/// Whether a single run of `n` units takes the blocked right-hand side of `avx.rs` on an AVX2
/// CPU: a long train (K X by columns) of whole registers (of the loop's sizes: 8, 12, 24, 48).
#[cfg(target_arch = "x86_64")]
pub(super) const fn blocked(n: usize) -> bool {
    n >= COLUMNS_MIN_N && n.is_multiple_of(4) && n / 4 <= MAX_REGISTERS
}

/// The batch's constants as arrays.
pub(in crate::runner) struct Kernel<'a, const N: usize, const NX: usize, const W: usize> {
    pub(super) plant: PlantLanes<'a, N, NX, W>,
    pub(super) obs: FixedObserver<N, NX>,
    pub(super) K: [[f64; NX]; N],
    /// K column-major, for long trains (N >= [`COLUMNS_MIN_N`]: the inner loop then runs over
    /// rows and vectorises; by rows, n = 48 took 80 % more instructions).
    pub(super) KT: [[f64; N]; NX],
    pub(super) inv_rho_hat: [f64; N],
    pub(super) rho_hat: [f64; N],
}

impl<const N: usize, const NX: usize, const W: usize> Kernel<'_, N, NX, W> {
    /// dy/dt of every lane; `TRUTH` (samples): also the signals of the sample, into `sig` (left
    /// as they are otherwise). d and e are formed at every stage for the oracle, which needs e.
    /// `AVX`: the caller is compiled for AVX2 and runs on a CPU with it, so that a single run of
    /// a long train ([`blocked`]) takes the blocked form. A constant, so that each instance
    /// compiles one of the two forms, not both (as a field of the kernel, both: 7 % of
    /// sim-runner's build).
    ///
    /// # Safety
    /// With `AVX = true`, the CPU must have AVX2 (the blocked form's instructions). `AVX =
    /// false` is always safe.
    #[inline(always)]
    pub(super) unsafe fn rhs<const D: usize, const S: u8, const TRUTH: bool, const AVX: bool>(
        &self,
        at: &AtTime<N, W>,
        y: &[[f64; W]; D],
        dy: &mut [[f64; W]; D],
        sig: &mut Signals<N, W>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if const { W == 1 && AVX && blocked(N) } {
            // SAFETY: with AVX = true the CPU has AVX2 (this function's contract).
            return unsafe { self.rhs_blocked::<D, S, TRUTH>(at, y, dy, sig) };
        }
        // Read from y and written into dy in place (copies of the arrays cost as much as a
        // unit's arithmetic).
        let X: &[[f64; W]; NX] = y[..NX].try_into().unwrap();
        let P: &[[f64; W]; N] = y[NX..NX + N].try_into().unwrap();
        // The signals are kept where they are made, and read through references: a copy of an
        // n = 48 array is a call to memcpy.
        let (d_flat, d_lanes);
        let d_hat: &[[f64; W]; N] = if const { W == 1 } {
            // A single run's observer on f64 lanes rather than [f64; 1] ones: LLVM's code for
            // the one-element arrays took 7 % more instructions on the paper case.
            d_flat = self.obs.d_hat(flat(P), flat(X));
            as_lanes(&d_flat)
        } else {
            d_lanes = self.obs.d_hat(P, X);
            &d_lanes
        };
        let kx = if N >= COLUMNS_MIN_N {
            mul_columns(&self.KT, X)
        } else {
            mul_rows(&self.K, X)
        };
        let u = law(&at.u_e, d_hat, &self.inv_rho_hat, &kx);
        let (dX, dz) = dy.split_at_mut(NX);
        let dX: &mut [[f64; W]; NX] = dX.try_into().unwrap();
        let (v, _) = self.plant.eval_into(at, X, &u, dX);
        let w_m = modelled_input(&self.rho_hat, &u, &at.u_e);
        let mut e_own = [[0.0; W]; N];
        let e: &[[f64; W]; N] = if TRUTH {
            (sig.d, sig.e, sig.power) = self.plant.truth_of(X, dX, &v, &u, &w_m, d_hat);
            sig.d_hat = *d_hat;
            sig.u = u;
            &sig.e
        } else {
            if S == ORACLE {
                (_, e_own, _) = self.plant.truth_of(X, dX, &v, &u, &w_m, d_hat);
            }
            &e_own
        };
        let (dP, dzeta) = dz.split_at_mut(N);
        let dP: &mut [[f64; W]; N] = dP.try_into().unwrap();
        let zeta = &y[NX + N..];
        if const { W == 1 } {
            let (zeta, dzeta) = (flat_rows(zeta), flat_rows_mut(dzeta));
            self.observer::<S, f64>(
                flat(P),
                zeta,
                flat(X),
                flat(&w_m),
                flat(e),
                flat_mut(dP),
                dzeta,
            );
        } else {
            self.observer::<S, [f64; W]>(P, zeta, X, &w_m, e, dP, dzeta);
        }
    }

    /// Ṗ (and ζ̇ for the causal observer, from ζ) of strategy `S`.
    #[inline(always)]
    fn observer<const S: u8, V: dobc::Lane<Scalar = f64>>(
        &self,
        P: &[V; N],
        zeta: &[V],
        X: &[V; NX],
        w_m: &[V; N],
        e: &[V; N],
        dP: &mut [V; N],
        dzeta: &mut [V],
    ) {
        match S {
            TDOBC => self.obs.derivative_tdobc(P, X, w_m, dP),
            ORACLE => self.obs.derivative_oracle(P, X, w_m, e, dP),
            _ => {
                let zeta: &[V; N] = zeta[..N].try_into().unwrap();
                let dzeta: &mut [V; N] = (&mut dzeta[..N]).try_into().unwrap();
                self.obs.derivative_causal(P, zeta, X, w_m, dP, dzeta);
            }
        }
    }
}
