#!/usr/bin/env bash
# Fig. 13: the 120-body default model of all.sh on 50 unseen seed-17 bodies at 1000, 6890 and
# 12500 vertices (2048: the default row of all.sh), beside the baselines at each resolution.
set -euo pipefail
B=target/release/bodymark
for n in 1000 6890 12500; do
  $B -q synth --count 50 --seed 17 --vertices $n --augment rotate --out scratch/exp/res$n
  $B -q detect scratch/exp/res$n --out scratch/exp/pred/res$n --model scratch/exp/default.bmmodel --force
  $B -q detect scratch/exp/res$n --out scratch/exp/pred/res$n-tnn --model scratch/exp/template-nn.bmm --force
  $B -q eval --truth scratch/exp/res$n --pred scratch/exp/pred/res$n --label phds-res$n \
    --pred scratch/exp/pred/res$n-tnn --label template-nn-res$n \
    --landmarks seed17 --report reports/phds/experiments/fig13-res$n --force
  python3 reports/phds/experiments/table.py reports/phds/experiments/fig13-res$n/report.json | tail -2
done
