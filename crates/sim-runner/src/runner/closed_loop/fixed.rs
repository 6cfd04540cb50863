//! The RK4 loop of [`super`] with the unit count and the strategy fixed at compile time.
//!
//! Everything the right-hand side reads lives in fixed-size arrays (no bounds checks, no
//! slice re-borrowing, every short loop unrolled), the observer is the dense
//! [`FixedObserver`](dobc::FixedObserver), and the strategy is a type parameter, so a stage has no branch on it.
//! Reference, feed-forward and O(t) are computed once per distinct time: RK4 evaluates at
//! t_k (= the previous step's t_{k+1}), twice at t_k + h/2 and at t_{k+1}.
//!
//! The operations and their order are those of [`Loop::rhs`], so the results are
//! bit-identical to the slice path (the fixed observer and plant are checked bit for bit by
//! the unit tests of `dobc` and `train-model`; whole paper runs, seeded and with a ρ override,
//! were compared against the slice path when this loop was written).

use super::{Loop, all_finite};
use crate::kernel::dim::{Dyn, Fixed};
use crate::metrics::MetricsAccumulator;
use crate::metrics::lanes::MetricsLanes;
use crate::metrics::trace::{TraceRecorder, TraceSample};
use crate::runner::code::{ORACLE, TDOBC};

#[cfg(target_arch = "x86_64")]
mod avx;
mod kernel;

use crate::kernel::{
    COLUMNS_MIN_N, VelocityChain, arr, lanes_of, law, modelled_input, mul_columns, mul_rows,
    one_lane, rows, transpose,
};
use kernel::{AtTime, Kernel, Signals};

impl<'l, 'a, const N: usize, const NX: usize, const AVX: bool> Kernel<'l, 'a, N, NX, AVX> {
    /// dy/dt; `TRUTH` (samples): also the signals of the sample, into `sig` (left as it is
    /// otherwise). d and e are formed at every stage for the oracle, which needs e.
    #[inline(always)]
    fn rhs<const D: usize, const S: u8, const TRUTH: bool>(
        &self,
        at: &AtTime<N>,
        y: &[f64; D],
        dy: &mut [f64; D],
        sig: &mut Signals<N>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if AVX && avx::blocked(N) {
            // SAFETY: AVX kernels are only built by rk4_avx, which runs on AVX CPUs only.
            return unsafe { self.rhs_avx::<D, S, TRUTH>(at, y, dy, sig) };
        }
        let r = at.r;
        // The state is read from y and the derivative written into dy in place (copies of
        // the arrays cost as much as a unit's arithmetic).
        let X: &[f64; NX] = y[..NX].try_into().unwrap();
        let P: &[f64; N] = y[NX..NX + N].try_into().unwrap();
        let (dX, dz) = dy.split_at_mut(NX);
        let dX: &mut [f64; NX] = dX.try_into().unwrap();
        let (dP, dzeta) = dz.split_at_mut(N);
        let dP: &mut [f64; N] = dP.try_into().unwrap();
        let (mut sx, mut sv) = ([0.0; N], [0.0; N]);
        for i in 0..N {
            sx[i] = X[i] + r.x - self.offset[i];
            sv[i] = X[N + i] + r.v;
        }
        let d_hat = self.obs.d_hat(P, X);
        let kx = if N >= COLUMNS_MIN_N {
            mul_columns(&self.KT, lanes_of(X))
        } else {
            mul_rows(&self.K, lanes_of(X))
        };
        let u = one_lane(law(&at.u_e, lanes_of(&d_hat), &self.inv_rho_hat, &kx));
        let dv = self.plant.acceleration(&sx, &sv, &u, &at.o);
        for i in 0..N {
            dX[i] = sv[i] - r.v;
            dX[N + i] = dv[i] - r.a;
        }
        let w_m = one_lane(modelled_input(&self.rho_hat, lanes_of(&u), &at.u_e));
        let (mut d, mut e, mut power) = ([0.0; N], [0.0; N], 0.0);
        if TRUTH || S == ORACLE {
            (d, e, power) = self.truth(X, dX, &w_m, &d_hat, &u, &sv);
        }
        match S {
            TDOBC => self.obs.derivative_tdobc(P, X, &w_m, dP),
            ORACLE => self.obs.derivative_oracle(P, X, &w_m, &e, dP),
            _ => {
                let zeta: &[f64; N] = y[NX + N..NX + 2 * N].try_into().unwrap();
                let dzeta: &mut [f64; N] = (&mut dzeta[..N]).try_into().unwrap();
                self.obs.derivative_causal(P, zeta, X, &w_m, dP, dzeta);
            }
        }
        if TRUTH {
            *sig = Signals {
                d_hat,
                u,
                d,
                e,
                power,
            };
        }
    }
}

/// Below this magnitude, a sum of fewer than 10⁸ values cannot overflow, in any order.
const SMALL: f64 = 1e300;

/// Every |v_j| < [`SMALL`] (so finite, and so is any sum of them: the divergence checks
/// below, sums of D dependent additions, are only evaluated when this fails, and then give
/// the slice loop's answer). A reduction of comparisons, which LLVM may reorder.
#[inline(always)]
fn all_below<const L: usize>(v: &[f64; L]) -> bool {
    let mut small = true;
    for x in v {
        small &= x.abs() < SMALL;
    }
    small
}

/// [`Loop::sample`] for the signals of a fixed-size evaluation.
#[inline(always)]
fn sample<const N: usize, const NX: usize, const D: usize>(
    t: f64,
    at: &AtTime<N>,
    y: &[f64; D],
    s: &Signals<N>,
    acc: &mut MetricsLanes<Fixed<N>, 1>,
    rec: &mut Option<&mut TraceRecorder>,
) -> bool {
    let X: &[f64; NX] = y[..NX].try_into().unwrap();
    let small = all_below(&[s.power]) & all_below(&s.e) & all_below(X);
    if !small {
        let check: f64 = s.power + s.e.iter().sum::<f64>() + X.iter().sum::<f64>();
        if !check.is_finite() {
            return false;
        }
    }
    let (x_err, v_err): (&[f64; N], &[f64; N]) =
        (y[..N].try_into().unwrap(), y[N..NX].try_into().unwrap());
    acc.push(
        t,
        lanes_of(x_err),
        lanes_of(v_err),
        lanes_of(&s.e),
        &[s.power],
    );
    if let Some(rec) = rec {
        rec.offer(
            &TraceSample {
                t,
                x_r: at.r.x,
                v_r: at.r.v,
                x_err: &X[..N],
                v_err: &X[N..],
                d: &s.d,
                d_hat: &s.d_hat,
                u: &s.u,
                o: &at.o,
                command: &[],
                f_model: &[],
            },
            false,
        );
    }
    true
}

/// Classical RK4 as in [`super::rk4`], for `N` units, `NX = 2N`, `D = dim y` and strategy `S`.
/// Leaves y at the last step reached; the divergence time if any. None when the observer has
/// no fixed form (the caller then takes the slice path).
pub(in crate::runner) fn rk4<const N: usize, const NX: usize, const D: usize, const S: u8>(
    lp: &Loop<'_>,
    steps: u64,
    dt: f64,
    y_out: &mut [f64],
    acc: &mut MetricsAccumulator,
    rec: &mut Option<&mut TraceRecorder>,
) -> Option<Option<f64>> {
    #[cfg(target_arch = "x86_64")]
    if lp.isa >= crate::base::isa::Isa::Avx2 {
        // SAFETY: the CPU supports AVX (a Prepared's instruction set is one the CPU runs).
        return unsafe { rk4_avx::<N, NX, D, S>(lp, steps, dt, y_out, acc, rec) };
    }
    rk4_body::<N, NX, D, S, false>(lp, steps, dt, y_out, acc, rec)
}

/// [`rk4`] compiled with AVX: its three-operand forms save the register copies that SSE2
/// needs, and as no FMA is enabled, every operation rounds as in the SSE2 build (bit-identical).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn rk4_avx<const N: usize, const NX: usize, const D: usize, const S: u8>(
    lp: &Loop<'_>,
    steps: u64,
    dt: f64,
    y_out: &mut [f64],
    acc: &mut MetricsAccumulator,
    rec: &mut Option<&mut TraceRecorder>,
) -> Option<Option<f64>> {
    rk4_body::<N, NX, D, S, true>(lp, steps, dt, y_out, acc, rec)
}

#[inline(always)]
fn rk4_body<const N: usize, const NX: usize, const D: usize, const S: u8, const AVX: bool>(
    lp: &Loop<'_>,
    steps: u64,
    dt: f64,
    y_out: &mut [f64],
    acc: &mut MetricsAccumulator,
    rec: &mut Option<&mut TraceRecorder>,
) -> Option<Option<f64>> {
    debug_assert!(lp.n == N && NX == 2 * N && y_out.len() == D);
    let (obs, plant) = super::super::fixed_forms::<N, NX>(lp.obs, &lp.plant.model)?;
    let (K, a_v) = (rows(lp.K), rows(&lp.plant.a_v_dense));
    let k = Kernel::<N, NX, AVX> {
        plant,
        obs,
        KT: transpose(&K),
        a_vT: transpose(&a_v),
        a_v_chain: VelocityChain::new(&a_v),
        K,
        a_v,
        inv_rho_hat: arr(&lp.inv_rho_hat),
        rho_hat: arr(&lp.rho_hat),
        rho: arr(&lp.plant.rho),
        masses: arr(&lp.plant.masses),
        offset: arr(&lp.plant.offset),
        lp,
    };
    let mut y: [f64; D] = arr(y_out);
    let (mut k1, mut k2, mut k3, mut k4) = ([0.0; D], [0.0; D], [0.0; D], [0.0; D]);
    let mut tmp = [0.0; D];
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let mut at0 = k.at(0.0);
    let mut result = None;
    let mut m = acc.0.to(0, Fixed::<N>);
    let mut s = Signals::ZERO;
    for step in 0..steps {
        let t = step as f64 * dt;
        k.rhs::<D, S, true>(&at0, &y, &mut k1, &mut s);
        if !sample::<N, NX, D>(t, &at0, &y, &s, &mut m, rec) {
            result = Some(t);
            break;
        }
        let at_half = k.at(t + h2);
        for j in 0..D {
            tmp[j] = y[j] + h2 * k1[j];
        }
        k.rhs::<D, S, false>(&at_half, &tmp, &mut k2, &mut s);
        for j in 0..D {
            tmp[j] = y[j] + h2 * k2[j];
        }
        k.rhs::<D, S, false>(&at_half, &tmp, &mut k3, &mut s);
        for j in 0..D {
            tmp[j] = y[j] + dt * k3[j];
        }
        let t1 = (step + 1) as f64 * dt;
        let at1 = k.at(t1);
        k.rhs::<D, S, false>(&at1, &tmp, &mut k4, &mut s);
        for j in 0..D {
            y[j] += h6 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
        if !all_below(&y) && !all_finite(&y) {
            result = Some(t1);
            break;
        }
        at0 = at1;
    }
    acc.0 = m.to(0, Dyn(N));
    y_out.copy_from_slice(&y);
    Some(result)
}
