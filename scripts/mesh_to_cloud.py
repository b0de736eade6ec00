#!/usr/bin/env python3
"""Sample a point cloud from each mesh of a directory (bodymark's own binary PLY meshes),
as a scanner that records only points would: N points uniform by area, Gaussian noise of
SIGMA mm (the meshes are in metres), written as a PLY of vertices only (with the faces'
normals, or without with --no-normals) or as .xyz text.

    python3 scripts/mesh_to_cloud.py IN_DIR OUT_DIR [--points 100000] [--noise-mm 1]
        [--no-normals] [--format ply|xyz|pcd] [--seed 0]
"""
import argparse, os, struct, sys
import numpy as np


def read_ply(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise SystemExit(f"{path}: only binary little-endian PLY is read here")
    nv = nf = 0
    vprops = []
    cur = None
    for line in header:
        t = line.split()
        if t[:2] == ["element", "vertex"]:
            nv, cur = int(t[2]), "v"
        elif t[:2] == ["element", "face"]:
            nf, cur = int(t[2]), "f"
        elif t[0] == "property" and cur == "v":
            vprops.append(t[1])
    sizes = {"double": 8, "float": 4, "int": 4, "uchar": 1, "uint": 4}
    kinds = {"double": "<f8", "float": "<f4", "int": "<i4", "uchar": "u1", "uint": "<u4"}
    vdt = np.dtype([(f"p{i}", kinds[p]) for i, p in enumerate(vprops)])
    v = np.frombuffer(data, dtype=vdt, count=nv, offset=end)
    xyz = np.stack([v["p0"], v["p1"], v["p2"]], axis=1).astype(np.float64)
    off = end + nv * vdt.itemsize
    fdt = np.dtype([("n", "u1"), ("i", "<i4", 3)])
    f = np.frombuffer(data, dtype=fdt, count=nf, offset=off)
    assert (f["n"] == 3).all()
    return xyz, f["i"].astype(np.int64)


def sample(xyz, faces, n, rng):
    a, b, c = xyz[faces[:, 0]], xyz[faces[:, 1]], xyz[faces[:, 2]]
    cr = np.cross(b - a, c - a)
    area = np.linalg.norm(cr, axis=1) / 2
    normal = cr / np.maximum(2 * area[:, None], 1e-300)
    fi = rng.choice(len(faces), size=n, p=area / area.sum())
    r1 = np.sqrt(rng.random(n))[:, None]
    r2 = rng.random(n)[:, None]
    p = a[fi] * (1 - r1) + b[fi] * (r1 * (1 - r2)) + c[fi] * (r1 * r2)
    return p, normal[fi]


def write(path, p, nrm, fmt):
    if fmt == "xyz":
        cols = p if nrm is None else np.hstack([p, nrm])
        np.savetxt(path, cols, fmt="%.6f")
        return
    if fmt == "pcd":
        fields = "x y z" + ("" if nrm is None else " normal_x normal_y normal_z")
        k = 3 if nrm is None else 6
        head = (f"# .PCD v0.7\nVERSION 0.7\nFIELDS {fields}\nSIZE {' '.join(['4'] * k)}\n"
                f"TYPE {' '.join(['F'] * k)}\nCOUNT {' '.join(['1'] * k)}\nWIDTH {len(p)}\n"
                f"HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(p)}\nDATA binary\n")
        cols = p if nrm is None else np.hstack([p, nrm])
        with open(path, "wb") as f:
            f.write(head.encode())
            f.write(cols.astype("<f4").tobytes())
        return
    props = "property float x\nproperty float y\nproperty float z\n"
    if nrm is not None:
        props += "property float nx\nproperty float ny\nproperty float nz\n"
    head = f"ply\nformat binary_little_endian 1.0\nelement vertex {len(p)}\n{props}end_header\n"
    cols = p if nrm is None else np.hstack([p, nrm])
    with open(path, "wb") as f:
        f.write(head.encode())
        f.write(cols.astype("<f4").tobytes())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("inp")
    ap.add_argument("out")
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--noise-mm", type=float, default=1.0)
    ap.add_argument("--no-normals", action="store_true")
    ap.add_argument("--format", default="ply", choices=["ply", "xyz", "pcd"])
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    names = sorted(n for n in os.listdir(a.inp) if n.endswith(".ply"))
    for k, name in enumerate(names):
        rng = np.random.default_rng(a.seed * 100_003 + k)
        xyz, faces = read_ply(os.path.join(a.inp, name))
        p, nrm = sample(xyz, faces, a.points, rng)
        p = p + rng.normal(0.0, a.noise_mm * 1e-3, size=p.shape)
        stem = name[:-4]
        write(os.path.join(a.out, f"{stem}.{a.format}"), p, None if a.no_normals else nrm, a.format)
    print(f"{len(names)} clouds of {a.points} points -> {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
