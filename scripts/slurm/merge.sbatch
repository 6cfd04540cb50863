#!/usr/bin/env bash
# The merge job of a sweep: joins OUT/shards/0..N-1 into OUT (manifest.json, runs.jsonl,
# summary.json, as from a one-machine sweep). submit.sh submits it with
# --dependency=afterok:<array job>, so it runs once every shard has finished.
#   sbatch merge.sbatch XTASK OUT N
#SBATCH --job-name=urt-merge
#SBATCH --open-mode=append
#SBATCH --cpus-per-task=1
set -euo pipefail
xtask=$1 out=$2 shards=$3
dirs=()
for ((i = 0; i < shards; i++)); do dirs+=("$out/shards/$i"); done
exec "$xtask" merge "${dirs[@]}" --out "$out"
