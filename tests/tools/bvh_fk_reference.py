#!/usr/bin/env python3
"""Independent BVH forward kinematics (python3 stdlib only) for the reference values in tests/test_bvh.cpp.

Reads the raw file text with its own parser (not the C++ reader), composes 3x3 matrices per channel
in the order written (R = R_c1 R_c2 R_c3, degrees), a position channel replacing that OFFSET component,
p_child = p_parent + R_parent * t_child, and prints global joint positions in the file's units.

usage: bvh_fk_reference.py FILE.bvh FRAME JOINT [JOINT...]
"""
import math
import sys


def rot(axis, deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    if axis == 'X':
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if axis == 'Y':
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def matvec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def parse(path):
    lines = open(path, newline='').read().replace('\r', '').split('\n')
    joints, stack, pending = [], [], None
    for n, line in enumerate(lines):
        t = line.split()
        if not t:
            continue
        if t[0] == 'MOTION':
            frames = int(lines[n + 1].split()[-1])
            data = [[float(x) for x in l.split()] for l in lines[n + 3:] if l.strip()]
            assert len(data) == frames
            return joints, data
        if t[0] in ('ROOT', 'JOINT'):
            joints.append({'name': t[1], 'parent': stack[-1] if stack else -1, 'channels': []})
            pending = len(joints) - 1
        elif t[0] == 'End':
            joints.append({'name': joints[stack[-1]]['name'] + '_end', 'parent': stack[-1], 'channels': []})
            pending = len(joints) - 1
        elif t[0] == '{':
            stack.append(pending)
        elif t[0] == '}':
            stack.pop()
        elif t[0] == 'OFFSET':
            joints[stack[-1]]['offset'] = [float(x) for x in t[1:4]]
        elif t[0] == 'CHANNELS':
            joints[stack[-1]]['channels'] = t[2:2 + int(t[1])]
    raise SystemExit('no MOTION')


def global_positions(joints, values):
    k, out = 0, []
    for j in joints:
        t, r = list(j['offset']), [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        for c in j['channels']:
            v = values[k]
            k += 1
            if c.endswith('position'):
                t['XYZ'.index(c[0])] = v
            else:
                r = matmul(r, rot(c[0], v))
        if j['parent'] < 0:
            out.append((r, t))
        else:
            rp, pp = out[j['parent']]
            out.append((matmul(rp, r), [a + b for a, b in zip(pp, matvec(rp, t))]))
    return out


if __name__ == '__main__':
    joints, data = parse(sys.argv[1])
    frame = int(sys.argv[2])
    g = global_positions(joints, data[frame])
    names = [j['name'] for j in joints]
    for name in sys.argv[3:]:
        p = g[names.index(name)][1]
        print('%s frame %d %s: %.9g %.9g %.9g' % (sys.argv[1].split('/')[-1], frame, name, *p))
