//! The FMU's `resources/`: the scenario file as given (its text, so that every parameter parses
//! to the bits the project's own run parsed) and `controller.json` (the strategy, the gain K as
//! IEEE 754 bit patterns, the instantiation token). At instantiation the scenario is prepared
//! with that K as `synthesis.K`: no LMI is solved, and the gain is the exported one bit for bit.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sim_runner::{Prepared, Scenario, StrategyKind, prepare};

/// The scenario's file name in `resources/`.
pub const SCENARIO_FILE: &str = "scenario.json";
/// The controller's file name in `resources/`.
pub const CONTROLLER_FILE: &str = "controller.json";

/// `resources/controller.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// The model description's instantiation token.
    pub instantiation_token: String,
    /// The observer.
    pub strategy: StrategyKind,
    /// K row-major (n × 2n, or n × 3n with the drive-aware gain), each entry's bits as 16 hex
    /// digits: what the FMU uses.
    pub K_bits: Vec<String>,
    /// K as decimal rows, for reading only.
    pub K: Vec<Vec<f64>>,
}

impl ControllerFile {
    /// The file for `strategy` and the gain of `p` (row-major, n rows).
    pub fn new(scenario_text: &str, p: &Prepared, strategy: StrategyKind) -> Self {
        let cols = p.scenario().gain_columns();
        let K = p.gain();
        let K_bits: Vec<String> = K.iter().map(|k| format!("{:016x}", k.to_bits())).collect();
        let mut h = Fnv::new();
        h.write(scenario_text.as_bytes());
        h.write(strategy.as_str().as_bytes());
        for b in &K_bits {
            h.write(b.as_bytes());
        }
        Self {
            instantiation_token: format!("{{urt-dobc-{:016x}}}", h.0),
            strategy,
            K_bits,
            K: K.chunks(cols).map(<[f64]>::to_vec).collect(),
        }
    }

    /// K from its bit patterns.
    pub fn gain(&self) -> Result<Vec<f64>, String> {
        self.K_bits
            .iter()
            .map(|b| {
                u64::from_str_radix(b, 16)
                    .map(f64::from_bits)
                    .map_err(|e| format!("{CONTROLLER_FILE}: K_bits entry {b:?}: {e}"))
            })
            .collect()
    }
}

/// FNV-1a, 64 bits: the token only has to change with the exported content.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// What an instance is built from.
pub struct Loaded {
    /// The scenario prepared with the exported K.
    pub prepared: Prepared,
    /// The controller file.
    pub controller: ControllerFile,
}

/// Reads `dir`/scenario.json and `dir`/controller.json and prepares the scenario with the
/// exported K.
pub fn load(dir: &Path) -> Result<Loaded, String> {
    let read = |f: &str| {
        std::fs::read_to_string(dir.join(f)).map_err(|e| format!("{}: {e}", dir.join(f).display()))
    };
    let text = read(SCENARIO_FILE)?;
    let controller: ControllerFile = serde_json::from_str(&read(CONTROLLER_FILE)?)
        .map_err(|e| format!("{CONTROLLER_FILE}: {e}"))?;
    let mut s = Scenario::from_json_str(&text).map_err(|e| format!("{SCENARIO_FILE}: {e}"))?;
    let (n, cols) = (s.n(), s.gain_columns());
    let K = controller.gain()?;
    if K.len() != n * cols {
        return Err(format!(
            "{CONTROLLER_FILE}: {} gain entries for {n} units (expected {n} × {cols})",
            K.len(),
        ));
    }
    s.synthesis.K = Some(K.chunks(cols).map(<[f64]>::to_vec).collect());
    let prepared = prepare(&s).map_err(|e| format!("{SCENARIO_FILE}: {e}"))?;
    Ok(Loaded {
        prepared,
        controller,
    })
}
