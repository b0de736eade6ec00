#!/usr/bin/env python3
"""Make the data sets of the experiments: symlinks to the first N bodies of a `bodymark synth`
directory plus a dataset.json restricted to them.

    python3 reports/phds/experiments/subsets.py   # scratch/exp/train120 (first 120 of train300)
"""
import json
import os

for src, dst, n in [
    ("scratch/data/train300", "scratch/exp/train120", 120),
]:
    os.makedirs(dst, exist_ok=True)
    d = json.load(open(f"{src}/dataset.json"))
    d["samples"] = d["samples"][:n]
    d["count"] = n
    stems = {s["stem"] for s in d["samples"]}
    for f in os.listdir(src):
        t = os.path.join(dst, f)
        if f.split(".")[0] in stems and not os.path.exists(t):
            os.symlink(os.path.abspath(os.path.join(src, f)), t)
    json.dump(d, open(f"{dst}/dataset.json", "w"), indent=1)
    print(dst, len(stems), "bodies")
