#!/usr/bin/env python3
"""tools/rc experiment novelty -> out/experiments/novelty.json (and novelty_box.png).

Runs the C++ driver (tools/experiments/novelty/experiment_novelty.cpp): simulated maps of the
novelty-* scenes (three stops, a nodding sweep at each, 1 cm range noise), a registration error of
0.2-0.5 deg and 1-2 cm on the current map, 20 seeds per case (box, cylinder, sphere, removed, moved,
no change), scored against the simulator's labels; the knob at 0.5x, 1x and 1.5x its default.
Simulated clouds are cached in out/experiments/novelty_cache/ (delete it to re-simulate).
"""
import argparse
import json
import os
import subprocess
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--case", default="")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    exe = os.path.join(args.build, "bin", "experiment_novelty")
    if not os.path.exists(exe):
        print("experiment_novelty: not built (cmake --build %s --target experiment_novelty)" % args.build,
              file=sys.stderr)
        return 1
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    cmd = [exe, "--scenes", os.path.join(root, "etc", "scenes"),
           "--cache", os.path.join(out_dir, "novelty_cache"),
           "--out", args.out, "--png", os.path.join(out_dir, "novelty_box.png"),
           "--seeds", str(args.seeds)]
    if args.case:
        cmd += ["--case", args.case]
    t0 = time.time()
    r = subprocess.run(cmd)
    if r.returncode != 0:
        return r.returncode
    with open(args.out) as f:
        d = json.load(f)
    d["experiment_seconds"] = round(time.time() - t0, 1)
    with open(args.out, "w") as f:
        json.dump(d, f, indent=2)
    keys = ["precision", "recall", "f1", "false_alarm_clusters_no_change", "removed_detected",
            "sq_size_error_pct", "sq_position_error_m", "sq_rotation_error_deg", "threshold_f1_min",
            "seconds_per_pair"]
    print(json.dumps({k: d[k] for k in keys}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
