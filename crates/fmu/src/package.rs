//! The `.fmu` archive of a prepared scenario's controller: `modelDescription.xml`,
//! `binaries/x86_64-linux/<modelIdentifier>.so` (this crate's cdylib) and `resources/`.

use sim_runner::{Prepared, SampledController, SimError, StrategyKind};

use crate::description::{Description, DriveDescription};
use crate::resources::{CONTROLLER_FILE, ControllerFile, SCENARIO_FILE};
use crate::zip::{self, Entry, ZipError};

/// Why no archive was made.
#[derive(Debug)]
pub enum ExportError {
    /// The scenario has no sampled controller, or the strategy is the oracle (bad input).
    Controller(SimError),
    /// The archive would exceed a zip's limits.
    Archive(ZipError),
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExportError::Controller(e) => write!(f, "{e}"),
            ExportError::Archive(ZipError::TooLarge(what)) => {
                write!(f, "{what} is too large for a zip without zip64")
            }
        }
    }
}

impl std::error::Error for ExportError {}

/// The archive's path of the shared library.
pub fn library_path() -> String {
    format!("binaries/x86_64-linux/{}.so", crate::MODEL_IDENTIFIER)
}

/// The FMU's file name for a scenario name: `<name>.fmu`, with every character outside
/// `[A-Za-z0-9._-]` replaced by `_`.
pub fn file_name(scenario_name: &str) -> String {
    let stem: String = scenario_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let stem = if stem.is_empty() || stem.starts_with('.') {
        format!("controller{stem}")
    } else {
        stem
    };
    format!("{stem}.fmu")
}

/// The model description of the export of `p` with `strategy`.
fn description_xml(p: &Prepared, strategy: StrategyKind, c: &ControllerFile) -> String {
    let s = p.scenario();
    let n = s.n();
    let x0: Vec<f64> = (0..n).map(|i| -(i as f64 * s.train.spacing_m)).collect();
    Description {
        scenario: &s.name,
        strategy: strategy.as_str(),
        token: &c.instantiation_token,
        n,
        period_s: s.period_steps() as f64 * s.sim.dt_s,
        delay_samples: s.controller.as_ref().map_or(0, |c| c.delay_samples),
        stop_time_s: p.steps() as f64 * s.sim.dt_s,
        x0: &x0,
        rho_hat: p.rho_hat(),
        K: p.gain(),
        drive: s
            .controller
            .as_ref()
            .and_then(|c| c.drive_model.as_ref())
            .map(|d| {
                let u = d.uses();
                let uses: Vec<&str> = [
                    ("observer", u.observer),
                    ("gain", u.gain),
                    ("feedforward", u.feedforward),
                ]
                .into_iter()
                .filter_map(|(name, on)| on.then_some(name))
                .collect();
                DriveDescription {
                    tau_s: (0..n).map(|i| d.tau(i)).collect(),
                    delay_s: (0..n).map(|i| d.delay(i)).collect(),
                    uses: uses.join(", "),
                }
            }),
    }
    .xml()
}

/// The `.fmu` bytes for the controller of `p` (prepared from `scenario_text`, which is stored
/// as is) with the observer `strategy`; `library` is the built cdylib of this crate.
pub fn archive(
    scenario_text: &str,
    p: &Prepared,
    strategy: StrategyKind,
    library: &[u8],
) -> Result<Vec<u8>, ExportError> {
    // The checks the instance will make, made now.
    SampledController::new(p, strategy).map_err(ExportError::Controller)?;
    let controller = ControllerFile::new(scenario_text, p, strategy);
    let xml = description_xml(p, strategy, &controller);
    let controller_json =
        serde_json::to_string_pretty(&controller).expect("plain data serializes") + "\n";
    let lib = library_path();
    let scenario_entry = format!("resources/{SCENARIO_FILE}");
    let controller_entry = format!("resources/{CONTROLLER_FILE}");
    zip::archive(&[
        Entry {
            name: "modelDescription.xml",
            data: xml.as_bytes(),
            mode: 0o644,
        },
        Entry {
            name: &lib,
            data: library,
            mode: 0o755,
        },
        Entry {
            name: &scenario_entry,
            data: scenario_text.as_bytes(),
            mode: 0o644,
        },
        Entry {
            name: &controller_entry,
            data: controller_json.as_bytes(),
            mode: 0o644,
        },
    ])
    .map_err(ExportError::Archive)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The drive model's τ̂ and L̂ are constants of the FMU exactly when the scenario has one.
    #[test]
    fn the_drive_model_is_declared() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");
        for (file, drive) in [
            ("metro-b6.json", false),
            ("metro-b6-drive-aware.json", true),
        ] {
            let text = std::fs::read_to_string(format!("{dir}{file}")).unwrap();
            let p =
                sim_runner::prepare(&sim_runner::Scenario::from_json_str(&text).unwrap()).unwrap();
            let k = StrategyKind::IdobcRobust;
            let xml = description_xml(&p, k, &ControllerFile::new(&text, &p, k));
            for i in 1..=3 {
                for (name, value) in [("drive_tau_hat", "0.3"), ("drive_delay_hat", "0.1")] {
                    let decl = format!(r#"name="{name}[{i}]""#);
                    assert_eq!(xml.contains(&decl), drive, "{file}: {decl}");
                    if drive {
                        let line = xml.lines().find(|l| l.contains(&decl)).unwrap();
                        assert!(
                            line.contains(&format!(r#"unit="s" start="{value}""#)),
                            "{line}"
                        );
                    }
                }
            }
            assert_eq!(
                xml.contains("used by: observer, gain, feedforward"),
                drive,
                "{file}"
            );
        }
    }

    #[test]
    fn file_names_are_plain() {
        assert_eq!(file_name("metro-b6"), "metro-b6.fmu");
        assert_eq!(file_name("a b/c"), "a_b_c.fmu");
        assert_eq!(file_name(""), "controller.fmu");
        assert_eq!(file_name(".x"), "controller.x.fmu");
    }
}
