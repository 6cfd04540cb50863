//! `cargo xtask`: the commands users type.

fn main() {
    println!("urt-dobc xtask: not yet wired");
}
