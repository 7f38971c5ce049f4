#!/usr/bin/env bash
# Merges the PARTS parts omis-part.sh wrote to DIR into OUT.exr (OUT.png and
# DIR/all.omisacc beside it), once every part has finished:
#   sbatch --dependency=afterok:JOB docs/slurm/omis-merge.sh DIR PARTS OUT.exr
#   without Slurm: docs/slurm/omis-merge.sh DIR PARTS OUT.exr
# A missing part (a task lost for good) is an error naming the indices to
# rerun; `omis merge` itself refuses parts of another scene or settings, a
# repeated seed and corrupted or truncated files.
#SBATCH --job-name=omis-merge
#SBATCH --output=omis-merge-%j.log
set -euo pipefail
if [ $# -ne 3 ]; then
    echo "usage: $0 DIR PARTS OUT.exr" >&2
    exit 2
fi
dir=$1 parts=$2 out=$3
files=() missing=()
for ((i = 0; i < parts; i++)); do
    if [ -f "$dir/part-$i.omisacc" ]; then files+=("$dir/part-$i.omisacc"); else missing+=("$i"); fi
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "error: part(s) ${missing[*]} of $parts missing in $dir: rerun them (sbatch --array=$(IFS=,; echo "${missing[*]}") docs/slurm/omis-part.sh ...)" >&2
    exit 1
fi
omis merge "${files[@]}" --out "$out" --png "${out%.*}.png" --accumulators "$dir/all.omisacc"
