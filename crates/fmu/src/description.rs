//! `modelDescription.xml` (FMI 3.0) of an exported controller: one co-simulation interface, the
//! units, the variables of [`Layout`] and their dependencies (docs/fmu.md#variables).

use std::fmt::Write as _;

use crate::layout::{Layout, Var};

/// What the model description states about one export.
pub struct Description<'a> {
    /// The scenario's name.
    pub scenario: &'a str,
    /// The observer strategy's report key.
    pub strategy: &'a str,
    /// Ties the description to the resources (checked at instantiation).
    pub token: &'a str,
    /// Number of units.
    pub n: usize,
    /// Controller period T_s \[s\] (the communication step).
    pub period_s: f64,
    /// `controller.delay_samples`: with d ≥ 1 the command sent at t_k is that of sample k − d,
    /// so in Step Mode it does not depend on the inputs set at t_k.
    pub delay_samples: u32,
    /// The scenario's run length \[s\] (the default experiment's stop time).
    pub stop_time_s: f64,
    /// Initial measured positions (the units at rest, unit i at −(i−1)·S) \[m\].
    pub x0: &'a [f64],
    /// ρ̂ (n).
    pub rho_hat: &'a [f64],
    /// K row-major (n × 2n, or n × 3n with the drive-aware gain).
    pub K: &'a [f64],
    /// `controller.drive_model`, when the scenario has one.
    pub drive: Option<DriveDescription>,
}

/// The controller's model of its drive, as exported (constants of the FMU).
pub struct DriveDescription {
    /// τ̂ per unit \[s\].
    pub tau_s: Vec<f64>,
    /// L̂ per unit \[s\].
    pub delay_s: Vec<f64>,
    /// What uses it, e.g. "observer, feedforward".
    pub uses: String,
}

/// XML attribute text with `& < > "` escaped.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A value reference list.
fn refs(it: impl Iterator<Item = u32>) -> String {
    it.map(|r| r.to_string()).collect::<Vec<_>>().join(" ")
}

impl Description<'_> {
    /// The model description document.
    pub fn xml(&self) -> String {
        let l = Layout::new(self.n, self.K.len() / self.n, self.drive.is_some());
        let cols = l.gain_columns();
        let n = self.n;
        let mut x = String::new();
        let w = &mut x;
        // Writing into a String cannot fail.
        let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            w,
            r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" description="{}" generationTool="urt-dobc {} (cargo xtask fmu)" instantiationToken="{}" variableNamingConvention="structured">"#,
            esc(&format!("urt-dobc sampled controller: {}", self.scenario)),
            esc(&format!(
                "The sampled DOBC tracking controller of scenario {} ({} observer, eq. 20 with the \
                 gain K, the controller's limiter, {} sample(s) of command delay{}), period {} s. \
                 Inputs: measured positions and speeds; outputs: traction commands and \
                 disturbance estimates.",
                self.scenario,
                self.strategy,
                self.delay_samples,
                self.drive.as_ref().map_or(String::new(), |d| format!(
                    "; its drive modelled as a lag drive_tau_hat after a dead time \
                     drive_delay_hat, used by: {}",
                    if d.uses.is_empty() {
                        "nothing"
                    } else {
                        &d.uses
                    }
                )),
                self.period_s
            )),
            env!("CARGO_PKG_VERSION"),
            esc(self.token),
        );
        let _ = writeln!(
            w,
            r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="false" fixedInternalStepSize="{}" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false"/>"#,
            crate::MODEL_IDENTIFIER,
            self.period_s
        );
        x.push_str(
            r#"  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Refused calls: wrong state, unknown value reference, a step other than the controller period"/>
  </LogCategories>
"#,
        );
        let w = &mut x;
        let _ = writeln!(
            w,
            r#"  <DefaultExperiment startTime="0" stopTime="{}" stepSize="{}"/>"#,
            self.stop_time_s, self.period_s
        );
        let _ = writeln!(w, "  <ModelVariables>");
        for v in l.all() {
            let name = l.name(v);
            let vr = l.vr(v);
            let (attrs, desc) = match v {
                Var::Time => (
                    r#"causality="independent" variability="continuous" unit="s""#.to_string(),
                    "time; sample k is at startTime + k*period_s".to_string(),
                ),
                Var::PositionIn(i) => (
                    format!(
                        r#"causality="input" variability="continuous" unit="m" start="{}""#,
                        self.x0[i]
                    ),
                    format!(
                        "measured absolute position of unit {} (unit 1's track coordinate; unit i starts at -(i-1)*spacing)",
                        i + 1
                    ),
                ),
                Var::SpeedIn(i) => (
                    r#"causality="input" variability="continuous" unit="m/s" start="0""#.into(),
                    format!("measured speed of unit {}", i + 1),
                ),
                Var::Command(i) => (
                    r#"causality="output" variability="discrete" unit="N""#.into(),
                    format!(
                        "traction command sent to unit {}'s drive (limited, after the delay line)",
                        i + 1
                    ),
                ),
                Var::Estimate(i) => (
                    r#"causality="output" variability="discrete" unit="N""#.into(),
                    format!("disturbance estimate d_hat of unit {}", i + 1),
                ),
                Var::Period => (
                    format!(
                        r#"causality="local" variability="constant" unit="s" start="{}""#,
                        self.period_s
                    ),
                    "controller period (the communication step)".into(),
                ),
                Var::RhoHat(i) => (
                    format!(
                        r#"causality="local" variability="constant" start="{}""#,
                        self.rho_hat[i]
                    ),
                    format!(
                        "the controller's belief of unit {}'s actuator health",
                        i + 1
                    ),
                ),
                Var::Gain(i, j) => (
                    format!(
                        r#"causality="local" variability="constant"{} start="{}""#,
                        match j {
                            _ if j < n => r#" unit="N/m""#,
                            _ if j < 2 * n => r#" unit="N.s/m""#,
                            _ => "",
                        },
                        self.K[i * cols + j]
                    ),
                    if j < 2 * n {
                        "controller gain (eq. 20), fixed at export".into()
                    } else {
                        "drive-aware gain on the modelled force of the feedback part (N per N), fixed at export".into()
                    },
                ),
                Var::DriveLag(i) => (
                    format!(
                        r#"causality="local" variability="constant" unit="s" start="{}""#,
                        self.drive.as_ref().map_or(f64::NAN, |d| d.tau_s[i])
                    ),
                    format!(
                        "the controller's modelled lag of unit {}'s drive (controller.drive_model.time_constant_s)",
                        i + 1
                    ),
                ),
                Var::DriveDelay(i) => (
                    format!(
                        r#"causality="local" variability="constant" unit="s" start="{}""#,
                        self.drive.as_ref().map_or(f64::NAN, |d| d.delay_s[i])
                    ),
                    format!(
                        "the controller's modelled dead time of unit {}'s drive, after the delay_samples (controller.drive_model.delay_s)",
                        i + 1
                    ),
                ),
            };
            let _ = writeln!(
                w,
                r#"    <Float64 name="{}" valueReference="{vr}" description="{}" {attrs}/>"#,
                esc(&name),
                esc(&desc)
            );
        }
        let _ = writeln!(w, "  </ModelVariables>");
        let _ = writeln!(w, "  <ModelStructure>");
        let all_inputs = || (0..n).map(Var::PositionIn).chain((0..n).map(Var::SpeedIn));
        let inputs = refs(all_inputs().map(|v| l.vr(v)));
        // In Step Mode a delayed command does not depend on the inputs of its sample; at
        // initialization (sample 0, whose command fills the delay line) it does.
        let command_step = if self.delay_samples == 0 {
            inputs.clone()
        } else {
            String::new()
        };
        for (kind, command) in [("Output", &command_step), ("InitialUnknown", &inputs)] {
            for i in 0..n {
                let _ = writeln!(
                    w,
                    r#"    <{kind} valueReference="{}" dependencies="{command}"/>"#,
                    l.vr(Var::Command(i))
                );
            }
            for i in 0..n {
                // d̂_k = P_k + L X_m with L = l_b·[0, I]: unit i's measured speed only.
                let _ = writeln!(
                    w,
                    r#"    <{kind} valueReference="{}" dependencies="{}"/>"#,
                    l.vr(Var::Estimate(i)),
                    l.vr(Var::SpeedIn(i))
                );
            }
        }
        let _ = writeln!(w, "  </ModelStructure>");
        let _ = writeln!(w, "</fmiModelDescription>");
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_attribute_text() {
        assert_eq!(esc(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&apos;");
    }
}
