#!/usr/bin/env python3
"""How far the simulated centre of pressure runs past the filtered ZMP where the filter holds it on the
edge of the shrunk support (docs/filter.md "The margin"; the figures of docs/results.md come from this
script on the outputs of scripts/upper_body_study.sh). Needs /usr/bin/python3 with h5py and numpy, and
outputs replayed in MuJoCo (`mrac run --verify` or `mrac verify`).

  /usr/bin/python3 scripts/edge_overshoot.py OUT/*.h5

Per output, up to the first step a sole corner is off the floor in the PD replay (the whole clip when it
stands): the steps whose output ZMP is on the shrunk support's edge (distance within 1e-6 m), which edge
(fore/aft: a toe or heel; lateral: a foot's outer side), how many of them leave one foot under 10 % of
the planned load, and the simulated CoP's overshoot beyond the ZMP along the edge's outward normal
(median, 90th percentile, largest), against the margin; "at the sole edge" counts the steps where the
simulated CoP is within 1 mm of the true support's edge (the foot then pivots). The support is the
first step's (the feet are planted); its edges are taken along the world axes, the stance frame of the
corpus outputs (feet facing x).
"""
import sys
import h5py
import numpy as np

for p in sys.argv[1:]:
    f = h5py.File(p, 'r')
    S = 'verify/filtered/'
    if S + 'cop' not in f:
        print(p, ': no PD replay (verify/filtered)')
        continue
    t = f['time'][:]
    z = f['zmp/output'][:, :2]
    c = f[S + 'cop'][:, :2]
    od = f['zmp/output_distance'][:]
    poly = f['support/polygon'][0].reshape(-1, 2)[:int(f['support/polygon_count'][0])]
    shr = f['support/shrunk'][0].reshape(-1, 2)[:int(f['support/shrunk_count'][0])]
    lc = f[S + 'left_corners'][:]
    rc = f[S + 'right_corners'][:]
    full = max(lc.max(), rc.max())
    bad = np.where((lc < full) | (rc < full))[0]
    n = bad[0] if len(bad) else len(t)
    FL = f['feet/left/force'][:, 2]
    FR = f['feet/right/force'][:, 2]
    margin = poly[:, 0].max() - shr[:, 0].max()
    over, kinds, unloaded = [], {'fore/aft': 0, 'lateral': 0}, 0
    for i in np.where(np.abs(od[:n]) < 1e-6)[0]:
        gaps = [shr[:, 0].max() - z[i, 0], z[i, 0] - shr[:, 0].min(), shr[:, 1].max() - z[i, 1], z[i, 1] - shr[:, 1].min()]
        k = int(np.argmin(gaps))
        kinds['fore/aft' if k < 2 else 'lateral'] += 1
        over.append((c[i] - z[i]).dot([(1, 0), (-1, 0), (0, 1), (0, -1)][k]))
        unloaded += min(FL[i], FR[i]) < 0.1 * (FL[i] + FR[i])
    o = np.array(over) if over else np.zeros(1)
    print('%s: %s %.2f s; on the edge %d steps (fore/aft %d, lateral %d, a foot under 10%% of the load %d); '
          'CoP overshoot median %.1f, p90 %.1f, max %.1f mm (margin %.1f mm); at the sole edge on %d' %
          (p, 'tips at' if len(bad) else 'stands, to', t[n - 1], len(over), kinds['fore/aft'], kinds['lateral'], unloaded,
           1e3 * np.median(o), 1e3 * np.percentile(o, 90), 1e3 * o.max(), 1e3 * margin, int((o >= margin - 1e-3).sum()) if over else 0))
