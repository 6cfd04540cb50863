//! Which switching term the observer uses (see `docs/observer.md`, section "Strategies").

use crate::{ObserverError, Real, validate};

/// The observer's strategy: the switching term `c·sat(ê/δ)` of eq. 13 and where `ê` comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Strategy {
    /// Traditional DOBC (paper refs [20, 27]): no switching term, `c = 0`.
    Tdobc,
    /// The paper's IDOBC with `ê = e = d̂ − d` **taken from the truth** (an oracle).
    ///
    /// Not realizable on a real plant: `e` needs the unknown `d`. It exists to reproduce the
    /// paper. The caller supplies `e` as `e_true` on every evaluation.
    IdobcOracle {
        /// Switching gain `c ≥ 0` (units of d per second).
        c: f64,
        /// Saturation width `δ > 0` (units of d).
        delta: f64,
    },
    /// Realizable IDOBC: `ê = −ℓ·B⁺(X − X̂)` from a state predictor `X̂`
    /// (see `docs/observer.md`, section "The causal surrogate").
    ///
    /// Only `ζ = B⁺X̂` enters `ê`, so the observer carries `ζ ∈ ℝ^m` instead of `X̂ ∈ ℝ^nx`
    /// (an exact reduction, see [`Observer`](crate::Observer)).
    IdobcCausal {
        /// Switching gain `c ≥ 0` (units of d per second).
        c: f64,
        /// Saturation width `δ > 0` (units of d).
        delta: f64,
        /// Predictor gain `ℓ > 0` [1/s]: bandwidth of the filter whose lag is `ê − e`.
        ell: f64,
    },
    /// The causal IDOBC for noisy measurements: as [`Strategy::IdobcCausal`], with the
    /// boundary layer of `sat` widened to the measured noise level, per channel,
    /// `δ_i = max(δ, g·ℓ·σ̂_i)`, where `σ̂_i` is the noise level of the predictor residual
    /// `r_i = [B⁺X − ζ]_i` measured online from its sample-to-sample changes
    /// (see `docs/observer.md`, section "A causal IDOBC that stands noise").
    ///
    /// The measurement is made by the sampled forms ([`DiscreteObserver`](crate::DiscreteObserver),
    /// [`FixedDiscreteObserver`](crate::FixedDiscreteObserver)); the continuous form has no
    /// samples and uses `δ` (it then equals the causal strategy with the same `c, δ, ℓ`).
    IdobcRobust {
        /// Switching gain `c ≥ 0` (units of d per second).
        c: f64,
        /// Smallest saturation width `δ > 0` (units of d), used when there is no noise.
        delta: f64,
        /// Predictor gain `ℓ > 0` (1/s).
        ell: f64,
        /// `g ≥ 0`: the boundary layer in standard deviations of the noise in `ê`
        /// (`0` gives the causal strategy).
        noise_gain: f64,
        /// `τ > 0` (seconds): time constant of the running noise measurement.
        noise_tau_s: f64,
    },
}

impl Strategy {
    /// Short stable name as used in reports: `"tdobc"`, `"idobc_oracle"`, `"idobc_causal"`,
    /// `"idobc_robust"`.
    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Tdobc => "tdobc",
            Strategy::IdobcOracle { .. } => "idobc_oracle",
            Strategy::IdobcCausal { .. } => "idobc_causal",
            Strategy::IdobcRobust { .. } => "idobc_robust",
        }
    }

    /// Whether the observer carries the reduced predictor `ζ = B⁺X̂` (causal and robust).
    pub fn has_predictor(&self) -> bool {
        matches!(
            self,
            Strategy::IdobcCausal { .. } | Strategy::IdobcRobust { .. }
        )
    }

    /// The switching gain `c` (0 for [`Strategy::Tdobc`]).
    pub fn c(&self) -> f64 {
        match *self {
            Strategy::Tdobc => 0.0,
            Strategy::IdobcOracle { c, .. }
            | Strategy::IdobcCausal { c, .. }
            | Strategy::IdobcRobust { c, .. } => c,
        }
    }
}

/// The strategy's scalars as the hot path uses them, checked once: `c ≥ 0`, `δ > 0`,
/// `ℓ > 0`, all finite. Shared by the `std` and the fixed-size construction, so both accept
/// and refuse the same parameters and compute `1/δ` and `ℓ/δ` with the same operations.
/// Formed in `f64`; an `f32` observer rounds each once ([`Gains::to`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Gains<T: Real = f64> {
    /// `c` (zero for TDOBC).
    pub c: T,
    /// `1/δ` (zero for TDOBC).
    pub inv_delta: T,
    /// `ℓ` (zero unless causal).
    pub ell: T,
    /// `ℓ/δ`: `ê/δ = −(ℓ/δ)(B⁺X − ζ)`.
    pub ell_inv_delta: T,
    /// `δ` (zero for TDOBC).
    pub delta: T,
    /// Robust strategy: `g·ℓ` (zero otherwise).
    pub noise_gain_ell: T,
    /// Robust strategy: `τ` (zero otherwise).
    pub noise_tau: T,
}

impl Gains<f64> {
    pub(crate) fn new(strategy: Strategy) -> Result<Self, ObserverError> {
        let (mut noise_gain_ell, mut noise_tau, mut delta_) = (0.0, 0.0, 0.0);
        let (c, inv_delta, ell) = match strategy {
            Strategy::Tdobc => (0.0, 0.0, 0.0),
            Strategy::IdobcOracle { c, delta } => {
                validate::param("c", c, false)?;
                validate::param("delta", delta, true)?;
                (c, 1.0 / delta, 0.0)
            }
            Strategy::IdobcCausal { c, delta, ell } => {
                validate::param("c", c, false)?;
                validate::param("delta", delta, true)?;
                validate::param("ell", ell, true)?;
                (c, 1.0 / delta, ell)
            }
            Strategy::IdobcRobust {
                c,
                delta,
                ell,
                noise_gain,
                noise_tau_s,
            } => {
                validate::param("c", c, false)?;
                validate::param("delta", delta, true)?;
                validate::param("ell", ell, true)?;
                validate::param("noise_gain", noise_gain, false)?;
                validate::param("noise_tau_s", noise_tau_s, true)?;
                noise_gain_ell = noise_gain * ell;
                noise_tau = noise_tau_s;
                (c, 1.0 / delta, ell)
            }
        };
        if let Strategy::IdobcOracle { delta, .. }
        | Strategy::IdobcCausal { delta, .. }
        | Strategy::IdobcRobust { delta, .. } = strategy
        {
            delta_ = delta;
        }
        Ok(Self {
            c,
            inv_delta,
            ell,
            ell_inv_delta: ell * inv_delta,
            delta: delta_,
            noise_gain_ell,
            noise_tau,
        })
    }
    /// The gains rounded to `T`, each once. Refused if a gain that is finite (nonzero) in
    /// `f64` is not in `T` (out of `f32`'s range, about `1e-38 … 3e38` for `1/δ`, `ℓ/δ`),
    /// naming the strategy parameter it comes from; for `f64` the identity.
    pub(crate) fn to<T: Real>(&self, strategy: Strategy) -> Result<Gains<T>, ObserverError> {
        let (delta, ell, noise_gain, noise_tau_s) = match strategy {
            Strategy::Tdobc => (0.0, 0.0, 0.0, 0.0),
            Strategy::IdobcOracle { delta, .. } => (delta, 0.0, 0.0, 0.0),
            Strategy::IdobcCausal { delta, ell, .. } => (delta, ell, 0.0, 0.0),
            Strategy::IdobcRobust {
                delta,
                ell,
                noise_gain,
                noise_tau_s,
                ..
            } => (delta, ell, noise_gain, noise_tau_s),
        };
        let cast = |value: f64, name: &'static str, param: f64| -> Result<T, ObserverError> {
            let t = T::from_f64(value);
            if (value.is_finite() && !t.is_finite()) || (value != 0.0 && t == T::ZERO) {
                return Err(ObserverError::ParameterNotRepresentable {
                    name,
                    value: param,
                    float: T::NAME,
                });
            }
            Ok(t)
        };
        Ok(Gains {
            c: cast(self.c, "c", self.c)?,
            inv_delta: cast(self.inv_delta, "delta", delta)?,
            ell: cast(self.ell, "ell", ell)?,
            ell_inv_delta: cast(self.ell_inv_delta, "ell/delta", ell / delta)?,
            delta: cast(self.delta, "delta", delta)?,
            noise_gain_ell: cast(self.noise_gain_ell, "noise_gain·ell", noise_gain * ell)?,
            noise_tau: cast(self.noise_tau, "noise_tau_s", noise_tau_s)?,
        })
    }
}

/// `σ_r = E|r_k − r_(k−1)|·√π/(2√2)` for white Gaussian noise in `r`: the difference of two
/// independent samples has standard deviation `√2·σ`, and `E|N(0, s²)| = s·√(2/π)`.
const MEAN_ABS_DIFF_TO_STD: f64 = 0.626_657_068_657_750_1;

/// The noise measurement of the robust strategy, per sample, for slices of any length (the
/// same operations for the `std` and the fixed-size observer, so they agree bit for bit).
///
/// `r` is the predictor residual `B⁺X − ζ` at this sample; `r_prev` and `mad` (the running
/// mean of `|Δr|`) are the measurement's state, `count` the samples seen so far. Writes the
/// per-channel `ℓ/δ_i`, `δ_i = max(δ, g·ℓ·σ̂_i)`, to `ell_inv_delta`. The running mean is a
/// plain mean over the first samples and an exponential one of time constant `τ` after
/// `τ/dt` samples, so that the level is known after a few samples, not after `τ`.
#[inline]
pub(crate) fn measure_noise<T: Real>(
    g: &Gains<T>,
    dt: T,
    count: u64,
    r: &[T],
    r_prev: &mut [T],
    mad: &mut [T],
    ell_inv_delta: &mut [T],
) {
    if count > 0 {
        let alpha = (dt / g.noise_tau)
            .max(T::ONE / T::from_u64(count))
            .min(T::ONE);
        for ((m, &x), &p) in mad.iter_mut().zip(r).zip(r_prev.iter()) {
            *m += alpha * ((x - p).abs() - *m);
        }
    }
    r_prev.copy_from_slice(r);
    let to_std = T::from_f64(MEAN_ABS_DIFF_TO_STD);
    for (k, &m) in ell_inv_delta.iter_mut().zip(mad.iter()) {
        let delta = g.delta.max(g.noise_gain_ell * (to_std * m));
        *k = g.ell * (T::ONE / delta);
    }
}
