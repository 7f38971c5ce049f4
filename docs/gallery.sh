#!/bin/sh
# The images at the top of README.md, each made by the command under it
# there: docs/gallery-direct.png, gallery-paths.png, gallery-env.png.
# Usage: docs/gallery.sh [OMIS] (default target/release/omis), from anywhere.
set -e
cd "$(dirname "$0")/.."
omis=${1:-target/release/omis}
tmp=$(mktemp -d)
# Each exactly as README shows it, with --out/--png naming where it goes.
"$omis" --spp 256 --out "$tmp/a.exr" --png docs/gallery-direct.png
"$omis" --max-depth -1 --spp 256 --out "$tmp/b.exr" --png docs/gallery-paths.png
"$omis" assets/spheres.gltf --env assets/sky.exr --spp 256 --out "$tmp/c.exr" --png docs/gallery-env.png
rm -rf "$tmp"
