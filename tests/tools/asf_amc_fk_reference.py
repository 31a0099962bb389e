#!/usr/bin/env python3
"""Independent ASF/AMC forward kinematics (python3 stdlib only) for the reference values in
tests/test_asf_amc.cpp.

Bone-tip formulation (as in the CMU mocapPlayer and CalciferZh's AMCParser, unlike the C++ reader's
joint offsets): G_root = Rz Ry Rx(root rx ry rz), tip_root = root position; for a bone b with
parent p: G_b = G_p C_b M_b C_b^T and tip_b = tip_p + length_b * G_b * direction_b, where
C_b = Rz(az) Ry(ay) Rx(ax) from the axis line and M_b the dof rotations applied in the order listed
(rx ry rz → Rz Ry Rx); directions are normalised (the file rounds them to 6 digits). Prints bone tips in file units (CMU: 1/0.45 inch).

usage: asf_amc_fk_reference.py FILE.asf FILE.amc FRAME(1-based) BONE [BONE...]
"""
import math
import sys


def rot(axis, rad):
    c, s = math.cos(rad), math.sin(rad)
    if axis == 0:
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if axis == 1:
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def mm(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mv(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def tr(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def read_asf(path):
    bones, hierarchy, section, cur = {}, {}, None, None
    for line in open(path):
        t = line.split('#')[0].replace('(', ' ').replace(')', ' ').split()
        if not t:
            continue
        if t[0].startswith(':'):
            section = t[0]
            continue
        if section == ':bonedata':
            if t[0] == 'begin':
                cur = {'dof': []}
            elif t[0] == 'end':
                bones[cur['name']] = cur
            elif t[0] == 'name':
                cur['name'] = t[1]
            elif t[0] == 'direction':  # a unit vector written to 6 digits: normalised, as the C++ reader does
                d = [float(x) for x in t[1:4]]
                n = math.sqrt(sum(x * x for x in d))
                cur['direction'] = [x / n for x in d]
            elif t[0] == 'length':
                cur['length'] = float(t[1])
            elif t[0] == 'axis':
                ang = [math.radians(float(x)) for x in t[1:4]]
                assert t[4] == 'XYZ'
                cur['C'] = mm(rot(2, ang[2]), mm(rot(1, ang[1]), rot(0, ang[0])))
            elif t[0] == 'dof':
                cur['dof'] = ['xyz'.index(d[1]) for d in t[1:]]
        elif section == ':hierarchy' and t[0] not in ('begin', 'end'):
            for c in t[1:]:
                hierarchy[c] = t[0]
    return bones, hierarchy


def read_frame(path, frame):
    values, current = {}, None
    for line in open(path):
        t = line.split()
        if not t or t[0].startswith('#') or t[0].startswith(':'):
            continue
        if len(t) == 1 and t[0].isdigit():
            current = int(t[0])
            continue
        if current == frame:
            values[t[0]] = [float(x) for x in t[1:]]
    return values


def tips(bones, hierarchy, values):
    r = values['root']
    g = {'root': mm(rot(2, math.radians(r[5])), mm(rot(1, math.radians(r[4])), rot(0, math.radians(r[3]))))}
    tip = {'root': r[0:3]}

    def solve(name):
        if name in tip:
            return
        parent = hierarchy[name]
        solve(parent)
        b = bones[name]
        m = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        for axis, v in zip(b['dof'], values.get(name, [])):
            m = mm(rot(axis, math.radians(v)), m)
        g[name] = mm(g[parent], mm(b['C'], mm(m, tr(b['C']))))
        tip[name] = [a + b['length'] * d for a, d in zip(tip[parent], mv(g[name], b['direction']))]

    for name in bones:
        solve(name)
    return tip


if __name__ == '__main__':
    bones, hierarchy = read_asf(sys.argv[1])
    t = tips(bones, hierarchy, read_frame(sys.argv[2], int(sys.argv[3])))
    for name in sys.argv[4:]:
        print('frame %s tip of %s: %.9g %.9g %.9g' % (sys.argv[3], name, *t[name]))
