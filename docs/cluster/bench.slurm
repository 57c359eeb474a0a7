#!/bin/bash
# One shard of an nngtl benchmark per Slurm array task.
#
#   jid=$(sbatch --parsable --array=1-8 docs/cluster/bench.slurm)
#   sbatch --dependency=afterok:$jid docs/cluster/merge.slurm
#
# (docs/cluster/submit.sh does both.) Settings come from the environment, so
# the same script runs outside Slurm: set SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT yourself (the test `cluster_slurm_shard_loop` does).
#
#SBATCH --job-name=nngtl-bench
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=01:00:00
#SBATCH --output=nngtl-bench-%A_%a.log
set -euo pipefail

NNGTL="${NNGTL:-nngtl}"                   # the binary (cargo build --release)
BENCH_OUT="${BENCH_OUT:-bench-shards}"    # shared folder: one sub-folder per shard
BENCH_ARGS="${BENCH_ARGS:---instances 240 --seed 4242 --strategies uniform,biased,nn --models models}"

: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N}"
: "${SLURM_ARRAY_TASK_COUNT:?not an array task: submit with sbatch --array=1-N}"
I="$SLURM_ARRAY_TASK_ID"
N="$SLURM_ARRAY_TASK_COUNT"

mkdir -p "$BENCH_OUT"
# shellcheck disable=SC2086  # BENCH_ARGS is a list of arguments
"$NNGTL" bench $BENCH_ARGS \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --shard "$I/$N" \
    --out "$BENCH_OUT/shard-$I"
