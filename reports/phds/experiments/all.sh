#!/usr/bin/env bash
# Every variant (about 40 s each on the idle 2-core machine), then the baselines' predictions
# on the same test set (template-nn trained on the same 120 bodies).
set -euo pipefail
cd "$(dirname "$0")/../../.."
R=reports/phds/experiments/run.sh
B=target/release/bodymark
$R default
for b in hks sihks wks curvature normal sdf phds position body-position; do $R no-$b without=$b; done
$R no-positions without=position,body-position
$R normals-world normals=world
for t in 0.01 0.03 0.1; do $R tau-$t tau=$t; done
$R labels-01 labels=0-1
$B -q train --method template-nn --data scratch/exp/train120 --landmarks seed17 -o scratch/exp/template-nn.bmm --force
$B -q detect scratch/data/test --out scratch/exp/pred/template-nn --model scratch/exp/template-nn.bmm --force
$B -q detect scratch/data/test --out scratch/exp/pred/random-vertex --method random-vertex --force
