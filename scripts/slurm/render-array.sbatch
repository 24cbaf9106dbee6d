#!/usr/bin/env bash
# A Slurm job array renders one scene's frames in shards: task K of N renders the frames f with
# f mod N == K, so the array together renders every frame exactly once (bit-identical to one run).
#   sbatch --array=0-7 scripts/slurm/render-array.sbatch scenes/head-orbit.json [volcast render options]
# VOLCAST names the binary (default: volcast on PATH).
#SBATCH --job-name=volcast
#SBATCH --cpus-per-task=2
#SBATCH --output=volcast-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-N}"
exec "${VOLCAST:-volcast}" render "$@" --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}"
