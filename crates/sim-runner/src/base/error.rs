//! The scenario's error type, [`ScenarioError`]: below the scenario and every block that
//! validates its own fields (actuators, sensors, drive model, per-unit values), so that they
//! need not import the scenario that holds them.

use std::path::PathBuf;

use train_model::ModelError;

/// Why a scenario was rejected. `Display` is one line naming the field.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not valid JSON.
    #[error("scenario is not valid JSON: {message} (line {line}, column {column})")]
    Syntax {
        /// serde_json's message.
        message: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// A field is missing, unknown or of the wrong type.
    #[error("{field}: {message}")]
    Field {
        /// JSON path of the object or field (`train`, `sim.dt_s`, …).
        field: String,
        /// What is wrong (serde's message, with the line when known).
        message: String,
    },
    /// A value is out of range.
    #[error("{field} = {value}: expected {expected}")]
    Invalid {
        /// JSON path of the field.
        field: String,
        /// The offending value.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The train, track or profile is invalid (its message names the field).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The file could not be read.
    #[error("cannot read scenario {path}: {source}")]
    Io {
        /// The path given.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl ScenarioError {
    /// [`ScenarioError::Invalid`]: `field` = `value`, expected `expected`.
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}
