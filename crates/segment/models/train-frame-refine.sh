#!/usr/bin/env bash
# Fits the frame refiner that `Segmenter` applies by default
# (crates/segment/models/frame-refine.json; bodymark_segment::refine), from synthetic bodies only.
#
#   scripts/fetch-assets.sh                              # once: the CC0 body assets
#   crates/segment/models/train-frame-refine.sh [MODEL] # about 6 min on 2 cores
#
# 600 bodies for each of the seeds 5001, 5002, 5003, 5004 (other subjects than the segmentation
# model's training seeds 101-110 and the evaluation seed 9001 of reports/segment; all pose
# families; every other body with scanner holes; random rotations; 1.2k-15k vertices) are
# segmented by MODEL (default: the embedded segment-default.bmseg) with the refinement off,
# and the refiner is fitted on their features and true frame corrections. Refit it after
# retraining the segmentation model: it corrects that model's boundary centres.
set -euo pipefail
cd "$(dirname "$0")/../../.."
MODEL="${1:-crates/segment/models/segment-default.bmseg}"
OUT="${OUT:-crates/segment/models/frame-refine.json}"
cargo run --release -q -p bodymark-segment --example experiment -- refine "$OUT" 600 5001,5002,5003,5004 "$MODEL"
