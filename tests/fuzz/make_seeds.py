#!/usr/bin/env python3
"""Writes the seed inputs of every fuzz harness into OUT/<harness>/ (never into the repository).

Seeds: the project's own files (data/*.bvh, models/*), a few HDF5 mutation recipes (fuzz_h5) and,
when present, the third-party corpus
(../shared/corpus), cut short so libFuzzer mutates small inputs: BVH files keep their hierarchy and
the first frames (the Frames: line rewritten), AMC files their first frames.

usage: make_seeds.py OUT PROJECT_DIR [CORPUS_DIR]
"""
import json
import os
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
