# Sourced by .ci/run: the record of the real parts (Slurm, a browser, the C compiler, ...) that
# CI installs and starts and that tests use, and the summary .ci/run prints at its end, one line
# per part: used, or why not (docs/ci.md#real-parts).
#
# The record is a file of "PART<TAB>TEXT" lines, $URT_REAL_PARTS (exported, so tests see it):
# - a CI step appends what it did and how long it took: `real_part_step PART WHAT CMD ARGS...`
#   runs CMD, timed, and appends "WHAT in N s" or "WHAT FAILED (exit C) after N s";
# - a test that uses a real part appends "used: HOW" (a test that finds the part missing
#   appends "NOT used: WHY", and fails under CI=true).
# A part is `used` in the summary when some test appended a "used" line for it.
#
# To add a part: `real_part_declare PART` in .ci/run, its install/start steps under
# real_part_step, and the "used:" line from the test that uses it.

export URT_REAL_PARTS=${URT_REAL_PARTS:-$PWD/target/ci/real-parts.tsv}
mkdir -p "$(dirname "$URT_REAL_PARTS")"
: >"$URT_REAL_PARTS"
REAL_PARTS=()

real_part_declare() { REAL_PARTS+=("$1"); }

real_part_note() { printf '%s\t%s\n' "$1" "$2" >>"$URT_REAL_PARTS"; }

real_part_step() {
    local part=$1 what=$2 t0=$SECONDS rc=0
    shift 2
    "$@" || rc=$?
    if [ "$rc" = 0 ]; then
        real_part_note "$part" "$what in $((SECONDS - t0)) s"
    else
        real_part_note "$part" "$what FAILED (exit $rc) after $((SECONDS - t0)) s"
    fi
    return "$rc"
}

real_parts_summary() {
    local part notes verdict
    echo "== real parts (one line each: used, or why not)"
    for part in "${REAL_PARTS[@]}"; do
        notes=$(awk -F'\t' -v p="$part" '$1 == p { printf "%s%s", sep, $2; sep = "; " }' "$URT_REAL_PARTS")
        if awk -F'\t' -v p="$part" '$1 == p && $2 ~ /^used/ { found = 1 } END { exit !found }' "$URT_REAL_PARTS"; then
            verdict=used
        else
            verdict="NOT used"
        fi
        echo "real part $part: $verdict (${notes:-no step or test reported on it})"
    done
}
