#!/usr/bin/env bash
#SBATCH --job-name=dexspace-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=dexspace-merge-%j.log
# Merges the parts of map-array.sbatch into WORK/map.dexmap, the bytes an
# unsharded `dexspace map` with the same settings writes. Run it after the whole
# array succeeded (--dependency=afterok:<array job id>). It exits with code 2,
# naming the part, if a part is missing, duplicated or built with other settings.
set -euo pipefail
: "${WORK:?set WORK to the folder of map-array.sbatch}"
DEXSPACE="${DEXSPACE:-dexspace}"
exec "$DEXSPACE" merge --out "$WORK/map.dexmap" "$WORK"/parts/part-*.dexmap
