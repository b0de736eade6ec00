#!/usr/bin/env python3
"""Landmarks for every mesh of a directory on a Dask cluster, one task per scan.

    python examples/dask_batch.py IN_DIR OUT_DIR [--scheduler ADDRESS] [--workers N]

Each mesh of IN_DIR (.ply .obj .off .stl, optionally .gz) goes through ``bodymark.detect`` on
a worker (``bodymark.batch.detect_file``) and its ``STEM.landmarks.json`` lands in OUT_DIR,
written to a temporary file and renamed, so an output is either whole or absent. The run is resumable: outputs that exist and
parse are skipped. A worker that dies mid-scan (killed, out of memory, its machine gone) costs
only its scan, which the scheduler gives to another worker (Dask retries a task whose worker
died up to ``distributed.scheduler.allowed-failures`` times, 3 by default). A mesh that fails
(unreadable, not a body) is listed at the end with its error, and the exit status is 1.

Without --scheduler a LocalCluster of --workers processes (one thread each) runs on this
machine; with it, the work goes to that scheduler's workers, which need ``pip install .`` of
this repository and read access to IN_DIR and OUT_DIR (a shared file system). Each task runs
bodymark's own parallel code on ``RAYON_NUM_THREADS`` threads (set it in the workers'
environment; this script sets 1 for its LocalCluster, so N workers use N cores).

See docs/scale-out.md for the throughput measured on the project's machine and the same with Ray.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import List, Optional, Tuple

from bodymark.batch import detect_file, finished, list_meshes

def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("in_dir", type=Path, help="directory of meshes")
    ap.add_argument("out_dir", type=Path, help="directory for STEM.landmarks.json (created)")
    ap.add_argument("--scheduler", help="address of a Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="LocalCluster worker processes (default: the number of cores)")
    ap.add_argument("--method", default="phds", help="landmark method (bodymark.methods())")
    ap.add_argument("--units", help="units of every mesh: m, cm, mm, in (default: guessed)")
    args = ap.parse_args(argv)

    if not args.in_dir.is_dir():
        print(f"error: {args.in_dir}: not a directory", file=sys.stderr)
        return 2
    if args.out_dir.resolve() == args.in_dir.resolve():
        print("error: OUT_DIR must not be IN_DIR (its ground truth would be replaced)",
              file=sys.stderr)
        return 2
    args.out_dir.mkdir(parents=True, exist_ok=True)
    meshes = list_meshes(args.in_dir)
    jobs = []
    skipped = 0
    for path, stem in meshes:
        out = args.out_dir / f"{stem}.landmarks.json"
        if finished(out):
            skipped += 1
        else:
            jobs.append((path, stem, out))

    from dask.distributed import Client, LocalCluster, as_completed

    t0 = time.time()
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        os.environ.setdefault("RAYON_NUM_THREADS", "1")
        cluster = LocalCluster(n_workers=max(1, args.workers), threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    failures: List[Tuple[str, str]] = []
    written = 0
    try:
        futures = {
            client.submit(detect_file, str(path), str(out), args.method, args.units,
                          key=f"detect-{stem}-{time.time_ns()}", pure=False): path
            for path, stem, out in jobs
        }
        for fut in as_completed(futures):
            path = futures[fut]
            try:
                fut.result()
                written += 1
            except Exception as e:  # the mesh's own failure, or a task that killed workers
                failures.append((str(path), f"{type(e).__name__}: {e}"))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    dt = time.time() - t0
    print(f"{len(meshes)} meshes: {written} written, {skipped} already done, "
          f"{len(failures)} failed in {dt:.1f} s -> {args.out_dir}", file=sys.stderr)
    if failures:
        print("failed:", file=sys.stderr)
        for p, e in failures:
            print(f"  {p}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
