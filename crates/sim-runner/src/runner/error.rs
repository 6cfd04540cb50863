//! Why a scenario could not be prepared, run or its outputs written: [`SimError`] (below the
//! preparation and the gain, which both return it).

use train_model::ModelError;

use crate::base::isa::IsaError;
use crate::config::scenario::ScenarioError;

/// Why a scenario could not be prepared or its outputs written.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A model or profile parameter is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The observer could not be built.
    #[error("observer: {0}")]
    Observer(#[from] dobc::ObserverError),
    /// Theorem 2's LMI gave no gain.
    #[error("synthesis of K failed: {0}")]
    Synthesis(#[from] lmi_synth::SynthError),
    /// The check of a given gain failed.
    #[error("synthesis.K: {0}")]
    Verify(#[from] lmi_synth::VerifyError),
    /// The drive-aware gain's predictive law does not stabilise the sampled loop on its own
    /// design model (docs/synthesis.md#drive-aware).
    #[error(
        "the drive-aware gain's sampled loop is unstable on its design model (spectral radius {radius:.6}, needs < 1)"
    )]
    SampledLoop {
        /// The spectral radius found.
        radius: f64,
    },
    /// `URT_ISA` names no instruction set, or one this CPU lacks.
    #[error(transparent)]
    Isa(#[from] IsaError),
    /// Writing outputs failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// File or directory.
        path: std::path::PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An argument is invalid.
    #[error("{field} = {value}: expected {expected}")]
    Invalid {
        /// What was given.
        field: String,
        /// Its value.
        value: String,
        /// What was expected.
        expected: String,
    },
}
