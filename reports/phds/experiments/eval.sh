#!/usr/bin/env bash
# Score the variants of one table beside the two baselines:
#   reports/phds/experiments/eval.sh TABLE VARIANT...
# Writes reports/phds/experiments/TABLE/ (report.md, report.json, pck.png, per_landmark.csv).
set -euo pipefail
table=$1; shift
args=()
for v in "$@" random-vertex template-nn; do
  [ -d "scratch/exp/pred/$v" ] && args+=(--pred "scratch/exp/pred/$v" --label "$v")
done
target/release/bodymark -q eval --truth scratch/data/test "${args[@]}" \
  --landmarks seed17 --report "reports/phds/experiments/$table" --force
python3 reports/phds/experiments/table.py "reports/phds/experiments/$table/report.json"
