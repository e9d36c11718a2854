#!/usr/bin/env bash
# Submits a sharded map build: an array of SHARDS tasks (at most PARALLEL at once)
# and a merge job that starts only when every task succeeded.
#
#   WORK=/shared/run1 MAP_ARGS="--robot paper-7r --lock 6=149" docs/cluster/submit-map.sh 8 4
#
# Prints the array's and the merge job's ids; the map is WORK/map.dexmap.
set -euo pipefail
SHARDS="${1:?usage: submit-map.sh SHARDS [PARALLEL]}"
PARALLEL="${2:-$SHARDS}"
: "${WORK:?set WORK to a folder that every node sees}"
export WORK MAP_ARGS="${MAP_ARGS:-}" DEXSPACE="${DEXSPACE:-dexspace}"
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$WORK"
cd "$WORK"
array=$(sbatch --parsable --array="0-$((SHARDS - 1))%$PARALLEL" "$here/map-array.sbatch")
array="${array%%;*}"
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes "$here/map-merge.sbatch")
merge="${merge%%;*}"
echo "$array $merge"
