//! The sampled form of the fixed-size observer (available without `std`).

use crate::strategy::measure_noise;
use crate::{FixedObserver, Lane, Real, Strategy};

/// Sampled [`FixedObserver`]: one classical RK4 step of the observer ODE per sample with the
/// measurement `X`, the modeled input `w_m` and (oracle only) `e_true` held over the step, as
/// [`DiscreteObserver`](crate::DiscreteObserver) does; the same operations in the same order,
/// so the two agree bit for bit when the fixed observer comes from
/// [`Observer::fixed`](crate::Observer::fixed) or
/// [`Observer::fixed_matrices`](crate::Observer::fixed_matrices). See
/// `docs/observer.md`, section "The discrete form".
///
/// Everything is in fixed-size arrays: no allocation, `no_std`. `T` is the observer's float
/// type (`f64` by default, or `f32`: [`FixedObserver::from_f64`]); every signal and `dt` are
/// in it.
///
/// Typical loop at sample `k`: measure `X_k`, read `d̂_k = `[`estimate`](Self::estimate)`(X_k)`,
/// compute the control and `w_m,k`, then [`step`](Self::step)`(dt, X_k, w_m,k, e)`.
#[derive(Debug, Clone)]
pub struct FixedDiscreteObserver<const M: usize, const NX: usize, T: Real = f64> {
    observer: FixedObserver<M, NX, T>,
    P: [T; M],
    /// `ζ = B⁺X̂` (causal strategy only; zeros otherwise are never read).
    zeta: [T; M],
    d_hat: [T; M],
    /// Robust strategy: the noise measurement (last residual, running mean of `|Δr|`,
    /// samples seen) and the resulting `ℓ/δ_i`.
    r_prev: [T; M],
    mad: [T; M],
    count: u64,
    ell_inv_delta: [T; M],
}

/// A [`Strategy`] without its parameters: which derivative a step evaluates. Passed as a
/// constant to [`FixedDiscreteObserver::step_only`], it lets the compiler keep the code of
/// that strategy alone (the flash figures of `docs/embedding.md`, section "Sizes, RAM and
/// stack").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// [`Strategy::Tdobc`].
    Tdobc,
    /// [`Strategy::IdobcOracle`].
    Oracle,
    /// [`Strategy::IdobcCausal`].
    Causal,
    /// [`Strategy::IdobcRobust`].
    Robust,
}

impl StepKind {
    /// The kind of `strategy`.
    #[inline(always)]
    pub fn of(strategy: &Strategy) -> Self {
        match strategy {
            Strategy::Tdobc => StepKind::Tdobc,
            Strategy::IdobcOracle { .. } => StepKind::Oracle,
            Strategy::IdobcCausal { .. } => StepKind::Causal,
            Strategy::IdobcRobust { .. } => StepKind::Robust,
        }
    }
}

/// The derivative of the state `(P, ζ)` for the observer's strategy.
#[inline(always)]
fn derivative<const M: usize, const NX: usize, T: Real>(
    obs: &FixedObserver<M, NX, T>,
    P: &[T; M],
    zeta: &[T; M],
    X: &[T; NX],
    w_m: &[T; M],
    e_true: Option<&[T; M]>,
    ell_inv_delta: &[T; M],
    dP: &mut [T; M],
    dzeta: &mut [T; M],
) {
    match (obs.strategy(), e_true) {
        (Strategy::IdobcOracle { .. }, Some(e)) => obs.derivative_oracle(P, X, w_m, e, dP),
        (Strategy::IdobcCausal { .. }, _) => obs.derivative_causal(P, zeta, X, w_m, dP, dzeta),
        (Strategy::IdobcRobust { .. }, _) => {
            obs.derivative_robust(P, zeta, X, w_m, ell_inv_delta, dP, dzeta)
        }
        _ => obs.derivative_tdobc(P, X, w_m, dP),
    }
}

/// [`derivative`] for the strategy of kind `kind` (the oracle without `e_true` is TDOBC): the
/// same calls, chosen by `kind` rather than by the observer's strategy, so that a constant
/// `kind` leaves one of them.
#[inline(always)]
fn derivative_of<const M: usize, const NX: usize, T: Real, V: Lane<Scalar = T>>(
    kind: StepKind,
    obs: &FixedObserver<M, NX, T>,
    P: &[V; M],
    zeta: &[V; M],
    X: &[V; NX],
    w_m: &[V; M],
    e_true: Option<&[V; M]>,
    ell_inv_delta: &[T; M],
    dP: &mut [V; M],
    dzeta: &mut [V; M],
) {
    match (kind, e_true) {
        (StepKind::Oracle, Some(e)) => obs.derivative_oracle(P, X, w_m, e, dP),
        (StepKind::Causal, _) => obs.derivative_causal(P, zeta, X, w_m, dP, dzeta),
        (StepKind::Robust, _) => obs.derivative_robust(P, zeta, X, w_m, ell_inv_delta, dP, dzeta),
        _ => obs.derivative_tdobc(P, X, w_m, dP),
    }
}

impl<const M: usize, const NX: usize, T: Real> FixedDiscreteObserver<M, NX, T> {
    /// Takes ownership of `observer` and initializes its state from `X0` (`d̂ = 0`).
    pub fn new(observer: FixedObserver<M, NX, T>, X0: &[T; NX]) -> Self {
        let mut s = Self {
            observer,
            P: [T::ZERO; M],
            zeta: [T::ZERO; M],
            d_hat: [T::ZERO; M],
            r_prev: [T::ZERO; M],
            mad: [T::ZERO; M],
            count: 0,
            ell_inv_delta: [T::ZERO; M],
        };
        s.reset(X0);
        s
    }

    /// Re-initializes the state from `X0` as at construction (`P = −L X0`, `ζ = B⁺X0`, `d̂ = 0`).
    pub fn reset(&mut self, X0: &[T; NX]) {
        (self.P, self.zeta) = self.observer.init(X0);
        self.d_hat = self.observer.d_hat(&self.P, X0);
        (self.r_prev, self.mad, self.count) = ([T::ZERO; M], [T::ZERO; M], 0);
        self.ell_inv_delta = [self.observer.g.ell_inv_delta; M];
    }

    /// Advances the observer by `dt` with `X`, `w_m` and `e_true` held over the step and
    /// returns `d̂ = P(t + dt) + L X`. The robust strategy first measures the noise of the
    /// sample (`docs/observer.md`, section "A causal IDOBC that stands noise") and sets its
    /// boundary layers for the step.
    ///
    /// `e_true` is used by [`Strategy::IdobcOracle`] only; the oracle without it leaves the
    /// switching term out, as [`DiscreteObserver::step`](crate::DiscreteObserver::step).
    pub fn step(&mut self, dt: T, X: &[T; NX], w_m: &[T; M], e_true: Option<&[T; M]>) -> [T; M] {
        let obs = &self.observer;
        let causal = obs.strategy().has_predictor();
        if let Strategy::IdobcRobust { .. } = obs.strategy() {
            let r = obs.residual(&self.zeta, X);
            let (count, mad, r_prev) = (self.count, &mut self.mad, &mut self.r_prev);
            measure_noise(&obs.g, dt, count, &r, r_prev, mad, &mut self.ell_inv_delta);
            self.count += 1;
        }
        let k = &self.ell_inv_delta;
        let (P, zeta) = (&mut self.P, &mut self.zeta);
        let h2 = T::from_f64(0.5) * dt;
        let (mut k1p, mut k1z) = ([T::ZERO; M], [T::ZERO; M]);
        let (mut k2p, mut k2z) = ([T::ZERO; M], [T::ZERO; M]);
        let (mut k3p, mut k3z) = ([T::ZERO; M], [T::ZERO; M]);
        let (mut k4p, mut k4z) = ([T::ZERO; M], [T::ZERO; M]);
        let (mut tp, mut tz) = ([T::ZERO; M], [T::ZERO; M]);
        derivative(obs, P, zeta, X, w_m, e_true, k, &mut k1p, &mut k1z);
        axpy(&mut tp, P, h2, &k1p);
        axpy(&mut tz, zeta, h2, &k1z);
        derivative(obs, &tp, &tz, X, w_m, e_true, k, &mut k2p, &mut k2z);
        axpy(&mut tp, P, h2, &k2p);
        axpy(&mut tz, zeta, h2, &k2z);
        derivative(obs, &tp, &tz, X, w_m, e_true, k, &mut k3p, &mut k3z);
        axpy(&mut tp, P, dt, &k3p);
        axpy(&mut tz, zeta, dt, &k3z);
        derivative(obs, &tp, &tz, X, w_m, e_true, k, &mut k4p, &mut k4z);
        let h6 = dt / T::from_f64(6.0);
        let two = T::from_f64(2.0);
        for i in 0..M {
            P[i] += h6 * (k1p[i] + two * (k2p[i] + k3p[i]) + k4p[i]);
        }
        if causal {
            for i in 0..M {
                zeta[i] += h6 * (k1z[i] + two * (k2z[i] + k3z[i]) + k4z[i]);
            }
        }
        self.d_hat = obs.d_hat(P, X);
        self.d_hat
    }

    /// [`step`](Self::step) with the strategy's kind given by the caller: `Some(d̂)` when
    /// `kind` is the kind of the observer's strategy, else `None` (the state untouched).
    ///
    /// Called with a constant `kind`, the step is compiled for that strategy alone: a firmware
    /// that uses one strategy and calls only this links no other strategy's derivative, where
    /// `step` carries every strategy's in each of its four RK4 stages (`docs/embedding.md`,
    /// section "Sizes, RAM and stack"). The operations, and so the results, are those of
    /// `step`, bit for bit. It is always inlined, so that the constant reaches it.
    ///
    /// Its body repeats `step`'s with the derivative chosen by `kind`: folding both into one
    /// generic body changed the host's code for `step` (measured: −10 % to +13 % instructions
    /// per step depending on the size), and `step` is the host's hot path.
    ///
    /// ```
    /// use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, StepKind, Strategy};
    /// let mats = FixedMatrices::from_plant(
    ///     &[[0.0, 1.0], [-2.0, -0.5]],
    ///     &[[0.0], [1.0]],
    ///     &[[0.0, 30.0]],
    ///     &[[0.0, 1.0]],
    /// );
    /// let s = Strategy::IdobcCausal { c: 0.2, delta: 0.05, ell: 20.0 };
    /// let mut a = FixedDiscreteObserver::new(FixedObserver::new(s, &mats).unwrap(), &[0.0; 2]);
    /// let mut b = a.clone();
    /// let X = [0.01, -0.02];
    /// assert_eq!(a.step_only(StepKind::Causal, 1e-3, &X, &[0.1], None), Some(b.step(1e-3, &X, &[0.1], None)));
    /// assert_eq!(a.step_only(StepKind::Tdobc, 1e-3, &X, &[0.1], None), None);
    /// ```
    #[inline(always)]
    pub fn step_only(
        &mut self,
        kind: StepKind,
        dt: T,
        X: &[T; NX],
        w_m: &[T; M],
        e_true: Option<&[T; M]>,
    ) -> Option<[T; M]> {
        if StepKind::of(&self.observer.strategy()) != kind {
            return None;
        }
        let obs = &self.observer;
        if kind == StepKind::Robust {
            let r = obs.residual(&self.zeta, X);
            let (count, mad, r_prev) = (self.count, &mut self.mad, &mut self.r_prev);
            measure_noise(&obs.g, dt, count, &r, r_prev, mad, &mut self.ell_inv_delta);
            self.count += 1;
        }
        let k = &self.ell_inv_delta;
        rk4_of(
            kind,
            obs,
            dt,
            &mut self.P,
            &mut self.zeta,
            X,
            w_m,
            e_true,
            k,
        );
        self.d_hat = obs.d_hat(&self.P, X);
        Some(self.d_hat)
    }

    /// Sets the state `(P, ζ)` (`ζ` is read by the causal strategy only) and refreshes
    /// `d̂ = P + L X`, as after a [`step`](Self::step) at the measurement `X`: for a caller
    /// that steps several observers of one design side by side with
    /// [`FixedObserver::step_lanes`] and hands each its run's lane back. The robust
    /// strategy's noise measurement is left as it is.
    pub fn set_state(&mut self, P: &[T; M], zeta: &[T; M], X: &[T; NX]) {
        (self.P, self.zeta) = (*P, *zeta);
        self.d_hat = self.observer.d_hat(P, X);
    }

    /// Refreshes `d̂ = P + L X` with a new measurement `X` without advancing time.
    pub fn estimate(&mut self, X: &[T; NX]) -> [T; M] {
        self.d_hat = self.observer.d_hat(&self.P, X);
        self.d_hat
    }

    /// The last estimate (from [`step`](Self::step), [`estimate`](Self::estimate) or
    /// [`reset`](Self::reset)).
    pub fn d_hat(&self) -> [T; M] {
        self.d_hat
    }

    /// `P` of the observer state.
    pub fn p(&self) -> &[T; M] {
        &self.P
    }

    /// The robust strategy's current boundary layers `δ_i = max(δ, g·ℓ·σ̂_i)` (from its noise
    /// measurement; `δ` before the second sample). None for the other strategies.
    pub fn boundary_layer(&self) -> Option<[T; M]> {
        matches!(self.observer.strategy(), Strategy::IdobcRobust { .. }).then(|| {
            let mut d = [T::ZERO; M];
            for i in 0..M {
                d[i] = self.observer.g.ell / self.ell_inv_delta[i];
            }
            d
        })
    }

    /// `ζ = B⁺X̂` of the observer state (causal strategy; otherwise `B⁺X(0)`, never read).
    pub fn zeta(&self) -> &[T; M] {
        &self.zeta
    }

    /// The underlying fixed observer.
    pub fn observer(&self) -> &FixedObserver<M, NX, T> {
        &self.observer
    }
}

#[inline(always)]
fn axpy<T: Real, const M: usize>(out: &mut [T; M], z: &[T; M], h: T, k: &[T; M]) {
    for i in 0..M {
        out[i] = z[i] + h * k[i];
    }
}

impl<const M: usize, const NX: usize, T: Real> FixedObserver<M, NX, T> {
    /// [`FixedDiscreteObserver::step_only`] for W runs of this observer side by side: the
    /// state `(P, ζ)`, `X`, `w_m` and `e_true` of each run in one [`Lane`] per component
    /// (`P[i]` = `P_i` of every run), each run getting the bits of its own `step_only` (the
    /// same operations in the same order, one IEEE operation per lane). The caller holds the
    /// state, from [`FixedDiscreteObserver::p`] and [`FixedDiscreteObserver::zeta`], and
    /// gives it back with [`FixedDiscreteObserver::set_state`]. Returns false, and changes
    /// nothing, for [`StepKind::Robust`] (its noise measurement is each run's own: use
    /// [`FixedDiscreteObserver::step`]) and when `kind` is not this observer's.
    ///
    /// It runs `step_only`'s RK4 (one body, `rk4_of`), on lanes.
    ///
    /// ```
    /// use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, StepKind, Strategy};
    /// let mats = FixedMatrices::from_plant(
    ///     &[[0.0, 1.0], [-2.0, -0.5]],
    ///     &[[0.0], [1.0]],
    ///     &[[0.0, 30.0]],
    ///     &[[0.0, 1.0]],
    /// );
    /// let s = Strategy::IdobcCausal { c: 0.2, delta: 0.05, ell: 20.0 };
    /// let obs = FixedObserver::<1, 2>::new(s, &mats).unwrap();
    /// let mut one = FixedDiscreteObserver::new(obs.clone(), &[0.0, 0.0]);
    /// // Two runs side by side, the second as the first.
    /// let (mut P, mut zeta) = ([[one.p()[0]; 2]], [[one.zeta()[0]; 2]]);
    /// let (X, w) = ([[0.0; 2], [0.01; 2]], [[0.0; 2]]);
    /// assert!(obs.step_lanes(StepKind::Causal, 1e-3, &mut P, &mut zeta, &X, &w, None));
    /// let d_hat = one.step(1e-3, &[0.0, 0.01], &[0.0], None);
    /// assert_eq!(P[0][1].to_bits(), one.p()[0].to_bits());
    /// assert!(d_hat[0] > 0.0);
    /// ```
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn step_lanes<V: Lane<Scalar = T>>(
        &self,
        kind: StepKind,
        dt: T,
        P: &mut [V; M],
        zeta: &mut [V; M],
        X: &[V; NX],
        w_m: &[V; M],
        e_true: Option<&[V; M]>,
    ) -> bool {
        if kind == StepKind::Robust || StepKind::of(&self.strategy()) != kind {
            return false;
        }
        // The causal strategy's ℓ/δ, as `FixedDiscreteObserver::reset` sets it.
        let k = &[self.g.ell_inv_delta; M];
        rk4_of(kind, self, dt, P, zeta, X, w_m, e_true, k);
        true
    }
}

/// One classical RK4 step of `(P, ζ)` over `dt` for the strategy of kind `kind`, with `X`,
/// `w_m` and `e_true` held and `ℓ/δ_i = ell_inv_delta[i]` (`ζ` advanced by the causal and
/// robust kinds only): the body of [`FixedDiscreteObserver::step_only`] (`V = T`) and of
/// [`FixedObserver::step_lanes`] (W runs side by side). `step` keeps its own copy: folded into
/// a body of this kind, the host's code for it moved by −10 … +13 % (instructions per step).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rk4_of<const M: usize, const NX: usize, T: Real, V: Lane<Scalar = T>>(
    kind: StepKind,
    obs: &FixedObserver<M, NX, T>,
    dt: T,
    P: &mut [V; M],
    zeta: &mut [V; M],
    X: &[V; NX],
    w_m: &[V; M],
    e_true: Option<&[V; M]>,
    k: &[T; M],
) {
    let causal = matches!(kind, StepKind::Causal | StepKind::Robust);
    let h2 = T::from_f64(0.5) * dt;
    let zero = P[0].splat(T::ZERO);
    let (mut k1p, mut k1z) = ([zero; M], [zero; M]);
    let (mut k2p, mut k2z) = ([zero; M], [zero; M]);
    let (mut k3p, mut k3z) = ([zero; M], [zero; M]);
    let (mut k4p, mut k4z) = ([zero; M], [zero; M]);
    let (mut tp, mut tz) = ([zero; M], [zero; M]);
    derivative_of(kind, obs, P, zeta, X, w_m, e_true, k, &mut k1p, &mut k1z);
    axpy_lanes(&mut tp, P, h2, &k1p);
    axpy_lanes(&mut tz, zeta, h2, &k1z);
    derivative_of(kind, obs, &tp, &tz, X, w_m, e_true, k, &mut k2p, &mut k2z);
    axpy_lanes(&mut tp, P, h2, &k2p);
    axpy_lanes(&mut tz, zeta, h2, &k2z);
    derivative_of(kind, obs, &tp, &tz, X, w_m, e_true, k, &mut k3p, &mut k3z);
    axpy_lanes(&mut tp, P, dt, &k3p);
    axpy_lanes(&mut tz, zeta, dt, &k3z);
    derivative_of(kind, obs, &tp, &tz, X, w_m, e_true, k, &mut k4p, &mut k4z);
    let h6 = dt / T::from_f64(6.0);
    let two = T::from_f64(2.0);
    for i in 0..M {
        P[i] = rk4_lanes(P[i], h6, two, [k1p[i], k2p[i], k3p[i], k4p[i]]);
    }
    if causal {
        for i in 0..M {
            zeta[i] = rk4_lanes(zeta[i], h6, two, [k1z[i], k2z[i], k3z[i], k4z[i]]);
        }
    }
}

/// [`axpy`] on lanes: `z + h·k` (h the left operand, as in `axpy`).
#[inline(always)]
fn axpy_lanes<T: Real, V: Lane<Scalar = T>, const M: usize>(
    out: &mut [V; M],
    z: &[V; M],
    h: T,
    k: &[V; M],
) {
    for i in 0..M {
        out[i] = z[i].add(k[i].scaled(h));
    }
}

/// `z + h6·(k1 + 2·(k2 + k3) + k4)`, as `step`'s last update.
#[inline(always)]
fn rk4_lanes<T: Real, V: Lane<Scalar = T>>(z: V, h6: T, two: T, [k1, k2, k3, k4]: [V; 4]) -> V {
    z.add(k1.add(k2.add(k3).scaled(two)).add(k4).scaled(h6))
}
