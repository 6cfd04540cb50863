#![cfg_attr(not(feature = "std"), no_std)]
#![doc = include_str!("../README.md")]
//!
//! # Modules at a glance
//! - [`Observer`] (`std`): continuous form (paper eq. 13), for a simulator that integrates
//!   plant and observer together; checked construction from faer matrices.
//! - [`DiscreteObserver`] (`std`): sampled form (one RK4 step per sample, zero-order hold).
//! - [`FixedObserver`] and [`FixedDiscreteObserver`] (always, also `no_std`): the same
//!   observer with compile-time sizes, built from precomputed arrays ([`FixedMatrices`]), in
//!   `f64` or, for a single-precision FPU, `f32` ([`Real`]).
//! - [`DriveCoefficients`], [`FixedDriveModel`] (also `no_std`) and [`DriveModel`] (`std`):
//!   the controller's model of its drive (dead time, then a lag), whose force F̂ is the
//!   observer's input when the drive lags (`docs/observer.md`, section 9).
//! - [`lyapunov`] and [`iss_bound`] (`std`): Theorem 1 with the `c√n` correction
//!   (`docs/observer.md`, section "Theorem 1").
//!
//! Derivation, signs and every deviation from the paper: `docs/observer.md` of the workspace.

#[cfg(feature = "std")]
mod discrete;
mod drive;
mod error;
mod fixed;
mod fixed_discrete;
#[cfg(feature = "std")]
mod iss;
mod lane;
#[cfg(feature = "std")]
mod lyapunov;
#[cfg(feature = "std")]
mod observer;
mod real;
#[cfg(feature = "std")]
mod sparse;
mod strategy;
mod terms;
mod validate;

#[cfg(feature = "std")]
pub use discrete::DiscreteObserver;
#[cfg(feature = "std")]
pub use drive::DriveModel;
pub use drive::{DriveCoefficients, FixedDriveModel};
pub use error::ObserverError;
pub use fixed::{FixedMatrices, FixedObserver};
pub use fixed_discrete::{FixedDiscreteObserver, StepKind};
#[cfg(feature = "std")]
pub use iss::{IssBound, iss_bound};
pub use lane::Lane;
#[cfg(target_arch = "x86_64")]
pub use lane::{Avx, F64x4};
#[cfg(feature = "std")]
pub use lyapunov::{KRONECKER_MAX_N, lyapunov, relative_residual};
#[cfg(feature = "std")]
pub use observer::Observer;
pub use real::Real;
pub use strategy::Strategy;
