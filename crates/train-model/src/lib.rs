//! The multiple point-mass model of an urban rail train (Zhou, Zhang & Yang, *Appl. Sci.* 2023,
//! 13, 7403, section 2), as fixed by the project's specification (sections 1–3, 8, 9).
//!
//! - [`params`]: the scenario's `train`, `track`, `profile` sections (serde), validated with
//!   errors that name the JSON field ([`ModelError`]).
//! - [`resistance`]: Davis and additional (curve, ramp, tunnel) resistance, paper eqs. (4)–(5).
//! - [`TrainModel`]: the nonlinear n-unit dynamics (paper eq. 6, docs/model.md#plant), the feed-forward force
//!   u_e (paper eq. 9, docs/model.md#feedforward) and the linear error model [`ErrorModel`] (paper eqs. 10–12, docs/model.md#error-model).
//! - [`Profile`]: target curves (docs/model.md#profiles), a symmetric trapezoid and a jerk-limited S-curve.
//!
//! See `docs/model.md` for the equations with signs restored and every deviation from the paper.

pub mod error;
pub mod linear;
pub mod model;
pub mod params;
pub mod profile;
pub mod resistance;
pub mod track;

pub use error::ModelError;
pub use linear::ErrorModel;
pub use model::TrainModel;
pub use params::{PerUnit, ProfileParams, TrackParams, TrackSegment, TrainParams, validate_rho};
pub use profile::{JerkLimited, Profile, Reference, Trapezoid};
pub use track::TrackResistance;
