#!/usr/bin/env bash
# Submits a sweep to Slurm: a job array of N shard tasks and a merge job after them.
#
#   scripts/slurm/submit.sh SCENARIO --shards N --out DIR [--only LIST] [sweep args...]
#
# - The sweep arguments (--seeds, --set, --grid, --rho, --strategies, ...) are those of
#   `cargo xtask sweep`; they are checked first (`sweep --dry-run`, which also synthesizes K),
#   so bad input is refused here, exit 2, before anything is submitted.
# - Task I runs `xtask sweep SCENARIO --shard I/N ... --out DIR/shards/I`; the merge job
#   (--dependency=afterok on the array) writes DIR/manifest.json, DIR/runs.jsonl and
#   DIR/summary.json, byte-identical to a one-machine sweep's. Logs go to DIR/shards/logs/.
# - --only LIST (e.g. 2 or 1,3): submit only these tasks, and a merge after them: to redo the
#   shards that failed or were cancelled (they resume from what they had written).
# - XTASK: the xtask binary (default: built here with cargo build --release -p xtask; on a
#   cluster it must be on a file system the nodes share, as must DIR).
# - SBATCH_ARGS: extra sbatch options for every job (e.g. "--partition=long --time=2:00:00").
#
# Prints "array <jobid>" and "merge <jobid>". See docs/cluster.md.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)

usage() { echo "usage: $0 SCENARIO --shards N --out DIR [--only LIST] [sweep args...]" >&2; exit 2; }
[ $# -ge 1 ] || usage
scenario=$1
shift
shards="" out="" only=""
args=()
while [ $# -gt 0 ]; do
    case "$1" in
        --shards) shards=${2:-}; shift 2 || usage ;;
        --shards=*) shards=${1#*=}; shift ;;
        --out) out=${2:-}; shift 2 || usage ;;
        --out=*) out=${1#*=}; shift ;;
        --only) only=${2:-}; shift 2 || usage ;;
        --only=*) only=${1#*=}; shift ;;
        --shard|--shard=*|--threads|--threads=*) echo "error: $1: set by submit.sh (one shard per task, its CPUs as threads)" >&2; exit 2 ;;
        *) args+=("$1"); shift ;;
    esac
done
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || { echo "error: --shards: expected a positive integer, got \"$shards\"" >&2; exit 2; }
[ -n "$out" ] || { echo "error: --out: missing (the directory of the merged sweep)" >&2; exit 2; }
[ -f "$scenario" ] || { echo "error: $scenario: no such scenario file" >&2; exit 2; }
command -v sbatch >/dev/null || { echo "error: sbatch not found: is Slurm installed (scripts/slurm/local-cluster.sh start)?" >&2; exit 1; }
if [ -n "$only" ]; then
    [[ "$only" =~ ^[0-9]+(,[0-9]+)*$ ]] || { echo "error: --only: expected task numbers like 2 or 1,3, got \"$only\"" >&2; exit 2; }
    for t in ${only//,/ }; do
        [ "$t" -lt "$shards" ] || { echo "error: --only: task $t is not below --shards $shards" >&2; exit 2; }
    done
    array=$only
else
    array="0-$((shards - 1))"
fi

if [ -z "${XTASK:-}" ]; then
    (cd "$root" && cargo build --release -q -p xtask)
    XTASK=$root/target/release/xtask
fi
scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
mkdir -p "$(dirname "$out")"
out=$(cd "$(dirname "$out")" && pwd)/$(basename "$out")

# Every shard's arguments, checked before anything is submitted (writes nothing).
"$XTASK" sweep "$scenario" --shard "0/$shards" --out "$out/shards/0" --dry-run "${args[@]}" >/dev/null

mkdir -p "$out/shards/logs"
# shellcheck disable=SC2086
array_job=$(sbatch --parsable ${SBATCH_ARGS:-} --array="$array" --output="$out/shards/logs/shard-%a.out" \
    "$here/shard.sbatch" "$XTASK" "$scenario" "$out" "$shards" "${args[@]}")
array_job=${array_job%%;*}
# shellcheck disable=SC2086
merge_job=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$array_job" --kill-on-invalid-dep=yes \
    --output="$out/shards/logs/merge.out" "$here/merge.sbatch" "$XTASK" "$out" "$shards")
merge_job=${merge_job%%;*}
echo "array $array_job"
echo "merge $merge_job"
