#!/usr/bin/env python3
"""Writes data/demo_reach_wave.bvh: a synthetic standing human made by this project (not captured,
not copied from any data set), for the README's main command and the tests.

A DAZ-like hierarchy (hip, abdomen, chest, neck, head, rCollar/rShldr/rForeArm/rHand, rThigh/rShin/
rFoot and the left side) with its own proportions (1.71 m), in centimetres, Y up, facing +z, 120 Hz,
11 s. The subject stands with the feet planted (the hip and legs do not move), reaches forward with
both arms while bending the torso forwards a little (1-5.5 s), then raises the right arm and waves
the right hand while looking at it (6-10.5 s), with a slow lateral sway throughout. Every joint angle
is a sum of minimum-jerk ramps and sines, so the motion is smooth.

usage: python3 data/make_demo_clip.py [output.bvh]      (python3 standard library only)
"""
import math
import os
import sys

RATE = 120
DURATION = 11.0

# name, parent, offset (cm). Right side is -x (the subject faces +z, y up).
JOINTS = [
    ("hip", None, (0, 0, 0)),
    ("abdomen", "hip", (0, 10, -1)),
    ("chest", "abdomen", (0, 16, 0)),
    ("neck", "chest", (0, 22, -1)),
    ("head", "neck", (0, 9, 1)),
    ("rCollar", "chest", (-3, 19, -1)),
    ("rShldr", "rCollar", (-14, -1, 0)),
    ("rForeArm", "rShldr", (0, -29, 0)),
    ("rHand", "rForeArm", (0, -25, 0)),
    ("lCollar", "chest", (3, 19, -1)),
    ("lShldr", "lCollar", (14, -1, 0)),
    ("lForeArm", "lShldr", (0, -29, 0)),
    ("lHand", "lForeArm", (0, -25, 0)),
    ("rThigh", "hip", (-9, -4, 0)),
    ("rShin", "rThigh", (0, -43, 0)),
    ("rFoot", "rShin", (0, -42, 0)),
    ("lThigh", "hip", (9, -4, 0)),
    ("lShin", "lThigh", (0, -43, 0)),
    ("lFoot", "lShin", (0, -42, 0)),
]
END_SITES = {"head": (0, 18, 2), "rHand": (0, -17, 0), "lHand": (0, -17, 0), "rFoot": (0, -7, 14), "lFoot": (0, -7, 14)}
HIP_HEIGHT = 96.0  # toes (foot end sites) on y = 0


def ramp(t, t0, t1):
    """Minimum-jerk step from 0 (t <= t0) to 1 (t >= t1)."""
    if t <= t0:
        return 0.0
    if t >= t1:
        return 1.0
    s = (t - t0) / (t1 - t0)
    return s * s * s * (10 - 15 * s + 6 * s * s)


def pose(t):
    """Joint angles in degrees, per joint: (z, x, y) for the channels Zrotation Xrotation Yrotation."""
    reach = ramp(t, 1.0, 2.5) - ramp(t, 4.0, 5.5)
    wave = ramp(t, 6.0, 7.0) - ramp(t, 9.5, 10.5)
    waving = ramp(t, 6.8, 7.2) - ramp(t, 9.3, 9.7)
    phase = 2 * math.pi * 1.25 * (t - 7.0)
    sway = math.sin(2 * math.pi * 0.2 * t)
    a = {name: [0.0, 0.0, 0.0] for name, _, _ in JOINTS}
    a["abdomen"] = [1.0 * sway, 6.0 * reach + 1.5 * wave, 0.0]  # +x rotation bends forwards
    a["chest"] = [0.5 * sway, 6.0 * reach, 0.0]
    a["neck"] = [0.0, -4.0 * reach, -15.0 * wave]                  # look towards the waving hand
    a["head"] = [0.0, -4.0 * reach + 5.0 * wave, 0.0]
    # Arms: shoulder flexion forwards is -x rotation; elbows 10° bent at rest, straight when reaching.
    a["lShldr"] = [2.0, -92.0 * reach, 0.0]
    a["lForeArm"] = [0.0, -10.0 * (1 - reach), 0.0]
    a["lHand"] = [0.0, 10.0 * reach, 0.0]
    a["rShldr"] = [-2.0 - 83.0 * wave, -92.0 * reach, 0.0]         # -z raises the right arm sideways
    a["rForeArm"] = [-95.0 * wave + 20.0 * waving * math.sin(phase), -10.0 * (1 - reach) * (1 - wave), 0.0]
    a["rHand"] = [15.0 * waving * math.sin(phase - 0.6), 10.0 * reach, 0.0]
    return a


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "demo_reach_wave.bvh")
    children = {name: [c for c, p, _ in JOINTS if p == name] for name, _, _ in JOINTS}
    offsets = {name: off for name, _, off in JOINTS}
    lines = ["HIERARCHY"]

    def write(name, depth):
        ind = "  " * depth
        lines.append(ind + ("ROOT " if depth == 0 else "JOINT ") + name)
        lines.append(ind + "{")
        lines.append(ind + "  OFFSET %g %g %g" % offsets[name])
        if depth == 0:
            lines.append(ind + "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(ind + "  CHANNELS 3 Zrotation Xrotation Yrotation")
        for c in children[name]:
            write(c, depth + 1)
        if name in END_SITES:
            lines.extend([ind + "  End Site", ind + "  {", ind + "    OFFSET %g %g %g" % END_SITES[name], ind + "  }"])
        lines.append(ind + "}")

    write("hip", 0)
    order = []

    def visit(name):
        order.append(name)
        for c in children[name]:
            visit(c)

    visit("hip")
    frames = int(round(DURATION * RATE))
    lines += ["MOTION", "Frames: %d" % frames, "Frame Time: %.10f" % (1.0 / RATE)]
    for f in range(frames):
        a = pose(f / RATE)
        values = [0.0, HIP_HEIGHT, 0.0]
        for name in order:
            values += a[name]
        lines.append(" ".join("%.4f" % (v + 0.0) for v in values))
    with open(out, "w", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
    print("wrote %s: %d joints, %d frames at %d Hz" % (out, len(JOINTS), frames, RATE))


if __name__ == "__main__":
    main()
