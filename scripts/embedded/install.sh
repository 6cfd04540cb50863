#!/usr/bin/env bash
# Installs what `cargo xtask embedded` and `scripts/embedded/msrv.sh` need, on Debian 12 as root:
#
#   1. the Rust targets thumbv7em-none-eabihf, riscv32imac-unknown-none-elf and
#      wasm32-unknown-unknown: rustup's prebuilt standard libraries when `rustup target add`
#      answers, otherwise Debian's own Rust for the browsers (rustc-web, cargo-web 1.96 from
#      bookworm-security) with its library source (rust-web-src), which builds `core` for any
#      target with -Zbuild-std (no toolchain download: Debian's archive only);
#   2. QEMU for Arm and RISC-V (qemu-system-arm, qemu-system-riscv32) from bookworm-backports,
#      the same version as the image's qemu-utils (bookworm's own QEMU 7.2 would REMOVE
#      qemu-utils 10: qemu-utils 10 breaks qemu-system-common << 8). The system's apt sources
#      are left as they are: backports is read through a private apt configuration;
#   3. Rust 1.85 (dobc's rust-version): bookworm's rustc-web/cargo-web 1.85.0+dfsg3-1~deb12u3
#      and their library source, unpacked with `dpkg-deb -x` under $MSRV_DIR (default
#      /opt/urt-dobc/rust-1.85), not installed (the 1.96 packages have the same names).
#
# Idempotent: each part is skipped when what it installs is there (it says so). Node.js (for
# the wasm module) is expected on the machine and only checked.
#
# Environment: EMBEDDED_ROUTE=auto|rustup|debian (auto: rustup, else Debian; debian: install
# Debian's Rust even when rustup could add the targets); MSRV=0 skips part 3; WORK (default
# /var/cache/urt-dobc-embedded): where the private apt lists and downloads go.
set -euo pipefail

TARGETS=(thumbv7em-none-eabihf riscv32imac-unknown-none-elf wasm32-unknown-unknown)
ROUTE="${EMBEDDED_ROUTE:-auto}"
MSRV_VERSION=1.85.0+dfsg3-1~deb12u3
MSRV_DIR="${MSRV_DIR:-/opt/urt-dobc/rust-1.85}"
WORK="${WORK:-/var/cache/urt-dobc-embedded}"
export DEBIAN_FRONTEND=noninteractive

say() { echo "install.sh: $*"; }
die() {
    echo "install.sh: error: $*" >&2
    exit 1
}

[ "$(id -u)" = 0 ] || die "run as root (apt-get install)"
[ -r /etc/debian_version ] || die "this script is for Debian 12 (bookworm)"
case "$(cut -d. -f1 /etc/debian_version)" in
    12 | bookworm*) ;;
    *) say "warning: Debian $(cat /etc/debian_version), not 12: the package versions may differ" ;;
esac
case "$ROUTE" in auto | rustup | debian) ;; *) die "EMBEDDED_ROUTE=$ROUTE: expected auto, rustup or debian" ;; esac

APT_UPDATED=0
apt_update() {
    if [ "$APT_UPDATED" = 0 ]; then
        apt-get update -q >/dev/null
        APT_UPDATED=1
    fi
}
installed() { # installed PKG [VERSION]: true when dpkg has PKG (at VERSION) installed
    local v
    v=$(dpkg-query -W -f='${Status} ${Version}' "$1" 2>/dev/null) || return 1
    case "$v" in "install ok installed "*) ;; *) return 1 ;; esac
    [ -z "${2:-}" ] || [ "${v##* }" = "$2" ]
}

# ------------------------------------------------------------------ 1. the Rust targets
rustup_targets_present() {
    command -v rustup >/dev/null || return 1
    local have t
    have=$(rustup target list --installed 2>/dev/null) || return 1
    for t in "${TARGETS[@]}"; do
        grep -qx "$t" <<<"$have" || return 1
    done
}
debian_rust_present() {
    installed rustc-web && installed cargo-web && installed rust-web-src && installed lld-22 \
        && [ -x /usr/bin/rust-lld ] \
        && [ "$(dpkg-query -W -f='${Version}' rustc-web)" = "$(dpkg-query -W -f='${Version}' rust-web-src)" ]
}
install_debian_rust() {
    if debian_rust_present; then
        say "Debian's Rust already installed: $(/usr/bin/rustc -V) with rust-web-src $(dpkg-query -W -f='${Version}' rust-web-src) (nothing done)"
        return
    fi
    apt_update
    # rust-web-llvm's /usr/bin/rust-lld links to lld-22, which it does not depend on.
    apt-get install -y -q --no-install-recommends rustc-web cargo-web rust-web-src rust-web-llvm lld-22 >/dev/null
    debian_rust_present || die "rustc-web and rust-web-src differ in version or rust-lld is missing: -Zbuild-std would fail"
    say "installed Debian's Rust: $(/usr/bin/rustc -V), core built from /usr/lib/rustlib/src/rust/library with -Zbuild-std"
}

if [ "$ROUTE" != debian ] && rustup_targets_present; then
    say "rustup targets already installed for $(rustc -V): ${TARGETS[*]} (nothing done)"
elif [ "$ROUTE" != debian ] && command -v rustup >/dev/null \
    && timeout 180 rustup target add "${TARGETS[@]}" >/dev/null 2>&1; then
    say "added rustup's prebuilt targets to $(rustc -V): ${TARGETS[*]}"
elif [ "$ROUTE" = rustup ]; then
    die "rustup could not add ${TARGETS[*]} (EMBEDDED_ROUTE=rustup)"
else
    [ "$ROUTE" = debian ] || say "rustup could not add the targets: Debian's Rust instead"
    install_debian_rust
fi

# ------------------------------------------------------------------ 2. QEMU from backports
qemu_ok() {
    command -v qemu-system-arm >/dev/null && command -v qemu-system-riscv32 >/dev/null \
        && qemu-system-arm -machine help | grep -q mps2-an386 \
        && qemu-system-arm -machine help | grep -q mps2-an500
}
if qemu_ok; then
    say "QEMU already installed: $(qemu-system-arm --version | head -n1), qemu-system-riscv32 (nothing done)"
else
    BPO="$WORK/apt-bpo"
    mkdir -p "$BPO/lists/partial" "$BPO/archives/partial" "$BPO/deb"
    # apt's download user (_apt) must read and write there.
    chmod 755 "$WORK" "$BPO"
    chown _apt "$BPO/deb" "$BPO/lists/partial" "$BPO/archives/partial" 2>/dev/null || chmod 777 "$BPO/deb"
    mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
    [ -n "$mirror" ] || mirror=$(awk '$1 == "deb" && $3 == "bookworm" {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
    [ -n "$mirror" ] || die "no Debian mirror found in /etc/apt/sources.list.d/debian.sources or /etc/apt/sources.list"
    echo "deb $mirror bookworm-backports main" >"$BPO/sources.list"
    APT_BPO=(-o Dir::Etc::sourcelist="$BPO/sources.list" -o Dir::Etc::sourceparts=-
        -o Dir::State::lists="$BPO/lists" -o Dir::Cache::archives="$BPO/archives")
    apt-get "${APT_BPO[@]}" update -q >/dev/null
    rm -f "$BPO"/deb/*.deb
    # From QEMU 9 on, riscv32/64 are their own package (qemu-system-misc from backports does
    # not install on bookworm); it needs opensbi >= 1.5, also from backports.
    (cd "$BPO/deb" && apt-get "${APT_BPO[@]}" download -q \
        qemu-system-arm qemu-system-riscv qemu-system-common qemu-system-data opensbi >/dev/null)
    # Their dependencies come from bookworm. A plain install would remove nothing here, but
    # check first: the point is to keep the image's packages.
    apt_update
    sim=$(apt-get install -s -y --no-install-recommends "$BPO"/deb/*.deb)
    if grep -q '^Remv ' <<<"$sim"; then
        grep '^Remv ' <<<"$sim" >&2
        die "installing QEMU from backports would remove the packages above: not done"
    fi
    apt-get install -y -q --no-install-recommends "$BPO"/deb/*.deb >/dev/null
    apt-mark auto qemu-system-common qemu-system-data opensbi >/dev/null
    qemu_ok || die "QEMU installed but qemu-system-arm lacks mps2-an386/mps2-an500 or qemu-system-riscv32 is missing"
    say "installed QEMU from bookworm-backports: $(qemu-system-arm --version | head -n1), qemu-system-riscv32"
fi
command -v llvm-size >/dev/null || {
    apt_update
    apt-get install -y -q --no-install-recommends llvm >/dev/null
    say "installed llvm (llvm-size, for the images' sizes)"
}

# ------------------------------------------------------------------ 3. Rust 1.85, unpacked
msrv_ok() {
    [ -x "$MSRV_DIR/bin/rustc" ] && [ -x "$MSRV_DIR/bin/cargo" ] \
        && "$MSRV_DIR/bin/rustc" -V 2>/dev/null | grep -q '^rustc 1\.85\.' \
        && "$MSRV_DIR/bin/cargo" -V 2>/dev/null | grep -q '^cargo 1\.85\.'
}
if [ "${MSRV:-1}" = 0 ]; then
    say "MSRV=0: Rust 1.85 not unpacked"
elif msrv_ok; then
    say "Rust 1.85 already unpacked in $MSRV_DIR: $("$MSRV_DIR/bin/rustc" -V) (nothing done)"
else
    apt_update
    DL="$WORK/msrv-deb"
    rm -rf "$DL" "$MSRV_DIR.tmp"
    mkdir -p "$DL" "$MSRV_DIR.tmp"
    chown _apt "$DL" 2>/dev/null || chmod 777 "$DL"
    # The compiler, its standard library, cargo, the library source (for -Zbuild-std), and the
    # shared libraries they load that the image does not have.
    (cd "$DL" && apt-get download -q "rustc-web=$MSRV_VERSION" "libstd-rust-web-dev=$MSRV_VERSION" \
        "libstd-rust-web-1.85=$MSRV_VERSION" "cargo-web=$MSRV_VERSION" "rust-web-src=$MSRV_VERSION" \
        libllvm19 libpcre3 libhttp-parser2.9 >/dev/null)
    for deb in "$DL"/*.deb; do
        dpkg-deb -x "$deb" "$MSRV_DIR.tmp/root"
    done
    R="$MSRV_DIR.tmp/root"
    mkdir -p "$MSRV_DIR.tmp/bin"
    # Wrappers: the unpacked programs with the unpacked libraries on the library path.
    for tool in rustc cargo rustdoc; do
        real="$R/usr/bin/$tool"
        [ -x "$real" ] || real=$(ls "$R"/usr/lib/rust-web/bin/"$tool" 2>/dev/null || true)
        [ -x "$real" ] || die "$tool not found in the unpacked 1.85 packages"
        cat >"$MSRV_DIR.tmp/bin/$tool" <<WRAP
#!/bin/sh
# Rust 1.85 from Debian's rustc-web/cargo-web $MSRV_VERSION, unpacked by scripts/embedded/install.sh.
LD_LIBRARY_PATH="$MSRV_DIR/root/usr/lib/x86_64-linux-gnu:$MSRV_DIR/root/lib/x86_64-linux-gnu\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}" exec "${real/$MSRV_DIR.tmp/$MSRV_DIR}" "\$@"
WRAP
        chmod +x "$MSRV_DIR.tmp/bin/$tool"
    done
    rm -rf "$MSRV_DIR"
    mv "$MSRV_DIR.tmp" "$MSRV_DIR"
    rm -rf "$DL"
    msrv_ok || die "Rust 1.85 unpacked in $MSRV_DIR but does not run: $("$MSRV_DIR/bin/rustc" -V 2>&1 | head -n3)"
    say "unpacked Rust 1.85 in $MSRV_DIR: $("$MSRV_DIR/bin/rustc" -V), $("$MSRV_DIR/bin/cargo" -V)"
fi

# ------------------------------------------------------------------ node
if command -v node >/dev/null; then
    say "node $(node --version) present (runs the wasm module)"
else
    die "node not found: install Node.js (Debian: apt-get install nodejs) for the wasm32 target"
fi
