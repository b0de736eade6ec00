#!/usr/bin/env bash
# The clothed synthetic sets of reports/clothes/: 20 standing bodies (seed 23, A-pose and
# relaxed, 12,000 vertices, randomly rotated) in each outfit, the same bodies every time;
# detected with the built-in model and scored. Then the summary table.
#
#   scripts/clothes-report.sh [WORK_DIR]        # about 9 min on 2 cores
#
# BODYMARK (default target/release/bodymark) and BODYMARK_ASSETS as for every command.
set -euo pipefail
cd "$(dirname "$0")/.."
B="${BODYMARK:-target/release/bodymark}"
W="${1:-scratch/clothes}"
mkdir -p "$W"
for o in none bare tight tshirt+trousers hoodie+trousers tshirt+skirt dress; do
  if [ "$o" = none ]; then aug=rotate; else aug="clothes=$o,rotate"; fi
  "$B" synth --count 20 --seed 23 --vertices 12000 --poses a_pose,relaxed --augment "$aug" --out "$W/set_$o" --force -q
  "$B" detect "$W/set_$o" --out "$W/pred_$o" --force -q || true   # a refused body is listed, the rest go on
  "$B" eval --truth "$W/set_$o" --pred "$W/pred_$o" --report "$W/rep_$o" --force -q
done
python3 scripts/clothes-summary.py "$W"
