//! Typed errors for invalid parameters and infeasible profiles.

/// Everything that can be wrong with user input to this crate.
///
/// Messages name the field by its JSON path in the scenario file (docs/scenario.md), e.g.
/// `train.masses_kg[1] = -5: expected a finite number > 0`.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter has a value outside its allowed range (or an array has the wrong length).
    #[error("{field} = {value}: expected {expected}")]
    Invalid {
        /// JSON path of the field, e.g. `track.segments[1].end_m`.
        field: String,
        /// The offending value as written (or a short description such as `2 entries`).
        value: String,
        /// What an acceptable value looks like.
        expected: String,
    },
    /// A target profile cannot cover its distance in its duration under its limits (docs/model.md#profiles).
    #[error(
        "profile ({kind}): distance_m = {distance_m} cannot be reached in duration_s = {duration_s} \
         under its limits ({limits}): at most {max_distance_m:.6} m is reachable; \
         it needs duration_s >= {min_duration_s:.6}{alternative}"
    )]
    Unreachable {
        /// Profile kind as in the JSON `kind` field (`trapezoid`, `jerk_limited`).
        kind: &'static str,
        /// Requested distance D \[m\].
        distance_m: f64,
        /// Requested duration T \[s\].
        duration_s: f64,
        /// The limits in force, e.g. `accel_mps2 = 0.8`.
        limits: String,
        /// Largest distance reachable in `duration_s` under the limits \[m\].
        max_distance_m: f64,
        /// Shortest duration that reaches `distance_m` under the limits \[s\].
        min_duration_s: f64,
        /// Another way out, e.g. `, or accel_mps2 >= 1.2` (may be empty).
        alternative: String,
    },
}

impl ModelError {
    /// Shorthand for [`ModelError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        ModelError::Invalid {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

/// `value` must be finite and `> 0`.
pub(crate) fn positive(field: impl FnOnce() -> String, value: f64) -> Result<(), ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ModelError::invalid(field(), value, "a finite number > 0"))
    }
}

/// `value` must be finite and `>= 0`.
pub(crate) fn non_negative(field: impl FnOnce() -> String, value: f64) -> Result<(), ModelError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::invalid(field(), value, "a finite number >= 0"))
    }
}

/// `value` must be finite.
pub(crate) fn finite(field: impl FnOnce() -> String, value: f64) -> Result<(), ModelError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::invalid(field(), value, "a finite number"))
    }
}
