#!/usr/bin/env bash
# Counts the closed-loop code (issue "one closed-loop kernel", docs/performance.md#closed-loop-code):
# the runner and every fixed-size, AVX and lane form of the plant, observer, metrics,
# disturbance and drive, in train-model, dobc and sim-runner.
#
# A code line is a line that is not blank, not a comment (`//`, `///`, `//!`) and not inside an
# inline test module (`#[cfg(test)]` followed by `mod NAME {`). The files are those counted when
# the figure was first taken, at their paths now (sim-runner's layer folders moved them, not
# their code); a file or directory that no longer exists is skipped with a note, and new
# closed-loop modules must be added below to keep the figure honest.
#
# Usage: scripts/count-closed-loop-lines.sh [-v]   (-v: one line per file)
set -euo pipefail
cd "$(dirname "$0")/.."

# Directories: every .rs file below them. Files: as named.
paths=(
    # sim-runner: the runner (set-up, continuous, fixed, AVX, batched, sampled, dopri5 loops)
    crates/sim-runner/src/runner
    # sim-runner: the generic building blocks (products, control law, truth; any lane count)
    # and the slice loop's K X
    crates/sim-runner/src/kernel
    # sim-runner: metrics (scalar, per-unit, lanes, deployment; not the traces beside them),
    # disturbance and drive forms
    crates/sim-runner/src/metrics/mod.rs
    crates/sim-runner/src/metrics/lanes.rs
    crates/sim-runner/src/metrics/deployment.rs
    crates/sim-runner/src/metrics/deployment
    crates/sim-runner/src/blocks/disturbance.rs
    crates/sim-runner/src/blocks/disturbance
    crates/sim-runner/src/blocks/actuators.rs
    crates/sim-runner/src/blocks/actuators
    # train-model: the plant acceleration (slice, fixed, AVX, lanes)
    crates/train-model/src/model.rs
    crates/train-model/src/model
    # dobc: the observer (sparse, fixed, AVX, lanes) and its discrete step (slice, fixed)
    crates/dobc/src/observer.rs
    crates/dobc/src/sparse.rs
    crates/dobc/src/fixed.rs
    crates/dobc/src/fixed
    crates/dobc/src/discrete.rs
    crates/dobc/src/fixed_discrete.rs
    # dobc: the lane type of the observer and the plant (arrays, AVX registers)
    crates/dobc/src/lane.rs
    # dobc: each strategy's per-channel terms, for every form of the observer
    crates/dobc/src/terms.rs
)

verbose=0
[ "${1:-}" = "-v" ] && verbose=1

files=()
for p in "${paths[@]}"; do
    if [ -d "$p" ]; then
        while IFS= read -r f; do files+=("$f"); done < <(find "$p" -name '*.rs' | sort)
    elif [ -f "$p" ]; then
        files+=("$p")
    else
        echo "note: $p does not exist (skipped)" >&2
    fi
done

count() {
    awk '
        /^[[:space:]]*$/ { next }
        skip { depth += gsub(/\{/, "{"); depth -= gsub(/\}/, "}"); if (depth <= 0) skip = 0; next }
        /^[[:space:]]*#\[cfg\(test\)\][[:space:]]*$/ { pending = 1; next }
        pending && /^[[:space:]]*(pub[^ ]* )?mod [A-Za-z_0-9]+[[:space:]]*\{/ {
            pending = 0; skip = 1; depth = gsub(/\{/, "{") - gsub(/\}/, "}"); if (depth <= 0) skip = 0; next
        }
        { if (pending) { pending = 0; if ($0 !~ /^[[:space:]]*\/\//) n++ } }
        /^[[:space:]]*\/\// { next }
        { n++ }
        END { print n + 0 }
    ' "$1"
}

total=0
raw=0
counted=0
for f in "${files[@]}"; do
    c=$(count "$f")
    r=$(wc -l < "$f")
    total=$((total + c))
    raw=$((raw + r))
    counted=$((counted + 1))
    [ "$verbose" = 1 ] && printf '%6d %6d  %s\n' "$c" "$r" "$f"
done
[ "$verbose" = 1 ] && printf '%6s %6s\n' code all
echo "closed-loop code lines: $total (all lines of those files: $raw, files: $counted)"
