#!/usr/bin/env python3
"""tools/rc experiment corridor [--seeds A..B]: the thermography paper's Thermo-ICP corridor
(docs/registration.md), one run per seed (default 1..10; 3-4 minutes a seed with the calibration
in the loop, the default; about 25-60 s with --calibration rig-file).

Each seed runs BUILD/bin/rc-experiment-corridor: the Kenaf stands at the experiment's origin and at
(-200 mm, 0, 0, 10 deg) from it in etc/scenes/corridor.scene; each sweep is the simulated rotating
laser with the thermal camera's rendered frames (its pan table tracking the laser as tools/rc demo
drives it by default, --pan track; --pan swing: the demo's former free swing, +-1.2 rad at 1 rad/s), fused by the fusion component's core (rc::fusion::StreamFusion,
etc/fusion.conf's values) from the gyro odometry; then plain ICP and
Thermo-ICP from the identity. Seed N draws the simulator's noise with seeds 2N-1 and 2N and, with
--calibration estimated (default), the robot as assembled for seed N (tools/experiments/common/
sim_rig.hpp) whose rig the fusion takes from calibrateSimulatedRig (simulated board captures of
that robot); --calibration rig-file fuses with the rig file the renderer also uses (exact).
Writes the per-seed table, the mean, the worst seed and how many seeds met the goals
(tests/experiments/seedtable.py).
"""
import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seedtable import Goal, SeedTable, parse_seeds, SeedsError  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

GOALS = [
    Goal("thermo_error_mm", "<=", 10.0),
    Goal("thermo_yaw_error_deg", "<=", 0.3),
    Goal("icp_degenerate", "==", True),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "corridor.json"))
    ap.add_argument("--seeds", default="1..10", help="seeds to run, e.g. 1..10, 3 or 1,4,7 (default 1..10)")
    ap.add_argument("--rig", help="rig file (default etc/rigs/rotating.conf)")
    ap.add_argument("--calibration", default="estimated", choices=["rig-file", "estimated"],
                    help="rig-file: the renderer and the fusion use the rig file (exact); estimated: the robot as "
                         "assembled per seed and the rig its calibration estimates (tools/experiments/common/"
                         "sim_calibration.hpp; minutes more a seed)")
    ap.add_argument("--pan", default="track", choices=["track", "swing"],
                    help="the thermal pan pattern: track the laser (tools/rc demo's default) or the former free swing")
    ap.add_argument("--diag-true-chain", action="store_true",
                    help="diagnostic: the estimated rig with the laser's true chain and head")
    ap.add_argument("--diag-decompose", action="store_true",
                    help="diagnostic (estimated calibration): the same captured data fused again with the laser's true "
                         "chain and head, with the thermal camera's true mount and lens, and with the true rig; "
                         "Thermo-ICP on each from the identity and from the true pose (key diag_decompose)")
    ap.add_argument("--clouds", help="also write each seed's two fused sweeps (PLY) to this folder")
    ap.add_argument("--jobs", type=int, default=1, help="seeds run at once (only on an idle machine)")
    args = ap.parse_args()
    try:
        seeds = parse_seeds(args.seeds)
    except SeedsError as e:
        sys.exit("experiment corridor: %s" % e)
    exe = os.path.join(args.build, "bin", "rc-experiment-corridor")
    if not os.access(exe, os.X_OK):
        sys.exit("experiment corridor: %s is missing (build target rc-experiment-corridor)" % exe)
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    def run_seed(seed):
        seed_out = os.path.join(out_dir, "corridor-seed%d.json" % seed)
        cmd = [exe, "--root", ROOT, "--seed", str(seed), "--out", seed_out]
        if args.rig:
            cmd += ["--rig", args.rig]
        cmd += ["--calibration", args.calibration, "--pan", args.pan]
        if args.diag_true_chain:
            cmd += ["--diag-true-chain", "1"]
        if args.diag_decompose:
            cmd += ["--diag-decompose", "1"]
        if args.clouds:
            d = os.path.join(args.clouds, "seed%d" % seed)
            os.makedirs(d, exist_ok=True)
            cmd += ["--clouds", d]
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            sys.stderr.write(r.stderr)
            raise RuntimeError("experiment corridor: the driver failed on seed %d (exit %d)" % (seed, r.returncode))
        with open(seed_out) as f:
            res = json.load(f)
        os.remove(seed_out)
        res.pop("seed", None)
        print("corridor seed %d: thermo %.2f mm %.3f deg, icp %.1f mm degenerate %s (%.0f s)" % (
            seed, res["thermo_error_mm"], res["thermo_yaw_error_deg"], res["icp_error_mm"],
            res["icp_degenerate"], res["seconds"]), file=sys.stderr)
        return res

    try:
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            results = list(pool.map(run_seed, seeds))
    except RuntimeError as e:
        sys.exit(str(e))
    table = SeedTable("corridor", GOALS)
    for seed, res in zip(seeds, results):
        table.add(seed, res)
    summary = table.summary()
    summary["goals_met"] = summary["goals_met_on_worst_seed"]
    summary["command"] = "tools/rc experiment corridor --seeds %s%s%s" % (
        args.seeds, "" if args.pan == "track" else " --pan " + args.pan, " --diag-true-chain" if args.diag_true_chain else "")
    if args.diag_decompose:
        summary["command"] += " --diag-decompose"
    pan_text = ("tracking the laser, as tools/rc demo --pan track" if args.pan == "track"
                else "the demo's former free swing, +-1.2 rad at 1 rad/s")
    cal_text = ("the rig file the renderer uses (exact)" if args.calibration == "rig-file"
                else "estimated by calibrateSimulatedRig on the seed's assembled rig")
    summary["method"] = ("two stop-and-scan sweeps per seed through the in-process pipeline (simulated robot, "
                         "rendered thermal frames (pan: %s), rc::fusion::StreamFusion with etc/fusion.conf's values, "
                         "gyro odometry); calibration: %s" % (pan_text, cal_text))
    with open(args.out, "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    print(table.text())
    print("wrote %s" % args.out, file=sys.stderr)


if __name__ == "__main__":
    main()
