#!/usr/bin/env bash
# Installs Debian's `chromium` (headless browser for the index.html render test,
# crates/sim-runner/tests/browser_report.rs). Needs root (or sudo) and apt-get
# (scripts/lib/apt.sh).
# Does nothing when a chromium binary is already on PATH.
# Exit status: 0 when chromium is available afterwards, 1 otherwise.
set -euo pipefail

for bin in chromium chromium-browser; do
    if command -v "$bin" >/dev/null 2>&1; then
        echo "install-chromium: $bin already present: $(command -v "$bin")"
        exit 0
    fi
done

start=$(date +%s)
. "$(dirname "$0")/../lib/apt.sh"
apt_install install-chromium chromium
end=$(date +%s)

if command -v chromium >/dev/null 2>&1; then
    echo "install-chromium: installed $(chromium --version 2>/dev/null || echo chromium) in $((end - start)) s"
else
    echo "install-chromium: apt-get finished but no chromium on PATH" >&2
    exit 1
fi
