//! The fixed-size kernel's data: the run's constants as arrays ([`Kernel`]), the per-time
//! inputs and the sample's signals, and the truth that the scalar and the
//! AVX right-hand sides share.

use dobc::FixedObserver;
use train_model::Reference;
use train_model::model::FixedPlant;

use super::super::Loop;
use crate::kernel::{
    self, COLUMNS_MIN_N, VelocityChain, lanes_of, mul_columns, mul_rows, one_lane,
};

/// Per-time inputs: reference, u_e, O.
#[derive(Clone, Copy)]
pub(super) struct AtTime<const N: usize> {
    pub(super) r: Reference,
    pub(super) u_e: [f64; N],
    pub(super) o: [f64; N],
}

/// Outputs of one evaluation that the sample needs.
#[derive(Clone, Copy)]
pub(super) struct Signals<const N: usize> {
    pub(super) d_hat: [f64; N],
    pub(super) u: [f64; N],
    pub(super) d: [f64; N],
    pub(super) e: [f64; N],
    pub(super) power: f64,
}

impl<const N: usize> Signals<N> {
    pub(super) const ZERO: Self = Self {
        d_hat: [0.0; N],
        u: [0.0; N],
        d: [0.0; N],
        e: [0.0; N],
        power: 0.0,
    };
}

/// The run's constants as arrays. `AVX`: built by [`rk4_avx`], after the CPU was checked.
pub(super) struct Kernel<'l, 'a, const N: usize, const NX: usize, const AVX: bool> {
    pub(super) lp: &'l Loop<'a>,
    pub(super) plant: FixedPlant<'l, N>,
    pub(super) obs: FixedObserver<N, NX>,
    pub(super) K: [[f64; NX]; N],
    pub(super) a_v: [[f64; NX]; N],
    /// K and the velocity rows of A column-major, for long trains (N >= [`COLUMNS_MIN_N`]).
    pub(super) KT: [[f64; N]; NX],
    pub(super) a_vT: [[f64; N]; NX],
    /// The velocity rows of A as a chain ([`VelocityChain`]), when they are one (the train's are).
    pub(super) a_v_chain: Option<VelocityChain<N>>,
    pub(super) inv_rho_hat: [f64; N],
    pub(super) rho_hat: [f64; N],
    pub(super) rho: [f64; N],
    pub(super) masses: [f64; N],
    pub(super) offset: [f64; N],
}

impl<'l, 'a, const N: usize, const NX: usize, const AVX: bool> Kernel<'l, 'a, N, NX, AVX> {
    #[inline(always)]
    pub(super) fn at(&self, t: f64) -> AtTime<N> {
        let lp = self.lp;
        let r = lp.profile.sample(t);
        let u_e = self.plant.feedforward(r.v, r.a, lp.accel);
        let mut o = [0.0; N];
        lp.dist.eval(t, &mut o);
        AtTime { r, u_e, o }
    }

    /// The true d, e = d̂ − d and the traction power, from X, its derivative and the signals
    /// of the evaluation ([`kernel::truth`], one lane).
    #[inline(always)]
    pub(super) fn truth(
        &self,
        X: &[f64; NX],
        dX: &[f64; NX],
        w_m: &[f64; N],
        d_hat: &[f64; N],
        u: &[f64; N],
        sv: &[f64; N],
    ) -> ([f64; N], [f64; N], f64) {
        let X = lanes_of(X);
        let ax = match &self.a_v_chain {
            Some(c) => c.mul(X),
            None if N >= COLUMNS_MIN_N => mul_columns(&self.a_vT, X),
            None => mul_rows(&self.a_v, X),
        };
        let (d, e, power) = kernel::truth(
            &ax,
            &lanes_of(dX)[N..],
            &self.masses,
            lanes_of(w_m),
            lanes_of(d_hat),
            &self.rho,
            lanes_of(u),
            lanes_of(sv),
        );
        (one_lane(d), one_lane(e), power[0])
    }
}
