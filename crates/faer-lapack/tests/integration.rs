//! faer-lapack's integration tests as one test binary: each file of `tests/` is a module here
//! (run one with `cargo test --release -p faer-lapack --test integration <file>::`). One binary
//! links once and compiles the generic code the files share once.

mod blas3;
mod cholesky;
mod clarabel_sdp;
mod common;
mod non_finite;
mod svd;
mod syevr;
