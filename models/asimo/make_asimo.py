#!/usr/bin/env python3
"""Generate mrac's bundled ASIMO-class humanoid: asimo.urdf and asimo.json (this directory).

    python3 models/asimo/make_asimo.py          # writes both files, runs every check
    python3 models/asimo/make_asimo.py --check  # runs the checks, fails if the files are stale

The model is mrac's approximation of a 2005 "new ASIMO"-class robot, written from Honda's public
overall figures only (130 cm, 54 kg, 34 DoF, about 45 cm across the shoulders). Every link length,
mass, inertia and joint limit below is our own plausible choice, not Honda data.

Conventions (see docs/robots.md):
  * zero posture = standing straight, arms hanging, every link frame aligned with the torso frame
    (URDF convention: x forward, y left, z up); all joint origins have rpy = 0;
  * the right side is built first; the left side is its mirror image in the x-z plane: positions
    y -> -y, joint axes (ax, ay, az) -> (-ax, ay, -az). Equal angles on both sides therefore give a
    mirror-symmetric posture, and both sides share the same limits;
  * pitch joints turn about +y (positive tips the far end of a hanging limb backwards: knee
    flexion > 0, hip/shoulder flexion < 0, elbow flexion < 0, ankle dorsiflexion < 0);
    roll joints: positive = abduction (limb away from the body); yaw joints: positive = outward
    (external) rotation; hand joints: positive = closing.

Standard library only. The generator asserts the total mass, that every inertia is positive
definite and satisfies the triangle inequality, that the model is a tree with 34 revolute joints,
the standing height, flat and level soles in the standing posture, and that no two non-ignored
collision capsules are closer than 1 cm in the zero and in the standing posture.
"""

import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
URDF_PATH = os.path.join(HERE, "asimo.urdf")
JSON_PATH = os.path.join(HERE, "asimo.json")

TOTAL_MASS = 54.0
HEIGHT = 1.30
MIN_CLEARANCE = 0.01

# ---------------------------------------------------------------------------------------------
# Dimensions (metres). Heights in the zero posture, measured from the sole plane:
#   sole 0 | ankle 0.08 | knee 0.38 | hip centre 0.68 | torso origin 0.74 | waist (chest origin)
#   0.84 | shoulders 1.03 | neck yaw 1.07 | neck pitch/roll 1.10 | top of head 1.30
# ---------------------------------------------------------------------------------------------
ANKLE_HEIGHT = 0.08          # ankle joint centre above the sole
SHANK = 0.30                 # knee -> ankle
THIGH = 0.30                 # hip centre -> knee
HIP_Y = 0.0775               # hip yaw axes 0.155 m apart
HIP_Z = -0.06                # hip centre below the torso origin
WAIST_Z = 0.10               # waist yaw joint above the torso origin
SHOULDER_Y = 0.185           # shoulder centres 0.37 m apart (0.45 m across the upper arms)
SHOULDER_Z = 0.19            # shoulder centre above the waist joint
NECK_Z = 0.23                # neck yaw joint above the waist joint
NECK_PITCH_Z = 0.03          # neck pitch/roll centre above the neck yaw joint
HEAD_TOP = 0.20              # top of the head above the neck pitch/roll centre
UPPER_ARM = 0.23             # shoulder centre -> elbow
FOREARM = 0.22               # elbow -> wrist centre
PALM_CENTRE = 0.05           # wrist centre -> palm centre
KNUCKLES = 0.09              # wrist centre -> finger joint
SOLE_X = (-0.09, 0.13)       # sole extent along x, relative to the ankle (0.22 m long)
SOLE_Y = 0.06                # sole half width (0.12 m wide)


# ---------------------------------------------------------------------------------------------
# Small vector / matrix helpers (3-vectors as lists, 3x3 matrices as lists of rows)
# ---------------------------------------------------------------------------------------------
def vadd(a, b):
    return [a[i] + b[i] for i in range(3)]


def vsub(a, b):
    return [a[i] - b[i] for i in range(3)]


def vscale(a, s):
    return [a[i] * s for i in range(3)]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a):
    return math.sqrt(dot(a, a))


def matmul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def matvec(A, v):
    return [dot(A[i], v) for i in range(3)]


def eye():
    return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def axis_angle(axis, q):
    """Rotation matrix of angle q about the unit axis (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(q), math.sin(q)
    C = 1.0 - c
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


def sym_eigenvalues(I):
    """Eigenvalues of a symmetric 3x3 matrix (closed form, ascending)."""
    p1 = I[0][1] ** 2 + I[0][2] ** 2 + I[1][2] ** 2
    q = (I[0][0] + I[1][1] + I[2][2]) / 3.0
    if p1 == 0.0:
        return sorted([I[0][0], I[1][1], I[2][2]])
    p2 = sum((I[i][i] - q) ** 2 for i in range(3)) + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    B = [[(I[i][j] - (q if i == j else 0.0)) / p for j in range(3)] for i in range(3)]
    detB = (B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1])
            - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0])
            + B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0]))
    r = max(-1.0, min(1.0, detB / 2.0))
    phi = math.acos(r) / 3.0
    e1 = q + 2.0 * p * math.cos(phi)
    e3 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    e2 = 3.0 * q - e1 - e3
    return sorted([e1, e2, e3])


# ---------------------------------------------------------------------------------------------
# Solid-body inertias (about the body's own centre, link axes)
# ---------------------------------------------------------------------------------------------
def box_inertia(m, sx, sy, sz):
    return [[m * (sy * sy + sz * sz) / 12.0, 0.0, 0.0],
            [0.0, m * (sx * sx + sz * sz) / 12.0, 0.0],
            [0.0, 0.0, m * (sx * sx + sy * sy) / 12.0]]


def cylinder_inertia(m, r, length, axis):
    """Solid cylinder along 'x', 'y' or 'z'."""
    a = m * r * r / 2.0
    b = m * (3.0 * r * r + length * length) / 12.0
    d = {"x": (a, b, b), "y": (b, a, b), "z": (b, b, a)}[axis]
    return [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]


class Part:
    """A solid primitive of a link: mass, centre (link frame), shape for inertia and visual."""

    def __init__(self, mass, centre, shape, size):
        self.mass = mass
        self.centre = list(centre)
        self.shape = shape            # "box" (sx, sy, sz) or "cylinder" (r, length, axis)
        self.size = size

    def inertia(self):
        if self.shape == "box":
            return box_inertia(self.mass, *self.size)
        return cylinder_inertia(self.mass, *self.size)


def composite(parts):
    """Mass, COM and inertia about the COM of a set of solid parts (parallel-axis theorem)."""
    m = sum(p.mass for p in parts)
    c = [sum(p.mass * p.centre[i] for p in parts) / m for i in range(3)]
    I = [[0.0] * 3 for _ in range(3)]
    for p in parts:
        Ip = p.inertia()
        d = vsub(p.centre, c)
        dd = dot(d, d)
        for i in range(3):
            for j in range(3):
                I[i][j] += Ip[i][j] + p.mass * ((dd if i == j else 0.0) - d[i] * d[j])
    return m, c, I


# ---------------------------------------------------------------------------------------------
# Model description
# ---------------------------------------------------------------------------------------------
class Link:
    def __init__(self, name, parts=None):
        self.name = name
        self.parts = parts or []      # empty: massless fixed frame (no <inertial>)


class Joint:
    def __init__(self, name, jtype, parent, child, xyz, axis=None, lower=0.0, upper=0.0,
                 effort=0.0, velocity=0.0):
        self.name = name
        self.type = jtype
        self.parent = parent
        self.child = child
        self.xyz = list(xyz)
        self.axis = list(axis) if axis else None
        self.lower, self.upper, self.effort, self.velocity = lower, upper, effort, velocity


X, Y, Z = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]
NX, NZ = [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]


def box(m, centre, sx, sy, sz):
    return Part(m, centre, "box", (sx, sy, sz))


def cyl(m, centre, r, length, axis):
    return Part(m, centre, "cylinder", (r, length, axis))


def right_arm():
    """Right arm, shoulder centre at the chest. Right-side axes: roll -x, yaw -z, pitch +y."""
    L, J = [], []
    L.append(Link("r_shoulder_pitch_link", [cyl(0.4, [0, 0, 0], 0.045, 0.08, "y")]))
    L.append(Link("r_shoulder_roll_link", [box(0.4, [0, 0, -0.02], 0.07, 0.07, 0.07)]))
    L.append(Link("r_upper_arm", [cyl(1.4, [0, 0, -0.115], 0.042, 0.20, "z")]))
    L.append(Link("r_forearm", [cyl(0.9, [0, 0, -0.10], 0.038, 0.19, "z")]))
    L.append(Link("r_wrist_yaw_link", [box(0.25, [0, 0, 0.01], 0.05, 0.05, 0.05)]))
    L.append(Link("r_wrist_pitch_link", [box(0.15, [0, 0, 0], 0.04, 0.04, 0.04)]))
    L.append(Link("r_hand", [box(0.35, [0, 0, -0.045], 0.08, 0.03, 0.09)]))
    L.append(Link("r_thumb", [box(0.05, [0, 0, -0.02], 0.02, 0.02, 0.05)]))
    L.append(Link("r_fingers", [box(0.10, [0, 0, -0.03], 0.07, 0.025, 0.06)]))
    sh = [0.0, -SHOULDER_Y, SHOULDER_Z]
    J.append(Joint("r_shoulder_pitch", "revolute", "chest", "r_shoulder_pitch_link", sh, Y,
                   -3.0, 1.0, 50.0, 6.0))
    J.append(Joint("r_shoulder_roll", "revolute", "r_shoulder_pitch_link", "r_shoulder_roll_link",
                   [0, 0, 0], NX, -0.35, 2.8, 50.0, 6.0))
    J.append(Joint("r_shoulder_yaw", "revolute", "r_shoulder_roll_link", "r_upper_arm",
                   [0, 0, 0], NZ, -1.6, 1.6, 30.0, 6.0))
    J.append(Joint("r_elbow", "revolute", "r_upper_arm", "r_forearm", [0, 0, -UPPER_ARM], Y,
                   -2.5, 0.0, 40.0, 6.0))
    J.append(Joint("r_wrist_yaw", "revolute", "r_forearm", "r_wrist_yaw_link", [0, 0, -FOREARM],
                   NZ, -1.6, 1.6, 15.0, 8.0))
    J.append(Joint("r_wrist_pitch", "revolute", "r_wrist_yaw_link", "r_wrist_pitch_link",
                   [0, 0, 0], Y, -1.2, 1.2, 12.0, 8.0))
    J.append(Joint("r_wrist_roll", "revolute", "r_wrist_pitch_link", "r_hand", [0, 0, 0], NX,
                   -0.7, 0.7, 12.0, 8.0))
    # the right palm faces +y (towards the body): thumb on the front edge of the palm side
    J.append(Joint("r_hand_thumb", "revolute", "r_hand", "r_thumb", [0.03, 0.012, -0.03], Z,
                   0.0, 1.0, 3.0, 4.0))
    J.append(Joint("r_hand_fingers", "revolute", "r_hand", "r_fingers", [0, 0, -KNUCKLES], X,
                   0.0, 1.0, 3.0, 4.0))
    # task frames: at the joint centres, on the distal link
    L += [Link("r_shoulder_frame"), Link("r_elbow_frame"), Link("r_hand_frame")]
    J.append(Joint("r_shoulder_frame_joint", "fixed", "r_upper_arm", "r_shoulder_frame", [0, 0, 0]))
    J.append(Joint("r_elbow_frame_joint", "fixed", "r_forearm", "r_elbow_frame", [0, 0, 0]))
    J.append(Joint("r_hand_frame_joint", "fixed", "r_hand", "r_hand_frame",
                   [0, 0, -PALM_CENTRE]))
    return L, J


def right_leg():
    """Right leg: hip yaw/roll/pitch axes meet at the hip centre, ankle pitch/roll at the ankle."""
    L, J = [], []
    L.append(Link("r_hip_yaw_link", [box(0.6, [0, 0, 0.04], 0.10, 0.08, 0.06)]))
    L.append(Link("r_hip_roll_link", [box(0.9, [0, 0, 0], 0.10, 0.10, 0.08)]))
    L.append(Link("r_thigh", [box(3.6, [0, 0, -0.13], 0.11, 0.11, 0.26)]))
    L.append(Link("r_shank", [box(2.2, [0, 0, -0.12], 0.10, 0.10, 0.24)]))
    L.append(Link("r_ankle_pitch_link", [box(0.3, [0, 0, 0], 0.05, 0.05, 0.05)]))
    sole_c = 0.5 * (SOLE_X[0] + SOLE_X[1])
    L.append(Link("r_foot", [box(1.4, [sole_c, 0, -0.055], SOLE_X[1] - SOLE_X[0], 2 * SOLE_Y,
                                 0.05)]))
    J.append(Joint("r_hip_yaw", "revolute", "torso", "r_hip_yaw_link", [0, -HIP_Y, HIP_Z], NZ,
                   -0.5, 0.8, 100.0, 5.0))
    J.append(Joint("r_hip_roll", "revolute", "r_hip_yaw_link", "r_hip_roll_link", [0, 0, 0], NX,
                   -0.45, 0.75, 150.0, 6.0))
    J.append(Joint("r_hip_pitch", "revolute", "r_hip_roll_link", "r_thigh", [0, 0, 0], Y,
                   -1.8, 0.6, 150.0, 6.0))
    J.append(Joint("r_knee", "revolute", "r_thigh", "r_shank", [0, 0, -THIGH], Y,
                   0.0, 2.3, 150.0, 7.0))
    J.append(Joint("r_ankle_pitch", "revolute", "r_shank", "r_ankle_pitch_link", [0, 0, -SHANK],
                   Y, -1.0, 0.8, 120.0, 6.0))
    J.append(Joint("r_ankle_roll", "revolute", "r_ankle_pitch_link", "r_foot", [0, 0, 0], NX,
                   -0.4, 0.4, 100.0, 6.0))
    L += [Link("r_ankle"), Link("r_sole")]
    J.append(Joint("r_ankle_joint", "fixed", "r_foot", "r_ankle", [0, 0, 0]))
    J.append(Joint("r_sole_joint", "fixed", "r_foot", "r_sole", [0, 0, -ANKLE_HEIGHT]))
    return L, J


def mirror_name(n):
    return "l_" + n[2:] if n.startswith("r_") else n


def mirror(links, joints):
    """Left side = mirror of the right side in the x-z plane."""
    ml = []
    for l in links:
        parts = [Part(p.mass, [p.centre[0], -p.centre[1], p.centre[2]], p.shape, p.size)
                 for p in l.parts]
        ml.append(Link(mirror_name(l.name), parts))
    mj = []
    for j in joints:
        axis = [-j.axis[0], j.axis[1], -j.axis[2]] if j.axis else None
        axis = [a + 0.0 for a in axis] if axis else None   # no -0.0
        mj.append(Joint(mirror_name(j.name), j.type, mirror_name(j.parent), mirror_name(j.child),
                        [j.xyz[0], -j.xyz[1] + 0.0, j.xyz[2]], axis, j.lower, j.upper, j.effort,
                        j.velocity))
    return ml, mj


def build_model():
    links, joints = [], []
    # torso = pelvis / hip block (the floating base); chest with the backpack (battery, computer)
    links.append(Link("torso", [box(8.0, [0.01, 0, -0.01], 0.18, 0.25, 0.16)]))
    links.append(Link("chest", [box(11.0, [0.02, 0, 0.12], 0.18, 0.28, 0.24),
                                box(6.0, [-0.15, 0, 0.13], 0.14, 0.26, 0.26)]))
    links.append(Link("neck_yaw_link", [box(0.3, [0, 0, 0.015], 0.06, 0.06, 0.04)]))
    links.append(Link("neck_pitch_link", [box(0.3, [0, 0, 0], 0.05, 0.05, 0.05)]))
    links.append(Link("head", [box(2.4, [0.01, 0, 0.09], 0.22, 0.22, 0.22)]))
    links += [Link("chest_frame"), Link("head_frame")]
    joints.append(Joint("waist_yaw", "revolute", "torso", "chest", [0, 0, WAIST_Z], Z,
                        -1.5, 1.5, 80.0, 3.0))
    joints.append(Joint("neck_yaw", "revolute", "chest", "neck_yaw_link", [0, 0, NECK_Z], Z,
                        -1.6, 1.6, 15.0, 4.0))
    joints.append(Joint("neck_pitch", "revolute", "neck_yaw_link", "neck_pitch_link",
                        [0, 0, NECK_PITCH_Z], Y, -0.4, 0.7, 12.0, 4.0))
    joints.append(Joint("neck_roll", "revolute", "neck_pitch_link", "head", [0, 0, 0], X,
                        -0.3, 0.3, 10.0, 4.0))
    joints.append(Joint("chest_frame_joint", "fixed", "chest", "chest_frame", [0, 0, 0.12]))
    joints.append(Joint("head_frame_joint", "fixed", "head", "head_frame", [0.01, 0, 0.09]))
    for build in (right_arm, right_leg):
        rl, rj = build()
        ll, lj = mirror(rl, rj)
        links += rl + ll
        joints += rj + lj
    return links, joints


# ---------------------------------------------------------------------------------------------
# Robot config (the JSON beside the URDF, docs/robot-config.md)
# ---------------------------------------------------------------------------------------------
LEG = ["hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"]
STAND_KNEE = 0.35


def standing_posture():
    q = {}
    for s in ("r_", "l_"):
        q[s + "hip_pitch"] = -STAND_KNEE / 2
        q[s + "knee"] = STAND_KNEE
        q[s + "ankle_pitch"] = -STAND_KNEE / 2
        q[s + "shoulder_roll"] = 0.15          # arms slightly away from the body (mirrored axes)
        q[s + "elbow"] = -0.3                  # slightly bent (elbow flexion is negative)
    return q


def capsule(link, p0, p1, r):
    return {"link": link, "p0": p0, "p1": p1, "radius": r}


def right_capsules():
    return [
        capsule("r_upper_arm", [0, 0, -0.03], [0, 0, -0.20], 0.042),
        capsule("r_forearm", [0, 0, -0.03], [0, 0, -0.19], 0.038),
        capsule("r_hand", [0, 0, -0.02], [0, 0, -0.115], 0.035),
        capsule("r_thigh", [0, 0, -0.04], [0, 0, -0.26], 0.055),
        capsule("r_shank", [0, 0, -0.04], [0, 0, -0.25], 0.05),
        # two capsules side by side span the 0.12 m wide foot; their bottoms touch the sole plane
        capsule("r_foot", [SOLE_X[0] + 0.04, -0.02, -0.04], [SOLE_X[1] - 0.04, -0.02, -0.04], 0.04),
        capsule("r_foot", [SOLE_X[0] + 0.04, 0.02, -0.04], [SOLE_X[1] - 0.04, 0.02, -0.04], 0.04),
    ]


def build_config():
    caps = [capsule("torso", [0, -0.03, 0], [0, 0.03, 0], 0.08),
            capsule("chest", [0.0, -0.05, 0.12], [0.0, 0.05, 0.12], 0.10),
            capsule("chest", [-0.17, -0.07, 0.13], [-0.17, 0.07, 0.13], 0.08),   # backpack
            capsule("head", [0.01, -0.01, 0.09], [0.01, 0.01, 0.09], 0.11)]
    for c in right_capsules():
        caps.append(c)
    for c in right_capsules():
        caps.append(capsule(mirror_name(c["link"]), [c["p0"][0], -c["p0"][1] + 0.0, c["p0"][2]],
                            [c["p1"][0], -c["p1"][1] + 0.0, c["p1"][2]], c["radius"]))
    poly = [[SOLE_X[1], -SOLE_Y], [SOLE_X[1], SOLE_Y], [SOLE_X[0], SOLE_Y], [SOLE_X[0], -SOLE_Y]]
    feet = {}
    for side, s in (("right", "r_"), ("left", "l_")):
        feet[side] = {"link": s + "foot", "ankle_frame": s + "ankle", "sole_frame": s + "sole",
                      "sole_polygon": poly, "leg_joints": [s + j for j in LEG]}
    task = {"pelvis": "torso", "chest": "chest_frame", "head": "head_frame"}
    for s in ("r_", "l_"):
        for t in ("shoulder", "elbow", "hand"):
            task[s + t] = s + t + "_frame"
    kp_rot, kp_pos = 225.0, 400.0
    gains = {"torso": {"kp": [kp_rot] * 3 + [kp_pos] * 3,
                       "kv": [2 * math.sqrt(kp_rot)] * 3 + [2 * math.sqrt(kp_pos)] * 3},
             "upper_body": {"kp": 400.0, "kv": 40.0}}
    ignore = [["torso", "chest"], ["chest", "head"],
              ["chest", "r_upper_arm"], ["chest", "l_upper_arm"],
              ["torso", "r_thigh"], ["torso", "l_thigh"],
              ["r_forearm", "r_hand"], ["l_forearm", "l_hand"],
              ["r_shank", "r_foot"], ["l_shank", "l_foot"]]
    return {
        "name": "asimo",
        "urdf": "asimo.urdf",
        "base_link": "torso",
        "extra_frames": {},
        "feet": feet,
        "task_frames": task,
        "standing_posture": standing_posture(),
        "collision_capsules": caps,
        "collision_ignore": ignore,
        "gains": gains,
    }


# ---------------------------------------------------------------------------------------------
# Kinematics and checks
# ---------------------------------------------------------------------------------------------
def forward_kinematics(links, joints, q):
    """World pose (R, p) of every link; torso at the origin, unrotated. q: joint -> angle."""
    by_child = {j.child: j for j in joints}
    pose = {}

    def solve(name):
        if name in pose:
            return pose[name]
        if name not in by_child:
            pose[name] = (eye(), [0.0, 0.0, 0.0])
            return pose[name]
        j = by_child[name]
        Rp, pp = solve(j.parent)
        p = vadd(pp, matvec(Rp, j.xyz))
        R = Rp
        if j.type == "revolute":
            R = matmul(Rp, axis_angle(j.axis, q.get(j.name, 0.0)))
        pose[name] = (R, p)
        return pose[name]

    for l in links:
        solve(l.name)
    return pose


def centre_of_mass(links, pose):
    m_tot, c = 0.0, [0.0, 0.0, 0.0]
    for l in links:
        if not l.parts:
            continue
        m, com, _ = composite(l.parts)
        R, p = pose[l.name]
        c = vadd(c, vscale(vadd(p, matvec(R, com)), m))
        m_tot += m
    return vscale(c, 1.0 / m_tot)


def seg_seg_distance(p1, q1, p2, q2):
    """Distance between segments p1-q1 and p2-q2 (Ericson, Real-Time Collision Detection 5.1.9)."""
    eps = 1e-12
    d1, d2, r = vsub(q1, p1), vsub(q2, p2), vsub(p1, p2)
    a, e, f = dot(d1, d1), dot(d2, d2), dot(d2, r)
    clamp = lambda x: max(0.0, min(1.0, x))
    if a <= eps and e <= eps:
        s = t = 0.0
    elif a <= eps:
        s, t = 0.0, clamp(f / e)
    else:
        c = dot(d1, r)
        if e <= eps:
            t, s = 0.0, clamp(-c / a)
        else:
            b = dot(d1, d2)
            den = a * e - b * b
            s = clamp((b * f - c * e) / den) if den > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, clamp(-c / a)
            elif t > 1.0:
                t, s = 1.0, clamp((b - c) / a)
    return norm(vsub(vadd(p1, vscale(d1, s)), vadd(p2, vscale(d2, t))))


def capsule_clearances(cfg, links, joints, q):
    """Smallest surface distance of every checked capsule pair, ascending."""
    pose = forward_kinematics(links, joints, q)
    parent = {j.child: j.parent for j in joints}
    ignore = {frozenset(p) for p in cfg["collision_ignore"]}
    caps = []
    for c in cfg["collision_capsules"]:
        R, p = pose[c["link"]]
        caps.append((c["link"], vadd(p, matvec(R, c["p0"])), vadd(p, matvec(R, c["p1"])),
                     c["radius"]))
    out = []
    for i in range(len(caps)):
        for k in range(i + 1, len(caps)):
            a, b = caps[i], caps[k]
            if a[0] == b[0] or frozenset((a[0], b[0])) in ignore:
                continue
            if parent.get(a[0]) == b[0] or parent.get(b[0]) == a[0]:
                continue
            d = seg_seg_distance(a[1], a[2], b[1], b[2]) - a[3] - b[3]
            out.append((d, a[0], b[0]))
    return sorted(out)


def check(links, joints, cfg):
    names = [l.name for l in links]
    assert len(set(names)) == len(names), "duplicate link names"
    assert len({j.name for j in joints}) == len(joints), "duplicate joint names"
    children = [j.child for j in joints]
    assert len(set(children)) == len(children), "a link has two parents"
    roots = [n for n in names if n not in children]
    assert roots == ["torso"], "root must be torso, got %s" % roots
    assert all(j.parent in names and j.child in names for j in joints)
    revolute = [j for j in joints if j.type == "revolute"]
    assert len(revolute) == 34, "expected 34 revolute joints, got %d" % len(revolute)
    assert all(j.type in ("revolute", "fixed") for j in joints)
    for j in revolute:
        assert sorted(abs(a) for a in j.axis) == [0.0, 0.0, 1.0], j.name
        assert j.lower < j.upper and j.effort > 0 and j.velocity > 0, j.name

    total = 0.0
    for l in links:
        if not l.parts:
            continue
        m, _, I = composite(l.parts)
        total += m
        ev = sym_eigenvalues(I)
        assert ev[0] > 0.0, "inertia of %s not positive definite" % l.name
        assert ev[2] <= ev[0] + ev[1] + 1e-12, "inertia of %s violates the triangle inequality" % l.name
    assert abs(total - TOTAL_MASS) < 1e-9, "total mass %.12f != %.1f" % (total, TOTAL_MASS)

    # height: top of the head above the sole plane, zero posture
    pose = forward_kinematics(links, joints, {})
    sole_z = pose["r_sole"][1][2]
    head_top = pose["head"][1][2] + 0.09 + 0.11      # head capsule/box top
    height = head_top - sole_z
    assert abs(height - HEIGHT) < 1e-9, "height %.4f" % height

    # every frame the config names exists
    frames = set(names) | set(cfg["extra_frames"])
    for role, f in cfg["task_frames"].items():
        assert f in frames, "task frame %s -> %s missing" % (role, f)
    for side in cfg["feet"].values():
        for k in ("link", "ankle_frame", "sole_frame"):
            assert side[k] in frames, side[k]
        for jn in side["leg_joints"]:
            assert jn in {j.name for j in revolute}, jn
    for c in cfg["collision_capsules"]:
        assert c["link"] in names, c["link"]
    for a, b in cfg["collision_ignore"]:
        assert a in names and b in names, (a, b)
    for jn, v in cfg["standing_posture"].items():
        j = next(j for j in revolute if j.name == jn)
        assert j.lower <= v <= j.upper, jn

    # the sole frames: the sole plane touches the bottom of the foot box; in the standing posture
    # both soles are level, flat and at the same height
    for s in ("r_", "l_"):
        foot = next(l for l in links if l.name == s + "foot").parts[0]
        assert abs((foot.centre[2] - foot.size[2] / 2) - (-ANKLE_HEIGHT)) < 1e-12
    qs = cfg["standing_posture"]
    ps = forward_kinematics(links, joints, qs)
    for s in ("r_", "l_"):
        R = ps[s + "sole"][0]
        assert abs(R[2][2] - 1.0) < 1e-12, "%ssole not flat in the standing posture" % s
    assert abs(ps["r_sole"][1][2] - ps["l_sole"][1][2]) < 1e-12
    assert abs(ps["r_sole"][1][0] - ps["l_sole"][1][0]) < 1e-12

    # self-collision clearance
    for label, q in (("zero", {}), ("standing", qs)):
        cl = capsule_clearances(cfg, links, joints, q)
        assert cl[0][0] >= MIN_CLEARANCE, "%s posture: %s and %s %.4f m apart" % (
            label, cl[0][1], cl[0][2], cl[0][0])

    # summary
    sole_s = ps["r_sole"][1][2]
    com_s = centre_of_mass(links, ps)
    com_0 = centre_of_mass(links, pose)
    ankle_x = ps["r_ankle"][1][0]
    head_s = ps["head"][1][2] + 0.2 - sole_s
    return {
        "mass": total, "dof": len(revolute), "height": height,
        "standing_height": head_s,
        "com_zero": [com_0[0] - pose["r_ankle"][1][0], com_0[1], com_0[2] - sole_z],
        "com_standing": [com_s[0] - ankle_x, com_s[1], com_s[2] - sole_s],
        "hip_width": 2 * HIP_Y,
        "min_clearance_zero": capsule_clearances(cfg, links, joints, {})[0],
        "min_clearance_standing": capsule_clearances(cfg, links, joints, qs)[0],
        "torso_height_standing": -sole_s,
    }


# ---------------------------------------------------------------------------------------------
# Writers
# ---------------------------------------------------------------------------------------------
def num(x):
    s = format(x, ".10g")
    return "0" if s in ("-0", "0") else s


def vec(v):
    return " ".join(num(a) for a in v)


def urdf_text(links, joints):
    out = ['<?xml version="1.0"?>',
           "<!--",
           "  GENERATED by models/asimo/make_asimo.py: do not edit by hand; edit the generator and rerun",
           "  (python3 models/asimo/make_asimo.py).",
           "",
           "  mrac's ASIMO-class humanoid: an approximation written from Honda's public overall",
           "  figures for the 2005 \"new ASIMO\" (130 cm, 54 kg, 34 DoF, ~45 cm shoulder width).",
           "  Link lengths, masses, inertias and joint limits are mrac's plausible choices,",
           "  NOT Honda data. Zero posture: standing straight, arms hanging; x forward, y left,",
           "  z up. Left-side axes mirror the right side (see docs/robots.md).",
           "-->",
           '<robot name="asimo">']
    for l in links:
        if not l.parts:
            out.append('  <link name="%s"/>' % l.name)
            continue
        m, c, I = composite(l.parts)
        out.append('  <link name="%s">' % l.name)
        out.append("    <inertial>")
        out.append('      <origin xyz="%s" rpy="0 0 0"/>' % vec(c))
        out.append('      <mass value="%s"/>' % num(m))
        out.append('      <inertia ixx="%s" ixy="%s" ixz="%s" iyy="%s" iyz="%s" izz="%s"/>' % (
            num(I[0][0]), num(I[0][1]), num(I[0][2]), num(I[1][1]), num(I[1][2]), num(I[2][2])))
        out.append("    </inertial>")
        for p in l.parts:
            out.append("    <visual>")
            if p.shape == "box":
                out.append('      <origin xyz="%s" rpy="0 0 0"/>' % vec(p.centre))
                out.append('      <geometry><box size="%s"/></geometry>' % vec(p.size))
            else:
                r, length, axis = p.size
                rpy = {"x": "0 1.5707963268 0", "y": "1.5707963268 0 0", "z": "0 0 0"}[axis]
                out.append('      <origin xyz="%s" rpy="%s"/>' % (vec(p.centre), rpy))
                out.append('      <geometry><cylinder radius="%s" length="%s"/></geometry>' % (
                    num(r), num(length)))
            out.append("    </visual>")
        out.append("  </link>")
    for j in joints:
        out.append('  <joint name="%s" type="%s">' % (j.name, j.type))
        out.append('    <parent link="%s"/>' % j.parent)
        out.append('    <child link="%s"/>' % j.child)
        out.append('    <origin xyz="%s" rpy="0 0 0"/>' % vec(j.xyz))
        if j.type == "revolute":
            out.append('    <axis xyz="%s"/>' % vec(j.axis))
            out.append('    <limit lower="%s" upper="%s" effort="%s" velocity="%s"/>' % (
                num(j.lower), num(j.upper), num(j.effort), num(j.velocity)))
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def json_text(obj, indent=0):
    """JSON with lists of numbers (and lists of such lists) kept on one line."""
    pad = "  " * indent

    def flat(v):
        return isinstance(v, (int, float, str)) or (
            isinstance(v, list) and all(isinstance(x, (int, float, str)) for x in v)) or (
            isinstance(v, list) and all(isinstance(x, list) for x in v) and all(
                all(isinstance(y, (int, float)) for y in x) for x in v))

    def scalar(v):
        if isinstance(v, float):
            return num(round(v, 10))
        return json.dumps(v)

    def one_line(v):
        if isinstance(v, list):
            return "[" + ", ".join(one_line(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(json.dumps(k) + ": " + one_line(x) for k, x in v.items()) + "}"
        return scalar(v)

    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = []
        for k, v in obj.items():
            if flat(v) or (isinstance(v, dict) and all(flat(x) for x in v.values())
                           and len(one_line(v)) + len(pad) + len(k) < 96):
                items.append(pad + "  " + json.dumps(k) + ": " + one_line(v))
            else:
                items.append(pad + "  " + json.dumps(k) + ": " + json_text(v, indent + 1))
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        return "[\n" + ",\n".join(pad + "  " + one_line(v) for v in obj) + "\n" + pad + "]"
    return one_line(obj)


def check_written(urdf, cfg_text):
    """The text we write parses back to the same model: XML well formed, 34 revolute joints, 54 kg."""
    import xml.etree.ElementTree as ET
    root = ET.fromstring(urdf)
    kinds = [j.get("type") for j in root.findall("joint")]
    assert kinds.count("revolute") == 34 and set(kinds) == {"revolute", "fixed"}, kinds
    mass = sum(float(m.get("value")) for m in root.iter("mass"))
    assert abs(mass - TOTAL_MASS) < 1e-9, mass
    json.loads(cfg_text)


def main(argv):
    links, joints = build_model()
    cfg = build_config()
    summary = check(links, joints, cfg)
    urdf, cfg_text = urdf_text(links, joints), json_text(cfg) + "\n"
    check_written(urdf, cfg_text)
    if "--check" in argv:
        # the committed files must be what this generator writes
        for path, text in ((URDF_PATH, urdf), (JSON_PATH, cfg_text)):
            with open(path) as f:
                if f.read() != text:
                    print("%s is stale: rerun python3 models/asimo/make_asimo.py" % path)
                    return 1
        print("asimo.urdf and asimo.json are up to date")
    else:
        for path, text in ((URDF_PATH, urdf), (JSON_PATH, cfg_text)):
            with open(path, "w") as f:
                f.write(text)
            print("wrote %s" % path)
    print("mass %.3f kg, %d DoF, height %.3f m (standing posture %.3f m)" % (
        summary["mass"], summary["dof"], summary["height"], summary["standing_height"]))
    print("CoM zero posture: %+.4f %+.4f %.4f m (x from ankle, z above soles)" % tuple(
        summary["com_zero"]))
    print("CoM standing:     %+.4f %+.4f %.4f m" % tuple(summary["com_standing"]))
    print("torso origin above soles, standing: %.4f m" % summary["torso_height_standing"])
    print("min capsule clearance: zero %.4f m (%s/%s), standing %.4f m (%s/%s)" % (
        summary["min_clearance_zero"] + summary["min_clearance_standing"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
