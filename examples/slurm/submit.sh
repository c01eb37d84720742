#!/bin/bash
# Runs an experiment matrix on a SLURM cluster as N shards, then merges them.
#   examples/slurm/submit.sh configs/paper_table2_offline.yaml 8 [OUT]
# Results: OUT/merged/table.md, OUT/merged/report/index.html (OUT: results/<name>).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
EXPERIMENT=${1:?usage: submit.sh EXPERIMENT.yaml SHARDS [OUT]}
SHARDS=${2:?usage: submit.sh EXPERIMENT.yaml SHARDS [OUT]}
OUT=${3:-results/$(basename "$EXPERIMENT" .yaml)}
mkdir -p logs
# Validate before queueing anything: a config error costs no cluster time.
"${MIC:-mic}" run "$EXPERIMENT" --dry-run
array=$(sbatch --parsable --array="1-$SHARDS" "$here/run_matrix.sbatch" "$EXPERIMENT" "$OUT")
sbatch --dependency="afterok:${array%%;*}" "$here/merge.sbatch" "$OUT"
echo "queued shards as job $array; the merge runs when all $SHARDS are done"
