#!/usr/bin/env bash
# The README's picture of the air scenes (ch. 4): warm_plume (air temperature) and moist_inlet
# (relative humidity) at t = 0, 1, 2 and 3 s, one row each, from headless runs of the release
# build. Needs ffmpeg. Writes assets/readme/air_scenes.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${SPHLUX:-target/release/sphlux}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
rows=()
for scene in warm_plume moist_inlet; do
    "$bin" "$scene" --headless --out "$tmp/$scene" --size 256x192 --frames 91 --frame-step 30 --frame-end 90
    ffmpeg -loglevel error -y \
        -i "$tmp/$scene/frame_00000.png" -i "$tmp/$scene/frame_00030.png" \
        -i "$tmp/$scene/frame_00060.png" -i "$tmp/$scene/frame_00090.png" \
        -filter_complex hstack=inputs=4 "$tmp/$scene.png"
    rows+=(-i "$tmp/$scene.png")
done
ffmpeg -loglevel error -y "${rows[@]}" -filter_complex vstack=inputs=2 "$tmp/air_scenes.png"
mv "$tmp/air_scenes.png" assets/readme/air_scenes.png
echo "wrote assets/readme/air_scenes.png"
