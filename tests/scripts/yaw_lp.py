#!/usr/bin/env python3
"""The oracle of tests/test_yaw_friction.cpp: for each row of a CSV written by the test (a rectangle's
centre, yaw and half-lengths, a ground force, a ZMP, mu, and mrac's interval of vertical moments about the
ZMP and whether any is carried), the interval recomputed as two linear programmes (SciPy's HiGHS) over the four corner forces with a
friction pyramid mu in the rectangle's frame. Prints the largest difference in N m; exit 1 on a row
where one is feasible and the other not."""
import csv, math, sys
import numpy as np
from scipy.optimize import linprog

worst = 0.0
for row in csv.DictReader(open(sys.argv[1])):
    v = {k: float(x) for k, x in row.items()}
    c, s = math.cos(v["yaw"]), math.sin(v["yaw"])
    R = np.array([[c, -s], [s, c]])
    corners = [np.array([v["cx"], v["cy"]]) + R @ np.array([sx * v["X"], sy * v["Y"]])
               for sx in (1, -1) for sy in (1, -1)]
    p = np.array([v["px"], v["py"]])
    f = np.array([v["fx"], v["fy"], v["fz"]])
    mu = v["mu"]
    # variables: per corner the force in the rectangle's frame (t1, t2, n); world force R [t1 t2], n
    n = 12
    A_eq = np.zeros((5, n)); b_eq = np.array([f[0], f[1], f[2], 0.0, 0.0])
    A_ub, b_ub = [], []
    obj = np.zeros(n)
    for i, ci in enumerate(corners):
        r = ci - p
        for k in range(2):  # world x, y of the tangential force: R[:, k] t_k
            A_eq[0, 3 * i + k] = R[0, k]; A_eq[1, 3 * i + k] = R[1, k]
        A_eq[2, 3 * i + 2] = 1.0
        A_eq[3, 3 * i + 2] = r[1]   # moment about p, x: r_y n
        A_eq[4, 3 * i + 2] = -r[0]  # y: -r_x n
        for k in range(2):  # n_z: r_x f_y - r_y f_x
            obj[3 * i + k] = r[0] * R[1, k] - r[1] * R[0, k]
        for k in range(2):
            for sg in (1, -1):
                a = np.zeros(n); a[3 * i + k] = sg; a[3 * i + 2] = -mu; A_ub.append(a); b_ub.append(0.0)
    bounds = [(None, None), (None, None), (0, None)] * 4
    lo = linprog(obj, A_ub=np.array(A_ub), b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    hi = linprog(-obj, A_ub=np.array(A_ub), b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    feasible = lo.status == 0 and hi.status == 0
    if feasible != (v["carried"] == 1):
        print("row %s: LP feasible %s, mrac's interval [%g, %g]" % (row, feasible, v["lo"], v["hi"]))
        sys.exit(1)
    if feasible:
        worst = max(worst, abs(lo.fun - v["lo"]), abs(-hi.fun - v["hi"]))
print("%.3e" % worst)
