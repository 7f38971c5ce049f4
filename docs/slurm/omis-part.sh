#!/usr/bin/env bash
# One part of an omis render as a Slurm array task: its seed is the task's
# index, its per-pixel sums go to DIR/part-SEED.omisacc (image and preview
# beside it), written to a temporary file and renamed when complete.
#   sbatch --array=0-7 docs/slurm/omis-part.sh SCENE SPP DIR [omis render flags]
#   without Slurm: SLURM_ARRAY_TASK_ID=3 docs/slurm/omis-part.sh SCENE SPP DIR
# A task that failed or was lost is rerun with the same index (sbatch
# --array=3 ...): the same seed draws the same samples, so the merged image
# is the image of an undisturbed run (up to float rounding). Every part needs the same SCENE and
# flags; `--method optimal-progressive` is not mergeable (docs/cluster.md).
# Edit the directives below to your cluster (no GPU: drop --gpus; omis runs
# on lavapipe).
#SBATCH --job-name=omis-part
#SBATCH --gpus=1
#SBATCH --requeue
#SBATCH --output=omis-part-%A_%a.log
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: $0 SCENE SPP DIR [omis render flags]" >&2
    exit 2
fi
scene=$1 spp=$2 dir=$3
shift 3
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
    echo "error: not an array task: submit with sbatch --array=0-N, or set SLURM_ARRAY_TASK_ID" >&2
    exit 2
fi
seed=$SLURM_ARRAY_TASK_ID
mkdir -p "$dir"
omis render "$scene" --spp "$spp" --seed "$seed" "$@" \
    --out "$dir/part-$seed.exr" --png "$dir/part-$seed.png" --accumulators "$dir/part-$seed.omisacc"
