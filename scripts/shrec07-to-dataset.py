#!/usr/bin/env python3
"""Turn a copy of the SHREC'07 watertight humans (with the BIM benchmark's hand-picked landmarks)
into a bodymark dataset directory (docs: ../shared/docs/evaluation.md).

Usage:
    python3 scripts/shrec07-to-dataset.py SRC OUT [--symlink] [--force]

SRC holds the meshes (STEM.ply / .off / .obj) and one landmark file per mesh, either
  * STEM.landmarks.json already in bodymark's schema (the copy the project is given), with
    catalog names or BIM indices/names as `name`, or
  * STEM.txt / STEM.vts: one landmark per line, "BIM_INDEX VERTEX" or "BIM_INDEX X Y Z"
    (or just "VERTEX" per line, in BIM order),
and optionally a dataset.json (subjects). OUT (e.g. scratch/data/shrec07) gets STEM.<mesh ext>
(copied, or symlinked with --symlink), STEM.landmarks.json with catalog names, and a
dataset.json naming the subject of each sample and the name mapping used. Only the standard
library is needed. Nothing is written into the repository: the meshes and landmarks are under
an academic licence.

Name mapping (BIM benchmark index -> bodymark catalog name; the catalog column "used by" in
docs/landmarks.md lists the same indices). BIM 23/24 have no catalog landmark and are dropped.
The script also checks the left/right convention: `_l`/`_r` is the subject's own side. On each
body it builds a frame from the landmarks themselves (front = heel -> toe, up = feet -> head_top,
subject's right = front x up) and reports any pair that lies on the wrong side; with more
than half the pairs on the wrong side of a body it swaps that body's pairs and says so.
"""
import argparse
import json
import os
import re
import shutil
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
CATALOG_RS = os.path.join(ROOT, "crates", "data", "src", "catalog.rs")

# BIM benchmark landmark index -> catalog name (BIM numbers its 36 landmarks 0..35).
BIM = {
    0: "toe_r", 1: "toe_l", 2: "heel_r", 3: "heel_l", 4: "knee_r", 5: "knee_l",
    6: "knee_inner_r", 7: "knee_inner_l", 8: "waist_r", 9: "waist_l", 10: "crotch",
    11: "fingertip_r", 12: "fingertip_l", 13: "elbow_r", 14: "elbow_l",
    15: "elbow_inner_r", 16: "elbow_inner_l", 17: "acromion_r", 18: "acromion_l",
    19: "axilla_r", 20: "axilla_l", 21: "nipple_r", 22: "nipple_l",
    25: "neck_front", 26: "neck_back", 27: "eye_r", 28: "eye_l", 29: "nose_tip", 30: "mouth",
    31: "ear_r", 32: "ear_l", 33: "head_top", 34: "hip_r", 35: "hip_l",
}
MESH_EXTS = (".ply", ".off", ".obj", ".stl")


def catalog_names():
    """The 44 landmark names of crates/data/src/catalog.rs (mid!(...) and pair!(...) entries)."""
    with open(CATALOG_RS, encoding="utf-8") as f:
        text = f.read()
    names = []
    for kind, a, b in re.findall(r'(mid|pair)!\(\s*"([a-z_]+)",\s*"([^"]*)"', text):
        names.append(a)
        if kind == "pair":
            names.append(b)
    if len(names) != 44:
        sys.exit(f"{CATALOG_RS}: expected 44 landmark names, found {len(names)}")
    return set(names)


def to_catalog(name, names, where):
    """A catalog name for a landmark name or BIM index found in a file."""
    if name in names:
        return name
    key = str(name).strip()
    if re.fullmatch(r"(bim[_ ]?)?\d+", key, re.IGNORECASE):
        idx = int(re.sub(r"\D", "", key))
        if idx in BIM:
            return BIM[idx]
        if 0 <= idx <= 35:
            return None  # a BIM landmark with no catalog counterpart
    sys.exit(f"{where}: unknown landmark name '{name}' (not in the catalog nor a BIM index)")


def read_ply_vertices(path):
    """Vertex positions of an ASCII or binary PLY (x, y, z as the first three properties)."""
    import struct

    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline()
            if not line:
                sys.exit(f"{path}: PLY header has no end_header")
            line = line.decode("ascii", "replace").strip()
            header.append(line)
            if line == "end_header":
                break
        fmt = next((h.split()[1] for h in header if h.startswith("format")), None)
        count, props, in_vertex = 0, [], False
        for h in header:
            p = h.split()
            if p[:2] == ["element", "vertex"]:
                count, in_vertex = int(p[2]), True
            elif p and p[0] == "element":
                in_vertex = False
            elif in_vertex and p[0] == "property":
                props.append(p[1])
        codes = {"float": "f", "float32": "f", "double": "d", "float64": "d", "int": "i",
                 "int32": "i", "uint": "I", "uint32": "I", "short": "h", "ushort": "H",
                 "char": "b", "uchar": "B", "int8": "b", "uint8": "B", "int16": "h",
                 "uint16": "H"}
        out = []
        if fmt == "ascii":
            for _ in range(count):
                v = f.readline().split()
                out.append([float(v[0]), float(v[1]), float(v[2])])
            return out
        order = "<" if fmt == "binary_little_endian" else ">"
        rec = struct.Struct(order + "".join(codes[p] for p in props))
        for _ in range(count):
            v = rec.unpack(f.read(rec.size))
            out.append([float(v[0]), float(v[1]), float(v[2])])
        return out


def read_off_obj_vertices(path):
    """Vertex positions of an OFF or OBJ file (ASCII)."""
    out = []
    with open(path, encoding="utf-8", errors="replace") as f:
        if path.endswith(".obj"):
            for line in f:
                if line.startswith("v "):
                    out.append([float(x) for x in line.split()[1:4]])
            return out
        tokens = [t for line in f for t in line.split("#")[0].split()]
    if tokens and tokens[0].upper().endswith("OFF"):
        tokens = tokens[1:]
    nv = int(tokens[0])
    return [[float(tokens[3 + 3 * i + k]) for k in range(3)] for i in range(nv)]


def vertices_of(mesh_path):
    if mesh_path.endswith(".ply"):
        return read_ply_vertices(mesh_path)
    return read_off_obj_vertices(mesh_path)


def read_landmarks(src, stem, mesh_path, names):
    """(catalog name, record) pairs of one sample, and the units its file states."""
    js = os.path.join(src, stem + ".landmarks.json")
    if os.path.exists(js):
        with open(js, encoding="utf-8") as f:
            try:
                data = json.load(f)
            except json.JSONDecodeError as e:
                sys.exit(f"{js}: not valid JSON: {e}")
        if not isinstance(data.get("landmarks"), list):
            sys.exit(f"{js}: no 'landmarks' list")
        out = []
        for i, rec in enumerate(data["landmarks"]):
            if "name" not in rec or "position" not in rec:
                sys.exit(f"{js}: landmark {i} lacks 'name' or 'position'")
            name = to_catalog(rec["name"], names, js)
            if name is not None:
                out.append((name, dict(rec, name=name)))
        return out, data.get("units", "unknown")
    for ext in (".txt", ".vts"):
        path = os.path.join(src, stem + ext)
        if not os.path.exists(path):
            continue
        verts = None
        out = []
        with open(path, encoding="utf-8") as f:
            rows = [line.split() for line in f if line.strip() and not line.startswith("#")]
        for k, row in enumerate(rows):
            if len(row) == 1:
                bim, rest = k, row
            else:
                bim, rest = int(row[0]), row[1:]
            name = to_catalog(str(bim), names, path)
            if name is None:
                continue
            if len(rest) == 1:
                verts = verts or vertices_of(mesh_path)
                vi = int(rest[0])
                if not 0 <= vi < len(verts):
                    sys.exit(f"{path}: line {k + 1}: vertex {vi} out of range ({len(verts)})")
                out.append((name, {"name": name, "position": verts[vi], "vertex": vi}))
            elif len(rest) == 3:
                out.append((name, {"name": name, "position": [float(x) for x in rest]}))
            else:
                sys.exit(f"{path}: line {k + 1}: expected 'INDEX VERTEX' or 'INDEX X Y Z'")
        return out, "unknown"
    sys.exit(f"{src}: no landmark file for mesh {os.path.basename(mesh_path)}")


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def side_check(stem, lms):
    """Pairs whose `_r` member is not on the subject's right, by a frame from the landmarks."""
    p = {n: r["position"] for n, r in lms}
    need = ["toe_l", "toe_r", "heel_l", "heel_r", "head_top"]
    if any(n not in p for n in need):
        return None
    mid = lambda a, b: [(a[i] + b[i]) / 2 for i in range(3)]  # noqa: E731
    toe, heel = mid(p["toe_l"], p["toe_r"]), mid(p["heel_l"], p["heel_r"])
    front, up = sub(toe, heel), sub(p["head_top"], heel)
    right = cross(front, up)
    wrong, pairs = [], 0
    for n in p:
        if n.endswith("_r") and n[:-2] + "_l" in p:
            pairs += 1
            if dot(sub(p[n], p[n[:-2] + "_l"]), right) < 0:
                wrong.append(n[:-2])
    return wrong, pairs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("src", help="directory with the SHREC'07 meshes and landmark files")
    ap.add_argument("out", help="dataset directory to write (e.g. scratch/data/shrec07)")
    ap.add_argument("--symlink", action="store_true", help="link the meshes instead of copying")
    ap.add_argument("--force", action="store_true", help="write into a non-empty OUT")
    a = ap.parse_args()
    names = catalog_names()
    if not os.path.isdir(a.src):
        sys.exit(f"{a.src}: not a directory")
    if os.path.isdir(a.out) and os.listdir(a.out) and not a.force:
        sys.exit(f"{a.out}: exists and is not empty (use --force to write into it)")
    os.makedirs(a.out, exist_ok=True)
    subjects = {}
    ds_path = os.path.join(a.src, "dataset.json")
    if os.path.exists(ds_path):
        with open(ds_path, encoding="utf-8") as f:
            for s in json.load(f).get("samples", []):
                if "subject" in s:
                    subjects[s["stem"]] = s["subject"]
    meshes = sorted(f for f in os.listdir(a.src) if f.lower().endswith(MESH_EXTS))
    if not meshes:
        sys.exit(f"{a.src}: no mesh files ({', '.join(MESH_EXTS)})")
    samples, counts, swapped = [], {}, []
    for fname in meshes:
        stem = os.path.splitext(fname)[0]
        src_mesh = os.path.join(a.src, fname)
        lms, units = read_landmarks(a.src, stem, src_mesh, names)
        seen = set()
        for n, _ in lms:
            if n in seen:
                sys.exit(f"{a.src}: {stem}: landmark {n} given twice")
            seen.add(n)
        check = side_check(stem, lms)
        if check is not None:
            wrong, pairs = check
            if wrong and 2 * len(wrong) > pairs:
                swap = {}
                for n, _ in lms:
                    if n.endswith("_l") or n.endswith("_r"):
                        swap[n] = n[:-2] + ("_r" if n.endswith("_l") else "_l")
                lms = [(swap.get(n, n), dict(r, name=swap.get(n, n))) for n, r in lms]
                swapped.append(stem)
                print(f"{stem}: left/right was the viewer's; swapped every pair", file=sys.stderr)
            elif wrong:
                print(f"{stem}: on the wrong side (kept): {', '.join(wrong)}", file=sys.stderr)
        dst_mesh = os.path.join(a.out, fname)
        if os.path.lexists(dst_mesh):
            os.remove(dst_mesh)
        if a.symlink:
            os.symlink(os.path.abspath(src_mesh), dst_mesh)
        else:
            shutil.copyfile(src_mesh, dst_mesh)
        recs = [r for _, r in lms]
        for n, _ in lms:
            counts[n] = counts.get(n, 0) + 1
        with open(os.path.join(a.out, stem + ".landmarks.json"), "w", encoding="utf-8") as f:
            json.dump({"mesh": fname, "units": units, "landmarks": recs}, f, indent=1)
            f.write("\n")
        samples.append({"stem": stem, "subject": subjects.get(stem, stem)})
    dataset = {
        "name": "shrec07",
        "samples": samples,
        "source": "SHREC'07 watertight humans with the BIM benchmark's landmarks, converted by "
                  "scripts/shrec07-to-dataset.py (BIM index -> catalog name table in the script). "
                  "Academic use only: never commit these files.",
        "landmark_counts": counts,
        "swapped_left_right": swapped,
    }
    with open(os.path.join(a.out, "dataset.json"), "w", encoding="utf-8") as f:
        json.dump(dataset, f, indent=1)
        f.write("\n")
    print(f"{len(samples)} samples, {len(counts)} landmark names "
          f"({sum(counts.values())} landmarks) written to {a.out}")


if __name__ == "__main__":
    main()
