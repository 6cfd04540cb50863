//! The eight BLAS/LAPACK routines Clarabel's SDP cone calls, implemented in
//! pure Rust on [faer] and exported under their Fortran symbol names:
//! `dgemm_`, `dsyrk_`, `dsyr2k_`, `dpotrf_`, `dpotrs_`, `dsyevr_`,
//! `dgesdd_`, `dgesvd_`.
//!
//! Clarabel (features `sdp`, `blas-src`, `lapack-src`) declares these symbols
//! and leaves them to whatever library the final link provides. This crate
//! provides them without a C or Fortran toolchain, and without downloads at
//! build time.
//!
//! # Linking it on purpose
//!
//! Nothing in Clarabel refers to this crate, so Cargo would leave it out of
//! the link. A crate that uses Clarabel's SDP cone must write, once:
//!
//! ```
//! use faer_lapack as _;
//! ```
//!
//! # Conventions
//!
//! Fortran calling convention as in the `blas-sys`/`lapack-sys` bindings
//! Clarabel uses: every argument by pointer, character flags as
//! `*const c_char` with no hidden length arguments, 32-bit integers,
//! column-major storage with leading dimensions, `info` out-parameters and
//! `lwork = -1` workspace queries. Flags are case-insensitive.
//!
//! - BLAS routines return without doing anything on a bad argument (the
//!   reference BLAS would call `xerbla` and stop the program).
//! - LAPACK routines set `info = -i` for a bad `i`-th argument, as LAPACK
//!   does, also for the few flag values not implemented here (see each
//!   routine).
//! - No panic crosses the FFI boundary: should one occur (a bug), a LAPACK
//!   routine sets `info = i32::MIN`, a BLAS routine returns.
//! - Everything runs on the calling thread (`Par::Seq`), so results do not
//!   depend on a thread count.
//!
//! # Feature `system-openblas`
//!
//! For cross-checking only: with it, this crate exports none of its own
//! symbols and links the system's `libopenblas` instead (which must then be
//! installed). The default build needs nothing but the Rust toolchain.

#[cfg(not(feature = "system-openblas"))]
mod blas3;
#[cfg(not(feature = "system-openblas"))]
mod cholesky;
#[cfg(not(feature = "system-openblas"))]
mod svd;
#[cfg(not(feature = "system-openblas"))]
mod syevr;
#[cfg(not(feature = "system-openblas"))]
mod util;

#[cfg(not(feature = "system-openblas"))]
pub use blas3::{dgemm_, dsyr2k_, dsyrk_};
#[cfg(not(feature = "system-openblas"))]
pub use cholesky::{dpotrf_, dpotrs_};
#[cfg(not(feature = "system-openblas"))]
pub use svd::{dgesdd_, dgesvd_};
#[cfg(not(feature = "system-openblas"))]
pub use syevr::dsyevr_;
