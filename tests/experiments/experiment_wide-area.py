#!/usr/bin/env python3
"""The thermography paper's wide-area experiment (issue 4, section 3): three rooms and a corridor,
three victims, the Kenaf driving etc/scenes/wide-area-moving.path without stopping while the
rotating laser (6 rpm) and the panning thermal camera work; every 10 s sweep fused by the fusion
component's core, victims accumulated across sweeps. Runs tools/experiments/wide-area
(rc-experiment-wide-area, in process) and writes its JSON, plus out/experiments/wide-area_top.png
(top view by temperature) and wide-area_binarised.png (hot points, victims found and true).

Victims are located by their body (rc::fusion::detectVictims' body estimate: the laser points grown
from the hot cluster above the fitted floor) and scored against the centre of each victim's
primitives' box. Three pipelines: "mapped" (the headline keys: each sweep's victim evidence moved by
the desktop mapper's pose correction, rc::mapping::Mapper in icp_odometry_loop, then detected over
all sweeps together), "accumulated" (the same evidence in the odometry frame) and "core" (the fusion
component's FusionCore::victims(), odometry frame).

Keys: victims_true, victims_found, false_positives, max_position_error_m (world frame: what drift
the mapper left counts), max_position_error_xy_m, max_position_error_drift_removed_m,
accumulated_* and core_* (the same for the other pipelines), mapper_* and
trajectory_max_error_{odometry,mapped}_m (sweep-start positions against the truth), and per
pipeline the truth and found victims (size, body_points, completed_m). Deterministic for a seed."""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("RC_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "wide-area.json"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("extra", nargs="*", help="passed to rc-experiment-wide-area")
    a = ap.parse_args()
    exe = os.path.join(a.build, "bin", "rc-experiment-wide-area")
    if not os.path.exists(exe):
        sys.exit("%s is not built (tools/rc setup)" % exe)
    d = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(d, exist_ok=True)
    cmd = [exe, "--root", ROOT, "--out", a.out, "--top", os.path.join(d, "wide-area_top.png"),
           "--binarised", os.path.join(d, "wide-area_binarised.png"), "--seed", str(a.seed)] + a.extra
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stderr[-4000:])
        sys.exit("rc-experiment-wide-area failed (exit %d)" % r.returncode)
    with open(a.out) as f:
        res = json.load(f)
    print(json.dumps(res, indent=2))
    for p in ("accumulated", "core"):
        print("%s: %d of 3, %d false, max error %.3f m (drift removed %.3f m)" % (
            p, res[p + "_victims_found"], res[p + "_false_positives"], res[p + "_max_position_error_m"],
            res[p + "_max_position_error_drift_removed_m"]))
    ok = (res["victims_found"] == res["victims_true"] == 3 and res["false_positives"] == 0
          and res["max_position_error_m"] <= 0.15)
    print("goal (3 of 3, 0 false, error <= 0.15 m): %s" % ("met" if ok else "NOT met"))


if __name__ == "__main__":
    main()
