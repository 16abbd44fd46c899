#!/bin/bash
# Join the shards of sweep-array.sbatch into OUT/merged (after the array, with
# `sbatch --dependency=afterok:<array job id> merge.sbatch OUT`). merge refuses
# a missing, duplicated or unfinished shard, or shards of different studies.
#SBATCH --job-name=roadwear-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=roadwear-merge-%j.out
set -euo pipefail
out=${1:?usage: sbatch merge.sbatch OUT}
"${ROADWEAR:-roadwear}" merge "$out"/shard-* --out "$out/merged" --force
