//! The closed-loop right-hand side and the fixed-step RK4 driver.
//!
//! The integrated state is y = [X, z]: the error state X = [x̃, ṽ] of docs/model.md#errors (not the absolute
//! positions, whose size, ~10³ m, would swamp millimetre errors in an adaptive error norm and
//! cost digits in RK4) and z the observer state (P, and the predictor X̂ for the causal IDOBC).
//! One evaluation of the right-hand side at (t, y):
//! 1. reference (x_r, v_r, a_r) and the absolute state x_i = x̃_i + x_r − (i−1)S, v_i = ṽ_i + v_r;
//! 2. d̂ = P + L X (depends on z only, so the control law can use it: no algebraic loop);
//! 3. u_i = (u_e,i − d̂_i)/ρ̂_i + [K X]_i (docs/closed-loop.md#control-law);
//! 4. plant derivative with the physical ρ and O(t) (docs/model.md#plant), Ẋ = [ẋ − v_r, v̇ − a_r];
//! 5. the truth d = M·(dṽ/dt − [A X]_v) − w_m with dṽ/dt = v̇ − a_r, and e = d̂ − d (docs/closed-loop.md#true-disturbance);
//! 6. observer derivative (docs/observer.md#observer-equation), the oracle being given e.
//!
//! The grid sample at t_k is the first RK4 stage of step k, so sampling costs nothing extra.
//! Work buffers are allocated once per run; the step loop allocates nothing.

use dobc::Observer;
use train_model::{Profile, Reference};

use super::{Prepared, RunSpec, StrategyKind};
use crate::blocks::disturbance::Disturbance;
use crate::kernel::kx;
use crate::kernel::slice::SlicePlant;
use crate::metrics::MetricsAccumulator;
use crate::metrics::trace::{TraceRecorder, TraceSample};

/// From this many units on, the slice loop computes K X with the vectorised product of
/// [`kx`] (for fewer, the call costs more than it saves).
const KX_VECTOR_MIN_N: usize = 8;

/// Everything one run needs, plus the outputs of the latest right-hand-side evaluation.
pub(super) struct Loop<'a> {
    pub(super) n: usize,
    /// The plant, with the run's ρ.
    pub(super) plant: SlicePlant<'a>,
    profile: &'a Profile,
    pub(super) obs: &'a Observer,
    oracle: bool,
    dist: Disturbance,
    K: &'a [f64],
    /// K column-major and the product K X, for the vectorised product of long trains
    /// (n >= [`KX_VECTOR_MIN_N`]; empty otherwise).
    KT: Vec<f64>,
    kx: Vec<f64>,
    kx_fn: kx::KxFn,
    rho_hat: Vec<f64>,
    inv_rho_hat: Vec<f64>,
    accel: bool,
    /// Time of the cached reference, u_e and O (NaN: none yet).
    t_cached: f64,
    r: Reference,
    // Outputs of the latest evaluation.
    pub(super) x_r: f64,
    pub(super) v_r: f64,
    pub(super) X: Vec<f64>,
    pub(super) d_hat: Vec<f64>,
    u_e: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) o: Vec<f64>,
    w_m: Vec<f64>,
    pub(super) d: Vec<f64>,
    pub(super) e: Vec<f64>,
    pub(super) power: f64,
}

impl<'a> Loop<'a> {
    /// K X row by row, as for short trains (the reference loop, [`Prepared::run_reference`]).
    pub(super) fn plain_kx(&mut self) {
        self.KT.clear();
    }

    pub(super) fn new(p: &'a Prepared, spec: &RunSpec) -> Self {
        let s = &p.scenario;
        let n = s.n();
        let (model, rho_hat) = p.plant_for(spec.rho.as_deref());
        Self {
            n,
            plant: SlicePlant::new(model, p.error_model.A.as_ref()),
            profile: &p.profile,
            obs: &p.observers[spec.strategy.index()],
            oracle: spec.strategy == StrategyKind::IdobcOracle,
            dist: p.disturbance(spec.seed),
            K: &p.K,
            KT: if n >= KX_VECTOR_MIN_N {
                kx::transpose(&p.K, n)
            } else {
                Vec::new()
            },
            kx: vec![0.0; n],
            kx_fn: kx::select(p.isa),
            inv_rho_hat: rho_hat.iter().map(|r| 1.0 / r).collect(),
            rho_hat,
            accel: s.sim.feedforward_accel,
            t_cached: f64::NAN,
            r: Reference {
                x: 0.0,
                v: 0.0,
                a: 0.0,
            },
            x_r: 0.0,
            v_r: 0.0,
            X: vec![0.0; 2 * n],
            d_hat: vec![0.0; n],
            u_e: vec![0.0; n],
            u: vec![0.0; n],
            o: vec![0.0; n],
            w_m: vec![0.0; n],
            d: vec![0.0; n],
            e: vec![0.0; n],
            power: 0.0,
        }
    }

    /// Length of y.
    pub(super) fn dim(&self) -> usize {
        2 * self.n + self.obs.state_len()
    }

    /// y(0): every unit on its reference (X(0) = 0), P(0) = −L X(0),
    /// X̂(0) = X(0) (docs/observer.md#observer-equation).
    pub(super) fn initial(&self) -> Vec<f64> {
        let n = self.n;
        let mut y = vec![0.0; self.dim()];
        let X0 = vec![0.0; 2 * n];
        self.obs.init(&X0, &mut y[2 * n..]);
        y
    }

    /// dy/dt at (t, y); leaves the signals of this evaluation in the output fields.
    #[inline]
    pub(super) fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.rhs_stage::<true>(t, y, dy)
    }

    /// [`Loop::rhs`]; `SAMPLE = false` (inner RK4 stages) skips the sample-only outputs
    /// (truth, power) unless the oracle needs the truth.
    #[inline(always)]
    fn rhs_stage<const SAMPLE: bool>(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.n;
        // Reference, u_e and O depend on t only, and RK4 evaluates each time twice (k2/k3 at
        // t + h/2, k4 of one step and k1 of the next at t_{k+1}): compute them once per time.
        if t.to_bits() != self.t_cached.to_bits() {
            self.r = self.profile.sample(t);
            self.plant
                .model
                .feedforward(self.r.v, self.r.a, self.accel, &mut self.u_e);
            self.dist.eval(t, &mut self.o);
            self.t_cached = t;
        }
        let r = self.r;
        let (Xs, z) = y.split_at(2 * n);
        let (dX, dz) = dy.split_at_mut(2 * n);
        let X = &mut self.X[..2 * n];
        X.copy_from_slice(&Xs[..2 * n]);
        self.obs.d_hat(z, X, &mut self.d_hat);
        let (d_hat, u_e, u) = (&self.d_hat[..n], &self.u_e[..n], &mut self.u[..n]);
        let inv = &self.inv_rho_hat[..n];
        if !self.KT.is_empty() {
            // Several rows at once, each summed in the order of the loop below (kernel/kx.rs).
            let kx = &mut self.kx[..n];
            (self.kx_fn)(&self.KT, X, kx);
            for i in 0..n {
                u[i] = (u_e[i] - d_hat[i]) * inv[i] + kx[i];
            }
        } else {
            for i in 0..n {
                let k = &self.K[i * 2 * n..(i + 1) * 2 * n];
                let mut kx = 0.0;
                for j in 0..2 * n {
                    kx += k[j] * X[j];
                }
                u[i] = (u_e[i] - d_hat[i]) * inv[i] + kx;
            }
        }
        self.plant.rhs(t, r, X, u, &self.o, dX);
        let (w_m, rho_hat) = (&mut self.w_m[..n], &self.rho_hat[..n]);
        for i in 0..n {
            w_m[i] = rho_hat[i] * u[i] - u_e[i];
        }
        // The truth is needed by the oracle at every stage, by the others only at samples.
        let e = &mut self.e;
        if SAMPLE || self.oracle {
            self.power = self.plant.truth(X, dX, u, w_m, d_hat, &mut self.d, e);
            self.x_r = r.x;
            self.v_r = r.v;
        }
        let e_true = if self.oracle { Some(&e[..n]) } else { None };
        self.obs.derivative(z, X, w_m, e_true, dz);
    }

    /// Feeds the latest evaluation (made at grid time t) to the metrics and the trace; false
    /// when a signal is not finite (divergence).
    #[inline]
    pub(super) fn sample(
        &self,
        t: f64,
        acc: &mut MetricsAccumulator,
        rec: &mut Option<&mut TraceRecorder>,
        last: bool,
    ) -> bool {
        let n = self.n;
        let check: f64 = self.power + self.e.iter().sum::<f64>() + self.X.iter().sum::<f64>();
        if !check.is_finite() {
            return false;
        }
        acc.push(t, &self.X[..n], &self.X[n..], &self.e, self.power);
        if let Some(rec) = rec {
            rec.offer(
                &TraceSample {
                    t,
                    x_r: self.x_r,
                    v_r: self.v_r,
                    x_err: &self.X[..n],
                    v_err: &self.X[n..],
                    d: &self.d,
                    d_hat: &self.d_hat,
                    u: &self.u,
                    o: &self.o,
                    command: &[],
                    f_model: &[],
                },
                last,
            );
        }
        true
    }
}

#[inline]
pub(super) fn all_finite(y: &[f64]) -> bool {
    // A NaN or ±∞ anywhere makes the sum non-finite; a finite overflow is divergence too.
    y.iter().sum::<f64>().is_finite()
}

/// Classical RK4 over `steps` steps of `dt`; t_k = k·dt as a product (docs/closed-loop.md#metrics). Returns the
/// divergence time, if any.
pub(super) fn rk4(
    lp: &mut Loop<'_>,
    steps: u64,
    dt: f64,
    y: &mut [f64],
    acc: &mut MetricsAccumulator,
    rec: &mut Option<&mut TraceRecorder>,
) -> Option<f64> {
    let dim = y.len();
    let mut k1 = vec![0.0; dim];
    let mut k2 = vec![0.0; dim];
    let mut k3 = vec![0.0; dim];
    let mut k4 = vec![0.0; dim];
    let mut tmp = vec![0.0; dim];
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    for k in 0..steps {
        let t = k as f64 * dt;
        lp.rhs(t, y, &mut k1);
        if !lp.sample(t, acc, rec, false) {
            return Some(t);
        }
        for j in 0..dim {
            tmp[j] = y[j] + h2 * k1[j];
        }
        lp.rhs_stage::<false>(t + h2, &tmp, &mut k2);
        for j in 0..dim {
            tmp[j] = y[j] + h2 * k2[j];
        }
        lp.rhs_stage::<false>(t + h2, &tmp, &mut k3);
        for j in 0..dim {
            tmp[j] = y[j] + dt * k3[j];
        }
        let t1 = (k + 1) as f64 * dt;
        lp.rhs_stage::<false>(t1, &tmp, &mut k4);
        for j in 0..dim {
            y[j] += h6 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
        if !all_finite(y) {
            return Some(t1);
        }
    }
    finish(lp, steps, dt, y, acc, rec)
}

/// The last sample, at t_n = steps·dt.
fn finish(
    lp: &mut Loop<'_>,
    steps: u64,
    dt: f64,
    y: &[f64],
    acc: &mut MetricsAccumulator,
    rec: &mut Option<&mut TraceRecorder>,
) -> Option<f64> {
    let t_n = steps as f64 * dt;
    let mut k1 = vec![0.0; y.len()];
    lp.rhs(t_n, y, &mut k1);
    if !lp.sample(t_n, acc, rec, true) {
        return Some(t_n);
    }
    None
}
