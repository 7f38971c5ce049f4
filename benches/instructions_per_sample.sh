#!/bin/bash
# Instructions per camera sample of the sample pass on lavapipe, counted by
# callgrind (deterministic, unlike timings on a shared 2-core machine):
# single-threaded llvmpipe, 64×64, the difference between 36 and 4 spp (the
# fixed costs cancel; a first run fills Mesa's shader cache so no JIT is
# counted).
# usage: benches/instructions_per_sample.sh LABEL [cornell|ml|SCENE.gltf] [power|balance|optimal|optimal-progressive]
#   (ml = the many-light corridor instead of the Cornell box; optimal instead of power)
#   SIZE (default 64): the image is SIZE²
#   PROBE (default target/release/examples/perf_probe): the probe binary (an A/B of two builds)
#   TECHNIQUES (default: the scene's default set): as omis render --techniques, e.g. bsdf,light-uniform
#   SPP_FROM / SPP_TO (default 4 / 36): the two spp whose difference is counted
#   MAX_DEPTH / OPTIMAL_VERTICES (default 2 / 4): paths (per camera sample, all its vertices)
# needs: valgrind, cargo build --release --example perf_probe
set -euo pipefail
cd "$(dirname "$0")/.."
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/omis-xdg-$(id -u)} LP_NUM_THREADS=0
mkdir -p -m 0700 "$XDG_RUNTIME_DIR"
B=$(mktemp); cp ${PROBE:-target/release/examples/perf_probe} "$B"; chmod +x "$B"
set -- "$1" "${2:-cornell}" "${3:-power}"
run() { valgrind --tool=callgrind --smc-check=all --callgrind-out-file=/dev/null $B ${SIZE:-64} $1 $2 $3 ${TECHNIQUES:-} 2>&1 | grep "refs" | awk '{gsub(",","",$4); print $4}'; }
run 1 $2 $3 >/dev/null   # fills Mesa's shader cache
a=$(run ${SPP_FROM:-4} $2 $3); b=$(run ${SPP_TO:-36} $2 $3)
echo "$1 $2 $3: $(( (b - a) / (${SIZE:-64}*${SIZE:-64}*(${SPP_TO:-36}-${SPP_FROM:-4})) )) instructions per camera sample"
