#!/usr/bin/env bash
# Builds the crates that declare rust-version 1.85 with Rust 1.85 itself: Debian's rustc-web
# and cargo-web 1.85.0+dfsg3-1~deb12u3, unpacked by scripts/embedded/install.sh under
# $MSRV_DIR (default /opt/urt-dobc/rust-1.85).
#
#   - dobc without std, for the host and for thumbv7em-none-eabihf (core from the 1.85 library
#     source, -Zbuild-std=core with RUSTC_BOOTSTRAP=1: the unpacked Rust has only the host's
#     standard library);
#   - train-model and dobc-ffi for the host (`cargo check`: every error a newer language or
#     library feature would give shows there; code generation adds nothing to that check);
#   - dobc with std (faer) as other people get it: `cargo package -p dobc`, the .crate unpacked
#     outside the workspace, its library checked on its own (dobc's features alone; the
#     workspace unifies more into them) with Cargo.lock's versions. With the same compiler,
#     versions, features and profile, faer and the rest are the units train-model's check
#     made: this check costs dobc alone (docs/ci.md#times).
#
# lmi-synth and faer-lapack declare 1.88 (as sim-runner) and are not checked here: with
# Rust 1.85 they cost a second faer stack (Clarabel's), about 300 of this script's 700 CPU-s
# on a cold machine (docs/ci.md#times).
#
# The crates are read from the workspace; their dependencies at the versions of Cargo.lock
# (--locked). Builds go to target/msrv. Exit 2 when Rust 1.85 is not unpacked.
set -euo pipefail
cd "$(dirname "$0")/../.."

MSRV_DIR="${MSRV_DIR:-/opt/urt-dobc/rust-1.85}"
if ! [ -x "$MSRV_DIR/bin/cargo" ] || ! "$MSRV_DIR/bin/rustc" -V 2>/dev/null | grep -q '^rustc 1\.85\.'; then
    echo "msrv.sh: error: Rust 1.85 not found in $MSRV_DIR; run scripts/embedded/install.sh as root (Debian 12)" >&2
    exit 2
fi
export RUSTC="$MSRV_DIR/bin/rustc" RUSTDOC="$MSRV_DIR/bin/rustdoc"
CARGO="$MSRV_DIR/bin/cargo"
export CARGO_TARGET_DIR="$PWD/target/msrv"
unset RUSTFLAGS CARGO_ENCODED_RUSTFLAGS RUSTUP_TOOLCHAIN
echo "msrv.sh: $("$RUSTC" -V), $("$CARGO" -V)"

# The rust-version each crate declares: this script checks the 1.85 ones.
for krate in dobc dobc-ffi train-model; do
    v=$("$CARGO" metadata --format-version 1 --no-deps --locked 2>/dev/null \
        | python3 -c "import json,sys; print(next(p.get('rust_version') or '' for p in json.load(sys.stdin)['packages'] if p['name'] == '$krate'))")
    echo "msrv.sh: $krate declares rust-version ${v:-(none)}"
done

# Each step's wall and CPU (user + system of the step's processes) time (docs/ci.md#times).
step() {
    local TIMEFORMAT="   %0R s wall, %1U s user + %1S s system CPU"
    echo "== $*"
    time "$@"
}
# These two are what docs/embedding.md promises ("dobc builds with Rust 1.85, for the host and
# for thumbv7em"): keep them `cargo build`, not `cargo check`. A check stops before code
# generation; the build also compiles core for thumbv7em from the 1.85 source and dobc's
# non-generic code for it, into the rlib a firmware links.
step "$CARGO" build --locked -p dobc --no-default-features
RUSTC_BOOTSTRAP=1 step "$CARGO" build --locked -p dobc --no-default-features \
    --target thumbv7em-none-eabihf -Zbuild-std=core
step "$CARGO" check --locked -p train-model -p dobc-ffi

. scripts/lib/dobc-crate.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
dir=$(unpack_dobc_crate "$CARGO" "$CARGO_TARGET_DIR" "$work")
cp Cargo.lock "$dir/Cargo.lock"
# The workspace's profile setting for build scripts (Cargo.toml, [profile.dev.build-override]):
# without it the build scripts, and so every unit above them, would be other units.
step "$CARGO" check --lib --manifest-path "$dir/Cargo.toml" \
    --config 'profile.dev.build-override.debug=false'
echo "msrv.sh: dobc (no_std: host and thumbv7em; std: host, as packaged), train-model and dobc-ffi build with $("$RUSTC" -V)"
