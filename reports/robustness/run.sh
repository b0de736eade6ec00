#!/usr/bin/env bash
# Regenerates reports/robustness/ (summary.md, robustness.csv and the PNG curves).
# Needs the body assets (scripts/fetch-assets.sh). About 10 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
export BODYMARK_ASSETS="${BODYMARK_ASSETS:-$PWD/assets/anny}"
BODIES="${BODIES:-6}"
SEED="${SEED:-4242}"
cargo run --release --locked -p bodymark-eval --example robustness -- reports/robustness "$BODIES" "$SEED" "${STUDIES:-}"
