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


ap = argparse.ArgumentParser()
ap.add_argument("outputs", nargs="+")
ap.add_argument("--mu", type=float, default=0.7)
ap.add_argument("--lp", action="store_true")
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
    print(line)
