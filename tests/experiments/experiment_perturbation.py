#!/usr/bin/env python3
"""tools/rc experiment perturbation: basin of convergence of p2p, p2plane and Thermo-ICP.

100 seeded initial perturbations (up to 0.5 m and 30 deg) of a simulated lab-room sweep pair, and
of the real scan ../shared/data/octomap-scan (registered against a cropped, noised, transformed
copy of itself; skipped with a message when the folder is absent). Success: within 2 deg and 5 cm.
Driver: BUILD/bin/rc-experiment-perturbation (tools/experiments/perturbation).
"""
import argparse
import bz2
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REAL = os.path.join(os.path.dirname(ROOT), "shared", "data", "octomap-scan", "scan.dat.bz2")


def real_scan_pcd(tmpdir):
    """The OctoMap scan (x y z per line) as an ASCII PCD, or None if it is not here."""
    if not os.path.exists(REAL):
        return None
    pts = []
    with bz2.open(REAL, "rt") as f:
        for line in f:
            v = line.split()
            if len(v) >= 3 and not line.startswith(("#", "NODE")):
                try:
                    pts.append("%s %s %s" % (float(v[0]), float(v[1]), float(v[2])))
                except ValueError:
                    pass
    path = os.path.join(tmpdir, "octomap_scan.pcd")
    with open(path, "w") as f:
        f.write("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %d\nHEIGHT 1\n"
                "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n" % (len(pts), len(pts)))
        f.write("\n".join(pts) + "\n")
    return path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "perturbation.json"))
    ap.add_argument("--trials", type=int, default=100)
    args = ap.parse_args()
    exe = os.path.join(args.build, "bin", "rc-experiment-perturbation")
    if not os.access(exe, os.X_OK):
        sys.exit("experiment perturbation: %s is missing (build target rc-experiment-perturbation)" % exe)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [exe, "--scene", os.path.join(ROOT, "etc", "scenes", "lab-room.scene"), "--trials", str(args.trials),
               "--out", args.out]
        real = real_scan_pcd(tmp)
        if real:
            cmd += ["--real", real]
        else:
            print("experiment perturbation: %s is absent: success_rate_real_p2plane skipped" % REAL, file=sys.stderr)
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        sys.exit("experiment perturbation: the driver failed (exit %d)" % r.returncode)
    sys.stderr.write(r.stderr)
    res = json.load(open(args.out))
    if not real:
        res["real_scan"] = "absent (%s)" % REAL
    with open(args.out, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
