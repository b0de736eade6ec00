#!/usr/bin/env bash
# Score the variants of one table: reports/phds/experiments/eval.sh TABLE VARIANT...
# Writes reports/phds/experiments/TABLE/ (report.md, report.json, pck.png, per_landmark.csv).
set -euo pipefail
table=$1; shift
args=()
for v in "$@"; do
  [ -d "scratch/exp/pred/$v" ] && args+=(--pred "scratch/exp/pred/$v" --label "$v")
done
nice -n 10 target/release/bodymark -q eval --truth scratch/exp/test20 "${args[@]}" \
  --landmarks seed17 --report "reports/phds/experiments/$table" --force
python3 reports/phds/experiments/table.py "reports/phds/experiments/$table/report.json"
