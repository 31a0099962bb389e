#!/usr/bin/env python3
"""Writes the seed inputs of every fuzz harness into OUT/<harness>/ (never into the repository).

Seeds: the project's own files (data/*.bvh, models/*), a few HDF5 mutation recipes (fuzz_h5) and,
when present, the third-party corpus
(../shared/corpus), cut short so libFuzzer mutates small inputs: BVH files keep their hierarchy and
the first frames (the Frames: line rewritten), AMC files their first frames.

usage: make_seeds.py OUT PROJECT_DIR [CORPUS_DIR]
"""
import json
import math
import os
import struct
import sys


def bvh_head(text, frames):
    lines = text.splitlines(keepends=True)
    out, i = [], 0
    while i < len(lines) and not lines[i].strip().lower().startswith("frames"):
        out.append(lines[i])
        i += 1
    if i + 1 >= len(lines):
        return text
    out.append("Frames: %d\n" % frames)
    out.append(lines[i + 1])  # Frame Time
    body = [l for l in lines[i + 2:] if l.strip()][:frames]
    out[-2] = "Frames: %d\n" % len(body)
    return "".join(out + body)


def amc_head(text, frames):
    out, seen = [], 0
    for l in text.splitlines(keepends=True):
        if l.strip().isdigit():
            seen += 1
            if seen > frames:
                break
        out.append(l)
    return "".join(out)


def write(out, harness, name, text):
    d = os.path.join(out, harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "w", encoding="utf-8", errors="surrogateescape", newline="") as f:
        f.write(text)


def read(path):
    with open(path, encoding="utf-8", errors="surrogateescape", newline="") as f:
        return f.read()


def write_bytes(out, harness, name, data):
    d = os.path.join(out, harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def c3d_file(proc, floats, frames=4, analog=(0, 0), gap=False, labels2=False):
    """A small C3D file (3 markers) as tests/c3d_writer.hpp writes it: proc 84 Intel, 85 DEC, 86 MIPS."""
    big = proc == 86

    def i16(v):
        return struct.pack(">h" if big else "<h", int(v))

    def f32(v):
        if proc != 85:
            return struct.pack(">f" if big else "<f", v)
        w = 0
        if v != 0:
            m, e = math.frexp(abs(v))
            frac = int(round(m * 16777216))
            if frac == 16777216:
                frac, e = 8388608, e + 1
            w = (0x80000000 if v < 0 else 0) | ((e + 128) << 23) | (frac & 0x7FFFFF)
        return bytes([(w >> 16) & 255, w >> 24, w & 255, (w >> 8) & 255])

    scale = -0.1 if floats else 0.1
    channels, ratio = analog
    labels = ["LASI", "RASI", "LPSI"]
    p = bytearray(b"\x01\x50\x00" + bytes([proc]))

    def group(gid, name):
        p.extend(bytes([len(name), 256 - gid]) + name.encode() + i16(3) + b"\x00")

    def param(gid, name, typ, dims, data):
        p.extend(bytes([len(name), gid]) + name.encode() + i16(2 + 2 + len(dims) + len(data) + 1))
        p.extend(bytes([typ & 255, len(dims)]) + bytes(dims) + data + b"\x00")

    def strs(gid, name, v):
        param(gid, name, -1, [8, len(v)], b"".join(x.ljust(8).encode() for x in v))

    group(1, "POINT")
    group(2, "ANALOG")
    param(1, "USED", 2, [], i16(3))
    param(1, "SCALE", 4, [], f32(scale))
    param(1, "RATE", 4, [], f32(100.0))
    param(1, "UNITS", -1, [2], b"mm")
    if labels2:
        strs(1, "LABELS", labels[:2])
        strs(1, "LABELS2", labels[2:])
    else:
        strs(1, "LABELS", labels)
    param(2, "USED", 2, [], i16(channels))
    p.extend(b"\x00\x00")
    blocks = (len(p) + 511) // 512
    p.extend(bytes(blocks * 512 - len(p)))
    p[2] = blocks
    h = bytes([2, 0x50]) + i16(3) + i16(channels * ratio) + i16(1) + i16(frames) + i16(10) + f32(scale)
    h += i16(2 + blocks) + i16(ratio) + f32(100.0)
    h += bytes(512 - len(h))
    d = bytearray()
    for f in range(frames):
        for m in range(3):
            xyz = (1000 * math.sin(0.1 * f + m), -800 * math.cos(0.07 * f), 900 + 10 * f)
            r = -1 if gap and m == 1 and 0 < f < frames - 1 else 2
            if floats:
                d.extend(b"".join(f32(v) for v in xyz) + f32(r))
            else:
                d.extend(b"".join(i16(round(v / 0.1)) for v in xyz) + i16(r))
        d.extend((f32(-1.0) if floats else i16(-32768)) * (channels * ratio))
    return h + bytes(p) + bytes(d)


def c3d_head(data, frames):
    """A C3D file cut to its first frames: the header's and TRIAL's last frame rewritten (Intel and DEC only)."""
    b = bytearray(data)
    first = struct.unpack("<H", b[6:8])[0]
    points, analog = struct.unpack("<HH", b[2:6])
    proc = b[(b[0] - 1) * 512 + 3]
    word = 4 if b[13 if proc == 85 else 15] & 0x80 else 2  # the header scale's sign bit: float storage
    b[8:10] = struct.pack("<H", first + frames - 1)
    at = b.find(b"ACTUAL_END_FIELD")
    if at > 0:
        link = at + 16
        b[link + 5:link + 7] = struct.pack("<H", first + frames - 1)
        b[link + 7:link + 9] = b"\x00\x00"
    start = (struct.unpack("<H", b[16:18])[0] - 1) * 512
    return bytes(b[:start + frames * (4 * points + analog) * word])


def npy(shape, values, descr="<f8", fortran=False):
    """A .npy file (v1.0) as numpy writes it: magic, the header dict padded to 64 bytes, the data."""
    shape_text = "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"
    head = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, fortran, shape_text)
    head += " " * (63 - (10 + len(head)) % 64) + "\n"
    fmt = {"<f8": "<%dd", "<f4": "<%df", "<i8": "<%dq", "<u4": "<%dI"}[descr]
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(head)) + head.encode() + struct.pack(fmt % len(values), *values)


def npz(arrays, compressed):
    """An .npz (zip of NAME.npy), stored (np.savez) or deflated (np.savez_compressed)."""
    import io
    import zipfile
    b = io.BytesIO()
    with zipfile.ZipFile(b, "w", zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED) as z:
        for name, data in arrays:
            z.writestr(zipfile.ZipInfo(name + ".npy", (1980, 1, 1, 0, 0, 0)), data,
                       zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED)
    return b.getvalue()


def smpl_seeds():
    """AMASS-like motions for tests/fuzz/fuzz_npz.cpp's 22-joint model, and a tiny body model."""
    frames = 3
    poses = [0.01 * (k % 7) for k in range(frames * 66)]
    motion = [("poses", npy((frames, 66), poses)), ("trans", npy((frames, 3), [0.0] * 9)),
              ("betas", npy((2,), [0.5, -0.5])), ("mocap_framerate", npy((), [60.0]))]
    split = [("root_orient", npy((frames, 3), poses[:9])), ("pose_body", npy((frames, 63), poses[:189])),
             ("trans", npy((frames, 3), [0.1] * 9)), ("betas", npy((1, 2), [0.0, 1.0])),
             ("mocap_frame_rate", npy((), [30.0], "<f4"))]
    parents = [4294967295, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
    model = [("v_template", npy((22, 3), [0.1 * k for k in range(66)])),
             ("J_regressor", npy((22, 22), [1.0 if i == j else 0.0 for i in range(22) for j in range(22)])),
             ("shapedirs", npy((22, 3, 1), [0.01] * 66, "<f4", True)),
             ("kintree_table", npy((2, 22), parents + list(range(22)), "<u4"))]
    return {"motion_stored.npz": npz(motion, False), "motion_deflated.npz": npz(motion, True),
            "motion_split.npz": npz(split, False), "model.npz": npz(model, True)}


def main():
    out, project = sys.argv[1], sys.argv[2]
    corpus = sys.argv[3] if len(sys.argv) > 3 and os.path.isdir(sys.argv[3]) else None
    bvhs = [os.path.join(project, "data", f) for f in sorted(os.listdir(os.path.join(project, "data"))) if f.endswith(".bvh")]
    asfs, amcs = [], []
    if corpus:
        for root, _, files in sorted(os.walk(os.path.join(corpus, "mocap"))):
            for f in sorted(files):
                p = os.path.join(root, f)
                if f.endswith(".bvh"):
                    bvhs.append(p)
                elif f.endswith(".asf"):
                    asfs.append(p)
                elif f.endswith(".amc"):
                    amcs.append(p)
    # C3D (tests/fuzz/fuzz_c3d.cpp): every storage format, analog samples, gaps, LABELS2; the corpus
    # trials cut to 4 frames.
    for proc, pname in ((84, "intel"), (85, "dec"), (86, "mips")):
        for floats in (False, True):
            kind = pname + ("_float" if floats else "_int16")
            write_bytes(out, "c3d", kind + ".c3d", c3d_file(proc, floats))
            write_bytes(out, "c3d", kind + "_analog_gap.c3d", c3d_file(proc, floats, 6, (2, 3), True, True))
    if corpus:
        for root, _, files in sorted(os.walk(os.path.join(corpus, "mocap"))):
            for f in sorted(files):
                if f.lower().endswith(".c3d"):
                    with open(os.path.join(root, f), "rb") as fh:
                        write_bytes(out, "c3d", f, c3d_head(fh.read(), 4))
    # NumPy .npz (tests/fuzz/fuzz_npz.cpp): AMASS-like motions stored and deflated, SMPL-X keys, a model.
    for name, data in smpl_seeds().items():
        write_bytes(out, "npz", name, data)
    for p in bvhs:
        name = os.path.basename(p)
        text = read(p)
        write(out, "bvh", name, bvh_head(text, 3))
        write(out, "bvh", "1frame_" + name, bvh_head(text, 1))
    for p in asfs:
        write(out, "asf", os.path.basename(p), read(p))
    for p in amcs:
        write(out, "amc", os.path.basename(p), amc_head(read(p), 3))
    # A hand-written AMC for the harness's skeleton (tests/fuzz/fuzz_amc.cpp) and a tiny ASF.
    write(out, "amc", "own.amc", ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 15 0 0 0 0\nlfemur 10 0 0\nltibia 20\n"
          "lfoot 0 0\nrfemur -5 1 2\nlowerback 1 2 3\nlclavicle 4 5\nlwrist 30\n2\nroot 0 15 1 0 90 0\nhead 1 1 1\n")
    write(out, "asf", "own.asf", ":version 1.10\n:name t\n:units\n  length 1\n  angle deg\n:root\n   order TX TY TZ RZ RY RX\n"
          "   axis XYZ\n   position 0 0 0\n   orientation 0 0 0\n:bonedata\n  begin\n     id 1\n     name upper\n"
          "     direction 1 0 0\n     length 10\n     axis 0 0 90 XYZ\n     dof rz rx\n  end\n:hierarchy\n  begin\n"
          "    root upper\n  end\n")
    # Robot: config, separator, URDF (tests/fuzz/fuzz_robot.cpp); the bare URDF uses the asimo config.
    models = os.path.join(project, "models")
    for robot in sorted(os.listdir(models)):
        cfg = os.path.join(models, robot, robot + ".json")
        if not os.path.isfile(cfg):
            continue
        urdf = os.path.normpath(os.path.join(models, robot, json.loads(read(cfg))["urdf"]))
        if not os.path.isfile(urdf):
            continue
        write(out, "robot", robot + ".txt", read(cfg) + "\n%%URDF%%\n" + read(urdf))
        if robot == "asimo":
            write(out, "robot", "asimo_urdf_only.urdf", read(urdf))
    # Parameter files (tests/fuzz/fuzz_params.cpp).
    write(out, "params", "all.json", json.dumps({
        "robot": "models/asimo", "rate": 100, "speed": 1.5, "margin": 0.02, "modification": "paper",
        "distribution": "optimised", "skip_frames": 1, "units": 0.01, "amc_rate": 120, "friction": 0.7,
        "collision_margin": 0.02, "no_collision": True, "json_trajectory": "no"}, indent=2))
    write(out, "params", "few.json", '{"rate": 200, "speed": 0.5}')
    write(out, "params", "bad.json", '{"rate": -1, "speeed": 2}')
    # HDF5 mutation recipes (tests/fuzz/fuzz_h5.cpp): the header byte alone (the valid output, with
    # and without verify/, rewritten or not), a value set, a dataset replaced, a JSON field set.
    h5 = os.path.join(out, "h5")
    os.makedirs(h5, exist_ok=True)
    for name, data in (("plain", b"\x00"), ("verified", b"\x01"), ("rewritten", b"\x03"),
                       ("set_value", b"\x01\x01\x05\x00\x00\x00\x31"), ("replace", b"\x00\x00\x08\x01\x00\x00\x30"),
                       ("json", b"\x01\x05\x00\x01\x06\x05")):
        with open(os.path.join(h5, name + ".bin"), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
