#!/usr/bin/env bash
# Trains the default segmentation model that `Segmenter::default_model()` embeds
# (crates/segment/models/segment-default.bmseg), from synthetic bodies only.
#
#   scripts/fetch-assets.sh                         # once: the CC0 body assets
#   cargo build --release -p bodymark
#   crates/segment/models/train-default.sh          # about 25 min on 2 cores (AMD EPYC)
#
# `bodymark synth --vertices K` makes one resolution per directory, so the script makes ten
# directories of COUNT bodies each (default 384; five resolutions from 1.2k to 15k vertices,
# each with and without scanner holes; all pose families; random rotations; every directory
# its own seed, so its own subjects), then 256 clothed bodies (seeds 111-112), and trains on all of
# them with one
# `bodymark train --method segment` command. (COUNT=24, the first default model's 240 bodies,
# trains in 40 s; reports/segment/README.md measures 24 to 384.)
# Seeds 101-112 are training seeds; the evaluation in reports/segment uses other seeds.
set -euo pipefail
cd "$(dirname "$0")/../../.."
BODYMARK="${BODYMARK:-target/release/bodymark}"
OUT="${1:-crates/segment/models/segment-default.bmseg}"
COUNT="${COUNT:-384}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
seed=101
data=()
for k in 1200 2500 5000 9000 15000; do
    "$BODYMARK" --quiet synth --count "$COUNT" --seed "$seed" --vertices "$k" --augment rotate --out "$WORK/v$k"
    "$BODYMARK" --quiet synth --count "$COUNT" --seed $((seed + 1)) --vertices "$k" --augment rotate,holes --out "$WORK/v$k-holes"
    data+=(--data "$WORK/v$k" --data "$WORK/v$k-holes")
    seed=$((seed + 2))
done
# Clothed bodies (issue 22; reports/clothes): standing poses, each bare or in one of five outfits
# (clothes=random), so that the classifier learns the legs below a dress and the limbs under
# loose garments. Slower to make (each is rebuilt from points): about 4 s a body.
"$BODYMARK" --quiet synth --count 160 --seed 111 --vertices 2500 --poses standing --augment clothes=random,rotate --out "$WORK/c2500"
"$BODYMARK" --quiet synth --count 96 --seed 112 --vertices 9000 --poses standing --augment clothes=random,rotate --out "$WORK/c9000"
data+=(--data "$WORK/c2500" --data "$WORK/c9000")
"$BODYMARK" train --method segment "${data[@]}" --seed 0 --set rounds=80 -o "$OUT" --force
