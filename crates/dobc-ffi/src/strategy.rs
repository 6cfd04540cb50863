//! The observer's strategy as C passes it.

use crate::status::{DobcStatus, Failure};
use dobc::Strategy;

/// The values of `DobcStrategy::kind` (`docs/observer.md`, section "Strategies").
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DobcStrategyKind {
    /// Traditional DOBC: no switching term (c, δ, ℓ, g, τ unused).
    Tdobc = 0,
    /// The paper's IDOBC with `ê = e_true` passed to every step (uses c, δ).
    IdobcOracle = 1,
    /// The realizable IDOBC with the reduced predictor (uses c, δ, ℓ).
    IdobcCausal = 2,
    /// The causal IDOBC whose boundary layer follows the measured noise (uses c, δ, ℓ, g, τ).
    IdobcRobust = 3,
}

/// A strategy and its parameters. Fields a kind does not use are ignored (set them to 0).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DobcStrategy {
    /// One of `DobcStrategyKind` (a plain integer here, so that any value C puts in is
    /// checked rather than assumed).
    pub kind: u32,
    /// Switching gain `c ≥ 0` (units of d per second).
    pub c: f64,
    /// Saturation width `δ > 0` (units of d); the robust strategy's smallest width.
    pub delta: f64,
    /// Predictor gain `ℓ > 0` (1/s).
    pub ell: f64,
    /// Robust only: `g ≥ 0`, the boundary layer in standard deviations of the noise in `ê`.
    pub noise_gain: f64,
    /// Robust only: `τ > 0` (seconds), time constant of the running noise measurement.
    pub noise_tau_s: f64,
}

impl DobcStrategy {
    /// The dobc strategy; the parameters' ranges are checked by the observer's construction.
    pub(crate) fn to_strategy(self) -> Result<Strategy, Failure> {
        let DobcStrategy {
            kind,
            c,
            delta,
            ell,
            noise_gain,
            noise_tau_s,
        } = self;
        Ok(match kind {
            k if k == DobcStrategyKind::Tdobc as u32 => Strategy::Tdobc,
            k if k == DobcStrategyKind::IdobcOracle as u32 => Strategy::IdobcOracle { c, delta },
            k if k == DobcStrategyKind::IdobcCausal as u32 => {
                Strategy::IdobcCausal { c, delta, ell }
            }
            k if k == DobcStrategyKind::IdobcRobust as u32 => Strategy::IdobcRobust {
                c,
                delta,
                ell,
                noise_gain,
                noise_tau_s,
            },
            other => {
                return Err(Failure::new(
                    DobcStatus::UnknownStrategy,
                    format_args!(
                        "strategy.kind = {other} is unknown, expected 0 (tdobc), 1 (idobc_oracle), 2 (idobc_causal) or 3 (idobc_robust)"
                    ),
                ));
            }
        })
    }
}
