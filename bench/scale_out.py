#!/usr/bin/env python3
"""Throughput of `detect` over a directory of scans: the CLI's own directory mode beside the
Dask and Ray examples with 1 and 2 workers (docs/scale-out.md).

    python bench/scale_out.py IN_DIR [--cli target/release/bodymark] [--engines cli,dask,ray]

Each engine runs into a fresh output directory; the wall time includes starting and stopping
the cluster, which is also measured alone (a second run over the finished outputs: nothing to
do but start, list, skip and stop). Prints a Markdown table: scans, seconds, scans per second,
the overhead, and the rate net of the overhead.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed(cmd) -> float:
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{r.stderr}")
    return dt


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("in_dir", type=Path)
    ap.add_argument("--cli", type=Path, default=ROOT / "target" / "release" / "bodymark")
    ap.add_argument("--engines", default="cli,dask,ray")
    args = ap.parse_args()
    from bodymark.batch import list_meshes

    n = len(list_meshes(args.in_dir))
    engines = args.engines.split(",")
    rows = []
    for engine in engines:
        for workers in (1, 2):
            out = Path(tempfile.mkdtemp(prefix=f"scale-{engine}{workers}-"))
            if engine == "cli":
                cmd = [str(args.cli), "--threads", str(workers), "detect", str(args.in_dir),
                       "--out", str(out), "-q", "--skip-existing"]
            else:
                script = ROOT / "examples" / f"{engine}_batch.py"
                cmd = [sys.executable, str(script), str(args.in_dir), str(out),
                       "--workers", str(workers)]
            total = timed(cmd)
            overhead = timed(cmd)  # everything done: start, list, skip, stop
            done = len(list(out.glob("*.landmarks.json")))
            assert done == n, f"{engine}: {done} of {n} outputs"
            net = n / max(total - overhead, 1e-9)
            label = "bodymark detect DIR (one process, rayon)" if engine == "cli" else engine
            rows.append((label, workers, n, total, n / total, overhead, net))
            shutil.rmtree(out)
    print("| engine | workers | scans | seconds | scans/s | overhead s | scans/s net of overhead |")
    print("|---|---|---|---|---|---|---|")
    for label, w, n, total, rate, over, net in rows:
        print(f"| {label} | {w} | {n} | {total:.1f} | {rate:.2f} | {over:.1f} | {net:.2f} |")


if __name__ == "__main__":
    main()
