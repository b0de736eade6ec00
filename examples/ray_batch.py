#!/usr/bin/env python3
"""Landmarks for every mesh of a directory on a Ray cluster, one task per scan.

    python examples/ray_batch.py IN_DIR OUT_DIR [--address ADDRESS] [--workers N]

The Ray twin of examples/dask_batch.py, with the same outputs and the same guarantees: each
STEM.landmarks.json is written atomically (``bodymark.batch.detect_file``), finished outputs
are skipped, a task whose worker process dies is retried (``max_retries``), and meshes that
fail are listed at the end (exit status 1). Without --address, Ray starts on this machine with
--workers CPUs; with it (``ray start --head`` on one machine, ``ray start --address ...`` on the
others), the workers need ``pip install .`` and the directories on a shared file system.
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
    ap.add_argument("in_dir", type=Path)
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--address", help="a running Ray cluster (default: start one here)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="CPUs of the local Ray instance (one task per CPU)")
    ap.add_argument("--method", default="phds")
    ap.add_argument("--units")
    args = ap.parse_args(argv)
    if args.out_dir.resolve() == args.in_dir.resolve():
        print("error: OUT_DIR must not be IN_DIR", file=sys.stderr)
        return 2
    args.out_dir.mkdir(parents=True, exist_ok=True)
    meshes = list_meshes(args.in_dir)
    jobs = [(p, args.out_dir / f"{s}.landmarks.json") for p, s in meshes]
    todo = [(p, o) for p, o in jobs if not finished(o)]

    import ray

    t0 = time.time()
    if args.address:
        ray.init(address=args.address)
    else:
        # one bodymark thread per task: N tasks use N cores
        ray.init(num_cpus=max(1, args.workers), include_dashboard=False,
                 runtime_env={"env_vars": {"RAYON_NUM_THREADS": "1"}})
    task = ray.remote(max_retries=3, retry_exceptions=False)(detect_file)
    refs = {task.remote(str(p), str(o), args.method, args.units): p for p, o in todo}
    failures: List[Tuple[str, str]] = []
    written = 0
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for r in done:
            try:
                ray.get(r)
                written += 1
            except Exception as e:  # the mesh's own failure, or retries used up
                failures.append((str(refs[r]), f"{type(e).__name__}: {e}"))
    ray.shutdown()
    print(f"{len(meshes)} meshes: {written} written, {len(jobs) - len(todo)} already done, "
          f"{len(failures)} failed in {time.time() - t0:.1f} s -> {args.out_dir}",
          file=sys.stderr)
    for p, e in failures:
        print(f"  {p}: {e}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
