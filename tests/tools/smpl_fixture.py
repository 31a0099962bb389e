#!/usr/bin/env python3
"""Synthetic SMPL-H body model and AMASS-style motions for tests/test_amass.cpp, with the joint
positions computed here by numpy (an FK written independently of the C++ reader).

The model has the SMPL-H layout (52 joints: the 22 SMPL body joints, 15 finger joints per hand) and
the keys of the model files (v_template V x 3, shapedirs V x 3 x 16, J_regressor J x V dense,
kintree_table 2 x J, posedirs, weights, f), with V = 3 J vertices scattered around rest joints of
human proportions (Y up, facing +Z, as SMPL). The joint regressor mixes three vertices per joint
with random weights summing to one, so the rest joints are not the vertices themselves.

SMPL's joint placement, as its reference code computes it:
  J = J_regressor @ (v_template + shapedirs @ betas)
  G_0 = [R(root) | J_0],  G_j = G_parent(j) @ [R(pose_j) | J_j - J_parent(j)]  (Rodrigues' formula)
  joint_j = G_j[:3, 3] + trans

usage: smpl_fixture.py OUT_DIR
writes model.npz (np.savez_compressed, kintree_table uint32 with 4294967295 at the root),
       model_i64.npz (np.savez, float32 arrays, kintree_table int64 with -1 at the root),
       motion.npz (compressed: poses N x 156, trans, betas, mocap_framerate, gender, dmpls),
       motion_stored.npz (the same, np.savez), motion_split.npz (SMPL-X keys: root_orient, pose_body,
       pose_hand, mocap_frame_rate), walk/ (a folder of two motions and the model, for mrac batch),
       expected.txt and expected_f32.txt (N x J lines "x y z": motion.npz through model.npz and
       model_i64.npz), dtypes.npz (one array per dtype the reader decodes)
"""
import os
import sys

import numpy as np

BODY = [  # name, parent, rest position (m, Y up, facing +Z)
    ("pelvis", -1, (0.0, -0.22, 0.03)), ("left_hip", 0, (0.07, -0.31, 0.02)),
    ("right_hip", 0, (-0.07, -0.31, 0.02)), ("spine1", 0, (0.0, -0.11, 0.0)),
    ("left_knee", 1, (0.10, -0.68, 0.02)), ("right_knee", 2, (-0.10, -0.68, 0.01)),
    ("spine2", 3, (0.005, 0.02, 0.0)), ("left_ankle", 4, (0.09, -1.07, -0.03)),
    ("right_ankle", 5, (-0.09, -1.07, -0.03)), ("spine3", 6, (0.0, 0.07, 0.03)),
    ("left_foot", 7, (0.12, -1.13, 0.10)), ("right_foot", 8, (-0.12, -1.13, 0.10)),
    ("neck", 9, (-0.01, 0.29, -0.01)), ("left_collar", 9, (0.045, 0.21, 0.02)),
    ("right_collar", 9, (-0.05, 0.21, 0.02)), ("head", 12, (0.01, 0.37, 0.03)),
    ("left_shoulder", 13, (0.16, 0.23, 0.02)), ("right_shoulder", 14, (-0.16, 0.23, 0.01)),
    ("left_elbow", 16, (0.42, 0.23, -0.01)), ("right_elbow", 17, (-0.42, 0.23, -0.02)),
    ("left_wrist", 18, (0.67, 0.23, -0.01)), ("right_wrist", 19, (-0.68, 0.23, -0.01)),
]


def model_layout():
    parents = [p for _, p, _ in BODY]
    rest = [np.array(r) for _, _, r in BODY]
    for side, wrist, sign in (("left", 20, 1.0), ("right", 21, -1.0)):  # 5 fingers x 3 joints
        for finger in range(5):
            prev = wrist
            for k in range(3):
                parents.append(prev)
                rest.append(rest[wrist] + np.array([sign * 0.03 * (k + 1), 0.0, 0.02 * (finger - 2)]))
                prev = len(parents) - 1
    return np.array(parents), np.array(rest)


def rodrigues(v):
    theta = np.linalg.norm(v)
    if theta < 1e-12:
        return np.eye(3)
    k = v / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K


def fk(parents, J, pose, trans):
    out = np.zeros((pose.shape[0], len(parents), 3))
    for f in range(pose.shape[0]):
        G = [None] * len(parents)
        for j, p in enumerate(parents):
            T = np.eye(4)
            T[:3, :3] = rodrigues(pose[f, 3 * j:3 * j + 3])
            T[:3, 3] = J[j] if p < 0 else J[j] - J[p]
            G[j] = T if p < 0 else G[p] @ T
            out[f, j] = G[j][:3, 3] + trans[f]
    return out


def main():
    out = sys.argv[1]
    os.makedirs(os.path.join(out, "walk"), exist_ok=True)
    rng = np.random.default_rng(17)
    parents, rest = model_layout()
    nj = len(parents)
    V, S = 3 * nj, 16
    v_template = np.repeat(rest, 3, axis=0) + rng.normal(0, 0.01, (V, 3))
    J_regressor = np.zeros((nj, V))
    for j in range(nj):
        w = rng.uniform(0.2, 1.0, 3)
        J_regressor[j, 3 * j:3 * j + 3] = w / w.sum()
    shapedirs = rng.normal(0, 0.004, (V, 3, S))
    kintree = np.stack([parents, np.arange(nj)]).astype(np.int64)
    kintree_u32 = kintree.copy()
    kintree_u32[0, 0] = 4294967295
    extra = dict(posedirs=rng.normal(0, 1e-3, (V, 3, 9)), weights=np.full((V, nj), 1.0 / nj),
                 f=np.array([[0, 1, 2]], dtype=np.uint32))
    np.savez_compressed(os.path.join(out, "model.npz"), v_template=v_template, shapedirs=shapedirs,
                        J_regressor=J_regressor, kintree_table=kintree_u32.astype(np.uint32), **extra)
    np.savez(os.path.join(out, "model_i64.npz"), v_template=v_template.astype(np.float32),
             shapedirs=shapedirs.astype(np.float32), J_regressor=J_regressor.astype(np.float32),
             kintree_table=kintree, **extra)

    # Motion: AMASS layout, Z up (root orientation Rx(+90 deg) o small yaw), arms down, a reach and
    # a knee bend, the pelvis swaying; the fingers curl.
    N, rate = 45, 60.0
    t = np.arange(N) / rate
    poses = np.zeros((N, 3 * nj))
    for f in range(N):
        yaw = 0.15 * np.sin(2 * np.pi * 0.7 * t[f])
        R = rodrigues(np.array([0, 0, yaw])) @ rodrigues(np.array([np.pi / 2, 0, 0]))
        ang = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
        axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * np.sin(ang))
        poses[f, 0:3] = ang * axis
    s = np.sin(2 * np.pi * 0.8 * t)
    poses[:, 3 * 16 + 2] = -1.2 + 0.3 * s  # left shoulder: arm down, swinging
    poses[:, 3 * 17 + 2] = 1.2 - 0.2 * s
    poses[:, 3 * 19 + 1] = 0.6 + 0.4 * s  # right elbow
    poses[:, 3 * 4 + 0] = 0.15 * (1 - np.cos(2 * np.pi * 0.8 * t))  # left knee
    poses[:, 3 * 5 + 0] = 0.15 * (1 - np.cos(2 * np.pi * 0.8 * t))
    poses[:, 3 * 9 + 0] = 0.05 * s  # spine3
    poses[:, 3 * 22:] = rng.uniform(-0.3, 0.3, (1, 3 * (nj - 22))) * s[:, None]  # fingers
    trans = np.stack([0.02 * s, 0.01 * np.cos(2 * np.pi * 0.8 * t), 1.0 + 0.01 * s], axis=1)
    betas = rng.normal(0, 1.0, S)
    motion = dict(poses=poses, trans=trans, betas=betas, mocap_framerate=np.array(rate),
                  gender=np.array("male"), dmpls=np.zeros((N, 8)))
    np.savez_compressed(os.path.join(out, "motion.npz"), **motion)
    np.savez(os.path.join(out, "motion_stored.npz"), **motion)
    np.savez(os.path.join(out, "motion_split.npz"), root_orient=poses[:, :3], pose_body=poses[:, 3:66],
             pose_hand=poses[:, 66:], trans=trans, betas=betas, mocap_frame_rate=np.array(rate),
             gender=np.array("male"), surface_model_type=np.array("smplh"))
    np.savez_compressed(os.path.join(out, "walk", "a_walk.npz"), **motion)
    motion_b = dict(motion, trans=trans + np.array([0.1, 0.0, 0.0]))
    np.savez_compressed(os.path.join(out, "walk", "b_walk.npz"), **motion_b)
    np.savez_compressed(os.path.join(out, "walk", "model.npz"), v_template=v_template, shapedirs=shapedirs,
                        J_regressor=J_regressor, kintree_table=kintree_u32.astype(np.uint32), **extra)

    for name, vt, sd, jr in (("expected.txt", v_template, shapedirs, J_regressor),
                             ("expected_f32.txt", v_template.astype(np.float32).astype(np.float64),
                              shapedirs.astype(np.float32).astype(np.float64),
                              J_regressor.astype(np.float32).astype(np.float64))):
        J = jr @ (vt + shapedirs_dot(sd, betas))
        joints = fk(parents, J, poses, trans)
        np.savetxt(os.path.join(out, name), joints.reshape(-1, 3), fmt="%.17g")

    np.savez(os.path.join(out, "dtypes.npz"), f4=(np.arange(6, dtype="<f4") / 4).reshape(2, 3),
             be_fortran=np.asfortranarray(np.arange(6, dtype=">f8").reshape(2, 3)),
             i2=np.array([-3, 7], dtype="<i2"), i8=np.array([-(2 ** 40)], dtype="<i8"),
             u4=np.array([4294967295], dtype="<u4"), b1=np.array([True, False]), u1=np.array([255], dtype="u1"),
             U=np.array(["male", "\u00e9t\u00e9"]), S=np.array([b"xy"]), scalar=np.array(3.5))


def shapedirs_dot(sd, betas):
    return np.einsum("vcs,s->vc", sd, betas)


if __name__ == "__main__":
    main()
