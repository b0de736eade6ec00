#!/usr/bin/env python3
"""Judge `bodymark segment` on the SHREC'07 meshes from their hand-picked landmarks.

Usage: judge_shrec07.py SHREC07_DIR OUT_DIR
  SHREC07_DIR  the dataset (NN.ply, NN.landmarks.json; never copied)
  OUT_DIR      NN.parts.json and NN.frame.json written by
               `bodymark segment NN.ply -o OUT_DIR/NN.parts.json --frame OUT_DIR/NN.frame.json`

Left/right: every `_l`/`_r` landmark on a limb (toe, heel, knee, knee_inner, fingertip, elbow,
elbow_inner) must lie in a segment of its own side, and of the right limb kind (leg/arm).
Frame (judged against landmark axes, which are themselves approximate):
  up    vs the torso axis crotch -> middle of neck_front/neck_back,
  front vs neck_back -> neck_front and the ear midpoint -> nose_tip (made orthogonal to up),
  left  vs acromion_r -> acromion_l.
Prints a Markdown table and a summary.
"""
import json
import math
import sys
from pathlib import Path

LIMB = {
    "toe": "leg", "heel": "leg", "knee": "leg", "knee_inner": "leg",
    "fingertip": "arm", "elbow": "arm", "elbow_inner": "arm",
}
KIND = {
    "upper_arm": "arm", "forearm": "arm", "hand": "arm",
    "thigh": "leg", "shank": "leg", "foot": "leg",
}


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def add(a, b):
    return [x + y for x, y in zip(a, b)]


def scale(a, s):
    return [x * s for x in a]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def norm(a):
    n = math.sqrt(dot(a, a))
    return scale(a, 1.0 / n) if n > 0 else a


def angle(a, b):
    a, b = norm(a), norm(b)
    return math.degrees(math.acos(max(-1.0, min(1.0, dot(a, b)))))


def orth(a, up):
    return sub(a, scale(up, dot(a, up)))


def main():
    data, out = Path(sys.argv[1]), Path(sys.argv[2])
    rows = []
    for lm_path in sorted(data.glob("*.landmarks.json")):
        stem = lm_path.name.split(".")[0]
        lms = {l["name"]: l for l in json.loads(lm_path.read_text())["landmarks"]}
        parts = json.loads((out / f"{stem}.parts.json").read_text())
        fr = json.loads((out / f"{stem}.frame.json").read_text())
        names, labels = parts["parts"], parts["labels"]
        judged, wrong_side, wrong_kind = 0, [], []
        for base, kind in LIMB.items():
            for side in "lr":
                l = lms.get(f"{base}_{side}")
                if l is None:
                    continue
                lab = labels[l["vertex"]]
                part = names[lab] if lab >= 0 else "none"
                if part[-2:] not in ("_l", "_r"):
                    wrong_kind.append(f"{base}_{side}:{part}")
                    continue
                if KIND[part[:-2]] != kind:
                    wrong_kind.append(f"{base}_{side}:{part}")
                judged += 1
                if part[-1] != side:
                    wrong_side.append(f"{base}_{side}:{part}")
        p = lambda n: lms[n]["position"]
        f = fr["frame"]
        up, front, left = f["up"], f["front"], f["left"]
        torso = sub(scale(add(p("neck_front"), p("neck_back")), 0.5), p("crotch"))
        neck_front = orth(sub(p("neck_front"), p("neck_back")), up)
        face = orth(sub(p("nose_tip"), scale(add(p("ear_l"), p("ear_r")), 0.5)), up)
        shoulders = sub(p("acromion_l"), p("acromion_r"))
        conf = fr["confidence"]
        rows.append({
            "mesh": stem,
            "judged": judged,
            "wrong_side": wrong_side,
            "wrong_kind": wrong_kind,
            "up": angle(up, torso),
            "front_neck": angle(front, neck_front),
            "front_face": angle(front, face),
            "left": angle(left, shoulders),
            "conf": (conf["segmentation"], conf["frame"]),
            "warnings": fr.get("warning_messages", []),
        })
    print("| mesh | limb landmarks judged | wrong side | wrong limb/part | up vs torso | front vs neck | front vs face | left vs shoulders | confidence seg/frame | warnings |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['mesh']} | {r['judged']} | {', '.join(r['wrong_side']) or '–'} | "
            f"{', '.join(r['wrong_kind']) or '–'} | {r['up']:.1f}° | {r['front_neck']:.1f}° | "
            f"{r['front_face']:.1f}° | {r['left']:.1f}° | {r['conf'][0]:.2f}/{r['conf'][1]:.2f} | "
            f"{len(r['warnings'])} |"
        )
    n = len(rows)
    lr_ok = sum(1 for r in rows if not r["wrong_side"])
    lm_total = sum(r["judged"] for r in rows)
    lm_wrong = sum(len(r["wrong_side"]) for r in rows)
    flip = lambda r: r["left"] > 90
    print()
    print(f"bodies with every judged limb landmark on its own side: {lr_ok}/{n}")
    print(f"limb landmarks on the wrong side: {lm_wrong}/{lm_total}; "
          f"on another limb or part: {sum(len(r['wrong_kind']) for r in rows)}")
    print(f"frame left axis within 90° of the shoulders (no mirror): {sum(1 for r in rows if not flip(r))}/{n}")
    for key, lim in (("up", 5), ("up", 15), ("front_neck", 10), ("front_neck", 30), ("front_face", 30), ("left", 15)):
        print(f"{key} within {lim}°: {sum(1 for r in rows if r[key] <= lim)}/{n}, "
              f"median {sorted(r[key] for r in rows)[n // 2]:.1f}°")


if __name__ == "__main__":
    main()
