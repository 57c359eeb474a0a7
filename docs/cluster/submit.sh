#!/bin/bash
# Submits the shard array and the merge that waits for it.
#   SHARDS=8 docs/cluster/submit.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
shards="${SHARDS:-8}"
jid=$(sbatch --parsable --array="1-$shards" "$here/bench.slurm")
sbatch --dependency="afterok:$jid" "$here/merge.slurm"
echo "submitted shards as job $jid; the merge runs after all of them succeed"
