//! Puts the memory map of the target's architecture where the runtime's link.x finds it
//! (the link search path of a dependency reaches the final link).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let mem = match env::var("CARGO_CFG_TARGET_ARCH")
        .unwrap_or_default()
        .as_str()
    {
        "riscv32" => "memory-riscv.x",
        _ => "memory-arm.x",
    };
    let src = dir.join("..").join(mem);
    fs::copy(&src, out.join("memory.x")).expect("copy the memory map");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed={}", src.display());
}
