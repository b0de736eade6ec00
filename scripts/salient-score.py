#!/usr/bin/env python3
"""Score a method that returns only the landmarks it is sure of (heatkp): per body, how many
landmarks it returned and the share of them within a fraction of the geodesic diameter of
the true landmark of their name. Reads the report.json of `bodymark eval`.

    python3 scripts/salient-score.py REPORT_DIR [--within 0.05]
"""
import argparse
import collections
import json
import os
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", help="a directory written by `bodymark eval`")
    ap.add_argument("--within", type=float, default=0.05, help="fraction of the diameter")
    a = ap.parse_args()
    path = os.path.join(a.report, "report.json")
    try:
        r = json.load(open(path))
    except (OSError, ValueError) as e:
        sys.exit(f"{path}: {e}")
    for m in r["models"]:
        counts, good, total = [], 0, 0
        per = collections.defaultdict(lambda: [0, 0])
        for s in m["per_sample"]:
            n = 0
            for lm in s["landmarks"]:
                e = lm.get("error")
                if e is None:
                    continue
                n += 1
                ok = e["geodesic_norm"] <= a.within
                good += ok
                per[lm["name"]][0] += 1
                per[lm["name"]][1] += ok
            counts.append(n)
            total += n
        bodies = len(counts)
        print(f"{m['label']}: {bodies} bodies, landmarks per body mean {total / max(bodies, 1):.1f} "
              f"min {min(counts) if counts else 0}, bodies with >= 8: {sum(c >= 8 for c in counts)}; "
              f"within {a.within:g} of the diameter: {good}/{total} = {good / max(total, 1):.3f}")
        for name, (n, ok) in sorted(per.items(), key=lambda x: x[1][1] / x[1][0]):
            print(f"  {name:16s} {n:4d} returned, {ok / n:.2f} within")


if __name__ == "__main__":
    main()
