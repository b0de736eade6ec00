"""Fixtures of the Python package's tests: the `bodymark` CLI they compare against, and a few
synthetic bodies made by it (`bodymark synth`, the CC0 body assets)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _cli() -> Path:
    """The CLI binary: $BODYMARK_CLI, else the newest of target/{release,debug}/bodymark."""
    env = os.environ.get("BODYMARK_CLI")
    if env:
        p = Path(env)
        if not p.is_file():
            raise RuntimeError(f"BODYMARK_CLI={env}: no such file")
        return p
    found = [ROOT / "target" / d / "bodymark" for d in ("release", "debug")]
    found = [p for p in found if p.is_file()]
    if not found:
        raise RuntimeError(
            "the bodymark CLI is not built: run `cargo build -p bodymark` or set BODYMARK_CLI"
        )
    return max(found, key=lambda p: p.stat().st_mtime)


@pytest.fixture(scope="session")
def cli() -> Path:
    return _cli()


def run(cli: Path, *args: str) -> subprocess.CompletedProcess:
    """Run the CLI; fail the test with its stderr when it fails."""
    r = subprocess.run([str(cli), *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"bodymark {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
    return r


@pytest.fixture(scope="session")
def bodies(cli: Path, tmp_path_factory) -> Path:
    """Four synthetic standing bodies (13,348 vertices each, metres) with their truth."""
    d = tmp_path_factory.mktemp("bodies")
    run(cli, "synth", "--count", "4", "--seed", "21", "--poses", "standing", "-o", str(d), "-q")
    return d


@pytest.fixture()
def body(bodies: Path) -> Path:
    return bodies / "000000.ply"


@pytest.fixture()
def mesh_dir(bodies: Path, tmp_path: Path) -> Path:
    """A directory holding only the bodies' meshes."""
    d = tmp_path / "meshes"
    d.mkdir()
    for p in sorted(bodies.glob("*.ply")):
        shutil.copy(p, d / p.name)
    return d
