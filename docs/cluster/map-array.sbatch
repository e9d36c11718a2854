#!/usr/bin/env bash
#SBATCH --job-name=dexspace-map
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --output=dexspace-map-%A_%a.log
# One share of a dexterity map per Slurm array task: task I of N builds the
# attitudes I, I+N, I+2N, ... of every workspace cube into parts/part-I.dexmap.
# A task that is killed or requeued resumes from its checkpoint.
#
# Submit it with submit-map.sh (array + dependent merge), or by hand:
#   jid=$(sbatch --parsable --array=0-7 map-array.sbatch)
#   sbatch --dependency=afterok:"$jid" map-merge.sbatch
#
# Settings come from the environment, which sbatch passes on:
#   WORK      a folder every node sees (parts, checkpoints, the merged map)
#   MAP_ARGS  robot and map settings, the same for every task and for an
#             unsharded build, e.g. "--robot paper-7r --lock 6=149 --voxel 1"
#   DEXSPACE  the dexspace binary (default: dexspace on PATH)
set -euo pipefail
: "${WORK:?set WORK to a folder that every node sees}"
DEXSPACE="${DEXSPACE:-dexspace}"
read -r -a map_args <<<"${MAP_ARGS:-}"
mkdir -p "$WORK/parts" "$WORK/checkpoints"
# dexspace uses every core it sees; under task/none that is the whole node.
export RAYON_NUM_THREADS="${RAYON_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}"
# --shard auto: I from SLURM_ARRAY_TASK_ID, N from SLURM_ARRAY_TASK_COUNT.
exec "$DEXSPACE" map "${map_args[@]}" --quiet --shard auto \
    --checkpoint "$WORK/checkpoints/task-$SLURM_ARRAY_TASK_ID" \
    --out "$WORK/parts/part-$SLURM_ARRAY_TASK_ID.dexmap"
