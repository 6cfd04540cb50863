//! Which switching term the observer uses (see `docs/observer.md`, section "Strategies").

use crate::{ObserverError, validate};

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
}

impl Strategy {
    /// Short stable name as used in reports: `"tdobc"`, `"idobc_oracle"`, `"idobc_causal"`.
    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Tdobc => "tdobc",
            Strategy::IdobcOracle { .. } => "idobc_oracle",
            Strategy::IdobcCausal { .. } => "idobc_causal",
        }
    }

    /// The switching gain `c` (0 for [`Strategy::Tdobc`]).
    pub fn c(&self) -> f64 {
        match *self {
            Strategy::Tdobc => 0.0,
            Strategy::IdobcOracle { c, .. } | Strategy::IdobcCausal { c, .. } => c,
        }
    }
}

/// The strategy's scalars as the hot path uses them, checked once: `c ≥ 0`, `δ > 0`,
/// `ℓ > 0`, all finite. Shared by the `std` and the fixed-size construction, so both accept
/// and refuse the same parameters and compute `1/δ` and `ℓ/δ` with the same operations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Gains {
    /// `c` (zero for TDOBC).
    pub c: f64,
    /// `1/δ` (zero for TDOBC).
    pub inv_delta: f64,
    /// `ℓ` (zero unless causal).
    pub ell: f64,
    /// `ℓ/δ`: `ê/δ = −(ℓ/δ)(B⁺X − ζ)`.
    pub ell_inv_delta: f64,
}

impl Gains {
    pub(crate) fn new(strategy: Strategy) -> Result<Self, ObserverError> {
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
        };
        Ok(Self {
            c,
            inv_delta,
            ell,
            ell_inv_delta: ell * inv_delta,
        })
    }
}
