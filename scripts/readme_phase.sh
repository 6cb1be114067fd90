#!/usr/bin/env bash
# The README's picture of the ch. 4 scenes: steamed_mirror (the fog forms, the logo appears),
# evaporating_drop (the drop shrinks) and mirror_condensation (drops condense and run down) at
# t = 0, 1 and 2 s, one row each, from headless runs of the release build. Needs ffmpeg.
# Writes assets/readme/phase_scenes.png. Takes about 15 minutes per scene on llvmpipe.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${SPHLUX:-target/release/sphlux}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scenes=(${SCENES:-steamed_mirror evaporating_drop mirror_condensation})
rows=()
for scene in "${scenes[@]}"; do
    "$bin" "$scene" --headless --out "$tmp/$scene" --size 320x240 --frames 61 --frame-step 30 --frame-end 60
    ffmpeg -loglevel error -y \
        -i "$tmp/$scene/frame_00000.png" -i "$tmp/$scene/frame_00030.png" \
        -i "$tmp/$scene/frame_00060.png" \
        -filter_complex hstack=inputs=3 "$tmp/$scene.png"
    rows+=(-i "$tmp/$scene.png")
done
if [ ${#scenes[@]} -eq 1 ]; then
    cp "$tmp/${scenes[0]}.png" "$tmp/phase_scenes.png"
else
    ffmpeg -loglevel error -y "${rows[@]}" -filter_complex vstack=inputs=${#scenes[@]} "$tmp/phase_scenes.png"
fi
mv "$tmp/phase_scenes.png" assets/readme/phase_scenes.png
echo "wrote assets/readme/phase_scenes.png"
