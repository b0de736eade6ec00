#!/usr/bin/env bash
# The project's test command (README.md, "Run the tests"). Fetches the CC0 body assets first if
# they are missing, so the synthetic-body tests run too.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/fetch-assets.sh >/dev/null
export BODYMARK_ASSETS="${BODYMARK_ASSETS:-$PWD/assets/anny}"
cargo test --workspace --locked "$@"
