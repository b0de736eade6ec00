"""The per-outfit table of reports/clothes/README.md from scripts/clothes-report.sh's work
directory (argument; default scratch/clothes): refusals, left/right swaps, geodesic error (mm)
overall, by pose and by whether the garment covers the landmark (its surface more than 10 mm
from the body's point), upside-down frames (head top off by more than a quarter of the
diameter), and how many bodies got the segmenter's "legs join" warning."""
import json, os, sys, statistics as st
W = sys.argv[1] if len(sys.argv) > 1 else 'scratch/clothes'
OUT = ['none', 'bare', 'tight', 'tshirt+trousers', 'hoodie+trousers', 'tshirt+skirt', 'dress']
rows = []
for o in OUT:
    rep = f'{W}/rep_{o}/report.json'
    if not os.path.exists(rep):
        continue
    m = json.load(open(rep))['models'][0]
    a = m['overall']
    ds = json.load(open(f'{W}/set_{o}/dataset.json'))
    depth = {}
    for s in ds['samples']:
        depth[s['stem']] = s.get('garment_depth_mm', {})
    cov, bare_e, flips, joined, refused = [], [], 0, 0, 0
    pose = {s['stem']: s['pose'] for s in ds['samples']}
    byp = {'a_pose': [], 'relaxed': []}
    n = len(m['per_sample'])
    for s in m['per_sample']:
        d = depth.get(s['stem'], {})
        errs = {l['name']: l['error'] for l in s['landmarks'] if l.get('error')}
        ht = errs.get('head_top')
        if ht and ht['geodesic_norm'] > 0.25:
            flips += 1
        for k, e in errs.items():
            (cov if d.get(k, 0) > 10 else bare_e).append(e['geodesic'] * 1000)
            byp[pose[s['stem']]].append(e['geodesic'] * 1000)
    for f in os.listdir(f'{W}/set_{o}'):
        if f.endswith('.ply'):
            p = f'{W}/pred_{o}/{f[:-4]}.landmarks.json'
            if not os.path.exists(p):
                refused += 1
                continue
            w = json.load(open(p)).get('warnings', [])
            if any('legs join only' in str(x) for x in w):
                joined += 1
    g = a['geodesic_mm']
    med = lambda v: f"{st.median(v):.1f}" if v else '—'
    rows.append((o, n, refused, a['swaps'], a['swap_checks'], g['mean'], g['median'], a['pck_001'], flips, joined, med(bare_e), med(cov), len(cov), med(byp['a_pose']), med(byp['relaxed'])))
print('| outfit | refused | swaps | mean | median | median, A-pose | median, relaxed | PCK@0.01 | upside down | "legs join" warned | median, on skin | median, under the garment (n) |')
print('|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|')
for r in rows:
    print(f'| {r[0]} | {r[2]} | {r[3]}/{r[4]} | {r[5]:.1f} | {r[6]:.1f} | {r[13]} | {r[14]} | {r[7]:.3f} | {r[8]} | {r[9]} | {r[10]} | {r[11]} ({r[12]}) |')
