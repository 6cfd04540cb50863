//! `controller.encoder_model`: what the controller believes about its position measurement,
//! a count of whole encoder pulses, and the estimate it forms from it
//! (`docs/scenario.md#encoder-model`, `docs/deployment.md#encoder-model`).
//!
//! A counted position x_m = x(0) + c·p̂ only says that the travel is in [c·p̂, (c+1)·p̂): taken
//! as the position it lags by p̂/2 on average, which is the floor of the drive-aware metro's
//! x̃ MAE. With this block the controller uses instead the position dead-reckoned from its
//! speeds and kept inside that interval (see [`crate::runner`]'s sampled controller), and,
//! with `speed_window_s`, a speed from the count over a window instead of the measured one.
//! Absent, nothing changes, bit for bit.

use serde::{Deserialize, Serialize};

use crate::base::error::ScenarioError;

/// `controller.encoder_model`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderModelParams {
    /// Wheel diameter D̂ \[m\] (> 0) of the encoder the controller believes it reads.
    pub wheel_diameter_m: f64,
    /// Pulses per revolution P̂ (≥ 1); one pulse is p̂ = πD̂/P̂ of travel.
    pub pulses_per_rev: u32,
    /// \[s\]: the speed is the count's difference over this window (a whole multiple of
    /// `controller.period_s`), led by the reference's acceleration over half the window,
    /// instead of the measured speed (for a speed that is itself a count per period). Absent:
    /// the measured speed is used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_window_s: Option<f64>,
}

impl EncoderModelParams {
    /// Travel per pulse p̂ = πD̂/P̂ \[m\].
    pub fn pulse_m(&self) -> f64 {
        crate::blocks::sensors::pulse_m(self.wheel_diameter_m, self.pulses_per_rev)
    }

    /// The speed window in whole controller periods (0: the measured speed is used), for a
    /// valid block.
    pub fn window_samples(&self, period_s: f64) -> usize {
        self.speed_window_s
            .map_or(0, |w| (w / period_s).round() as usize)
    }

    /// Checks every field against the controller's period `period_s` and a run of
    /// `duration_s`.
    pub fn validate(&self, period_s: f64, duration_s: f64) -> Result<(), ScenarioError> {
        const F: &str = "controller.encoder_model";
        crate::blocks::sensors::encoder(F, self.wheel_diameter_m, self.pulses_per_rev)?;
        if let Some(w) = self.speed_window_s {
            let q = w / period_s;
            let whole = q.is_finite() && q.round() >= 1.0 && (q - q.round()).abs() <= 1e-9 * q;
            if !(w.is_finite() && w > 0.0 && whole && w <= duration_s) {
                return Err(ScenarioError::invalid(
                    format!("{F}.speed_window_s"),
                    w,
                    format!(
                        "a whole multiple > 0 of controller.period_s = {period_s} s, at most \
                         the run ({duration_s} s)"
                    ),
                ));
            }
        }
        Ok(())
    }
}
