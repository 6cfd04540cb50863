//! Scenario files (docs/scenario.md): parse, apply the documented defaults, validate everything before
//! any work.
//!
//! Required sections: `name`, `train`, `track`, `profile`. Optional sections and their
//! defaults (docs/reproduction.md#paper-case):
//! - `disturbance`: `{"kind": "none"}` (see [`DisturbanceParams`]).
//! - `faults`: `rho` = all 1, `controller_knows` = true (ρ̂ = ρ; false: ρ̂ = 1).
//! - `observer`: `l_b` = 3·10⁴ (L = l_b·[0, I]), `c` = 2·10⁴ N/s, `delta` = 50 N,
//!   `predictor_gain` = 20 s⁻¹.
//! - `synthesis`: `margin` = 1e-6, `lambda`, `objective` (lmi-synth's defaults), `v_star_mps`
//!   (default: the profile's cruise speed), `K` (optional n×2n gain used as given; no LMI).
//! - `sim`: `dt_s` = 1e-3, `integrator` = `rk4` (or `dopri5` with `rtol` = 1e-8,
//!   `atol` = 1e-8, `h_max_s` = 0.1), `feedforward_accel` = true (the m_i·a_r term of docs/model.md#feedforward),
//!   `recovery_band_m` = 1e-4, `trace_stride` = 10.
//! - `controller`, `sensors`, `actuators`: absent by default (the ideal continuous loop).
//!   Any of them makes the run a sampled digital controller (see
//!   [`crate::runner`] and `docs/scenario.md#controller`); `sensors` or `actuators` without
//!   `controller` sample at `sim.dt_s`.
//!
//! Every object rejects unknown fields. Errors name the field by its JSON path.

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use train_model::{ProfileParams, TrackParams, TrainParams};

pub use crate::base::error::ScenarioError;
use crate::blocks::actuators::ActuatorsParams;
use crate::blocks::disturbance::{DisturbanceError, DisturbanceParams};
use crate::blocks::drive_model::DriveModelParams;
use crate::blocks::encoder_model::EncoderModelParams;
use crate::blocks::sensors::SensorsParams;

pub use super::validate::check_gain;

/// More steps than this are rejected (`sim.dt_s`): a run must stay tractable.
pub const MAX_STEPS: f64 = 1e8;

/// A complete, validated scenario (docs/scenario.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Scenario name (reports and output files).
    pub name: String,
    /// The train (docs/model.md#plant).
    pub train: TrainParams,
    /// The line (docs/model.md#plant additional resistance).
    pub track: TrackParams,
    /// Target profile of unit 1 (docs/model.md#profiles).
    pub profile: ProfileParams,
    /// External disturbance O_i(t).
    #[serde(default)]
    pub disturbance: DisturbanceParams,
    /// Actuator faults.
    #[serde(default)]
    pub faults: FaultParams,
    /// Observer settings (docs/observer.md#observer-equation, docs/scenario.md#observer).
    #[serde(default)]
    pub observer: ObserverParams,
    /// Controller gain synthesis (docs/synthesis.md#theorem-2).
    #[serde(default)]
    pub synthesis: SynthesisParams,
    /// Simulation settings.
    #[serde(default)]
    pub sim: SimParams,
    /// A sampled digital controller (absent: the continuous loop).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerParams>,
    /// What the controller measures (absent: the truth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorsParams>,
    /// Drive limits and dynamics (absent: every force applied at once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuators: Option<ActuatorsParams>,
}

/// `controller`: a sampled digital controller with zero-order hold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParams {
    /// Sample period T_s \[s\]: a whole multiple of `sim.dt_s`.
    pub period_s: f64,
    /// Whole samples of computation and transport delay (default 0).
    #[serde(default)]
    pub delay_samples: u32,
    /// The controller's model of its drive and what uses it (absent: the command is taken to
    /// be the force; `docs/scenario.md#drive-model`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive_model: Option<DriveModelParams>,
    /// The controller's model of its counted position and the estimate it forms from it
    /// (absent: the measurements are used as they come; `docs/scenario.md#encoder-model`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoder_model: Option<EncoderModelParams>,
}

/// `faults`: physical actuator health and what the controller knows about it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultParams {
    /// Physical ρ_i ∈ (0, 1], one per unit (default: all 1; filled in on load).
    #[serde(default)]
    pub rho: Option<Vec<f64>>,
    /// true: the controller's ρ̂ = ρ (the paper); false: ρ̂ = 1 (faults unknown).
    #[serde(default = "yes")]
    pub controller_knows: bool,
}

impl Default for FaultParams {
    fn default() -> Self {
        Self {
            rho: None,
            controller_knows: true,
        }
    }
}

fn yes() -> bool {
    true
}

/// `observer`: L = l_b·[0, I] and the switching term of docs/observer.md#observer-equation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverParams {
    /// l_b \[kg/s\] in L = l_b·[0_n, I_n] (docs/reproduction.md#paper-case).
    pub l_b: f64,
    /// Switching gain c \[N/s\] (IDOBC).
    pub c: f64,
    /// Saturation width δ \[N\] (IDOBC).
    pub delta: f64,
    /// Predictor gain ℓ \[1/s\] (causal IDOBC).
    pub predictor_gain: f64,
    /// Noise-robust IDOBC (`idobc_robust`): the boundary layer in standard deviations of the
    /// measured noise in ê (default [`ROBUST_NOISE_GAIN`]; 0 makes it the causal IDOBC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_noise_gain: Option<f64>,
    /// Noise-robust IDOBC: time constant \[s\] of the running noise measurement (default
    /// [`ROBUST_NOISE_TAU_S`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_noise_tau_s: Option<f64>,
    /// Noise-robust IDOBC: its own predictor gain ℓ \[1/s\] (default
    /// [`ROBUST_PREDICTOR_GAIN`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_predictor_gain: Option<f64>,
}

/// Default `observer.robust_noise_gain` (how it was chosen: `docs/observer.md#robust`).
pub const ROBUST_NOISE_GAIN: f64 = 2.0;
/// Default `observer.robust_predictor_gain` \[1/s\]: lower than the causal surrogate's 20, since
/// the noise in ê grows with ℓ (`docs/observer.md#robust`).
pub const ROBUST_PREDICTOR_GAIN: f64 = 2.0;
/// Default `observer.robust_noise_tau_s` \[s\].
pub const ROBUST_NOISE_TAU_S: f64 = 1.0;

impl ObserverParams {
    /// The `idobc_robust` strategy of these parameters, defaults filled in.
    pub fn robust_strategy(&self) -> dobc::Strategy {
        dobc::Strategy::IdobcRobust {
            c: self.c,
            delta: self.delta,
            ell: self.robust_predictor_gain.unwrap_or(ROBUST_PREDICTOR_GAIN),
            noise_gain: self.robust_noise_gain.unwrap_or(ROBUST_NOISE_GAIN),
            noise_tau_s: self.robust_noise_tau_s.unwrap_or(ROBUST_NOISE_TAU_S),
        }
    }
}

impl Default for ObserverParams {
    fn default() -> Self {
        Self {
            l_b: 3e4,
            c: 2e4,
            delta: 50.0,
            predictor_gain: 20.0,
            robust_noise_gain: None,
            robust_noise_tau_s: None,
            robust_predictor_gain: None,
        }
    }
}

/// `synthesis`: how K is obtained (docs/synthesis.md#theorem-2, docs/scenario.md#synthesis).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SynthesisParams {
    /// Strictness margin ε (default 1e-6).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// λ for objectives without their own (default: lmi-synth's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f64>,
    /// LMI objective (default: lmi-synth's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<lmi_synth::Objective>,
    /// Design speed v* \[m/s\] of the error model (default: the profile's cruise speed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_star_mps: Option<f64>,
    /// A gain from elsewhere (n rows of 2n numbers), used as given; no LMI is solved.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub K: Option<Vec<Vec<f64>>>,
}

/// Integration method of the closed loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical fixed-step RK4 at `dt_s` (the default).
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with dense output onto the grid k·dt_s.
    Dopri5,
}

/// `sim`: time grid, integrator and metric settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// Step of RK4 and of the metric grid \[s\].
    pub dt_s: f64,
    /// `rk4` or `dopri5`.
    pub integrator: Integrator,
    /// Relative tolerance (dopri5).
    pub rtol: f64,
    /// Absolute tolerance (dopri5), in the units of each state.
    pub atol: f64,
    /// Largest step (dopri5) \[s\].
    pub h_max_s: f64,
    /// Include the m_i·a_r term in u_e (docs/model.md#feedforward; ours, on by default).
    pub feedforward_accel: bool,
    /// Half-width of the recovery band on |x̃| \[m\] (see `metrics::RecoveryWindow`).
    pub recovery_band_m: f64,
    /// Traces keep every `trace_stride`-th grid sample.
    pub trace_stride: usize,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            integrator: Integrator::Rk4,
            rtol: 1e-8,
            atol: 1e-8,
            h_max_s: 0.1,
            feedforward_accel: true,
            recovery_band_m: 1e-4,
            trace_stride: 10,
        }
    }
}

impl From<DisturbanceError> for ScenarioError {
    fn from(e: DisturbanceError) -> Self {
        ScenarioError::Invalid {
            field: e.field,
            value: e.value,
            expected: e.expected.into(),
        }
    }
}

const SECTIONS: [&str; 12] = [
    "name",
    "train",
    "track",
    "profile",
    "disturbance",
    "faults",
    "observer",
    "synthesis",
    "sim",
    "controller",
    "sensors",
    "actuators",
];

/// Deserializes one section from the parsed tree so that the error can name it.
fn section<T: serde::de::DeserializeOwned>(
    obj: &serde_json::Map<String, Value>,
    key: &str,
) -> Result<Option<T>, ScenarioError> {
    match obj.get(key) {
        None => Ok(None),
        Some(v) => serde_json::from_value(v.clone())
            .map(Some)
            .map_err(|e| ScenarioError::Field {
                field: key.into(),
                message: e.to_string(),
            }),
    }
}

fn required<T>(v: Option<T>, key: &str) -> Result<T, ScenarioError> {
    v.ok_or_else(|| ScenarioError::Field {
        field: key.into(),
        message: "missing field (required)".into(),
    })
}

impl Scenario {
    /// Parses a scenario, applies the defaults and validates every field (see the module docs).
    pub fn from_json_str(text: &str) -> Result<Scenario, ScenarioError> {
        let value: Value = serde_json::from_str(text).map_err(|e| ScenarioError::Syntax {
            message: strip_position(&e.to_string()),
            line: e.line(),
            column: e.column(),
        })?;
        let Value::Object(obj) = &value else {
            return Err(ScenarioError::Field {
                field: "(top level)".into(),
                message: "expected a JSON object".into(),
            });
        };
        if let Some(k) = obj.keys().find(|k| !SECTIONS.contains(&k.as_str())) {
            return Err(ScenarioError::Field {
                field: k.clone(),
                message: format!("unknown field, expected one of {}", SECTIONS.join(", ")),
            });
        }
        if let Some(Value::Object(c)) = obj.get("controller")
            && c.contains_key("drive_model")
            && !c.contains_key("period_s")
        {
            // Without a period the block is no sampled controller: a continuous run has no
            // command to delay or lag, so its drive model would be ignored.
            return Err(ScenarioError::invalid(
                "controller.drive_model",
                "given",
                "a sampled controller (controller.period_s); the continuous loop has no drive \
                 model",
            ));
        }
        let mut s =
            Self::sections(obj).map_err(|e| match (e, serde_json::from_str::<Scenario>(text)) {
                // The direct parse knows the line and column of the offending value.
                (ScenarioError::Field { field, .. }, Err(direct)) if direct.line() > 0 => {
                    ScenarioError::Field {
                        field,
                        message: direct.to_string(),
                    }
                }
                (e, _) => e,
            })?;
        s.validate()?;
        if s.faults.rho.is_none() {
            s.faults.rho = Some(vec![1.0; s.train.n()]);
        }
        Ok(s)
    }

    fn sections(obj: &serde_json::Map<String, Value>) -> Result<Scenario, ScenarioError> {
        Ok(Scenario {
            name: required(section(obj, "name")?, "name")?,
            train: required(section(obj, "train")?, "train")?,
            track: required(section(obj, "track")?, "track")?,
            profile: required(section(obj, "profile")?, "profile")?,
            disturbance: section(obj, "disturbance")?.unwrap_or_default(),
            faults: section(obj, "faults")?.unwrap_or_default(),
            observer: section(obj, "observer")?.unwrap_or_default(),
            synthesis: section(obj, "synthesis")?.unwrap_or_default(),
            sim: section(obj, "sim")?.unwrap_or_default(),
            controller: section(obj, "controller")?,
            sensors: section(obj, "sensors")?,
            actuators: section(obj, "actuators")?,
        })
    }

    /// Reads and parses a scenario file; I/O errors name the path.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_json_str(&text)
    }

    /// Number of units n.
    pub fn n(&self) -> usize {
        self.train.n()
    }

    /// `controller.drive_model` when its `use` has `"gain"`: K is then the drive-aware gain
    /// (n × 3n on [X; F], with the predictor; docs/synthesis.md#drive-aware).
    pub fn drive_gain(&self) -> Option<&DriveModelParams> {
        self.controller
            .as_ref()
            .and_then(|c| c.drive_model.as_ref())
            .filter(|d| d.uses().gain)
    }

    /// Columns of K: 3n for the drive-aware gain ([`Scenario::drive_gain`]), else 2n.
    pub fn gain_columns(&self) -> usize {
        if self.drive_gain().is_some() {
            3 * self.n()
        } else {
            2 * self.n()
        }
    }

    /// Physical ρ (all 1 when not given).
    pub fn rho(&self) -> Vec<f64> {
        self.faults
            .rho
            .clone()
            .unwrap_or_else(|| vec![1.0; self.n()])
    }

    /// Number of RK4 steps / metric intervals N = T/dt: T/dt rounded when it is within
    /// 1e-9 relative of an integer, else rounded up (so t_N = N·dt ≥ T).
    pub fn steps(&self) -> u64 {
        steps(self.profile_duration(), self.sim.dt_s)
    }

    fn profile_duration(&self) -> f64 {
        match self.profile {
            ProfileParams::Trapezoid { duration_s, .. }
            | ProfileParams::JerkLimited { duration_s, .. } => duration_s,
        }
    }

    /// Whether runs use the sampled controller (a `controller`, `sensors` or `actuators` block).
    pub fn is_sampled(&self) -> bool {
        self.controller.is_some() || self.sensors.is_some() || self.actuators.is_some()
    }

    /// Grid steps per controller sample (1 without a `controller` block).
    pub fn period_steps(&self) -> u64 {
        self.controller
            .as_ref()
            .map_or(1, |c| (c.period_s / self.sim.dt_s).round() as u64)
    }
}

/// N of [`Scenario::steps`] for duration `t` and step `dt`.
pub fn steps(t: f64, dt: f64) -> u64 {
    let q = t / dt;
    let r = q.round();
    if (q - r).abs() <= 1e-9 * q.max(1.0) {
        r as u64
    } else {
        q.ceil() as u64
    }
}

/// serde_json appends " at line L column C"; the Syntax variant prints them itself.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count_rounding() {
        assert_eq!(steps(150.0, 1e-3), 150_000);
        assert_eq!(steps(1.0, 0.3), 4);
        assert_eq!(steps(0.3, 0.1), 3);
    }
}
