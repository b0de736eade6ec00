"""Helpers for running bodymark over many scans on any engine (Dask, Ray, multiprocessing):
list a directory's meshes, tell a finished output from a missing or cut-short one, and
detect one mesh into its output file atomically. ``examples/dask_batch.py`` and
``examples/ray_batch.py`` are built on these."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import List, Optional, Tuple, Union

PathLike = Union[str, "os.PathLike[str]"]


def mesh_stem(name: str) -> Optional[str]:
    """The stem of a mesh file name (``scan.ply.gz`` -> ``scan``), or None if not a mesh; the
    CLI's rule."""
    from . import _bodymark

    return _bodymark.mesh_stem(name)


def list_meshes(in_dir: PathLike) -> List[Tuple[Path, str]]:
    """``(path, output stem)`` of every mesh file in ``in_dir``, as the CLI's directory runs list
    them: sorted, hidden files skipped, and when two files share a stem (``s.ply`` and
    ``s.obj``) each output named after the whole file name, so that no output replaces
    another. Raises :class:`bodymark.BodymarkError` for a directory that cannot be read."""
    from . import _bodymark

    return [(Path(p), stem) for p, stem in _bodymark.list_meshes(os.fspath(in_dir))]


def finished(out: PathLike) -> bool:
    """Whether ``out`` exists and is a whole landmarks document (not cut short)."""
    try:
        with open(out, encoding="utf-8") as f:
            doc = json.load(f)
        return isinstance(doc, dict) and isinstance(doc.get("landmarks"), list)
    except (OSError, ValueError):
        return False


def detect_file(
    mesh: PathLike,
    out: PathLike,
    method: Optional[str] = "phds",
    units: Optional[str] = None,
) -> str:
    """The landmarks of one mesh file written to ``out``: through a temporary file beside it and
    renamed into place, so that ``out`` is either whole or absent, whoever kills the process.
    Returns ``out``. Raises :class:`bodymark.BodymarkError` for a mesh that cannot be read or
    processed."""
    from . import detect, read_mesh

    v, f = read_mesh(mesh)
    doc = detect(v, f, method=method, units=units, name=Path(mesh).name)
    target = Path(out)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=2)
            fh.write("\n")
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()
    return os.fspath(out)
