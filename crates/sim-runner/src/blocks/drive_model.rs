//! `controller.drive_model`: what the controller believes about its drive (a first-order lag τ̂
//! after a dead time L̂), and which parts of the controller use that belief
//! (`docs/scenario.md#drive-model`, `docs/deployment.md#drive-aware`).
//!
//! The belief may differ from the plant's `actuators` (the drive as it is): a design is then
//! mis-modelled, which is how its robustness is measured. Absent, nothing changes: the
//! controller is the one of `docs/deployment.md#the-sampled-controller`, bit for bit.

use serde::{Deserialize, Serialize};

use crate::base::error::ScenarioError;
use crate::base::per_unit::PerUnit;

/// The names of `controller.drive_model.use`, in their documented order.
pub const USES: [&str; 3] = ["observer", "gain", "feedforward"];

/// `controller.drive_model`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveModelParams {
    /// τ̂ \[s\] of the modelled lag τ̂·Ḟ = u(t − L̂) − F (> 0), one number or one per unit.
    pub time_constant_s: PerUnit<f64>,
    /// L̂ \[s\], the modelled dead time (≥ 0, on the `sim.dt_s` grid; default 0), one number or
    /// one per unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_s: Option<PerUnit<f64>>,
    /// Which parts use the model: any of [`USES`] (default: all of them).
    #[serde(default, rename = "use", skip_serializing_if = "Option::is_none")]
    pub uses: Option<Vec<String>>,
    /// \[lo, hi\] \[s\]: the drive-aware gain is designed robust over every τ̂ in this interval
    /// (shared by all units; two LMI vertices per plant vertex), which must hold each unit's τ̂.
    /// Absent: the gain is designed for τ̂ alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_time_constant_s: Option<[f64; 2]>,
}

/// Which parts of the controller use the drive model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct DriveUses {
    /// The observer's w_m is the modelled force F̂ instead of the command.
    pub observer: bool,
    /// K is designed on the model augmented with the lag, with a predictor over the delays.
    pub gain: bool,
    /// The feed-forward is asked of the drive ahead of time, inverted through the lag.
    pub feedforward: bool,
}

impl DriveModelParams {
    /// The parts that use the model (after [`DriveModelParams::validate`]).
    pub fn uses(&self) -> DriveUses {
        let on = |name: &str| {
            self.uses
                .as_ref()
                .is_none_or(|u| u.iter().any(|x| x == name))
        };
        DriveUses {
            observer: on("observer"),
            gain: on("gain"),
            feedforward: on("feedforward"),
        }
    }

    /// τ̂ of unit `i` (0-based).
    pub fn tau(&self, i: usize) -> f64 {
        *self.time_constant_s.get(i)
    }

    /// L̂ of unit `i` (0-based; 0 when not given).
    pub fn delay(&self, i: usize) -> f64 {
        self.delay_s.as_ref().map_or(0.0, |d| *d.get(i))
    }

    /// Checks every field for `n` units, the grid `dt` and a run of `duration_s`.
    pub fn validate(&self, n: usize, dt: f64, duration_s: f64) -> Result<(), ScenarioError> {
        const TAU: &str = "controller.drive_model.time_constant_s";
        const DELAY: &str = "controller.drive_model.delay_s";
        self.time_constant_s.check_len(TAU, n)?;
        for (path, &v) in self.time_constant_s.entries(TAU) {
            if !(v.is_finite() && v > 0.0) {
                return Err(ScenarioError::invalid(
                    path,
                    v.to_string(),
                    "a finite time constant > 0",
                ));
            }
        }
        if let Some(d) = &self.delay_s {
            d.check_len(DELAY, n)?;
            for (path, &v) in d.entries(DELAY) {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(ScenarioError::invalid(
                        path,
                        v.to_string(),
                        "a finite dead time >= 0",
                    ));
                }
                if v >= duration_s {
                    return Err(ScenarioError::invalid(
                        path,
                        v.to_string(),
                        format!("a dead time shorter than the run ({duration_s} s)"),
                    ));
                }
                let q = v / dt;
                if (q - q.round()).abs() > 1e-9 * q.max(1.0) {
                    return Err(ScenarioError::invalid(
                        path,
                        v.to_string(),
                        format!("a whole multiple of sim.dt_s = {dt} s"),
                    ));
                }
            }
        }
        if let Some(u) = &self.uses {
            for (i, name) in u.iter().enumerate() {
                let path = format!("controller.drive_model.use[{i}]");
                if !USES.contains(&name.as_str()) {
                    return Err(ScenarioError::invalid(
                        path,
                        format!("{name:?}"),
                        format!("one of {}", USES.map(|u| format!("{u:?}")).join(", ")),
                    ));
                }
                if u[..i].contains(name) {
                    return Err(ScenarioError::invalid(
                        path,
                        format!("{name:?}"),
                        "each entry once",
                    ));
                }
            }
        }
        if let Some([lo, hi]) = self.robust_time_constant_s {
            const RANGE: &str = "controller.drive_model.robust_time_constant_s";
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                return Err(ScenarioError::invalid(
                    RANGE,
                    format!("[{lo}, {hi}]"),
                    "[lo, hi] with 0 < lo <= hi (finite, s)",
                ));
            }
            for (path, &v) in self.time_constant_s.entries(TAU) {
                if v < lo || v > hi {
                    return Err(ScenarioError::invalid(
                        path,
                        v.to_string(),
                        format!("a time constant inside {RANGE} = [{lo}, {hi}]"),
                    ));
                }
            }
            if !self.uses().gain {
                return Err(ScenarioError::invalid(
                    RANGE,
                    format!("[{lo}, {hi}]"),
                    "absent unless \"gain\" is used (only the gain's design reads it)",
                ));
            }
        }
        if self.uses().gain {
            // The predictor looks Δ = d·T_s + L̂ ahead for every unit at once: a unit with a
            // shorter dead time would need commands not yet computed
            // (docs/synthesis.md#drive-aware).
            let l0 = self.delay(0);
            if let Some(i) = (1..n).find(|&i| self.delay(i) != l0) {
                return Err(ScenarioError::invalid(
                    format!("{DELAY}[{i}]"),
                    self.delay(i).to_string(),
                    format!(
                        "the same dead time for every unit ({l0} s, as unit 0) when \"gain\" is \
                         used: the predictor of the drive-aware gain has one horizon"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// L̂ of unit `i` in whole grid steps of `dt` (validated to be on the grid).
    pub fn delay_steps(&self, i: usize, dt: f64) -> u64 {
        (self.delay(i) / dt).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(json: &str) -> DriveModelParams {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn defaults_and_uses() {
        let p = params(r#"{"time_constant_s": 0.3}"#);
        assert_eq!(p.delay(2), 0.0);
        assert_eq!(
            p.uses(),
            DriveUses {
                observer: true,
                gain: true,
                feedforward: true
            }
        );
        let p = params(r#"{"time_constant_s": [0.3, 0.2], "delay_s": 0.1, "use": ["observer"]}"#);
        p.validate(2, 0.001, 10.0).unwrap();
        assert_eq!(
            (p.tau(1), p.delay(1), p.delay_steps(1, 0.001)),
            (0.2, 0.1, 100)
        );
        assert_eq!(
            p.uses(),
            DriveUses {
                observer: true,
                ..DriveUses::default()
            }
        );
        let none = params(r#"{"time_constant_s": 1, "use": []}"#);
        none.validate(2, 0.001, 10.0).unwrap();
        assert_eq!(none.uses(), DriveUses::default());
    }

    #[test]
    fn bad_values_name_the_field() {
        for (json, field) in [
            (
                r#"{"time_constant_s": 0}"#,
                "controller.drive_model.time_constant_s",
            ),
            (
                r#"{"time_constant_s": [0.3, -1]}"#,
                "controller.drive_model.time_constant_s[1]",
            ),
            (
                r#"{"time_constant_s": [0.3, 0.3, 0.3]}"#,
                "controller.drive_model.time_constant_s",
            ),
            (
                r#"{"time_constant_s": 0.3, "delay_s": -0.1}"#,
                "controller.drive_model.delay_s",
            ),
            (
                r#"{"time_constant_s": 0.3, "delay_s": [0, 0.0005]}"#,
                "controller.drive_model.delay_s[1]",
            ),
            (
                r#"{"time_constant_s": 0.3, "delay_s": 20}"#,
                "controller.drive_model.delay_s",
            ),
            (
                r#"{"time_constant_s": 0.3, "use": ["observer", "lead"]}"#,
                "controller.drive_model.use[1]",
            ),
            (
                r#"{"time_constant_s": 0.3, "use": ["observer", "observer"]}"#,
                "controller.drive_model.use[1]",
            ),
            (
                r#"{"time_constant_s": 0.3, "delay_s": [0.1, 0.05]}"#,
                "controller.drive_model.delay_s[1]",
            ),
            (
                r#"{"time_constant_s": 0.3, "robust_time_constant_s": [0.4, 0.6]}"#,
                "controller.drive_model.time_constant_s",
            ),
            (
                r#"{"time_constant_s": 0.3, "robust_time_constant_s": [0, 0.6]}"#,
                "controller.drive_model.robust_time_constant_s",
            ),
            (
                r#"{"time_constant_s": 0.3, "robust_time_constant_s": [0.6, 0.1]}"#,
                "controller.drive_model.robust_time_constant_s",
            ),
            (
                r#"{"time_constant_s": 0.3, "use": ["observer"], "robust_time_constant_s": [0.1, 0.6]}"#,
                "controller.drive_model.robust_time_constant_s",
            ),
        ] {
            let e = params(json)
                .validate(2, 0.001, 10.0)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("{field} = ")), "{json}: {e}");
        }
    }
}
