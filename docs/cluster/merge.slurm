#!/bin/bash
# Combines the shards of docs/cluster/bench.slurm once every array task
# succeeded (submit with --dependency=afterok:<array job id>).
#
#SBATCH --job-name=nngtl-bench-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
#SBATCH --output=nngtl-bench-merge-%j.log
set -euo pipefail

NNGTL="${NNGTL:-nngtl}"
BENCH_OUT="${BENCH_OUT:-bench-shards}"

"$NNGTL" bench merge "$BENCH_OUT"/shard-* --out "$BENCH_OUT/merged"
