#!/usr/bin/python3
"""The cost-efficient paper's lab-room runs mapped in four modes against the simulator's truth.

tools/rc experiment lab-room [--quick] [--runs 24,31] [--modes icp,odometry,...]
runs BUILD/bin/rc-experiment-lab-room, which simulates the fused sweeps once (cached under
out/experiments/lab-room-cache/), maps them and writes the JSON (keys per run and mode:
ate_rmse_m, final_drift_m, max_rotation_error_deg, seconds) and out/experiments/lab-room_top.png.
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "lab-room.json"))
    ap.add_argument("--quick", action="store_true", help="coarser sweeps (every 2nd beam, thin rays, faster nod)")
    ap.add_argument("--runs", default="24,31")
    ap.add_argument("--modes", default="icp,odometry,icp_odometry,icp_odometry_loop")
    a = ap.parse_args()
    exe = os.path.join(a.build, "bin", "rc-experiment-lab-room")
    if not os.path.exists(exe):
        sys.exit("experiment lab-room: %s is missing; build the target rc-experiment-lab-room" % exe)
    out_dir = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(out_dir, exist_ok=True)
    cmd = [exe, "--repo", ROOT, "--out", a.out, "--png", os.path.join(out_dir, "lab-room_top.png"),
           "--cache", os.path.join(out_dir, "lab-room-cache"), "--runs", a.runs, "--modes", a.modes]
    if a.quick:
        cmd.append("--quick")
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL)
    if r.returncode != 0:
        sys.exit("experiment lab-room: rc-experiment-lab-room failed (exit %d)" % r.returncode)
    with open(a.out) as f:
        res = json.load(f)
    print(json.dumps(res, indent=2))
    print("wrote %s and %s" % (a.out, os.path.join(out_dir, "lab-room_top.png")), file=sys.stderr)


if __name__ == "__main__":
    main()
