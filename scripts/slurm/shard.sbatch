#!/usr/bin/env bash
# One task of a sweep's job array: shard $SLURM_ARRAY_TASK_ID of N, in OUT/shards/<I>.
# Submitted by submit.sh as
#   sbatch --array=0-(N-1) shard.sbatch XTASK SCENARIO OUT N [sweep args...]
# Resumable: when Slurm requeues the task (node failure, preemption, `scontrol requeue`) or the
# task is submitted again, the sweep reads what OUT/shards/<I>/runs.jsonl holds, cuts a torn last
# line, and does only the missing runs.
#SBATCH --job-name=urt-sweep
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --cpus-per-task=1
set -euo pipefail
xtask=$1 scenario=$2 out=$3 shards=$4
shift 4
i=${SLURM_ARRAY_TASK_ID:?"not a job array task"}
echo "task $i/$shards on $(hostname -s), restart count ${SLURM_RESTART_COUNT:-0}"
exec "$xtask" sweep "$scenario" --shard "$i/$shards" --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$out/shards/$i" "$@"
