//! `include/dobc.h` is what cbindgen generates from the crate's sources now. With
//! `DOBC_BLESS=1` the test writes the header instead of comparing.

use std::path::Path;

#[test]
fn committed_header_is_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("cbindgen.toml");
    // The sources themselves (no `cargo metadata`, which a test should not run): cbindgen
    // follows lib.rs's `mod` declarations.
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(root.join("src/lib.rs"))
        .generate()
        .expect("cbindgen generates the header");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let path = root.join("include/dobc.h");
    if std::env::var_os("DOBC_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("write include/dobc.h");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    let fresh = String::from_utf8(fresh).expect("UTF-8 header");
    if committed != fresh {
        let (line, (old, new)) = committed
            .lines()
            .chain(std::iter::repeat("<end of file>"))
            .zip(fresh.lines().chain(std::iter::repeat("<end of file>")))
            .enumerate()
            .find(|(_, (a, b))| a != b)
            .expect("the texts differ somewhere");
        panic!(
            "include/dobc.h is not what cbindgen generates from src/ (line {}: committed {old:?}, \
             generated {new:?}); regenerate it with `DOBC_BLESS=1 cargo test -p dobc-ffi --test \
             header` and commit it",
            line + 1
        );
    }
}
