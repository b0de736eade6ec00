"""bodymark: anatomical landmarks, body parts, body frame, measurements and a fitted body model
for 3D human body meshes and scans, on numpy arrays.

Every function mirrors a ``bodymark`` command and returns the document that command writes, as
Python objects (``json.loads`` of the same text), so a result from Python and one from the CLI
on the same mesh are the same::

    import bodymark
    v, f = bodymark.read_mesh("scan.ply")
    doc = bodymark.detect(v, f, name="scan.ply")      # == bodymark detect scan.ply
    for lm in doc["landmarks"]:
        print(lm["name"], lm["position"], lm["confidence"])

Vertices are an ``(n, 3)`` float64 or float32 array in any units, orientation and pose; faces an
``(m, 3)`` int32, int64 or uint32 array of vertex indices. A mesh object with ``.vertices`` and
``.faces`` (trimesh) or ``.triangles`` (Open3D) may be passed alone instead:
``bodymark.detect(trimesh.load("scan.ply"))``. Wrong shapes or dtypes raise
``ValueError``; a mesh a command cannot process raises :class:`BodymarkError` with the CLI's
message. The work runs with the GIL released, on all cores (set ``RAYON_NUM_THREADS`` before
the first call to use fewer, e.g. one per Dask worker thread).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _bodymark
from ._bodymark import BodymarkError

__version__: str = _bodymark.__version__

__all__ = [
    "BodymarkError",
    "__version__",
    "align",
    "catalog",
    "detect",
    "fit",
    "measure",
    "methods",
    "read_mesh",
    "segment",
    "view",
]

PathLike = Union[str, "os.PathLike[str]"]
Landmarks = Union[Dict[str, Any], PathLike, None]

_FLOAT_DTYPES = (np.dtype(np.float64), np.dtype(np.float32))
_INT_DTYPES = (np.dtype(np.int32), np.dtype(np.int64), np.dtype(np.uint32))


def _unpack(vertices: Any, faces: Any) -> Tuple[Any, Any]:
    """(vertices, faces), also from a mesh object: trimesh's (``.vertices``, ``.faces``) or
    Open3D's (``.vertices``, ``.triangles``)."""
    if faces is not None:
        return vertices, faces
    for attr in ("faces", "triangles"):
        if hasattr(vertices, "vertices") and hasattr(vertices, attr):
            return np.asarray(vertices.vertices), np.asarray(getattr(vertices, attr))
    raise ValueError(
        "faces are missing: pass (vertices, faces) arrays, or a mesh object with .vertices and "
        f".faces (trimesh) or .triangles (Open3D); got {type(vertices).__name__}"
    )


def _arrays(vertices: Any, faces: Any) -> Tuple[bytes, bytes, int]:
    """Check shapes and dtypes; the little-endian bytes the native module takes."""
    vertices, faces = _unpack(vertices, faces)
    v = np.asarray(vertices)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (n, 3); got shape {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3) (triangles); got shape {f.shape}")
    if v.dtype not in _FLOAT_DTYPES:
        raise ValueError(
            f"vertices must be float64 or float32; got dtype {v.dtype} (shape {v.shape})"
        )
    if f.dtype not in _INT_DTYPES:
        raise ValueError(
            f"faces must be int32, int64 or uint32; got dtype {f.dtype} (shape {f.shape})"
        )
    vb = np.ascontiguousarray(v, dtype="<f8").tobytes()
    fb = np.ascontiguousarray(f, dtype="<i8").tobytes()
    return vb, fb, v.shape[0]


def _vertices(b: bytes) -> np.ndarray:
    return np.frombuffer(b, dtype="<f8").reshape(-1, 3).astype(np.float64)


def _faces(b: bytes) -> np.ndarray:
    return np.frombuffer(b, dtype="<i8").reshape(-1, 3).astype(np.int64)


def _landmarks(landmarks: Landmarks) -> Tuple[Optional[str], Optional[str]]:
    """A landmarks document (dict) as JSON text, or a path to a ``.landmarks.json``."""
    if landmarks is None:
        return None, None
    if isinstance(landmarks, dict):
        return json.dumps(landmarks), None
    if isinstance(landmarks, (str, os.PathLike)):
        return None, os.fspath(landmarks)
    raise ValueError(
        f"landmarks must be a landmarks document (dict) or a path; got {type(landmarks).__name__}"
    )


def read_mesh(path: PathLike) -> Tuple[np.ndarray, np.ndarray]:
    """Read a mesh file (.ply .obj .off .stl, optionally .gz) as ``bodymark`` reads it.

    Returns ``(vertices, faces)``: an ``(n, 3)`` float64 and an ``(m, 3)`` int64 array
    (polygons triangulated). Raises :class:`BodymarkError` naming the file and what is wrong.
    """
    vb, fb = _bodymark.read_mesh(os.fspath(path))
    return _vertices(vb), _faces(fb)


def detect(
    vertices: Any,
    faces: Any = None,
    method: Optional[str] = "phds",
    units: Optional[str] = None,
    model: Optional[PathLike] = None,
    landmarks: Optional[str] = None,
    name: str = "mesh",
) -> Dict[str, Any]:
    """Find the landmarks of a body mesh: ``bodymark detect``.

    Args:
        vertices: ``(n, 3)`` float64/float32 positions.
        faces: ``(m, 3)`` int32/int64/uint32 triangles.
        method: a method with a built-in model (``bodymark.methods()``); ignored when
            ``model`` is given.
        units: ``"m"``, ``"cm"``, ``"mm"`` or ``"in"``, recorded in the result (default:
            guessed from the body's height when the guess is confident, else ``"unknown"``).
        model: a model file from ``bodymark train`` instead of a built-in model.
        landmarks: only these landmarks: a set (``all``, ``seed17``, ``seed16``, ``seed8``) or
            a comma-separated list of names.
        name: the mesh's name, recorded as ``"mesh"`` in the result.

    Returns:
        The ``.landmarks.json`` document: ``{"mesh", "units", "landmarks": [{"name",
        "position", "vertex", "confidence", ...}], "method", "model", "warnings", "timings",
        ...}``. Positions are in the input's coordinates.
    """
    vb, fb, _ = _arrays(vertices, faces)
    if model is not None:
        method = None
    text = _bodymark.detect(
        vb,
        fb,
        name,
        method=method,
        model=None if model is None else os.fspath(model),
        landmarks=landmarks,
        units=units,
    )
    return json.loads(text)


def segment(
    vertices: Any,
    faces: Any = None,
    labels: str = "parts14",
    model: Optional[PathLike] = None,
    refine: bool = True,
    name: str = "mesh",
) -> Dict[str, Any]:
    """The body parts and the body frame: ``bodymark segment --frame``.

    Args:
        labels: ``"parts14"`` (left and right apart) or ``"parts8"`` (symmetric labels).
        model: a segmentation model from ``bodymark train --method segment``.
        refine: refine the body frame with the built-in learned correction.

    Returns:
        ``{"mesh", "parts": [part names], "labels": int32 array (n,) of indices into
        "parts" (-1: none), "frame": the --frame document (frame, aligning_transform,
        confidence, warnings, skeleton, timings)}``.
    """
    if labels not in ("parts14", "parts8"):
        raise ValueError(f"labels must be 'parts14' or 'parts8'; got {labels!r}")
    vb, fb, _ = _arrays(vertices, faces)
    parts, frame = _bodymark.segment(
        vb,
        fb,
        name,
        parts8=labels == "parts8",
        model=None if model is None else os.fspath(model),
        refine=refine,
    )
    doc = json.loads(parts)
    doc["labels"] = np.asarray(doc["labels"], dtype=np.int32)
    doc["frame"] = json.loads(frame)
    return doc


def align(
    vertices: Any,
    faces: Any = None,
    model: Optional[PathLike] = None,
    refine: bool = True,
    name: str = "mesh",
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """The mesh moved into its body frame: ``bodymark align``.

    +X is the subject's left, -Y the front, +Z up, the origin between the hips; units kept.
    Returns ``(aligned_vertices, frame_document)``; the faces are unchanged.
    """
    vb, fb, _ = _arrays(vertices, faces)
    ab, frame = _bodymark.align(
        vb, fb, name, model=None if model is None else os.fspath(model), refine=refine
    )
    return _vertices(ab), json.loads(frame)


def measure(
    vertices: Any,
    faces: Any = None,
    units: Optional[str] = None,
    landmarks: Landmarks = None,
    only: Optional[Sequence[str]] = None,
    on: str = "scan",
    name: str = "mesh",
    keep_noise: bool = False,
) -> Dict[str, Any]:
    """Anthropometric measurements (ISO 8559-1 / ISO 7250-1): ``bodymark measure``.

    Args:
        units: the mesh's units (default: guessed from the body's height; BodymarkError when
            the guess is not confident).
        landmarks: a landmarks document (e.g. from :func:`detect`) or a ``.landmarks.json``
            path (default: the built-in detector's).
        only: only these measurements (``bodymark methods --measurements`` lists them).
        on: ``"scan"`` (the scan itself), ``"fitted"`` (the body model fitted to it) or
            ``"combined"`` (the scan with the fitted body's landmarks and parts and the fitted
            surface under its holes: the most accurate); the last two need the body assets.
        keep_noise: with ``on="combined"``, measure the scan's vertices as they are (by
            default scanner noise is taken off against the fitted body first, and the
            document's ``denoised`` says how much); ``--keep-noise`` of the command line.

    Returns:
        The ``.measurements.json`` document: lengths in mm, areas in m2, volumes in L, mass
        in kg, each with its definition, confidence, warnings and tape path.
    """
    if on not in ("scan", "fitted", "combined"):
        raise ValueError(f"on must be 'scan', 'fitted' or 'combined'; got {on!r}")
    if keep_noise and on != "combined":
        raise ValueError("keep_noise applies to on='combined' only (the noise filter needs the fitted body)")
    vb, fb, _ = _arrays(vertices, faces)
    lj, lp = _landmarks(landmarks)
    text = _bodymark.measure(
        vb,
        fb,
        name,
        units=units,
        landmarks_json=lj,
        landmarks_path=lp,
        only=None if only is None else list(only),
        on=on,
        keep_noise=keep_noise,
    )
    return json.loads(text)


def fit(
    vertices: Any,
    faces: Any = None,
    units: Optional[str] = None,
    landmarks: Landmarks = None,
    offsets: bool = True,
    name: str = "mesh",
) -> Tuple[np.ndarray, np.ndarray, Dict[str, Any]]:
    """The body model fitted to the mesh: ``bodymark fit --params``.

    Needs the CC0 body assets (``scripts/fetch-assets.sh``; ``$BODYMARK_ASSETS`` names their
    folder). Returns ``(body_vertices, body_faces, params)``: the fitted body in the model's
    13,348-vertex skin topology, in the input's units and placement, and the parameters
    document (shape, pose, scale, residuals, landmarks, dense correspondence).
    """
    vb, fb, _ = _arrays(vertices, faces)
    lj, lp = _landmarks(landmarks)
    bv, bf, params = _bodymark.fit(
        vb, fb, name, units=units, landmarks_json=lj, landmarks_path=lp, offsets=offsets
    )
    return _vertices(bv), _faces(bf), json.loads(params)


def _doc(x: Any, what: str) -> Optional[str]:
    """A document (dict) or a path to one, as JSON text."""
    if x is None:
        return None
    if isinstance(x, dict):
        return json.dumps(_plain(x))
    if isinstance(x, (str, os.PathLike)):
        with open(x, encoding="utf-8") as f:
            return f.read()
    raise ValueError(f"{what} must be a document (dict) or a path; got {type(x).__name__}")


def _plain(x: Any) -> Any:
    """numpy arrays (segment()'s labels) as lists, for JSON."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    return x


def view(
    vertices: Any,
    faces: Any = None,
    landmarks: Any = None,
    truth: Any = None,
    parts: Any = None,
    measurements: Any = None,
    units: Optional[str] = None,
    display_faces: int = 400_000,
    name: str = "mesh",
    path: Optional[PathLike] = None,
) -> str:
    """The interactive viewer and landmark editor page of a mesh: ``bodymark view``.

    ``landmarks``, ``truth``, ``parts`` and ``measurements`` are documents as :func:`detect`,
    :func:`segment` and :func:`measure` return them, or paths to such files. Returns the page,
    one self-contained HTML document that works offline; with ``path``, also writes it there
    (never over an existing file). In Jupyter::

        import html
        from IPython.display import HTML
        HTML(f'<iframe srcdoc="{html.escape(bodymark.view(v, f, doc))}" width=900 height=700>'
             '</iframe>')
    """
    vb, fb, _ = _arrays(vertices, faces)
    page = _bodymark.view(
        vb,
        fb,
        name,
        landmarks=_doc(landmarks, "landmarks"),
        truth=_doc(truth, "truth"),
        parts=_doc(parts, "parts"),
        measurements=_doc(measurements, "measurements"),
        units=units,
        display_faces=int(display_faces),
    )
    if path is not None:
        with open(path, "x", encoding="utf-8") as f:
            f.write(page)
    return page


def methods() -> List[Dict[str, str]]:
    """The landmark methods ``detect(method=...)`` takes: ``[{"name", "summary", "kind"}]``."""
    return json.loads(_bodymark.methods())


def catalog() -> Dict[str, Any]:
    """The landmark catalog: ``{"landmarks": [{"name", "definition"}], "sets": {set: [names]}}``."""
    return json.loads(_bodymark.catalog())
