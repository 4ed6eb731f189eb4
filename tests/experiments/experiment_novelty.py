#!/usr/bin/env python3
"""tools/rc experiment novelty [--seeds A..B] -> out/experiments/novelty.json (and novelty_box.png).

Per seed N, the C++ driver (tools/experiments/novelty/experiment_novelty.cpp) maps independent
simulated runs of the novelty-* scenes: the current run with seed N, the reference run with seed
1000 + N (other range and odometry noise, other stops along the path, other stamps), each map built
by the desktop's mapper (rc::mapping::Mapper, etc/mapper.conf's defaults) from the Robex's wheel
odometry and its registration, and the current map moved by a start-pose error of 0.2-0.5 deg and
1-2 cm. Six cases (box, cylinder, sphere, removed, moved, no change) are scored against the
simulator's scenes; the detector runs with the visibility test (docs/novelty.md).
Default seeds 1..10 (2-4 minutes a seed: seven simulated runs of three nodding sweeps, cached in
out/experiments/novelty_cache/). Writes the per-seed table, the mean, the worst seed and how many
seeds met the goals (tests/experiments/seedtable.py).
"""
import argparse
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seedtable import Goal, SeedTable, parse_seeds, SeedsError  # noqa: E402

GOALS = [
    Goal("f1", ">=", 0.95),
    Goal("false_alarm_clusters_no_change", "==", 0),
    Goal("sq_size_error_pct", "<=", 5.0),
    Goal("sq_position_error_m", "<=", 0.02),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", default="1..10", help="seeds to run (default 1..10)")
    ap.add_argument("--case", default="", help="one case only (box, cylinder, sphere, removed, moved, no_change)")
    ap.add_argument("--no-visibility", action="store_true", help="the detector without the visibility test (diagnostic)")
    args = ap.parse_args()
    try:
        seeds = parse_seeds(args.seeds)
    except SeedsError as e:
        sys.exit("experiment novelty: %s" % e)
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    exe = os.path.join(args.build, "bin", "experiment_novelty")
    if not os.path.exists(exe):
        sys.exit("experiment novelty: not built (cmake --build %s --target experiment_novelty)" % args.build)
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    table = SeedTable("novelty", GOALS)
    t0 = time.time()
    for k, seed in enumerate(seeds):
        seed_out = os.path.join(out_dir, "novelty-seed%d.json" % seed)
        cmd = [exe, "--scenes", os.path.join(root, "etc", "scenes"), "--cache", os.path.join(out_dir, "novelty_cache"),
               "--rig", os.path.join(root, "etc", "rigs", "nodding.conf"), "--seed", str(seed), "--out", seed_out]
        if k == 0:
            cmd += ["--png", os.path.join(out_dir, "novelty_box.png")]
        if args.case:
            cmd += ["--case", args.case]
        if args.no_visibility:
            cmd.append("--no-visibility")
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            sys.stderr.write(r.stderr)
            sys.exit("experiment novelty: the driver failed on seed %d (exit %d)" % (seed, r.returncode))
        with open(seed_out) as f:
            res = json.load(f)
        os.remove(seed_out)
        res.pop("seed", None)
        table.add(seed, res)
        print("novelty seed %d: f1 %.4f, false alarms %d, size %.2f %%, position %.4f m" % (
            seed, res["f1"], res["false_alarm_clusters_no_change"], res["sq_size_error_pct"],
            res["sq_position_error_m"]), file=sys.stderr)
    summary = table.summary()
    summary["goals_met"] = summary["goals_met_on_worst_seed"]
    summary["experiment_seconds"] = round(time.time() - t0, 1)
    summary["method"] = ("per seed: reference (seed 1000+N) and current (seed N) maps from independent simulated runs "
                         "(other noise, stops and stamps), each built by rc::mapping::Mapper from wheel odometry and "
                         "registration; start-pose error 0.2-0.5 deg, 1-2 cm on the current map; visibility test %s"
                         % ("off" if args.no_visibility else "on"))
    with open(args.out, "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    print(table.text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
