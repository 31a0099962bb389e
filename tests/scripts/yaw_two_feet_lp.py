#!/usr/bin/env python3
"""The oracle of YawFriction.TwoFeetIntervalEqualsTheLinearProgramme (tests/test_yaw_friction.cpp): for
each row of a CSV written by the test (two feet, each a rectangle's centre, yaw and half-lengths, its
normal force and ZMP; the net tangential force and ZMP; mu; mrac's interval of vertical moments about the
net ZMP and whether any is carried), the interval recomputed as two linear programmes (SciPy's HiGHS) over
the eight corner forces: each foot's corners carry its normal force with its ZMP, the tangential forces
sum to the net one, a friction pyramid mu in each foot's frame. Prints the largest difference in N m;
exit 1 on a row where one is feasible and the other not."""
import csv, math, sys
import numpy as np
from scipy.optimize import linprog

worst = 0.0
for row in csv.DictReader(open(sys.argv[1])):
    v = {k: float(x) for k, x in row.items()}
    p = np.array([v["px"], v["py"]])
    mu = v["mu"]
    feet = []
    for k in ("R", "L"):
        c, s = math.cos(v["yaw" + k]), math.sin(v["yaw" + k])
        R = np.array([[c, -s], [s, c]])
        centre = np.array([v["cx" + k], v["cy" + k]])
        corners = [centre + R @ np.array([sx * v["X" + k], sy * v["Y" + k]]) for sx in (1, -1) for sy in (1, -1)]
        feet.append((R, corners, v["fz" + k], np.array([v["zx" + k], v["zy" + k]])))
    n = 24  # per corner: tangential (t1, t2) in its foot's frame, normal n
    A_eq, b_eq, A_ub, b_ub = [], [], [], []
    obj = np.zeros(n)
    bounds = []
    rows_t = [np.zeros(n), np.zeros(n)]
    for kf, (R, corners, fz, z) in enumerate(feet):
        rn, rx, ry = np.zeros(n), np.zeros(n), np.zeros(n)
        for i, ci in enumerate(corners):
            j = 3 * (4 * kf + i)
            rn[j + 2] = 1.0
            rx[j + 2] = ci[1] - z[1]  # moment about the foot ZMP, x: r_y n
            ry[j + 2] = -(ci[0] - z[0])
            r = ci - p
            for k in range(2):
                rows_t[0][j + k] = R[0, k]
                rows_t[1][j + k] = R[1, k]
                obj[j + k] = r[0] * R[1, k] - r[1] * R[0, k]
                for sg in (1, -1):
                    a = np.zeros(n); a[j + k] = sg; a[j + 2] = -mu; A_ub.append(a); b_ub.append(0.0)
            bounds += [(None, None), (None, None), (0, None)]
        A_eq += [rn, rx, ry]; b_eq += [fz, 0.0, 0.0]
    A_eq += rows_t; b_eq += [v["fx"], v["fy"]]
    args = dict(A_ub=np.array(A_ub), b_ub=b_ub, A_eq=np.array(A_eq), b_eq=b_eq, bounds=bounds, method="highs")
    lo = linprog(obj, **args)
    hi = linprog(-obj, **args)
    feasible = lo.status == 0 and hi.status == 0
    if feasible != (v["carried"] == 1):
        print("row %s: LP feasible %s, mrac's interval [%g, %g]" % (row, feasible, v["lo"], v["hi"]))
        sys.exit(1)
    if feasible:
        worst = max(worst, abs(lo.fun - v["lo"]), abs(-hi.fun - v["hi"]))
print("%.3e" % worst)
