#!/usr/bin/env bash
# Installs Debian's `chromium` (headless browser for the index.html render test,
# crates/sim-runner/tests/browser_report.rs). Needs root (or sudo) and apt-get.
# Does nothing when a chromium binary is already on PATH.
# Exit status: 0 when chromium is available afterwards, 1 otherwise.
set -euo pipefail

for bin in chromium chromium-browser; do
    if command -v "$bin" >/dev/null 2>&1; then
        echo "install-chromium: $bin already present: $(command -v "$bin")"
        exit 0
    fi
done

if ! command -v apt-get >/dev/null 2>&1; then
    echo "install-chromium: apt-get not found; install chromium by hand" >&2
    exit 1
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        SUDO="sudo -n"
    else
        echo "install-chromium: must run as root (or with sudo)" >&2
        exit 1
    fi
fi

export DEBIAN_FRONTEND=noninteractive
start=$(date +%s)
# Refresh the lists only when the candidate is unknown, so a warm machine stays offline.
if ! apt-cache policy chromium 2>/dev/null | grep -q 'Candidate: [0-9]'; then
    $SUDO apt-get update -q
fi
$SUDO apt-get install -y -q --no-install-recommends chromium
end=$(date +%s)

if command -v chromium >/dev/null 2>&1; then
    echo "install-chromium: installed $(chromium --version 2>/dev/null || echo chromium) in $((end - start)) s"
else
    echo "install-chromium: apt-get finished but no chromium on PATH" >&2
    exit 1
fi
