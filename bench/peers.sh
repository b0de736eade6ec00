#!/usr/bin/env bash
# Peer benchmark: times bodymark's spectral/geodesic primitives and the Python stack people use
# today (scipy eigsh, pyfmaps, potpourri3d, libigl, pymeshlab, scikit-learn) on the same meshes,
# single-threaded, in one run, and prints the ratios.
#
# Usage (from any directory; extra arguments go to `bodymark bench`, e.g. --mesh FILE):
#   bench/peers.sh                 # print the comparison
#   bench/peers.sh --write-doc     # also rewrite docs/benchmarks.md
#   bench/peers.sh --fixture       # also rewrite crates/spectral/tests/data/pyfmaps_hks_wks.json
# Environment: BENCH_VENV (default .venv-bench), BODYMARK (default target/release/bodymark),
# BENCH_REPEAT (default 3), PYTHON (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
PEER_ARGS=()
BENCH_ARGS=()
for a in "$@"; do
  case "$a" in
    --write-doc) PEER_ARGS+=(--write-doc docs/benchmarks.md) ;;
    --fixture) PEER_ARGS+=(--fixture crates/spectral/tests/data/pyfmaps_hks_wks.json) ;;
    *) BENCH_ARGS+=("$a") ;;
  esac
done
VENV=${BENCH_VENV:-.venv-bench}
BODYMARK=${BODYMARK:-target/release/bodymark}
REPEAT=${BENCH_REPEAT:-3}
PY=${PYTHON:-python3}
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 VECLIB_MAXIMUM_THREADS=1 NUMEXPR_NUM_THREADS=1

if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --upgrade pip || true
fi
STATUS="$VENV/install-status.txt"
: > "$STATUS"
for pkg in numpy scipy pyfmaps potpourri3d libigl pymeshlab scikit-learn; do
  if "$VENV/bin/python" -m pip install --quiet "$pkg" >"$VENV/pip-$pkg.log" 2>&1; then
    echo "$pkg ok $("$VENV/bin/python" -m pip show "$pkg" 2>/dev/null | sed -n 's/^Version: //p')" >> "$STATUS"
  else
    echo "$pkg FAILED (see $VENV/pip-$pkg.log)" >> "$STATUS"
  fi
done
cat "$STATUS"

if [ ! -x "$BODYMARK" ]; then
  cargo build --release --locked -p bodymark
fi
WORK=$(mktemp -d "${TMPDIR:-/tmp}/bodymark-bench.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
"$BODYMARK" --threads 1 bench --json --repeat "$REPEAT" --write-meshes "$WORK/meshes" ${BENCH_ARGS[@]+"${BENCH_ARGS[@]}"} \
  2>"$WORK/bench.log" | sed -n '/^{/,$p' > "$WORK/bodymark.json" || { cat "$WORK/bench.log"; exit 1; }
"$VENV/bin/python" bench/peers.py --bodymark "$WORK/bodymark.json" --status "$STATUS" \
  --repeat "$REPEAT" ${PEER_ARGS[@]+"${PEER_ARGS[@]}"}
