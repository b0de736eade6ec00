#!/usr/bin/env python3
"""Decimate every mesh of a bodymark dataset directory with a quadric-error decimator of
another lineage than bodymark's own (Garland-Heckbert via the PyPI package
`fast-simplification`), to make real-like stress sets: the long anisotropic triangles of
decimated scans and registrations (reports/real/README.md).

Usage:
    pip install fast-simplification==0.2.0 numpy
    python3 scripts/decimate-dataset.py SRC OUT TARGET_VERTICES

SRC holds binary little-endian PLY meshes (as `bodymark synth` writes them) with
STEM.landmarks.json sidecars. OUT gets the decimated STEM.ply, the sidecars with their
positions kept and their vertex indices dropped (they refer to the old mesh), and a copy of
dataset.json. Part labels (STEM.parts.json) are per vertex and are not carried over. Nothing
in SRC is changed; OUT's files are overwritten.
"""
import json
import os
import shutil
import sys

import numpy as np

TYPES = {"float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8", "uchar": "u1",
         "uint8": "u1", "int": "<i4", "int32": "<i4", "uint": "<u4", "uint32": "<u4"}


def read_ply(path):
    """Vertices (n x 3) and triangles (m x 3) of a binary little-endian triangle PLY."""
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline()
            if not line:
                sys.exit(f"{path}: no end_header: not a PLY file")
            header.append(line.decode("ascii", "replace").strip())
            if header[-1] == "end_header":
                break
        if not any(h.startswith("format binary_little_endian") for h in header):
            sys.exit(f"{path}: only binary little-endian PLY is read (convert it with `bodymark convert`)")
        nv = nf = 0
        vprops, list_types, element = [], None, None
        for h in header:
            w = h.split()
            if w[:1] == ["element"]:
                element = w[1]
                if element == "vertex":
                    nv = int(w[2])
                elif element == "face":
                    nf = int(w[2])
            elif w[:2] == ["property", "list"] and element == "face":
                list_types = (TYPES[w[2]], TYPES[w[3]])
            elif w[:1] == ["property"] and element == "vertex":
                vprops.append((w[2], TYPES[w[1]]))
        vdt = np.dtype(vprops)
        a = np.frombuffer(f.read(nv * vdt.itemsize), dtype=vdt)
        vertices = np.stack([a["x"], a["y"], a["z"]], 1).astype(float)
        fdt = np.dtype([("n", list_types[0]), ("i", list_types[1], 3)])
        b = np.frombuffer(f.read(nf * fdt.itemsize), dtype=fdt)
        if nf and not np.all(b["n"] == 3):
            sys.exit(f"{path}: only triangle meshes are read")
        return vertices, b["i"].astype(np.int64)


def write_ply(path, vertices, faces):
    with open(path, "wb") as f:
        f.write((f"ply\nformat binary_little_endian 1.0\nelement vertex {len(vertices)}\n"
                 "property double x\nproperty double y\nproperty double z\n"
                 f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
                 "end_header\n").encode())
        f.write(vertices.astype("<f8").tobytes())
        fd = np.zeros(len(faces), dtype=np.dtype([("n", "u1"), ("i", "<i4", 3)]))
        fd["n"] = 3
        fd["i"] = faces
        f.write(fd.tobytes())


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, out, target = sys.argv[1], sys.argv[2], int(sys.argv[3])
    import fast_simplification

    if os.path.abspath(src) == os.path.abspath(out):
        sys.exit("OUT must not be SRC: the source meshes are never replaced")
    os.makedirs(out, exist_ok=True)
    for name in sorted(os.listdir(src)):
        path = os.path.join(src, name)
        if name.endswith(".ply"):
            v, f = read_ply(path)
            if len(v) <= target:
                sys.exit(f"{path}: {len(v)} vertices, not more than the target {target}")
            v2, f2 = fast_simplification.simplify(
                v.astype(np.float32), f.astype(np.int32), target_reduction=1 - target / len(v))
            write_ply(os.path.join(out, name), v2.astype(float), f2)
        elif name.endswith(".landmarks.json"):
            doc = json.load(open(path))
            for lm in doc["landmarks"]:
                lm.pop("vertex", None)
            json.dump(doc, open(os.path.join(out, name), "w"), indent=1)
        elif name == "dataset.json":
            shutil.copy(path, os.path.join(out, name))


if __name__ == "__main__":
    main()
