#!/usr/bin/python3
# Compares two mrac .h5 outputs (scripts/compare_builds.sh): every dataset's bytes and attribute, the
# report JSON less its timings; prints SAME or DIFF and what differs.
import sys, json, h5py, numpy as np
def walk(f):
    out = {}
    def visit(name, obj):
        if isinstance(obj, h5py.Dataset): out[name] = obj
    f.visititems(visit)
    return out
a, b = h5py.File(sys.argv[1], 'r'), h5py.File(sys.argv[2], 'r')
da, db = walk(a), walk(b)
bad = []
if set(da) != set(db): bad.append('dataset sets differ: %s' % (set(da) ^ set(db)))
skip = ('seconds', 'version', 'commit', 'time_s', 'wall', 'created', 'build')
for n in sorted(set(da) & set(db)):
    x, y = da[n][()], db[n][()]
    if isinstance(x, bytes) or (hasattr(x, 'dtype') and x.dtype.kind in 'SOU'):
        if n.endswith('report') or n.endswith('json') or 'param' in n:
            try:
                jx = json.loads(x if isinstance(x, (bytes, str)) else x.tobytes()); jy = json.loads(y if isinstance(y, (bytes, str)) else y.tobytes())
                def strip(j):
                    if isinstance(j, dict): return {k: strip(v) for k, v in j.items() if not any(s in k for s in skip)}
                    if isinstance(j, list): return [strip(v) for v in j]
                    return j
                if strip(jx) != strip(jy): bad.append('json differs: ' + n)
                continue
            except Exception as e:
                pass
        if not np.array_equal(np.asarray(x), np.asarray(y)): bad.append('string differs: ' + n)
        continue
    if x.shape != y.shape or x.tobytes() != y.tobytes(): bad.append('dataset differs: %s %s %s' % (n, x.shape, y.shape))
for n in sorted(set(da) & set(db)):
    for k in set(da[n].attrs) | set(db[n].attrs):
        if any(s in k for s in skip): continue
        va, vb = da[n].attrs.get(k), db[n].attrs.get(k)
        if not np.array_equal(np.asarray(va), np.asarray(vb)): bad.append('attr %s/%s' % (n, k))
def strip(j):
    if isinstance(j, dict): return {k: strip(v) for k, v in j.items() if k not in ('timing_s', 'mrac_version', 'created')}
    if isinstance(j, list): return [strip(v) for v in j]
    return j
for k in set(a.attrs) | set(b.attrs):
    if any(s in k for s in skip): continue
    va, vb = a.attrs.get(k), b.attrs.get(k)
    try:
        if strip(json.loads(va)) == strip(json.loads(vb)): continue
    except Exception: pass
    if not np.array_equal(np.asarray(a.attrs.get(k)), np.asarray(b.attrs.get(k))): bad.append('root attr ' + k)
print(('SAME %d datasets' % len(da)) if not bad else 'DIFF\n  ' + '\n  '.join(bad[:20]))
