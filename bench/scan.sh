#!/usr/bin/env bash
# Scan-size benchmark: `bodymark detect` on binary PLY scans of about 1M and 4M vertices (wall
# clock and peak RSS of the whole process, per-stage timings), beside trimesh's load and Open3D's
# and pymeshlab's quadric decimation to 2048 vertices of the same files, in one run.
#
# Usage (from any directory): bench/scan.sh [BASE_MESH] [SIZES]
#   BASE_MESH: the surface the scans are made from (default: a synthetic body made with
#              `bodymark synth`, which needs BODYMARK_ASSETS; else the bumpy sphere)
#   SIZES:     comma-separated vertex counts (default 1000000,4000000)
# Environment: BENCH_VENV (default .venv-bench), BODYMARK (default target/release/bodymark),
# PYTHON (default python3), BENCH_THREADS (detect's --threads; default: all cores).
# Open3D needs libusb-1.0 (Debian: apt-get install libusb-1.0-0).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${BENCH_VENV:-.venv-bench}
BODYMARK=${BODYMARK:-target/release/bodymark}
PY=${PYTHON:-python3}
SIZES=${2:-1000000,4000000}
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --upgrade pip || true
fi
for pkg in numpy trimesh open3d pymeshlab; do
  "$VENV/bin/python" -m pip install --quiet "$pkg" >"$VENV/pip-$pkg.log" 2>&1 || echo "$pkg FAILED (see $VENV/pip-$pkg.log)"
done
if [ ! -x "$BODYMARK" ]; then
  cargo build --release --locked -p bodymark
fi
WORK=$(mktemp -d "${TMPDIR:-/tmp}/bodymark-scan.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
BASE=${1:-}
if [ -z "$BASE" ] && [ -n "${BODYMARK_ASSETS:-}" ]; then
  "$BODYMARK" -q synth --count 1 --seed 1 --out "$WORK/body" >/dev/null
  BASE=$(ls "$WORK"/body/*.ply | head -n1)
fi
THREADS=()
[ -n "${BENCH_THREADS:-}" ] && THREADS=(--threads "$BENCH_THREADS")
"$BODYMARK" ${THREADS[@]+"${THREADS[@]}"} bench --json --scan-sizes "$SIZES" --scan-dir "$WORK/scans" \
  ${BASE:+--scan-base "$BASE"} > "$WORK/bodymark.json"
"$VENV/bin/python" bench/scan_peers.py "$WORK/bodymark.json"
