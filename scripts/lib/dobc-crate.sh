# Sourced by .ci/package-dobc and scripts/embedded/msrv.sh, which both check the `dobc` crate as
# other people get it, outside the workspace:
#
#   unpack_dobc_crate CARGO TARGET_DIR WORK
#
# runs `CARGO package -p dobc --no-verify` (into TARGET_DIR/package; the callers' checks are the
# verification), unpacks that version's .crate into WORK and prints the unpacked crate's
# directory on stdout (cargo's messages go to stderr); returns 1 when a step fails (each step is
# checked: `set -e` does not reach into the command substitution the callers run it in). Run
# from the workspace root.
unpack_dobc_crate() {
    local cargo=$1 target=$2 work=$3 version crate
    echo "== $cargo package -p dobc --no-verify" >&2
    CARGO_TARGET_DIR="$target" "$cargo" package --locked -p dobc --allow-dirty --no-verify >&2 || return 1
    version=$("$cargo" metadata --format-version 1 --no-deps --locked |
        python3 -c "import json,sys; print(next(p['version'] for p in json.load(sys.stdin)['packages'] if p['name'] == 'dobc'))") || return 1
    crate="$target/package/dobc-$version.crate"
    # -m: the extracted files get the current time. With the archive's times, cargo's mtime
    # fingerprints could take an older build of the unpacked crate in the target dir for fresh
    # and check or test stale code.
    tar -xzmf "$crate" -C "$work" || return 1
    echo "== unpacked $(basename "$crate") to $work/dobc-$version (outside the workspace)" >&2
    echo "$work/dobc-$version"
}
