#!/usr/bin/env python3
"""Print the summary of a `bodymark eval` report.json as a Markdown table (one row per model)."""
import json
import sys

d = json.load(open(sys.argv[1]))
print("| Variant | Mean (norm) | Median | Max | PCK@0.01 | PCK@0.05 | Swaps | Misses |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for m in d["models"]:
    o = m["overall"]
    g = o["geodesic_norm"]
    print(
        f"| {m['label']} | {g['mean']:.4f} | {g['median']:.4f} | {g['max']:.3f} | "
        f"{o['pck_001']:.3f} | {o['pck_005']:.3f} | {o['swaps']}/{o['swap_checks']} | {o['misses']} |"
    )
