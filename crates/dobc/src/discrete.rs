//! The discrete (sampled) form of the observer for a controller with a fixed sample time.

use crate::strategy::{Gains, measure_noise};
use crate::{Observer, ObserverError, Strategy};

/// Sampled observer: one classical RK4 step of the observer ODE per sample, with the plant
/// state `X`, the modeled input `w_m` and (oracle only) `e_true` held constant over the step
/// (zero-order hold, as a sampled controller sees them). See `docs/observer.md`.
///
/// Owns the [`Observer`], its state `z` and all scratch, so [`step`](Self::step) allocates
/// nothing.
///
/// Typical loop at sample `k`: measure `X_k`, read `d̂_k = `[`estimate`](Self::estimate)`(X_k)`,
/// compute the control and `w_m,k`, then [`step`](Self::step)`(dt, X_k, w_m,k, e)`.
#[derive(Debug, Clone)]
pub struct DiscreteObserver {
    observer: Observer,
    z: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    d_hat: Vec<f64>,
    /// Robust strategy: its checked gains, the noise measurement (residual now and at the
    /// last sample, running mean of `|Δr|`, samples seen) and the resulting `ℓ/δ_i`.
    gains: Gains,
    r: Vec<f64>,
    r_prev: Vec<f64>,
    mad: Vec<f64>,
    count: u64,
    ell_inv_delta: Vec<f64>,
}

impl DiscreteObserver {
    /// Takes ownership of `observer` and initializes its state from `X0` (`d̂ = 0`).
    ///
    /// # Panics
    /// If `X0.len() != observer.nx()`.
    pub fn new(observer: Observer, X0: &[f64]) -> Self {
        let n = observer.state_len();
        let m = observer.m();
        let observer_strategy = observer.strategy();
        let mut s = Self {
            observer,
            z: vec![0.0; n],
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
            d_hat: vec![0.0; m],
            gains: Gains::new(observer_strategy).expect("checked by Observer::new"),
            r: vec![0.0; m],
            r_prev: vec![0.0; m],
            mad: vec![0.0; m],
            count: 0,
            ell_inv_delta: vec![0.0; m],
        };
        s.reset(X0);
        s
    }

    /// Re-initializes the state from `X0` as at construction (`P = −L X0`, `ζ = B⁺X0`, `d̂ = 0`).
    ///
    /// # Panics
    /// If `X0.len() != nx`.
    pub fn reset(&mut self, X0: &[f64]) {
        self.observer.init(X0, &mut self.z);
        self.observer.d_hat(&self.z, X0, &mut self.d_hat);
        self.r_prev.fill(0.0);
        self.mad.fill(0.0);
        self.count = 0;
        self.ell_inv_delta.fill(self.gains.ell_inv_delta);
    }

    /// Advances the observer by `dt` with `X`, `w_m` and `e_true` held over the step and
    /// returns `d̂ = P(t + dt) + L X` (the estimate at the end of the held interval).
    ///
    /// `e_true` is used by [`Strategy::IdobcOracle`](crate::Strategy::IdobcOracle) only; when
    /// the oracle gets `None` the switching term is left out, as in
    /// [`Observer::derivative`]. [`try_step`](Self::try_step) returns a typed error instead.
    ///
    /// # Panics
    /// If a slice has the wrong length (`X`: `nx`, `w_m`, `e_true`: `m`).
    pub fn step(&mut self, dt: f64, X: &[f64], w_m: &[f64], e_true: Option<&[f64]>) -> &[f64] {
        if let Strategy::IdobcRobust { .. } = self.observer.strategy() {
            self.observer.residual(&self.z, X, &mut self.r);
            let (g, count) = (&self.gains, self.count);
            measure_noise(
                g,
                dt,
                count,
                &self.r,
                &mut self.r_prev,
                &mut self.mad,
                &mut self.ell_inv_delta,
            );
            self.count += 1;
            // Moved out for the step and back after (no allocation: an empty Vec is free).
            let k = std::mem::take(&mut self.ell_inv_delta);
            self.rk4(dt, X, |obs, z, dz| obs.derivative_robust(z, X, w_m, &k, dz));
            self.ell_inv_delta = k;
            return &self.d_hat;
        }
        self.rk4(dt, X, |obs, z, dz| obs.derivative(z, X, w_m, e_true, dz))
    }

    #[inline(always)]
    fn rk4(&mut self, dt: f64, X: &[f64], f: impl Fn(&Observer, &[f64], &mut [f64])) -> &[f64] {
        let obs = &self.observer;
        let h2 = 0.5 * dt;
        f(obs, &self.z, &mut self.k1);
        axpy(&mut self.tmp, &self.z, h2, &self.k1);
        f(obs, &self.tmp, &mut self.k2);
        axpy(&mut self.tmp, &self.z, h2, &self.k2);
        f(obs, &self.tmp, &mut self.k3);
        axpy(&mut self.tmp, &self.z, dt, &self.k3);
        f(obs, &self.tmp, &mut self.k4);
        let h6 = dt / 6.0;
        for i in 0..self.z.len() {
            self.z[i] += h6 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        obs.d_hat(&self.z, X, &mut self.d_hat);
        &self.d_hat
    }

    /// Checked [`step`](Self::step): typed errors for wrong slice lengths, a non-finite or
    /// negative `dt`, and the oracle without `e_true`.
    pub fn try_step(
        &mut self,
        dt: f64,
        X: &[f64],
        w_m: &[f64],
        e_true: Option<&[f64]>,
    ) -> Result<&[f64], ObserverError> {
        crate::validate::param("dt", dt, false)?;
        self.observer.check_inputs(self.z.len(), X, w_m, e_true)?;
        Ok(self.step(dt, X, w_m, e_true))
    }

    /// Refreshes `d̂ = P + L X` with a new measurement `X` without advancing time.
    ///
    /// # Panics
    /// If `X.len() != nx`.
    pub fn estimate(&mut self, X: &[f64]) -> &[f64] {
        self.observer.d_hat(&self.z, X, &mut self.d_hat);
        &self.d_hat
    }

    /// The last estimate (from [`step`](Self::step), [`estimate`](Self::estimate) or
    /// [`reset`](Self::reset)).
    pub fn d_hat(&self) -> &[f64] {
        &self.d_hat
    }

    /// The robust strategy's current boundary layers `δ_i = max(δ, g·ℓ·σ̂_i)` (from its noise
    /// measurement; `δ` before the second sample). None for the other strategies.
    pub fn boundary_layer(&self) -> Option<Vec<f64>> {
        matches!(self.observer.strategy(), Strategy::IdobcRobust { .. }).then(|| {
            self.ell_inv_delta
                .iter()
                .map(|k| self.gains.ell / k)
                .collect()
        })
    }

    /// The observer state `z = [P, ζ]` (`ζ = B⁺X̂` for the causal and robust strategies).
    pub fn state(&self) -> &[f64] {
        &self.z
    }

    /// The underlying continuous observer.
    pub fn observer(&self) -> &Observer {
        &self.observer
    }
}

#[inline(always)]
fn axpy(out: &mut [f64], z: &[f64], h: f64, k: &[f64]) {
    for ((o, &a), &b) in out.iter_mut().zip(z).zip(k) {
        *o = a + h * b;
    }
}
