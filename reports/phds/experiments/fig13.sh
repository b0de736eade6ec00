#!/usr/bin/env bash
# Fig. 13 (reduced): the 60-body default model of all.sh on 20 unseen bodies at 1000, 6890, 12500 vertices.
set -euo pipefail
B=target/release/bodymark
for n in 1000 6890 12500; do
  nice -n 10 $B -q synth --count 20 --seed 17 --vertices $n --augment rotate --out scratch/exp/res$n
  nice -n 10 $B -q detect scratch/exp/res$n --out scratch/exp/pred/res$n --model scratch/exp/default.bmmodel --force
  nice -n 10 $B -q eval --truth scratch/exp/res$n --pred scratch/exp/pred/res$n --label res$n \
    --landmarks seed17 --report reports/phds/experiments/fig13-res$n --force
  python3 reports/phds/experiments/table.py reports/phds/experiments/fig13-res$n/report.json | tail -1
done
