#!/usr/bin/env bash
# Reduced-size ablations of paper 000 (issue 7 item 5): train on 60 bodies, test on 20.
# Usage (from the repository root): reports/phds/experiments/run.sh NAME [KEY=VALUE ...]
# Trains scratch/exp/NAME.bmmodel (seed17 landmarks) and detects on scratch/exp/test20.
set -euo pipefail
B=target/release/bodymark
name=$1; shift
sets=()
for kv in "$@"; do sets+=(--set "$kv"); done
start=$(date +%s)
nice -n 10 $B -q train --method phds --data scratch/exp/train60 --landmarks seed17 \
  "${sets[@]}" -o "scratch/exp/$name.bmmodel" --force
mid=$(date +%s)
nice -n 10 $B -q detect scratch/exp/test20 --out "scratch/exp/pred/$name" \
  --model "scratch/exp/$name.bmmodel" --force
end=$(date +%s)
echo "$name train $((mid-start)) s detect $((end-mid)) s ($*)"
