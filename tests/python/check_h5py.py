#!/usr/bin/env python3
"""Opens an mrac output with h5py (a reader we did not write) and checks the documented layout
(docs/formats.md): every dataset present with the right shape, the columns and units attributes,
the root attributes. Exit 77 (skip) when h5py is not installed."""
import json
import sys

try:
    import h5py  # Debian: python3-h5py
except ImportError:
    print("h5py not installed: skipping")
    sys.exit(77)

path = sys.argv[1]
f = h5py.File(path, "r")
T = f["time"].shape[0]
nq, nv = f["q"].shape[1], f["v"].shape[1]
nj = nv - 6
assert T > 0 and nq == nv + 1, (T, nq, nv)
expect = {
    "q": (T, nq), "v": (T, nv), "a": (T, nv), "tau": (T, nv), "com": (T, 3), "joint_names": (nj,),
    "zmp/reference": (T, 3), "zmp/commanded": (T, 3), "zmp/output": (T, 3), "zmp/net_wrench": (T, 6),
    "zmp/reference_distance": (T,), "zmp/output_distance": (T,),
    "support/polygon": (T, 32), "support/shrunk": (T, 32), "support/polygon_count": (T,),
    "torso/desired": (T, 7), "torso/modified": (T, 7), "torso/delta": (T, 6),
    "status/mode": (T,), "status/flight": (T,), "status/distribution": (T,), "status/f_t_norm": (T,),
    "robot_trajectory/q": (T, nj), "robot_trajectory/v": (T, nj), "robot_trajectory/joint_names": (nj,),
}
for side in ("right", "left"):
    for name, shape in (("force", (T, 3)), ("zmp", (T, 3)), ("ankle_moment", (T, 3)), ("moment_z", (T,)), ("eta", (T,))):
        expect[f"feet/{side}/{name}"] = shape
for name, shape in expect.items():
    assert name in f, f"missing dataset {name}"
    assert f[name].shape == shape, f"{name}: shape {f[name].shape}, expected {shape}"
cols = f["q"].attrs["columns"].split(",")
assert len(cols) == nq and cols[:4] == ["base_x", "base_y", "base_z", "base_qw"], cols[:4]
# Chunked; gzip (with shuffle) where it pays by 10x and more, the dense doubles uncompressed (docs/formats.md).
assert f["q"].chunks is not None and f["q"].compression is None
assert f["support/polygon"].compression == "gzip" and f["support/polygon"].shuffle and f["support/polygon"].chunks is not None
# robot_trajectory/q (written a block of rows at a time): q's joint columns in URDF order.
model_order = [n.decode() if isinstance(n, bytes) else n for n in f["joint_names"][()]]
urdf_order = [n.decode() if isinstance(n, bytes) else n for n in f["robot_trajectory/joint_names"][()]]
assert (f["robot_trajectory/q"][()] == f["q"][()][:, [7 + model_order.index(n) for n in urdf_order]]).all()
for a in ("mrac_version", "robot", "urdf_sha256", "clip_sha256", "rate", "quaternion_convention", "parameters", "report"):
    assert a in f.attrs, f"missing root attribute {a}"
report = json.loads(f.attrs["report"])
assert report["verdict"] in ("feasible_as_is", "feasible_after_filtering", "infeasible")
assert abs(float(f.attrs["rate"]) - 1.0 / (f["time"][1] - f["time"][0])) < 1e-6
# Foot forces sum to the net force (the net wrench's force part).
net = f["zmp/net_wrench"][:, 3:]
feet = f["feet/right/force"][:] + f["feet/left/force"][:]
assert abs(net - feet).max() < 1e-6, abs(net - feet).max()
print(f"h5py reads {path}: {T} steps, {len(expect)} datasets, verdict {report['verdict']}")
