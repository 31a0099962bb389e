#!/usr/bin/env python3
"""How much of the vertical (yaw) moment friction can carry each mrac output asks for (docs/filter.md
"The yaw moment"; the figures of docs/results.md come from this script on the outputs of
scripts/upper_body_study.sh). Needs /usr/bin/python3 with h5py and numpy (scipy for --lp).

  /usr/bin/python3 scripts/yaw_use.py OUT/*.h5            # Caron et al.'s bound, as yaw_friction.hpp
  /usr/bin/python3 scripts/yaw_use.py --lp OUT/x.h5        # also a linear programme over the corners

Per output: the largest use (the ground wrench's vertical moment about its ZMP over the bound at that
ZMP and force; above 1 friction cannot carry it), when, and how long it is above 1, beside the report's
verdict and PD replay verdict. The support is the first step's polygon (the feet are planted); its
inscribed rectangle is taken along the world axes, which is the stance frame of the corpus outputs
(feet facing x). Friction 0.7 unless --mu. --lp: the largest multiple of the moment that the support's
corners can carry with a friction cone of 8 sides inscribed in Coulomb's (SciPy's HiGHS), every 2nd step.
--feet W: each foot its own rectangle (the sole W m wide, at the hull's outer edges, facing x: the corpus
outputs' planted feet), at the loads and foot ZMPs of the output's distribution: the feet's use (each foot's
vertical moment over its own bound: what the paper's η split asks) and the two-foot use (the net moment
over what the eight corners carry with those loads, the tangential force split freely: SciPy's HiGHS,
every 2nd step; the bound of twoFootYawInterval in yaw_friction.hpp).
"""
import argparse, json, os
import h5py
import numpy as np


def inscribed_rectangle(poly):
    lo, hi = poly.min(0), poly.max(0)
    c, h = (lo + hi) / 2, (hi - lo) / 2
    def inside(p):
        return all((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-12
                   for a, b in zip(poly, np.roll(poly, -1, axis=0)))
    k = 1.0
    while not all(inside(c + np.array([sx * k * h[0], sy * k * h[1]])) for sx in (-1, 1) for sy in (-1, 1)):
        k *= 0.995
    return c, k * h


def net_wrench(f):
    """Net force, ZMP and vertical moment about it, from the output's foot wrenches."""
    Z = f["zmp/output"][:]
    F = f["feet/left/force"][:] + f["feet/right/force"][:]
    nz = f["feet/left/moment_z"][:] + f["feet/right/moment_z"][:]
    for side in ("left", "right"):
        d = f["feet/%s/zmp" % side][:, :2] - Z[:, :2]
        Fs = f["feet/%s/force" % side][:]
        nz = nz + d[:, 0] * Fs[:, 1] - d[:, 1] * Fs[:, 0]
    return F, Z, nz


def caron_use(poly, F, Z, nz, mu):
    c, (X, Y) = inscribed_rectangle(poly)
    dx, dy = Z[:, 0] - c[0], Z[:, 1] - c[1]
    fx, fy, fz = F[:, 0], F[:, 1], F[:, 2]
    tx, ty, lever = dy * fz, -dx * fz, dx * fy - dy * fx
    lo = -mu * (X + Y) * fz + np.abs(Y * fx - mu * tx) + np.abs(X * fy - mu * ty) - lever
    hi = mu * (X + Y) * fz - np.abs(Y * fx + mu * tx) - np.abs(X * fy + mu * ty) - lever
    carried = (fz > 1) & (np.abs(tx) <= Y * fz) & (np.abs(ty) <= X * fz)
    use = np.where(nz > 0, nz / np.maximum(hi, 1e-9), nz / np.minimum(lo, -1e-9))
    return np.where(carried, use, 0.0)


def lp_multiple(corners, f, p, nz, mu, sides=8):
    from scipy.optimize import linprog
    ang = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    g = np.stack([mu * np.cos(np.pi / sides) * np.cos(ang), mu * np.cos(np.pi / sides) * np.sin(ang),
                  np.ones(sides)], axis=1)
    n = len(corners) * sides
    A = np.zeros((6, n + 1))
    for i, (x, y) in enumerate(corners):
        r = np.array([x - p[0], y - p[1], 0.0])
        for j in range(sides):
            A[0:3, i * sides + j] = g[j]
            A[3:6, i * sides + j] = np.cross(r, g[j])
    A[5, n] = -nz
    res = linprog(np.r_[np.zeros(n), -1.0], A_eq=A, b_eq=[f[0], f[1], f[2], 0, 0, 0],
                  bounds=[(0, None)] * (n + 1), method="highs")
    return res.x[-1] if res.status == 0 else 0.0


def foot_rects(poly, width):
    lo, hi = poly.min(0), poly.max(0)
    return [(lo[0], hi[0], lo[1], lo[1] + width), (lo[0], hi[0], hi[1] - width, hi[1])]  # right, left


def rect_interval(b, F, Z, mu):
    c = np.array([(b[0] + b[1]) / 2, (b[2] + b[3]) / 2])
    X, Y = (b[1] - b[0]) / 2, (b[3] - b[2]) / 2
    dx, dy = Z[..., 0] - c[0], Z[..., 1] - c[1]
    fx, fy, fz = F[..., 0], F[..., 1], F[..., 2]
    tx, ty, lever = dy * fz, -dx * fz, dx * fy - dy * fx
    lo = -mu * (X + Y) * fz + np.abs(Y * fx - mu * tx) + np.abs(X * fy - mu * ty) - lever
    hi = mu * (X + Y) * fz - np.abs(Y * fx + mu * tx) - np.abs(X * fy + mu * ty) - lever
    return lo, hi


def feet_use(f, rects, mu):
    use = 0.0
    for side, b in zip(("right", "left"), rects):
        F, Z, m = f["feet/%s/force" % side][:], f["feet/%s/zmp" % side][:], f["feet/%s/moment_z" % side][:]
        lo, hi = rect_interval(b, F, Z, mu)
        u = np.where(m > 0, m / np.maximum(hi, 1e-9), m / np.minimum(lo, -1e-9))
        use = np.maximum(use, np.where(F[:, 2] > 1, u, 0.0))
    return use


def two_feet_bound(rects, fz, zk, fxy, p, mu, sign):
    from scipy.optimize import linprog
    C = [(k, (x, y)) for k, b in enumerate(rects) for x in b[:2] for y in b[2:]]
    n = 3 * len(C)
    A_eq, b_eq, A_ub, b_ub, bounds, obj = [], [], [], [], [], np.zeros(n)
    for k in range(2):
        rows = np.zeros((3, n))
        for i, (kk, (x, y)) in enumerate(C):
            if kk == k:
                rows[:, 3 * i + 2] = [1.0, x - zk[k][0], y - zk[k][1]]
        A_eq += list(rows); b_eq += [fz[k], 0.0, 0.0]
    for j in range(2):
        r = np.zeros(n); r[j::3] = 1.0; A_eq.append(r); b_eq.append(fxy[j])
    for i, (k, (x, y)) in enumerate(C):
        for j in range(2):
            for sg in (1, -1):
                a = np.zeros(n); a[3 * i + j] = sg; a[3 * i + 2] = -mu; A_ub.append(a); b_ub.append(0.0)
        obj[3 * i], obj[3 * i + 1] = -(y - p[1]), x - p[0]
        bounds += [(None, None), (None, None), (0, None if fz[k] > 1e-9 else 0)]
    r = linprog(-sign * obj, A_ub=np.array(A_ub), b_ub=b_ub, A_eq=np.array(A_eq), b_eq=b_eq, bounds=bounds,
                method="highs")
    return None if r.status else -sign * r.fun


ap = argparse.ArgumentParser()
ap.add_argument("outputs", nargs="+")
ap.add_argument("--mu", type=float, default=0.7)
ap.add_argument("--lp", action="store_true")
ap.add_argument("--feet", type=float, default=0.0, metavar="W")
a = ap.parse_args()
for path in a.outputs:
    f = h5py.File(path, "r")
    rep = json.load(open(path[:-3] + ".report.json"))
    verdict = rep.get("verdict") or rep.get("feasibility", {}).get("verdict", "?")
    replay = rep.get("verify", {}).get("filtered", {}).get("verdict", "-")
    poly = f["support/polygon"][0][:2 * int(f["support/polygon_count"][0])].reshape(-1, 2)
    t = f["time"][:]
    F, Z, nz = net_wrench(f)
    use = caron_use(poly, F, Z, nz, a.mu)
    i = int(np.argmax(use))
    line = "%-28s %-26s replay %-6s yaw use %5.2f at %6.2f s, %.3f s above 1" % (
        os.path.basename(path)[:-3], verdict, replay, use[i], t[i], (use > 1).sum() * (t[1] - t[0]))
    if a.lp:
        worst = min(((lp_multiple(poly, F[k], Z[k], nz[k], a.mu), t[k]) for k in range(0, len(t), 2)
                     if F[k, 2] > 1 and abs(nz[k]) > 1e-6), default=(np.inf, 0.0))
        line += "; LP: %.2f of the moment carried at %.2f s" % worst
    if a.feet > 0:
        rects = foot_rects(poly, a.feet)
        fu = feet_use(f, rects, a.mu)
        j = int(np.argmax(fu))
        line += "; feet (eta split) %.2f at %.2f s, %.3f s above 1" % (fu[j], t[j], (fu > 1).sum() * (t[1] - t[0]))
        two = np.zeros(len(t))
        for k in range(0, len(t), 2):
            fz = [f["feet/right/force"][k, 2], f["feet/left/force"][k, 2]]
            if F[k, 2] <= 1 or abs(nz[k]) < 1e-6:
                continue
            zk = [f["feet/right/zmp"][k], f["feet/left/zmp"][k]]
            b = two_feet_bound(rects, fz, zk, F[k, :2], Z[k], a.mu, 1 if nz[k] > 0 else -1)
            two[k] = abs(nz[k]) / max(abs(b), 1e-9) if b is not None and b * nz[k] > 0 else (np.inf if b is None else np.inf)
        j = int(np.argmax(two))
        line += "; two feet %.2f at %.2f s, %.3f s above 1" % (two[j], t[j], 2 * (two > 1).sum() * (t[1] - t[0]))
    print(line)
