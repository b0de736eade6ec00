#!/usr/bin/env bash
# All variants in priority order (about 95 s each on the shared 2-core machine).
cd "$(dirname "$0")/../../.."
R=reports/phds/experiments/run.sh
$R default
for b in hks sihks wks curvature normal sdf phds; do $R no-$b without=$b; done
$R normals-world normals=world
for t in 0.01 0.03 0.05 0.1; do $R tau-$t tau=$t; done
$R labels-01 labels=0-1
