#!/usr/bin/env python3
"""Peer comparison of `bodymark measure` (issue 15, deliverable 6).

Compares bodymark's tape-measure definitions with two peers on bodies made by
`bodymark synth` (each body: STEM.ply in metres, z up; STEM.landmarks.json;
STEM.parts.json with per-vertex parts14 labels; STEM.measurements.json with
bodymark's true measurements; and the directory's dataset.json with each body's
phenotype):

1. trimesh plane sections (always run). For the key girths the script takes the
   plane bodymark's definition uses (from the true landmarks) and computes with
   trimesh + scipy:
     raw_all    sum of the lengths of every section loop of the whole mesh
                (what a naive "slice and measure" tool reports),
     raw_near   length of the one loop nearest the body part (a naive tool that
                at least picks the right loop),
     hull_near  convex-hull perimeter of that loop (tape, no part restriction),
     raw_part   section length restricted to the faces of the right part(s)
                (parts.json labels, face label = majority of its corners),
     hull_part  convex-hull perimeter of the part-restricted section: bodymark's
                definition,
   all at bodymark's plane (definitions of bodymark commit 9140072), which for
   three girths comes from a level search (narrowest waist within 2% of stature
   of the waist landmarks, widest hip within 4% of the trochanters, widest calf
   from 15% to 55% of knee->ankle; steps of 0.4% of stature or 5% of the shank,
   and bodymark's "bridged < 15%" preference, reproduced here); for those
   hull_part_landmark_level is the tape at the landmarks' own level (no search).
   Planes are taken in bodymark synth's measuring frame (the skeleton's torso
   frame from dataset.json, not the world z axis). Each is compared with the true
   value in STEM.measurements.json.

2. clad-body 0.6.1 (with --clad; needs torch, anny 0.6.2 and clad-body in the
   environment). clad-body measures an `AnnyBody`: an anny-topology mesh plus the
   anny rigged model (skinning weights, vertex loops) and the posed bone heads and
   tails. Two runs per body:
     mesh   our posed PLY put into anny's vertex order (bodymark's 13,348-vertex
            skin is anny's 13,718-vertex default mesh without the eyes and the
            tongue, both in ascending template order; the missing 370 vertices
            are placed by their bone's rigid motion), with the anny model made
            from the body's phenotype (dataset.json) and the posed bones
            estimated by a rigid (Kabsch) fit, per bone, of anny's rest-pose
            vertices to ours;
     params clad-body's own `load_anny_from_params` (anny forward pass in
            clad-body's A-pose) from the same phenotype and local changes: a
            different pose of the same body shape.
   Slow keys (sleeve length, shoulder width; clad group C) are left out unless
   --clad-all is given. clad-body 0.6.1 passes the legacy pose parameterization
   "root_relative_world" to anny's forward pass, which anny 0.6.2 rejects
   (NotImplementedError); the script maps it to "local-bone", the equivalent
   anny's deprecation note names. It also writes waist_loop.csv: anny's waist
   loop (clad-body's waist_cm) on our bodies, split into level and shape effects.

Bodies:
    BODYMARK_ASSETS=assets/anny target/release/bodymark synth --count 20 \
        --seed 17 --poses a_pose,relaxed --out scratch/s15/peers/bodies2 -q

Usage (from the repository root; a venv with numpy, scipy, trimesh and, for
--clad, clad-body, anny, torch, roma):
    python scripts/measure-peers.py BODIES_DIR --out OUT_DIR [--clad [--clad-all]]
        [--limit N] [--waist-loop] [--summary-only]

Writes OUT_DIR/sections.csv (one row per body and girth), OUT_DIR/clad.csv (one
row per body and clad key, with --clad), OUT_DIR/waist_loop.csv (with --clad or
--waist-loop) and OUT_DIR/summary.md (mean ± SD [max |.|] of peer − bodymark
over the bodies). Only numpy, scipy, trimesh (and clad-body with its anny/torch
extra) are used. The write-up is reports/measure/peers.md.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

# parts14 label indices (the names are checked against each parts.json)
PARTS14 = ["head", "torso", "upper_arm_l", "upper_arm_r", "forearm_l", "forearm_r",
           "hand_l", "hand_r", "thigh_l", "thigh_r", "shank_l", "shank_r",
           "foot_l", "foot_r"]
TORSO, THIGH, SHANK, HEAD = 1, {"l": 8, "r": 9}, {"l": 10, "r": 11}, 0


# ---------------------------------------------------------------------------
# reading a synth body
# ---------------------------------------------------------------------------

class SynthBody:
    def __init__(self, root: str, sample: dict):
        stem = sample["stem"]
        self.stem = stem
        world = trimesh.load(os.path.join(root, stem + ".ply"), process=False)
        self.world = world
        # bodymark synth measures its truth in the skeleton's torso frame (generator.rs
        # torso_frame_of): up from the hips' middle to the shoulders' middle (joint heads of
        # upperleg01 and upperarm01), left along the hips made orthogonal to up,
        # front = left x up. Measuring coordinates: x front, y left, z up, metres.
        j = {k: np.asarray(v, float) for k, v in sample["joints"].items()}
        up = (j["upperarm01.L"] + j["upperarm01.R"]) / 2 - (j["upperleg01.L"] + j["upperleg01.R"]) / 2
        up /= np.linalg.norm(up)
        left = j["upperleg01.L"] - j["upperleg01.R"]
        left -= up * left.dot(up)
        left /= np.linalg.norm(left)
        front = np.cross(left, up)
        self.frame = np.vstack([front, left, up])  # rows: measuring axes in world coordinates
        self.tilt_deg = float(np.degrees(np.arccos(np.clip(up[2], -1, 1))))
        self.mesh = trimesh.Trimesh(vertices=np.asarray(world.vertices, float) @ self.frame.T,
                                    faces=np.asarray(world.faces), process=False)
        parts = json.load(open(os.path.join(root, stem + ".parts.json")))
        if parts["parts"] != PARTS14:
            raise SystemExit(f"{stem}: unexpected parts14 names {parts['parts']}")
        self.vlabel = np.asarray(parts["labels"], dtype=np.int64)
        lms = json.load(open(os.path.join(root, stem + ".landmarks.json")))["landmarks"]
        self.lm = {l["name"]: np.asarray(l["position"], float) @ self.frame.T for l in lms}
        ms = json.load(open(os.path.join(root, stem + ".measurements.json")))["measurements"]
        self.truth = {m["name"]: m["value"] for m in ms}
        v = np.asarray(self.mesh.vertices, float)
        self.floor = float(v[:, 2].min())
        # bodymark: stature = highest head vertex above the floor
        self.stature = float(v[self.vlabel == HEAD, 2].max() - self.floor)
        f = np.asarray(self.mesh.faces)
        self.flabel = majority(self.vlabel[f])
        # per-part centroid and principal axis (as bodymark's part_axis)
        self.axis = {}
        for l in range(14):
            p = v[self.vlabel == l]
            if len(p) >= 20:
                c = p.mean(0)
                w, vec = np.linalg.eigh(np.cov((p - c).T, bias=True))
                self.axis[l] = (c, vec[:, np.argmax(w)])
        self._sub = {}

    def z(self, p):
        return float(p[2] - self.floor)

    def submesh(self, labels):
        key = tuple(sorted(labels))
        if key not in self._sub:
            keep = np.nonzero(np.isin(self.flabel, key))[0]
            self._sub[key] = self.mesh.submesh([keep], append=True, repair=False)
        return self._sub[key]


def majority(l3: np.ndarray) -> np.ndarray:
    """bodymark's face label: the label two corners share, else the first corner's."""
    out = l3[:, 0].copy()
    same12 = (l3[:, 1] == l3[:, 2]) & (l3[:, 1] >= 0)
    out[same12] = l3[same12, 1]
    return out


# ---------------------------------------------------------------------------
# sections, tapes
# ---------------------------------------------------------------------------

def plane_basis(n):
    n = n / np.linalg.norm(n)
    hint = np.array([1.0, 0.0, 0.0])
    u = hint - n * hint.dot(n)
    if np.linalg.norm(u) < 1e-9:
        u = np.array([0.0, 1.0, 0.0]) - n * n[1]
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def loops(mesh, origin, normal):
    """Section polylines of `mesh` by the plane: list of (points (k,3), closed)."""
    path = mesh.section(plane_origin=origin, plane_normal=normal)
    if path is None:
        return []
    out = []
    # entity points, not path.discrete (which skips open chains in trimesh 5)
    for e in path.entities:
        idx = np.asarray(e.points)
        d = np.asarray(path.vertices[idx], float)
        if len(d) < 2:
            continue
        closed = len(d) > 2 and (idx[0] == idx[-1] or np.linalg.norm(d[0] - d[-1]) < 1e-12)
        out.append((d[:-1] if closed else d, closed))
    return out


def poly_len(pts, closed):
    l = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    if closed and len(pts) > 2:
        l += float(np.linalg.norm(pts[0] - pts[-1]))
    return l


def hull_tape(pieces, normal):
    """Convex-hull perimeter (m) of the pieces' points in the plane, and the length of
    the hull edges that span gaps (bodymark's `bridged`)."""
    if not pieces:
        return None, None
    u, v = plane_basis(normal)
    pts = np.vstack([p for p, _ in pieces])
    owner, arc, plen, closed = [], [], [], []
    for k, (p, c) in enumerate(pieces):
        a = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        owner += [k] * len(p)
        arc += list(a)
        plen.append(poly_len(p, c))
        closed.append(c)
    xy = np.column_stack([pts @ u, pts @ v])
    try:
        h = ConvexHull(xy)
    except Exception:
        return None, None
    hv = h.vertices
    per = 0.0
    bridged = 0.0
    for i in range(len(hv)):
        a, b = hv[i], hv[(i + 1) % len(hv)]
        chord = float(np.linalg.norm(xy[a] - xy[b]))
        per += chord
        follows = False
        if owner[a] == owner[b]:
            d = abs(arc[a] - arc[b])
            along = min(d, plen[owner[a]] - d) if closed[owner[a]] else d
            follows = along <= 1.05 * chord + 1e-12
        if not follows:
            bridged += chord
    return per, bridged


def near_pieces(pieces, anchor, radius):
    return [(p, c) for p, c in pieces
            if np.min(np.linalg.norm(p - anchor, axis=1)) <= radius]


def nearest_piece(pieces, anchor):
    if not pieces:
        return None
    d = [np.linalg.norm(p.mean(0) - anchor) for p, _ in pieces]
    return pieces[int(np.argmin(d))]


def all_methods(b: SynthBody, origin, normal, labels, anchor, radius):
    """Every method at one plane; lengths in mm."""
    whole = loops(b.mesh, origin, normal)
    part = near_pieces(loops(b.submesh(labels), origin, normal), anchor, radius)
    r = {}
    r["raw_all"] = 1000 * sum(poly_len(p, c) for p, c in whole) if whole else math.nan
    nb = nearest_piece(whole, anchor)
    r["raw_near"] = 1000 * poly_len(*nb) if nb else math.nan
    hn, _ = hull_tape([nb], normal) if nb else (None, None)
    r["hull_near"] = 1000 * hn if hn else math.nan
    r["raw_part"] = 1000 * sum(poly_len(p, c) for p, c in part) if part else math.nan
    hp, br = hull_tape(part, normal)
    r["hull_part"] = 1000 * hp if hp else math.nan
    r["_bridged"] = 1000 * br if br is not None else math.nan
    r["_origin"] = np.asarray(origin, float)
    return r


def horizontal(b: SynthBody, z, labels):
    """bodymark's horizontal tape set-up at height z (above the floor)."""
    v = b.mesh.vertices
    band = 0.02 * b.stature
    sel = (b.vlabel == TORSO) & (np.abs(v[:, 2] - b.floor - z) < band)
    c = v[sel].mean(0) if sel.any() else v[b.vlabel == TORSO].mean(0)
    origin = np.array([c[0], c[1], z + b.floor])
    return origin, np.array([0.0, 0.0, 1.0]), labels, origin, 0.3 * b.stature


def search(b, setups, largest):
    """bodymark's pick(): the widest/narrowest hull_part tape among the set-ups, preferring
    tapes that bridge less than 15% of their length. Returns (methods at the pick)."""
    cands = []
    for s in setups:
        part = near_pieces(loops(b.submesh(s[2]), s[0], s[1]), s[3], s[4])
        hp, br = hull_tape(part, s[1])
        if hp:
            cands.append((hp, br, s))
    if not cands:
        return None
    good = [c for c in cands if c[1] < 0.15 * c[0]] or cands
    best = max(good, key=lambda c: c[0]) if largest else min(good, key=lambda c: c[0])
    return all_methods(b, *best[2])


def limb_setup(b, part, frm, to, s):
    c, a = b.axis[part]
    if np.dot(to - frm, a) < 0:
        a = -a
    anchor = c + a * s
    return anchor, a, [part], anchor, 0.09 * b.stature


def at(b, part, frm, to, p):
    c, a = b.axis[part]
    if np.dot(to - frm, a) < 0:
        a = -a
    return float(np.dot(p - c, a))


GIRTHS = ["chest_girth", "bust_girth", "under_bust_girth", "waist_girth", "high_hip_girth",
          "hip_girth", "thigh_girth_l", "thigh_girth_r", "calf_girth_l", "calf_girth_r"]


def section_girths(b: SynthBody):
    """{girth: (fixed-plane methods, searched methods or None)}."""
    h = b.stature
    L = b.lm
    mid = lambda x, y: (L[x] + L[y]) / 2
    out = {}
    step = 0.004 * h

    def hsearch(z0, half, labels, largest):
        k = int(math.ceil(half / step))
        return search(b, [horizontal(b, z0 + i * step, labels) for i in range(-k, k + 1)], largest)

    zax = b.z(mid("axilla_l", "axilla_r")) - 0.01 * h
    out["chest_girth"] = (all_methods(b, *horizontal(b, zax, [TORSO])), None)
    # bust at the nipples' level; under-bust 4% of stature below it (bodymark 9140072)
    zn = b.z(mid("nipple_l", "nipple_r"))
    out["bust_girth"] = (all_methods(b, *horizontal(b, zn, [TORSO])), None)
    out["under_bust_girth"] = (all_methods(b, *horizontal(b, zn - 0.04 * h, [TORSO])), None)
    zw = b.z(mid("waist_l", "waist_r"))
    waist = hsearch(zw, 0.02 * h, [TORSO], False)
    out["waist_girth"] = (all_methods(b, *horizontal(b, zw, [TORSO])), waist)
    hips = [TORSO, THIGH["l"], THIGH["r"]]
    zh = b.z(mid("hip_l", "hip_r"))
    # bodymark: halfway between the level the waist search picked and the trochanters
    wz = b.z(waist["_origin"]) if waist is not None else zw
    out["high_hip_girth"] = (all_methods(b, *horizontal(b, (wz + zh) / 2, hips)), None)
    out["hip_girth"] = (all_methods(b, *horizontal(b, zh, hips)),
                        hsearch(zh, 0.04 * h, hips, True))
    for s in "lr":
        knee = mid(f"knee_{s}", f"knee_inner_{s}")
        cr = L["crotch"]
        t = at(b, THIGH[s], cr, knee, cr) + 0.03 * h
        out[f"thigh_girth_{s}"] = (all_methods(b, *limb_setup(b, THIGH[s], cr, knee, t)), None)
        ank = L[f"ankle_{s}"]
        sk, sa = at(b, SHANK[s], knee, ank, knee), at(b, SHANK[s], knee, ank, ank)
        setups = [limb_setup(b, SHANK[s], knee, ank, sk + 0.05 * k * (sa - sk)) for k in range(3, 12)]
        # the calf's "landmark level": 30% of the way down (clad-body's fallback level)
        out[f"calf_girth_{s}"] = (all_methods(b, *limb_setup(b, SHANK[s], knee, ank, sk + 0.30 * (sa - sk))),
                                  search(b, setups, True))
    return out


# ---------------------------------------------------------------------------
# clad-body
# ---------------------------------------------------------------------------

CLAD_TO_BODYMARK = {
    # clad key: (bodymark measurement(s) averaged, note)
    "height_cm": ["stature"],
    "bust_cm": ["bust_girth"],
    "underbust_cm": ["under_bust_girth"],
    "waist_cm": ["waist_girth"],
    "hip_cm": ["hip_girth"],
    "thigh_cm": ["thigh_girth_l", "thigh_girth_r"],
    "knee_cm": ["knee_girth_l", "knee_girth_r"],
    "calf_cm": ["calf_girth_l", "calf_girth_r"],
    "upperarm_cm": ["upper_arm_girth_l", "upper_arm_girth_r"],
    "wrist_cm": ["wrist_girth_l", "wrist_girth_r"],
    "neck_cm": ["neck_girth"],
    "inseam_cm": ["crotch_height"],
    "crotch_length_cm": ["crotch_length"],
    "back_neck_to_waist_cm": ["back_neck_to_waist"],
    "shoulder_width_cm": ["shoulder_breadth"],
    "sleeve_length_cm": ["arm_length_l", "arm_length_r"],
    "volume_m3": ["body_volume"],
    "mass_kg": ["mass"],
    "stomach_cm": [],
    "front_rise_cm": [],
    "back_rise_cm": [],
    "shirt_length_cm": [],
    "bmi": [],
    "body_fat_pct": [],
    "belly_depth_cm": [],
}


def clad_unit(key):
    """Factor from the clad value to bodymark's unit (mm, L, kg)."""
    if key.endswith("_cm"):
        return 10.0
    if key == "volume_m3":
        return 1000.0
    return 1.0


class CladRunner:
    def __init__(self, all_keys=False):
        import torch  # noqa: F401
        import anny  # noqa: F401
        import clad_body
        from clad_body.measure import REGISTRY
        self.torch = torch
        self.anny = anny
        # clad-body 0.6.1 calls anny's forward with pose_parameterization=
        # "root_relative_world", a name anny 0.6.2 accepts only in create_fullbody_model()
        # (its deprecation note: "use 'local-bone' with bone_orientation=
        # 'blender-rootidentity'", which create_fullbody_model's defaults already give);
        # forward() raises NotImplementedError. Map the legacy name at call time.
        from anny.models.phenotype import Anny
        if not getattr(Anny.forward, "_peers_shim", False):
            orig = Anny.forward

            def forward(self_, *a, pose_parameterization=None, **k):
                if pose_parameterization in ("root_relative", "root_relative_world"):
                    pose_parameterization = "local-bone"
                return orig(self_, *a, pose_parameterization=pose_parameterization, **k)
            forward._peers_shim = True
            Anny.forward = forward
        self.keys = sorted(REGISTRY) if all_keys else sorted(
            k for k in REGISTRY if k not in ("shoulder_width_cm", "sleeve_length_cm"))
        self.version = getattr(clad_body, "__version__", None)

    def model_for(self, local_names):
        return self.anny.create_fullbody_model(
            all_phenotypes=True, triangulate_faces=True,
            local_changes=list(local_names) or False,
        ).to(dtype=self.torch.float32, device="cpu")

    @staticmethod
    def params_of(sample):
        ph = dict(sample["phenotype"])
        local = ph.pop("local", {}) or {}
        p = {k: float(v) for k, v in ph.items()}
        if local:
            p["_local_changes"] = {k: float(v) for k, v in local.items()}
        return p

    def measure_params(self, sample):
        from clad_body.load import load_anny_from_params
        from clad_body.measure import measure
        body = load_anny_from_params(self.params_of(sample))
        return measure(body, only=self.keys, device="cpu")

    def measure_mesh(self, sample, b: SynthBody):
        """clad-body on our posed mesh (see the module docstring)."""
        torch = self.torch
        from clad_body.load.anny import AnnyBody
        from clad_body.measure import measure
        params = self.params_of(sample)
        local = params.get("_local_changes", {})
        model = self.model_for(local.keys())
        pk = {l: torch.tensor([params[l]], dtype=torch.float32)
              for l in model.phenotype_labels if l in params}
        lk = {l: torch.tensor([v], dtype=torch.float32) for l, v in local.items()}
        n = model.bone_count
        ident = torch.eye(4).expand(1, n, 4, 4).clone()
        with torch.no_grad():
            out = model(pose_parameters=ident, phenotype_kwargs=pk, local_changes_kwargs=lk,
                        return_bone_ends=True)
        rest = out["vertices"][0].double().numpy()
        heads = out["bone_heads"][0].double().numpy()
        tails = out["bone_tails"][0].double().numpy()
        faces = model.faces.cpu().numpy().astype(np.int64)
        base = model.base_mesh_vertex_indices.cpu().numpy()
        ours = np.asarray(b.world.vertices, float)  # world frame, z up
        nv = len(ours)
        # anny's reduced mesh and bodymark's skin are both in ascending template (hm08)
        # order; bodymark's skin drops the eyes and tongue (the helper vertices, last in hm08)
        if not (np.all(np.diff(base) > 0) and len(base) - nv == 370):
            raise RuntimeError("unexpected anny vertex layout")
        ofaces = np.asarray(b.world.faces)
        af = faces[(faces < nv).all(1)]
        same = set(map(tuple, np.sort(af, 1))) == set(map(tuple, np.sort(ofaces, 1)))
        # per bone: rigid fit of anny's rest vertices (weight >= 0.5) onto our posed ones
        vbw = model.vertex_bone_weights.cpu().double().numpy()
        vbi = model.vertex_bone_indices.cpu().numpy()
        T = {}
        resid = []
        parents = ([int(x) for x in model.bone_parents]
                   if hasattr(model, "bone_parents") else None)
        for j in range(n):
            w = np.where(vbi[:nv] == j, vbw[:nv], 0).sum(1)
            sel = w >= 0.5
            if sel.sum() >= 6:
                R, t, e = kabsch(rest[:nv][sel], ours[sel])
                T[j] = (R, t)
                resid.append(e)
        def motion(k):
            """The rigid motion of bone k, or of its nearest ancestor with skin."""
            while k not in T and parents is not None and int(parents[k]) >= 0:
                k = int(parents[k])
            return T.get(k, (np.eye(3), np.zeros(3)))
        posed_h = np.zeros_like(heads)
        posed_t = np.zeros_like(tails)
        for j in range(n):
            R, t = motion(j)  # head and tail move with their bone
            posed_h[j] = heads[j] @ R.T + t
            posed_t[j] = tails[j] @ R.T + t
        # our skin is anny's vertices [0, nv); the eyes and tongue follow their bone
        full = rest.copy()
        full[:nv] = ours
        dom = vbi[np.arange(len(vbi)), vbw.argmax(1)]
        for i in range(nv, len(full)):
            R, t = motion(int(dom[i]))
            full[i] = rest[i] @ R.T + t
        model._last_bone_heads = torch.from_numpy(posed_h[None].astype(np.float32))
        model._last_bone_tails = torch.from_numpy(posed_t[None].astype(np.float32))
        model._last_phenotype_kwargs = pk
        model._last_local_changes_kwargs = lk
        v = full.astype(np.float32)
        v[:, 2] -= v[:, 2].min()
        cxy = (v[:, :2].max(0) + v[:, :2].min(0)) / 2
        v[:, 0] -= cxy[0]
        v[:, 1] -= cxy[1]
        body = AnnyBody(vertices=v, faces=faces.astype(np.int32), source=b.stem,
                        phenotype_params=params, phenotype_kwargs=pk, local_changes_kwargs=lk,
                        _model=model, _xy_offset=(-cxy).astype(np.float32))
        m = measure(body, only=self.keys, device="cpu")
        info = {"faces_match": same, "kabsch_rms_mm_median": 1000 * float(np.median(resid)),
                "kabsch_rms_mm_max": 1000 * float(np.max(resid))}
        return m, info


def waist_loop_rows(samples, bodies):
    """Why clad-body's waist differs: anny's waist (Anthropometry.waist_circumference, which
    clad-body reports as waist_cm) is the polyline through 46 fixed template vertices. For each
    body: that loop on our mesh (length, level and height span in bodymark's torso frame), the
    convex hull of the loop seen from above, bodymark's hull tape of the torso at the loop's
    mean level, and bodymark's own waist (level picked by its narrowest-section search)."""
    import anny
    model = anny.create_fullbody_model(all_phenotypes=True, triangulate_faces=True,
                                       local_changes=False)
    idx = np.asarray(anny.Anthropometry(model).waist_vertex_indices)
    out = []
    for s in samples:
        b = SynthBody(bodies, s)
        if idx.max() >= len(b.mesh.vertices):
            raise RuntimeError("waist loop outside bodymark's skin")
        q = np.asarray(b.mesh.vertices)[idx]  # torso frame, metres
        ring = np.vstack([q, q[:1]])
        loop = 1000 * float(np.linalg.norm(np.diff(ring, axis=0), axis=1).sum())
        hull2 = ConvexHull(q[:, :2])
        zl = float(q[:, 2].mean() - b.floor)
        at_loop = all_methods(b, *horizontal(b, zl, [TORSO]))["hull_part"]
        h = b.stature
        zw = b.z((b.lm["waist_l"] + b.lm["waist_r"]) / 2)
        step = 0.004 * h
        k = int(math.ceil(0.02 * h / step))
        w = search(b, [horizontal(b, zw + i * step, [TORSO]) for i in range(-k, k + 1)], False)
        out.append({
            "stem": s["stem"], "pose": s["pose"],
            "loop_len_mm": loop,
            "loop_hull_top_mm": 1000 * float(hull2.area),
            "loop_level_mm": 1000 * zl,
            "loop_z_span_mm": 1000 * float(np.ptp(q[:, 2])),
            "torso_hull_at_loop_level_mm": at_loop,
            "bodymark_waist_level_mm": 1000 * b.z(w["_origin"]) if w else math.nan,
            "bodymark_waist_landmarks_level_mm": 1000 * zw,
            "bodymark_waist_girth_mm": b.truth.get("waist_girth", math.nan),
        })
    return out


def kabsch(a, b):
    ca, cb = a.mean(0), b.mean(0)
    H = (a - ca).T @ (b - cb)
    U, S, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    D = np.diag([1.0, 1.0, d])
    R = Vt.T @ D @ U.T
    t = cb - ca @ R.T
    e = float(np.sqrt(np.mean(np.sum((a @ R.T + t - b) ** 2, axis=1))))
    return R, t, e


# ---------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------

def fmt(x, nd=1):
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


METHODS = ["raw_all", "raw_near", "hull_near", "raw_part", "hull_part"]
# clad-body reports 0 when a search finds nothing (no arm contour, no crotch, ...)
CLAD_SIGNED = {"belly_depth_cm"}


def stats(d):
    d = np.asarray(d, float)
    d = d[~np.isnan(d)]
    if not len(d):
        return "—"
    sd = f" ± {d.std(ddof=1):.1f}" if len(d) > 1 else ""
    return f"{d.mean():+.1f}{sd} [{np.abs(d).max():.1f}]"


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k, v in r.items():
            try:
                r[k] = float(v) if v != "" else math.nan
            except ValueError:
                pass
    return rows


def summary(out, nbodies, bodies_name):
    rows = read_csv(os.path.join(out, "sections.csv"))
    md = ["# measure-peers summary", "",
          f"{nbodies} bodies from `{bodies_name}`; trimesh {trimesh.__version__}, "
          f"numpy {np.__version__}. Cells: mean ± SD [max |.|] of peer − bodymark truth.", "",
          "## trimesh plane sections (mm)", "",
          "All methods at bodymark's plane (after its level search, where the definition has "
          "one); the last column is hull_part at the landmarks' level, without the search.", "",
          "| girth | truth (mean) | " + " | ".join(METHODS + ["hull_part_landmark_level"]) + " |",
          "|---|---|" + "---|" * (len(METHODS) + 1)]
    for g in GIRTHS:
        rs = [r for r in rows if r["girth"] == g]
        tr = np.array([r["truth_mm"] for r in rs])
        cells = [stats(np.array([r[k] for r in rs]) - tr)
                 for k in METHODS + ["hull_part_landmark_level"]]
        md.append(f"| {g} | {np.nanmean(tr):.1f} | " + " | ".join(cells) + " |")
    cpath = os.path.join(out, "clad.csv")
    if os.path.exists(cpath):
        crow = read_csv(cpath)
        keys = sorted({r["clad_key"] for r in crow})
        md += ["", "## clad-body (mm; L for volume, kg for mass)", "",
               "Failures (clad-body returned 0: its search found nothing) are counted and left "
               "out of the differences.", "",
               "| clad key | bodymark | truth (mean) | clad mesh (mean) | mesh fails | mesh − truth "
               "| clad params (mean) | params fails | params − truth | mesh − params |",
               "|---|---|---|---|---|---|---|---|---|---|"]
        for key in keys:
            rs = [r for r in crow if r["clad_key"] == key]
            tr = np.array([r["truth"] for r in rs])
            cm = np.array([r["clad_mesh"] for r in rs])
            cp = np.array([r["clad_params"] for r in rs])
            if key not in CLAD_SIGNED:
                fm, fp = ~(cm > 0), ~(cp > 0)
                cm = np.where(fm, np.nan, cm)
                cp = np.where(fp, np.nan, cp)
            else:
                fm, fp = np.isnan(cm), np.isnan(cp)
            bm = rs[0]["bodymark"] if isinstance(rs[0]["bodymark"], str) else "—"
            md.append(
                f"| {key} | {bm} | {fmt(np.nanmean(tr)) if not np.isnan(tr).all() else '—'} | "
                f"{fmt(np.nanmean(cm))} | {int(fm.sum())} | {stats(cm - tr)} | {fmt(np.nanmean(cp))} | "
                f"{int(fp.sum())} | {stats(cp - tr)} | {stats(cm - cp)} |")
        # by pose, the girths
        md += ["", "### clad mesh − truth by pose (mm)", "",
               "| clad key | a_pose | relaxed |", "|---|---|---|"]
        for key in keys:
            rs = [r for r in crow if r["clad_key"] == key]
            if np.isnan([r["truth"] for r in rs]).all():
                continue
            cells = []
            for pose in ("a_pose", "relaxed"):
                d = [r["clad_mesh"] - r["truth"] for r in rs
                     if r["pose"] == pose and (r["clad_mesh"] > 0 or key in CLAD_SIGNED)]
                n = sum(1 for r in rs if r["pose"] == pose)
                cells.append(f"{stats(d)} (n={len(d)}/{n})")
            md.append(f"| {key} | " + " | ".join(cells) + " |")
    wpath = os.path.join(out, "waist_loop.csv")
    if os.path.exists(wpath):
        wl = read_csv(wpath)
        col = lambda k: np.array([r[k] for r in wl])
        truth = col("bodymark_waist_girth_mm")
        md += ["", "### anny's waist loop (clad-body's waist_cm) on our bodies (mm)", "",
               "| quantity | mean ± SD [max abs] |", "|---|---|",
               f"| loop polyline length − bodymark waist girth | {stats(col('loop_len_mm') - truth)} |",
               f"| loop hull seen from above − bodymark waist girth | {stats(col('loop_hull_top_mm') - truth)} |",
               f"| bodymark torso hull at the loop's mean level − bodymark waist girth | "
               f"{stats(col('torso_hull_at_loop_level_mm') - truth)} |",
               f"| loop mean level − bodymark waist level (its search) | "
               f"{stats(col('loop_level_mm') - col('bodymark_waist_level_mm'))} |",
               f"| loop height span (not planar) | {stats(col('loop_z_span_mm'))} |",
               f"| bodymark waist level (search) − waist landmarks level | "
               f"{stats(col('bodymark_waist_level_mm') - col('bodymark_waist_landmarks_level_mm'))} |"]
    text = "\n".join(md) + "\n"
    open(os.path.join(out, "summary.md"), "w").write(text)
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bodies")
    ap.add_argument("--out", required=True)
    ap.add_argument("--clad", action="store_true", help="also run clad-body")
    ap.add_argument("--clad-all", action="store_true",
                    help="clad-body: also shoulder width and sleeve length (slow)")
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--waist-loop", action="store_true",
                    help="only write waist_loop.csv (anny's waist loop on our bodies; needs anny)")
    ap.add_argument("--summary-only", action="store_true",
                    help="only rewrite summary.md from the CSVs in --out")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    ds = json.load(open(os.path.join(args.bodies, "dataset.json")))
    samples = ds["samples"][: args.limit or None]
    name = os.path.basename(os.path.normpath(args.bodies))
    if args.summary_only:
        print(summary(args.out, len(samples), name))
        return

    def write_waist_loop():
        wl = waist_loop_rows(samples, args.bodies)
        with open(os.path.join(args.out, "waist_loop.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, list(wl[0].keys()))
            w.writeheader()
            for r in wl:
                w.writerow({k: (fmt(v, 2) if isinstance(v, float) else v) for k, v in r.items()})
    if args.waist_loop:
        write_waist_loop()
        print(summary(args.out, len(samples), name))
        return

    rows = []
    t0 = time.time()
    for s in samples:
        b = SynthBody(args.bodies, s)
        for g, (fixed, srch) in section_girths(b).items():
            r = {"stem": s["stem"], "pose": s["pose"], "girth": g,
                 "truth_mm": b.truth.get(g, math.nan)}
            at = srch if srch else fixed  # bodymark's plane (its level search where it has one)
            for k in METHODS:
                r[k] = at[k]
            r["hull_part_landmark_level"] = fixed["hull_part"] if srch else math.nan
            rows.append(r)
        print(f"sections {s['stem']} ({time.time() - t0:.0f} s)", file=sys.stderr)
    cols = ["stem", "pose", "girth", "truth_mm"] + METHODS + ["hull_part_landmark_level"]
    with open(os.path.join(args.out, "sections.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (fmt(v, 2) if isinstance(v, float) else v) for k, v in r.items()})

    if args.clad:
        cr = CladRunner(all_keys=args.clad_all)
        crow = []
        for s in samples:
            b = SynthBody(args.bodies, s)
            t1 = time.time()
            mm, info = cr.measure_mesh(s, b)
            t2 = time.time()
            mp = cr.measure_params(s)
            t3 = time.time()
            for key in cr.keys:
                names = CLAD_TO_BODYMARK.get(key, [])
                tv = [b.truth[n] for n in names if n in b.truth]
                crow.append({
                    "stem": s["stem"], "pose": s["pose"], "clad_key": key,
                    "bodymark": "+".join(names),
                    "truth": float(np.mean(tv)) if tv else math.nan,
                    "clad_mesh": float(mm.get(key, math.nan)) * clad_unit(key),
                    "clad_params": float(mp.get(key, math.nan)) * clad_unit(key),
                    "faces_match": info["faces_match"],
                    "kabsch_rms_mm_median": info["kabsch_rms_mm_median"],
                    "kabsch_rms_mm_max": info["kabsch_rms_mm_max"],
                })
            print(f"clad {s['stem']}: mesh {t2 - t1:.1f} s, params {t3 - t2:.1f} s, "
                  f"faces match {info['faces_match']}, bone fit rms median "
                  f"{info['kabsch_rms_mm_median']:.2f} mm max {info['kabsch_rms_mm_max']:.2f} mm",
                  file=sys.stderr)
        with open(os.path.join(args.out, "clad.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, list(crow[0].keys()))
            w.writeheader()
            for r in crow:
                w.writerow({k: (fmt(v, 3) if isinstance(v, float) else v) for k, v in r.items()})
        write_waist_loop()
    print(summary(args.out, len(samples), name))


if __name__ == "__main__":
    main()
