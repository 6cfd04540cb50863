//! The plant side of W runs at once, shared by the batched continuous loop (`kernel`) and the
//! batched sampled loop (`runner/sampled/lanes.rs`): the reference, the feed-forward u_e (once
//! for every lane), each lane's disturbance O(t), the error-state derivative Ẋ under given
//! forces and the truth d, e and power, component-major (`X[j][l]` = state `j` of lane `l`).
//!
//! Each lane performs the scalar loops' operations in their order (no fused multiply-add, no
//! reassociation), so every lane is bit-identical to a scalar run.

#[cfg(target_arch = "x86_64")]
use dobc::{Avx, F64x4};
use train_model::model::FixedPlant;
use train_model::{Profile, Reference};

use crate::blocks::disturbance::Disturbance;
use crate::blocks::disturbance::lanes::DisturbanceLanes;
use crate::kernel::slice::SlicePlant;
use crate::kernel::{self, VelocityChain, arr, each_lane, flat, flat_mut, mul_rows, rows};
use crate::runner::Prepared;

/// Per-time inputs: the reference and u_e (shared by the lanes) and O (per lane).
#[derive(Clone, Copy)]
pub(in crate::runner) struct AtTime<const N: usize, const W: usize> {
    pub(in crate::runner) r: Reference,
    pub(in crate::runner) u_e: [f64; N],
    pub(in crate::runner) o: [[f64; W]; N],
}

/// One plant evaluation of every lane: Ẋ, and the absolute speeds and accelerations behind it.
pub(in crate::runner) struct PlantEval<const N: usize, const NX: usize, const W: usize> {
    pub(in crate::runner) dX: [[f64; W]; NX],
    pub(in crate::runner) v: [[f64; W]; N],
    pub(in crate::runner) dv: [[f64; W]; N],
}

/// The plant of `N` units (`NX = 2N` states) seen by W lanes.
pub(in crate::runner) struct PlantLanes<'a, const N: usize, const NX: usize, const W: usize> {
    pub(in crate::runner) profile: &'a Profile,
    /// Whether u_e includes the reference acceleration (`sim.feedforward_accel`).
    pub(in crate::runner) accel: bool,
    pub(in crate::runner) dist: DisturbanceLanes<'a, W>,
    pub(in crate::runner) plant: FixedPlant<'a, N>,
    /// (i−1)·S.
    pub(in crate::runner) offset: [f64; N],
    /// The velocity rows of A, for [A X]_v in the truth, and the same as a chain when they
    /// are one (the train's are; the same bits, [`VelocityChain`]).
    pub(in crate::runner) a_v: [[f64; NX]; N],
    pub(in crate::runner) a_v_chain: Option<VelocityChain<N>>,
    pub(in crate::runner) rho: [f64; N],
    pub(in crate::runner) masses: [f64; N],
    /// For W = 4 on a CPU with AVX: the plant acceleration on [`F64x4`] registers, one per unit
    /// (left to the arrays, LLVM splits a unit's four lanes into 2-wide halves).
    #[cfg(target_arch = "x86_64")]
    pub(in crate::runner) avx: Option<Avx>,
}

/// The [`Avx`] token for a W-lane plant: W = 4 and an instruction set that has AVX.
#[cfg(target_arch = "x86_64")]
fn avx_token<const W: usize>(isa: crate::base::isa::Isa) -> Option<Avx> {
    if W == 4 && isa >= crate::base::isa::Isa::Avx2 {
        Avx::detect()
    } else {
        None
    }
}

impl<'a, const N: usize, const NX: usize, const W: usize> PlantLanes<'a, N, NX, W> {
    /// The plant `sp` of a run of `p` as W lanes, with its fixed form `plant` and one
    /// disturbance per lane. Inlined, so that the loops that make one know its constants
    /// (the AVX token, the track) as when they built it themselves.
    #[inline(always)]
    pub(in crate::runner) fn new(
        p: &'a Prepared,
        sp: &SlicePlant<'_>,
        plant: FixedPlant<'a, N>,
        dists: &'a [Disturbance],
    ) -> Self {
        let a_v = rows(&sp.a_v_dense);
        Self {
            profile: &p.profile,
            accel: p.scenario.sim.feedforward_accel,
            dist: DisturbanceLanes::new(std::array::from_fn(|l| &dists[l])),
            plant,
            offset: arr(&sp.offset),
            a_v_chain: VelocityChain::new(&a_v),
            a_v,
            rho: arr(&sp.rho),
            masses: arr(&sp.masses),
            #[cfg(target_arch = "x86_64")]
            avx: avx_token::<W>(p.isa()),
        }
    }

    /// Reference, u_e and O at t.
    #[inline(always)]
    pub(in crate::runner) fn at(&self, t: f64) -> AtTime<N, W> {
        let r = self.profile.sample(t);
        let u_e = self.plant.feedforward(r.v, r.a, self.accel);
        let mut o = [[0.0; W]; N];
        self.dist.eval(t, &mut o);
        AtTime { r, u_e, o }
    }

    /// Ẋ of every lane at X under the drive's forces `f`: the sampled loop's evaluation (a
    /// single run's acceleration on `[f64; 1]` lanes, [`Self::eval_with`]).
    #[inline(always)]
    pub(in crate::runner) fn eval(
        &self,
        at: &AtTime<N, W>,
        X: &[[f64; W]; NX],
        f: &[[f64; W]; N],
    ) -> PlantEval<N, NX, W> {
        let mut dX = [[0.0; W]; NX];
        let (v, dv) = self.eval_with::<false>(at, X, f, &mut dX);
        PlantEval { dX, v, dv }
    }

    /// The continuous kernel's evaluation under the commands `f`, with Ẋ written into `dX`
    /// (its stage derivative: a `PlantEval` returned by value and copied into it costs a
    /// `memcpy` per stage at n = 48) and a single run's acceleration on `f64` lanes; the
    /// absolute speeds and accelerations returned.
    #[inline(always)]
    pub(in crate::runner) fn eval_into(
        &self,
        at: &AtTime<N, W>,
        X: &[[f64; W]; NX],
        f: &[[f64; W]; N],
        dX: &mut [[f64; W]; NX],
    ) -> ([[f64; W]; N], [[f64; W]; N]) {
        self.eval_with::<true>(at, X, f, dX)
    }

    /// [`Self::eval_into`]; `FLAT`: a single run's acceleration on `f64` lanes rather than
    /// `[f64; 1]` ones. The continuous kernel runs faster with it and the sampled loop without
    /// it, at nearly the same instruction counts (docs/performance.md#sampled-plant-lanes).
    #[inline(always)]
    fn eval_with<const FLAT: bool>(
        &self,
        at: &AtTime<N, W>,
        X: &[[f64; W]; NX],
        f: &[[f64; W]; N],
        dX: &mut [[f64; W]; NX],
    ) -> ([[f64; W]; N], [[f64; W]; N]) {
        let r = at.r;
        let (mut x, mut v) = ([[0.0; W]; N], [[0.0; W]; N]);
        for i in 0..N {
            each_lane::<W>(|l| {
                x[i][l] = X[i][l] + r.x - self.offset[i];
                v[i][l] = X[N + i][l] + r.v;
            });
        }
        let dv = self.acceleration::<FLAT>(&x, &v, f, &at.o);
        for i in 0..N {
            each_lane::<W>(|l| {
                dX[i][l] = v[i][l] - r.v;
                dX[N + i][l] = dv[i][l] - r.a;
            });
        }
        (v, dv)
    }

    /// v̇ of every lane ([`FixedPlant::acceleration`]; on [`F64x4`] registers for W = 4).
    #[inline(always)]
    fn acceleration<const FLAT: bool>(
        &self,
        x: &[[f64; W]; N],
        v: &[[f64; W]; N],
        f: &[[f64; W]; N],
        o: &[[f64; W]; N],
    ) -> [[f64; W]; N] {
        // The lane width a constant first: the W = 1 instances then hold no F64x4 path at all.
        #[cfg(target_arch = "x86_64")]
        if const { W == 4 }
            && let Some(avx) = self.avx
        {
            let four = |a: &[[f64; W]; N]| -> [F64x4; N] {
                std::array::from_fn(|i| avx.load(a[i].first_chunk().expect("W = 4")))
            };
            let dv = self
                .plant
                .acceleration(&four(x), &four(v), &four(f), &four(o));
            return std::array::from_fn(|i| {
                let d = dv[i].store();
                std::array::from_fn(|l| d[l])
            });
        }
        if const { W == 1 && FLAT } {
            // On f64 lanes rather than [f64; 1] ones, as the observer of a single run; the
            // result written in place (a copy at n = 48 is a call to memcpy).
            let mut dv = [[0.0; W]; N];
            *flat_mut(&mut dv) = self.plant.acceleration(flat(x), flat(v), flat(f), flat(o));
            return dv;
        }
        self.plant.acceleration(x, v, f, o)
    }

    /// The truth at X, given its evaluation `ev` under the forces `f`, the observer's w_m and
    /// d̂: d = M·(dṽ/dt − [A X]_v) − w_m, e = d̂ − d, and the traction power Σ ρ_i f_i v_i.
    #[inline(always)]
    pub(in crate::runner) fn truth(
        &self,
        X: &[[f64; W]; NX],
        ev: &PlantEval<N, NX, W>,
        f: &[[f64; W]; N],
        w_m: &[[f64; W]; N],
        d_hat: &[[f64; W]; N],
    ) -> ([[f64; W]; N], [[f64; W]; N], [f64; W]) {
        self.truth_of(X, &ev.dX, &ev.v, f, w_m, d_hat)
    }

    /// [`Self::truth`] from Ẋ and the absolute speeds v.
    #[inline(always)]
    pub(in crate::runner) fn truth_of(
        &self,
        X: &[[f64; W]; NX],
        dX: &[[f64; W]; NX],
        v: &[[f64; W]; N],
        f: &[[f64; W]; N],
        w_m: &[[f64; W]; N],
        d_hat: &[[f64; W]; N],
    ) -> ([[f64; W]; N], [[f64; W]; N], [f64; W]) {
        let ax = match &self.a_v_chain {
            Some(c) => c.mul(X),
            None => mul_rows(&self.a_v, X),
        };
        kernel::truth(&ax, &dX[N..], &self.masses, w_m, d_hat, &self.rho, f, v)
    }
}
