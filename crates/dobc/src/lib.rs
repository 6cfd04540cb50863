#![doc = include_str!("../README.md")]
//!
//! # Modules at a glance
//! - [`Observer`]: continuous form (eq. 13, spec section 5), for a simulator that integrates
//!   plant and observer together.
//! - [`DiscreteObserver`]: sampled form (one RK4 step per sample, zero-order hold).
//! - [`lyapunov`] and [`iss_bound`]: Theorem 1 with the `c√n` correction (spec section 6).
//!
//! Derivation, signs and every deviation from the paper: `docs/observer.md` of the workspace.

mod discrete;
mod error;
mod iss;
mod lyapunov;
mod observer;
mod sparse;
mod strategy;
mod validate;

pub use discrete::DiscreteObserver;
pub use error::ObserverError;
pub use iss::{IssBound, iss_bound};
pub use lyapunov::{KRONECKER_MAX_N, lyapunov, relative_residual};
pub use observer::{FixedObserver, Observer};
pub use strategy::Strategy;
