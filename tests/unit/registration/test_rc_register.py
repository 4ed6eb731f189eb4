#!/usr/bin/env python3
"""rc-register end to end: a known transform recovered from PCD/PLY files, JSON output, and one
clear error line with a non-zero exit for bad input. Usage: test_rc_register.py RC_REGISTER"""
import json
import math
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

exe = sys.argv[1]
fails = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        fails.append(what)


def room(rng):
    pts = []
    for axis in range(3):
        a, b = (axis + 1) % 3, (axis + 2) % 3
        lo, hi = np.array([-3.0, -2.0, 0.0]), np.array([3.0, 2.0, 2.5])
        for side in (lo[axis], hi[axis]):
            u, v = np.meshgrid(np.arange(lo[a], hi[a], 0.06), np.arange(lo[b], hi[b], 0.06))
            p = np.zeros((u.size, 3))
            p[:, axis], p[:, a], p[:, b] = side, u.ravel(), v.ravel()
            pts.append(p)
    box = np.array([[0.5, 0.3, 0.0], [1.3, 1.1, 0.8]])
    for axis in range(3):
        a, b = (axis + 1) % 3, (axis + 2) % 3
        for side in box[:, axis]:
            u, v = np.meshgrid(np.arange(box[0, a], box[1, a], 0.03), np.arange(box[0, b], box[1, b], 0.03))
            p = np.zeros((u.size, 3))
            p[:, axis], p[:, a], p[:, b] = side, u.ravel(), v.ravel()
            pts.append(p)
    p = np.vstack(pts)
    return p + rng.normal(0, 0.002, p.shape)


def write_pcd(path, p, temps=None):
    fields = "x y z" + (" temperature" if temps is not None else "")
    n = len(p)
    k = 4 if temps is not None else 3
    with open(path, "wb") as f:
        f.write(("VERSION 0.7\nFIELDS %s\nSIZE %s\nTYPE %s\nCOUNT %s\nWIDTH %d\nHEIGHT 1\nPOINTS %d\nDATA binary\n"
                 % (fields, " ".join(["4"] * k), " ".join(["F"] * k), " ".join(["1"] * k), n, n)).encode())
        a = p if temps is None else np.column_stack([p, temps])
        f.write(a.astype("<f4").tobytes())


def write_ply(path, p):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nend_header\n" % len(p))
        for q in p:
            f.write("%.6f %.6f %.6f\n" % tuple(q))


rng = np.random.default_rng(3)
tgt = room(rng)
yaw = math.radians(5)
R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
t = np.array([0.1, -0.05, 0.02])
src = (tgt - t) @ R  # source = T^-1 * target, so T_target_source = (R, t)
with tempfile.TemporaryDirectory() as d:
    sp, tp, js = os.path.join(d, "s.pcd"), os.path.join(d, "t.ply"), os.path.join(d, "r.json")
    write_pcd(sp, src, 20 + src[:, 0])
    write_ply(tp, tgt)
    outputs = {}
    for method in ("p2p", "p2plane", "thermo", "gicp"):
        # (This room has more than 16384 points, so the defaults voxelise both clouds; point-to-point
        # pairs between differently voxelised clouds are biased by the sampling, so p2p runs on
        # the full clouds.)
        extra = ["--voxel", "0"] if method == "p2p" else []
        r = subprocess.run([exe, sp, tp, "--method", method, "--json", js, "--max-iterations", "80"] + extra,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        check(r.returncode == 0, "%s runs (%s)" % (method, r.stderr.strip()))
        if r.returncode == 0:
            res = json.load(open(js))
            T = np.array(res["T_target_source"]).reshape(4, 4)
            check(np.abs(T[:3, 3] - t).max() < 0.003, "%s translation %s" % (method, T[:3, 3]))
            check(abs(math.atan2(T[1, 0], T[0, 0]) - yaw) < math.radians(0.05), "%s yaw" % method)
            check("T_target_source =" in r.stdout and "degeneracy" in r.stdout, "%s prints the report" % method)
            outputs[method] = r.stdout
    # --help states the defaults the code applies (it is generated from them); the gate it
    # promises is the gate the runs above ended with.
    r = subprocess.run([exe, "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    helptext = " ".join(r.stdout.split())
    check(r.returncode == 0, "--help exits 0")
    for phrase in ("p2plane (default)", "(default 1 m)", "for p2plane and gicp at least 1 m",
                   "the gate of p2plane and gicp stays 1 m", "(default cauchy)",
                   "the current gate for p2plane and gicp, the current gate / 3 for p2p and thermo",
                   "at most N iterations (default 50)", "at most 16384 points", "(>= 3; default 10)"):
        check(phrase in helptext, "--help says %r" % phrase)

    def final_gate(out):
        m = re.search(r"correspondence gate ([0-9.e+-]+) m -> ([0-9.e+-]+) m \(adaptive\)", out)
        return (float(m.group(1)), float(m.group(2))) if m else (None, None)

    for method in ("p2plane", "gicp"):
        first, last = final_gate(outputs.get(method, ""))
        check(first == 1.0 and last == 1.0, "%s: the gate stayed 1 m as --help says (%s -> %s)" % (method, first, last))
    # p2p: the gate shrinks, not below 3 x the target's median point spacing (nearest neighbours of
    # 2000 sampled target points against all of them).
    sample = tgt[np.random.default_rng(0).choice(len(tgt), 2000, replace=False)]
    nn = []
    for q in sample:
        d2 = np.sum((tgt - q) ** 2, axis=1)
        nn.append(np.sqrt(np.partition(d2, 1)[1]))
    spacing = float(np.median(nn))
    first, last = final_gate(outputs.get("p2p", ""))
    check(last is not None and 0.9 * 3 * spacing <= last < 1.0,
          "p2p: the gate shrank to %s m, not below 3 x spacing (%.4f m)" % (last, 3 * spacing))
    init = os.path.join(d, "init.txt")
    with open(init, "w") as f:
        f.write("1 0 0 0.1\n0 1 0 -0.05\n0 0 1 0.02\n0 0 0 1\n")
    r = subprocess.run([exe, sp, tp, "--init", init, "--json", js], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    check(r.returncode == 0 and json.load(open(js))["converged"], "--init file")
    # Bad input: one clear line on stderr, non-zero exit.
    empty, garbage, nanf = os.path.join(d, "e.ply"), os.path.join(d, "g.pcd"), os.path.join(d, "n.pcd")
    open(empty, "w").close()
    with open(garbage, "w") as f:
        f.write("this is not a cloud\n")
    write_pcd(nanf, np.full((10, 3), np.nan))
    for bad, why in ((empty, "empty file"), (garbage, "garbage"), (os.path.join(d, "missing.ply"), "missing"),
                     (nanf, "all NaN"), (os.path.join(d, "x.xyz"), "unknown extension")):
        r = subprocess.run([exe, bad, tp], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        check(r.returncode == 1 and len(lines) == 1 and lines[0].startswith("rc-register: error:"),
              "%s -> one error line, exit 1 (%d, %r)" % (why, r.returncode, r.stderr.strip()))
    r = subprocess.run([exe, sp], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    check(r.returncode == 2, "missing TARGET -> usage, exit 2")
    r = subprocess.run([exe, sp, tp, "--method", "ndt"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    check(r.returncode == 2 and "unknown registration method" in r.stderr, "bad method -> exit 2")
sys.exit(1 if fails else 0)
