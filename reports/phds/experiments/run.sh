#!/usr/bin/env bash
# Ablations of paper 000 (issue 7 item 5): train on the first 120 bodies of the train set,
# test on the 50-body seed-17 test set.
# Usage (from the repository root): reports/phds/experiments/run.sh NAME [KEY=VALUE ...]
# Trains scratch/exp/NAME.bmmodel (seed17 landmarks) and detects on scratch/data/test.
set -euo pipefail
B=target/release/bodymark
name=$1; shift
sets=()
for kv in "$@"; do sets+=(--set "$kv"); done
start=$(date +%s)
$B -q train --method phds --data scratch/exp/train120 --landmarks seed17 \
  "${sets[@]}" -o "scratch/exp/$name.bmmodel" --force
mid=$(date +%s)
$B -q detect scratch/data/test --out "scratch/exp/pred/$name" \
  --model "scratch/exp/$name.bmmodel" --force
end=$(date +%s)
echo "$name train $((mid-start)) s detect $((end-mid)) s ($*)"
