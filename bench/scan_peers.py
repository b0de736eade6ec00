#!/usr/bin/env python3
"""Scan-size peers: time the Python tools people use on big scans, on the PLY files that
`bodymark bench --scan-sizes ... --scan-dir DIR --json` wrote and timed, and print a Markdown
table with bodymark's figures and the ratios.

Each peer runs in its own process under /usr/bin/time (wall clock and peak resident memory of
the whole process, Python start-up and imports included, as for `bodymark detect`):

- trimesh: `trimesh.load(path)` (default processing: merges duplicate vertices);
- Open3D: `read_triangle_mesh` + `simplify_quadric_decimation` to 2F = 4092 triangles
  (about 2048 vertices on a closed surface, the size of bodymark's working mesh);
- pymeshlab: `load_new_mesh` + `meshing_decimation_quadric_edge_collapse` to 4092 faces.

Usage: scan_peers.py BODYMARK_JSON   (run by bench/scan.sh)
       scan_peers.py --one PEER FILE (one measurement; prints JSON)
"""

import json
import os
import subprocess
import sys
import tempfile
import time

TRIANGLES = 4092


def one(peer, path):
    t0 = time.perf_counter()
    out = {"peer": peer}
    if peer == "trimesh":
        import trimesh

        t = time.perf_counter()
        m = trimesh.load(path)
        out["load_s"] = time.perf_counter() - t
        out["vertices"] = int(len(m.vertices))
    elif peer == "open3d":
        import open3d as o3d

        t = time.perf_counter()
        m = o3d.io.read_triangle_mesh(path)
        out["load_s"] = time.perf_counter() - t
        t = time.perf_counter()
        s = m.simplify_quadric_decimation(target_number_of_triangles=TRIANGLES)
        out["decimate_s"] = time.perf_counter() - t
        out["vertices"] = len(s.vertices)
    elif peer == "pymeshlab":
        import pymeshlab

        ms = pymeshlab.MeshSet()
        t = time.perf_counter()
        ms.load_new_mesh(path)
        out["load_s"] = time.perf_counter() - t
        t = time.perf_counter()
        ms.meshing_decimation_quadric_edge_collapse(targetfacenum=TRIANGLES)
        out["decimate_s"] = time.perf_counter() - t
        out["vertices"] = ms.current_mesh().vertex_number()
    else:
        raise SystemExit(f"unknown peer {peer}")
    out["inside_s"] = time.perf_counter() - t0
    print(json.dumps(out))


def measure(peer, path):
    with tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
        cmd = ["/usr/bin/time", "-f", "%e %M", "-o", tf.name, sys.executable, __file__, "--one", peer, path]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            return {"peer": peer, "error": (p.stderr.strip().splitlines() or ["failed"])[-1]}
        wall, kib = open(tf.name).read().split()[-2:]
    r = json.loads(p.stdout.strip().splitlines()[-1])
    r["wall_s"] = float(wall)
    r["peak_mib"] = int(kib) / 1024
    return r


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--one":
        one(sys.argv[2], sys.argv[3])
        return
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    bm = json.load(open(sys.argv[1]))
    rows = []
    for s in bm["scans"]:
        peers = [measure(p, s["file"]) for p in ("trimesh", "open3d", "pymeshlab")]
        rows.append((s, peers))
    print(f"Machine: {bm['machine']['cpu']} ({bm['machine']['cores']} cores); load before the run {bm['load']};"
          f" {bm['date_utc']} UTC; scans from {bm['base']}.\n")
    print("| scan | tool | what | wall s | peak MiB | vs bodymark detect (wall / memory) |")
    print("|---|---|---|---|---|---|")
    for s, peers in rows:
        name = f"{s['vertices']:,} v"
        st = s["stages"]
        detail = ", ".join(f"{k} {v:.2f}" for k, v in st.items())
        print(f"| {name} | bodymark | `detect` (whole pipeline: {detail}) | {s['wall_s']:.2f} | "
              f"{s['peak_rss_mib']:.0f} | 1 |")
        for p in peers:
            if "error" in p:
                print(f"| {name} | {p['peer']} | failed: {p['error']} | | | |")
                continue
            what = f"load {p['load_s']:.2f}"
            if "decimate_s" in p:
                what += f" + quadric decimation to {TRIANGLES} triangles {p['decimate_s']:.2f}"
            print(f"| {name} | {p['peer']} | {what} | {p['wall_s']:.2f} | {p['peak_mib']:.0f} | "
                  f"{p['wall_s'] / s['wall_s']:.2f}× / {p['peak_mib'] / s['peak_rss_mib']:.2f}× |")
    out = os.environ.get("SCAN_PEERS_JSON")
    if out:
        with open(out, "w") as f:
            json.dump({"bodymark": bm, "peers": [[p for p in ps] for _, ps in rows]}, f, indent=1)


if __name__ == "__main__":
    main()
