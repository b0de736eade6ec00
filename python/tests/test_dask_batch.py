"""examples/dask_batch.py on a local Dask cluster: every output, resumable, failures listed,
and a worker killed mid-scan costs nothing but a retry."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import bodymark
from conftest import ROOT
from test_bodymark import assert_same

distributed = pytest.importorskip("distributed")

EXAMPLE = ROOT / "examples" / "dask_batch.py"


def batch(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(EXAMPLE), *args], capture_output=True,
                          text=True, timeout=timeout)


def outputs(out: Path):
    return sorted(p.name for p in out.glob("*.landmarks.json"))


def test_every_output_written_resumable_and_failures_listed(mesh_dir, tmp_path):
    (mesh_dir / "broken.ply").write_text("ply\nformat nonsense\n")
    out = tmp_path / "out"
    r = batch(str(mesh_dir), str(out), "--workers", "2")
    assert r.returncode == 1, r.stderr
    assert "broken.ply" in r.stderr.split("failed:")[-1]
    names = outputs(out)
    assert names == [f"00000{i}.landmarks.json" for i in range(4)]
    for n in names:
        doc = json.loads((out / n).read_text())
        mesh = mesh_dir / doc["mesh"]
        v, f = bodymark.read_mesh(mesh)
        assert_same(doc, bodymark.detect(v, f, name=mesh.name))
    assert not list(out.glob(".*.tmp")), "temporary files left behind"
    # a second run redoes nothing; without the broken mesh it succeeds
    mtimes = {n: (out / n).stat().st_mtime_ns for n in names}
    (mesh_dir / "broken.ply").unlink()
    r = batch(str(mesh_dir), str(out), "--workers", "1")
    assert r.returncode == 0, r.stderr
    assert "0 written, 4 already done" in r.stderr
    assert {n: (out / n).stat().st_mtime_ns for n in names} == mtimes
    # an output cut short is done again
    (out / names[1]).write_text('{"mesh": "000001.ply", "landm')
    r = batch(str(mesh_dir), str(out), "--workers", "1")
    assert r.returncode == 0 and "1 written, 3 already done" in r.stderr, r.stderr
    assert json.loads((out / names[1]).read_text())["landmarks"]


def test_a_worker_killed_mid_scan_is_survived(mesh_dir, tmp_path):
    from dask.distributed import Client, LocalCluster

    for p in sorted(mesh_dir.glob("*.ply")):  # 12 scans, so that work is in flight
        for k in (1, 2):
            shutil.copy(p, mesh_dir / f"{p.stem}_{k}.ply")
    out = tmp_path / "out"
    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        proc = subprocess.Popen(
            [sys.executable, str(EXAMPLE), str(mesh_dir), str(out), "--scheduler",
             cluster.scheduler_address],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        pids = client.run(os.getpid)
        victim = None
        deadline = time.time() + 120
        while victim is None and time.time() < deadline and proc.poll() is None:
            busy = {w: ts for w, ts in client.processing().items() if ts}
            done = len(outputs(out)) if out.exists() else 0
            if busy and done >= 1:
                victim = next(iter(busy))
                was_doing = list(busy[victim])
                os.kill(pids[victim], signal.SIGKILL)
            time.sleep(0.02)
        _, err = proc.communicate(timeout=600)
    assert victim is not None, "no scan was in flight to kill a worker under"
    assert was_doing, "the killed worker was doing nothing"
    assert proc.returncode == 0, err
    assert "12 written" in err, err
    assert len(outputs(out)) == 12
    for n in outputs(out):
        assert json.loads((out / n).read_text())["landmarks"], n
