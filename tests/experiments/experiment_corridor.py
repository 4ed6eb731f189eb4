#!/usr/bin/env python3
"""tools/rc experiment corridor: the thermography paper's Thermo-ICP corridor (docs/registration.md).

Runs BUILD/bin/rc-experiment-corridor (two simulated sweeps of etc/scenes/corridor.scene with the
rotating rig, temperatures as a fused sweep carries them; ICP vs Thermo-ICP) and writes its keys.
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "corridor.json"))
    ap.add_argument("--clouds", help="also write the two sweeps (PLY) to this folder")
    args = ap.parse_args()
    exe = os.path.join(args.build, "bin", "rc-experiment-corridor")
    if not os.access(exe, os.X_OK):
        sys.exit("experiment corridor: %s is missing (build target rc-experiment-corridor)" % exe)
    cmd = [exe, "--scene", os.path.join(ROOT, "etc", "scenes", "corridor.scene"), "--out", args.out]
    if args.clouds:
        os.makedirs(args.clouds, exist_ok=True)
        cmd += ["--clouds", args.clouds]
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        sys.exit("experiment corridor: the driver failed (exit %d)" % r.returncode)
    res = json.load(open(args.out))
    goals = {
        "thermo_error_mm <= 10": res["thermo_error_mm"] <= 10,
        "thermo yaw error <= 0.3 deg": abs(res["thermo_yaw_deg"] - res["truth_yaw_deg"]) <= 0.3,
        "ICP flagged degenerate along the corridor": res["icp_degenerate"],
    }
    res["goals_met"] = all(goals.values())
    with open(args.out, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(json.dumps(res, indent=2))
    for k, v in goals.items():
        print("%-45s %s" % (k, "ok" if v else "MISSED"), file=sys.stderr)


if __name__ == "__main__":
    main()
