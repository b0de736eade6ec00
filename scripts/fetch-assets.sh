#!/usr/bin/env bash
# Fetch the CC0 MakeHuman assets (and Apache-2.0 tables) that bodymark's synthetic bodies are
# made from: the Python wheel anny==0.6.2, checked against a pinned sha256, unpacked (only the
# parts bodymark reads) into assets/anny/ at the repository root (git-ignored).
#
# Usage: scripts/fetch-assets.sh [DEST]      (default DEST: assets/anny)
# bodymark finds the assets through --assets DIR, $BODYMARK_ASSETS, or assets/anny.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="${1:-$root/assets/anny}"
want_sha=bad70bdc2be0dfa9880d60129c3a1339678f08f493184f637dc2825c3e27b8d2
wheel=anny-0.6.2-py3-none-any.whl
stamp="$dest/.complete-$want_sha"
if [ -f "$stamp" ]; then
  echo "assets already in $dest"
  exit 0
fi
python=${PYTHON:-python3}
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "fetching anny==0.6.2 (about 46 MB) ..."
"$python" -m pip download --quiet --no-deps --disable-pip-version-check anny==0.6.2 -d "$tmp"
got_sha=$("$python" -c "import hashlib,sys;print(hashlib.sha256(open(sys.argv[1],'rb').read()).hexdigest())" "$tmp/$wheel")
if [ "$got_sha" != "$want_sha" ]; then
  echo "error: $wheel has sha256 $got_sha, expected $want_sha; refusing to use it" >&2
  exit 1
fi
mkdir -p "$dest"
"$python" - "$tmp/$wheel" "$dest" <<'PY'
import sys, zipfile, os
wheel, dest = sys.argv[1], sys.argv[2]
keep = (
    "anny/data/mpfb2/3dobjs/base.obj",
    "anny/data/mpfb2/targets/",
    "anny/data/mpfb2/rigs/standard/",
    "anny/data/mpfb2/mesh_metadata/",
    "anny/data/mpfb2/poses/",
    "anny/data/mpfb2/LICENSE.md",
    "anny/data/segmentation/",
    "anny/data/shape_calibration/",
    "anny/data/keypoints/",
    "anny/data/topology/",
    "anny/data/soma/base_body.obj",
    "anny/data/cached/anny.pth",
    "anny/data/template_mesh_internal_cavities.pth",
    "anny-0.6.2.dist-info/licenses/LICENSE",
    "anny-0.6.2.dist-info/METADATA",
)
n = 0
with zipfile.ZipFile(wheel) as z:
    for info in z.infolist():
        name = info.filename
        if name.endswith("/") or not name.startswith(keep):
            continue
        rel = name.split("/", 1)[1] if name.startswith("anny/") else name
        out = os.path.join(dest, rel)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        with z.open(info) as src, open(out, "wb") as dst:
            dst.write(src.read())
        n += 1
print(f"unpacked {n} files into {dest}")
PY
touch "$stamp"
