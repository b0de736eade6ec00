#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest): `pip install .` into a fresh virtualenv,
# then the package against the CLI on the same meshes, the Dask example on a local cluster,
# and the `bodymark view` pages in headless Chromium (selenium; skipped when Debian's chromium
# and chromium-driver are missing, unless BODYMARK_REQUIRE_BROWSER is set, as in CI).
# Run after scripts/test.sh, whose build it reuses: the extension is built in cargo's dev
# profile here (MATURIN_PEP517_ARGS) so that CI does not build the whole workspace a second
# time in release; a plain `pip install .` builds the release profile.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/fetch-assets.sh >/dev/null
export BODYMARK_ASSETS="${BODYMARK_ASSETS:-$PWD/assets/anny}"
python="${PYTHON:-python3}"
venv="$PWD/target/python-test-venv"
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade pip
cargo build -q --locked -p bodymark
MATURIN_PEP517_ARGS="${MATURIN_PEP517_ARGS:---profile dev}" \
    "$venv/bin/python" -m pip install -q ".[test]"
# import from the installed package, not the source tree
(cd "$venv" && "$venv/bin/python" -c "import bodymark; print('bodymark', bodymark.__version__, 'from', bodymark.__file__)")
export BODYMARK_CLI="${BODYMARK_CLI:-$PWD/target/debug/bodymark}"
"$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests "$@"
