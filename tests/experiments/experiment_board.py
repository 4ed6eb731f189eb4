#!/usr/bin/env python3
"""The thermography paper's board experiment (issue 4 section 3, issue 14): one 10 s scan of the
rotating laser (beta = 60 deg, 6 rpm) while the Kenaf climbs the block, every board point
classified hot or cold from the fused temperature and compared with the board's true pattern where
its central beam really hit. Per seed, tools/experiments/board (rc-experiment-board, in process:
libs/simulation's World + renderer + the fusion component's core):
  - the robot is etc/rigs/rotating-board.conf as assembled for the seed (mounts, lenses, pan axis,
    thermal clock offset, encoders, a real thermal sensor: docs/simulation.md);
  - the rig the pipeline uses is what the project's calibration estimates from simulated board
    captures of that robot (tools/experiments/common/sim_calibration.hpp);
  - the fusion runs the shipped configuration (the library's defaults = etc/fusion.conf).

`--seeds A..B` (default 1..10; settings were tuned on 101..110 only) runs one seed at a time
(`--jobs N` in parallel, under nice) and writes out/experiments/board.json: the per-seed keys, the
mean, the worst seed and the seeds meeting the goals (tests/experiments/seedtable.py), plus the
same table for the exact (true) calibration (`diag_exact_calibration`) and without the thermal
clock offset (`diag_no_clock_offset`). Per-seed JSON and pictures in out/experiments/board/.

Keys per seed: board_points, excluded, correct, fraction_correct, fraction_excluded,
fraction_correct_without_motion_compensation, hot_threshold_c, excluded_by, calibration{...},
thermal_clock_offset_s, diag_pixel_error_*, and diag_exact_calibration_* / diag_no_clock_offset_*;
diagnostics of steps off as shipped and of the exact rig at the pan's true angle (diag_thermal_alignment*,
diag_ambiguity_*, diag_exact_true_pan_*) and diag_wrong_breakdown (docs/fusion.md, board).
Goal on the worst seed: fraction_correct >= 0.99 with fraction_excluded <= 0.10."""
import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seedtable import Goal, SeedTable, SeedsError, parse_seeds  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
GOALS = [("fraction_correct", ">=", 0.99), ("fraction_excluded", "<=", 0.10)]


def run_seed(exe, d, seed, extra, reuse=False):
    out = os.path.join(d, "seed-%d.json" % seed)
    if reuse and os.path.exists(out):
        with open(out) as f:
            return json.load(f)
    cmd = ["nice", exe, "--root", ROOT, "--out", out, "--png", os.path.join(d, "seed-%d.png" % seed),
           "--seed", str(seed)] + extra
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stderr[-4000:])
        raise RuntimeError("rc-experiment-board --seed %d failed (exit %d)" % (seed, r.returncode))
    with open(out) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("RC_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "board.json"))
    ap.add_argument("--seeds", default="1..10")
    ap.add_argument("--jobs", type=int, default=1, help="seeds run at once (only on an idle machine)")
    ap.add_argument("--reuse", action="store_true",
                    help="take a seed's out/experiments/board/seed-N.json where it exists (seeds run one by one "
                         "with the same build) instead of running it again")
    ap.add_argument("extra", nargs="*", help="passed to rc-experiment-board (e.g. --rig FILE)")
    a = ap.parse_args()
    try:
        seeds = parse_seeds(a.seeds)
    except SeedsError as e:
        sys.exit(str(e))
    exe = os.path.join(a.build, "bin", "rc-experiment-board")
    if not os.path.exists(exe):
        sys.exit("%s is not built (tools/rc setup)" % exe)
    d = os.path.join(os.path.dirname(os.path.abspath(a.out)), "board")
    os.makedirs(d, exist_ok=True)
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        results = list(pool.map(lambda s: run_seed(exe, d, s, a.extra, a.reuse), seeds))
    head = SeedTable("board", [Goal(*g) for g in GOALS])
    exact = SeedTable("board, exact calibration", [Goal("diag_exact_calibration_" + k, op, v) for k, op, v in GOALS])
    no_off = SeedTable("board, no clock offset", [Goal("diag_no_clock_offset_" + k, op, v) for k, op, v in GOALS])
    for s, r in zip(seeds, results):
        head.add(s, r)
        exact.add(s, {k: v for k, v in r.items() if k.startswith("diag_exact_calibration_")})
        no_off.add(s, {k: v for k, v in r.items() if k.startswith("diag_no_clock_offset_")})
    res = head.summary()
    res["diag_exact_calibration"] = exact.summary()
    res["diag_no_clock_offset"] = no_off.summary()
    res["command"] = "tools/rc experiment board --seeds %s%s" % (a.seeds, " --reuse" if a.reuse else "")
    with open(a.out, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(head.text())
    print(exact.text())
    print(no_off.text())
    print("written: %s (per seed: %s)" % (a.out, d))


if __name__ == "__main__":
    main()
