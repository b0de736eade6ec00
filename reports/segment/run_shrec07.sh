#!/usr/bin/env bash
# Segment the 20 SHREC'07 meshes with the built-in model, draw them, and judge the result
# from the annotated landmarks. The meshes are only read, never copied.
#
#   SHREC07=../shared/data/shrec07 reports/segment/run_shrec07.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
BODYMARK="${BODYMARK:-target/release/bodymark}"
SHREC07="${SHREC07:?set SHREC07 to the shrec07 dataset directory}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
mkdir -p reports/segment/shrec07
for mesh in "$SHREC07"/*.ply; do
    stem="$(basename "$mesh" .ply)"
    "$BODYMARK" --quiet segment "$mesh" -o "$WORK/$stem.parts.json" --frame "$WORK/$stem.frame.json" \
        --render "reports/segment/shrec07/$stem.png" --size 600 --force 2>"$WORK/$stem.log" || {
        echo "$stem: failed"; cat "$WORK/$stem.log"; continue; }
done
python3 reports/segment/judge_shrec07.py "$SHREC07" "$WORK"
