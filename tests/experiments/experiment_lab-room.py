#!/usr/bin/python3
"""tools/rc experiment lab-room [--seeds A..B]: the cost-efficient paper's lab-room runs mapped by
the desktop's mapper against the simulator's truth, one simulation per seed.

Default seeds 1..3, not 1..10: one seed takes about 8-12 minutes on two cores (the simulated
sweeps of runs 24 and 31, cached per seed under out/experiments/lab-room-cache/seedN/, and the
mapping in mode icp_odometry_loop with its loop closures, 3-5 minutes a run).
Each seed runs BUILD/bin/rc-experiment-lab-room --seed N (laser and odometry noise of the
simulator drawn with seed N); the goal key `loop_final_drift_m` is the larger final drift of the
two runs in mode icp_odometry_loop. Writes the per-seed table, the mean, the worst seed and how
many seeds met the goal (tests/experiments/seedtable.py); the first seed's top views go to
out/experiments/lab-room_top.png. --modes adds the other mapper modes to every seed's record.
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seedtable import Goal, SeedTable, parse_seeds, SeedsError  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GOALS = [Goal("loop_final_drift_m", "<=", 0.02)]


def write_summary(table, a, seeds):
    summary = table.summary()
    summary["goals_met"] = summary["goals_met_on_worst_seed"]
    summary["seeds_requested"] = seeds
    summary["method"] = ("per seed: runs %s simulated (Robex wheel odometry with its typical slip, nodding UTM-30LX, "
                         "1 cm range noise), mapped by rc::mapping::Mapper with etc/mapper.conf's defaults" % a.runs)
    summary["command"] = "tools/rc experiment lab-room --seeds %s" % a.seeds
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    os.replace(tmp, a.out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "lab-room.json"))
    ap.add_argument("--seeds", default="1..3", help="seeds to run (default 1..3: a seed takes 8-12 minutes)")
    ap.add_argument("--quick", action="store_true", help="coarser sweeps (every 2nd beam, thin rays, faster nod)")
    ap.add_argument("--runs", default="24,31")
    ap.add_argument("--modes", default="icp_odometry_loop",
                    help="mapper modes per seed (icp, odometry, icp_odometry, icp_odometry_loop); the goal needs icp_odometry_loop")
    ap.add_argument("--turn-test", action="store_true", help="also the registration-only turn test (first seed)")
    a = ap.parse_args()
    try:
        seeds = parse_seeds(a.seeds)
    except SeedsError as e:
        sys.exit("experiment lab-room: %s" % e)
    if "icp_odometry_loop" not in a.modes.split(","):
        sys.exit("experiment lab-room: --modes must include icp_odometry_loop (the goal's mode)")
    exe = os.path.join(a.build, "bin", "rc-experiment-lab-room")
    if not os.path.exists(exe):
        sys.exit("experiment lab-room: %s is missing; build the target rc-experiment-lab-room" % exe)
    out_dir = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(out_dir, exist_ok=True)
    table = SeedTable("lab-room", GOALS)
    for k, seed in enumerate(seeds):
        seed_out = os.path.join(out_dir, "lab-room-seed%d.json" % seed)
        png = os.path.join(out_dir, "lab-room_top.png" if k == 0 else "lab-room_top-seed%d.png" % seed)
        cmd = [exe, "--repo", ROOT, "--out", seed_out, "--png", png, "--seed", str(seed),
               "--cache", os.path.join(out_dir, "lab-room-cache", "seed%d" % seed), "--runs", a.runs, "--modes", a.modes]
        if a.quick:
            cmd.append("--quick")
        if not (a.turn_test and k == 0):
            cmd.append("--no-turn-test")
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL)
        if r.returncode != 0:
            sys.exit("experiment lab-room: rc-experiment-lab-room failed on seed %d (exit %d)" % (seed, r.returncode))
        with open(seed_out) as f:
            res = json.load(f)
        os.remove(seed_out)
        res.pop("seed", None)
        table.add(seed, res)
        print("lab-room seed %d: loop-closure drift %.4f m" % (seed, res["loop_final_drift_m"]), file=sys.stderr)
        # The table so far after every seed (a seed takes minutes): an interrupted run keeps the
        # seeds it finished; `seeds_requested` says which were asked for.
        write_summary(table, a, seeds)
    print(table.text())
    print("wrote %s" % a.out, file=sys.stderr)


if __name__ == "__main__":
    main()
