#!/bin/bash
# One shard of a sweep per Slurm array task; each writes OUT/shard-<task id>.
#
#   jid=$(sbatch --parsable --array=0-3 sweep-array.sbatch STUDY.toml OUT)
#   sbatch --dependency=afterok:$jid merge.sbatch OUT
#
# --array=0-(N-1) cuts the study into N shards (roadwear reads
# SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT: `--shard auto`). Every run's
# road seed depends only on the run, so the merged result is the unsharded one
# byte for byte, whatever N. Set ROADWEAR to the binary if it is not on PATH;
# the study file, its vehicle and road files and OUT must be on a file system
# every node sees.
#SBATCH --job-name=roadwear-sweep
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=roadwear-sweep-%A_%a.out
set -euo pipefail
study=${1:?usage: sbatch --array=0-3 sweep-array.sbatch STUDY.toml OUT}
out=${2:?usage: sbatch --array=0-3 sweep-array.sbatch STUDY.toml OUT}
"${ROADWEAR:-roadwear}" sweep "$study" --shard auto --out "$out/shard-$SLURM_ARRAY_TASK_ID" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --force
