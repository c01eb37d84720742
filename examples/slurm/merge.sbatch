#!/bin/bash
# Joins the shard outputs of run_matrix.sbatch once they are all done and
# writes the table (and an HTML report). submit.sh queues it after the array.
#SBATCH --job-name=mic-merge
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=00:30:00
#SBATCH --output=logs/%x-%j.out
set -euo pipefail

OUT=${1:?usage: sbatch merge.sbatch OUT}
MIC=${MIC:-mic}
"$MIC" merge --out "$OUT/merged" "$OUT"/shard-*-of-*
"$MIC" report "$OUT/merged"
cat "$OUT/merged/table.md"
