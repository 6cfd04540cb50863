//! Links the system OpenBLAS only when the `system-openblas` feature is on;
//! the default build links nothing beyond the Rust toolchain.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_SYSTEM_OPENBLAS").is_some() {
        println!("cargo:rustc-link-lib=openblas");
    }
}
