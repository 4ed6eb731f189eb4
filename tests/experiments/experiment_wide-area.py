#!/usr/bin/env python3
"""The thermography paper's wide-area experiment (issue 4 section 3, issue 14): three rooms and a
corridor, three victims, the Kenaf driving etc/scenes/wide-area-moving.path without stopping while
the rotating laser (6 rpm) and the panning thermal camera work; every 10 s sweep fused by the
fusion component's core in its shipped configuration, victims accumulated across sweeps. Per seed,
tools/experiments/wide-area (rc-experiment-wide-area, in process):
  - the robot is etc/rigs/rotating-wide-area.conf as assembled for the seed (docs/simulation.md);
  - the pipeline's rig is what the project's calibration estimates from simulated board captures of
    that robot (tools/experiments/common/sim_calibration.hpp);
  - the laser's rigid placement on the robot: the pipeline runs first with the drawing's placement
    (diag_drawing_placement_*), then with the one the hand-eye calibration of that pass's
    registrations against the odometry estimates (rc::calibration::estimatePlacementHandEye), on
    the same captured data (the headline keys; `-- --placement drawing`: one pass, the drawing's);
  - a further pass fuses the same robot's data with the exact (true) rig and exposure stamps
    (diag_exact_calibration_*), so the cost of calibration and clock errors is visible.

Victims are located by their body (rc::fusion::detectVictims' body estimate) and scored against
the centre of each victim's primitives' box. Three pipelines: "mapped" (the headline keys: each
sweep's victim evidence moved by the desktop mapper's pose correction, then detected over all
sweeps), "accumulated" (odometry frame) and "core" (the fusion component's victims()).

`--seeds A..B` (default 1..10) writes out/experiments/wide-area.json with the per-seed keys, the
mean, the worst seed and the seeds meeting the goals (tests/experiments/seedtable.py), and the
same table for the exact calibration. One seed takes minutes (`--jobs N` only on an idle machine).
Goal on the worst seed: 3 of 3 found, 0 false, max_position_error_m <= 0.15."""
import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seedtable import Goal, SeedTable, SeedsError, parse_seeds  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
GOALS = [("victims_found", ">=", 3), ("false_positives", "<=", 0), ("max_position_error_m", "<=", 0.15)]


def run_seed(exe, d, seed, extra):
    out = os.path.join(d, "seed-%d.json" % seed)
    cmd = ["nice", exe, "--root", ROOT, "--out", out, "--top", os.path.join(d, "seed-%d_top.png" % seed),
           "--binarised", os.path.join(d, "seed-%d_binarised.png" % seed), "--seed", str(seed)] + extra
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stderr[-4000:])
        raise RuntimeError("rc-experiment-wide-area --seed %d failed (exit %d)" % (seed, r.returncode))
    with open(out) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("RC_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "wide-area.json"))
    ap.add_argument("--seeds", default="1..10")
    ap.add_argument("--jobs", type=int, default=1, help="seeds run at once (only on an idle machine)")
    ap.add_argument("--collect", action="store_true",
                    help="run nothing: build the table from the per-seed files a run wrote (seeds run in pieces)")
    ap.add_argument("extra", nargs="*", help="passed to rc-experiment-wide-area")
    a = ap.parse_args()
    try:
        seeds = parse_seeds(a.seeds)
    except SeedsError as e:
        sys.exit(str(e))
    exe = os.path.join(a.build, "bin", "rc-experiment-wide-area")
    if not os.path.exists(exe):
        sys.exit("%s is not built (tools/rc setup)" % exe)
    d = os.path.join(os.path.dirname(os.path.abspath(a.out)), "wide-area")
    os.makedirs(d, exist_ok=True)
    if a.collect:
        results = []
        for s in seeds:
            f = os.path.join(d, "seed-%d.json" % s)
            if not os.path.exists(f):
                sys.exit("experiment wide-area --collect: %s is missing (seed %d not run)" % (f, s))
            with open(f) as fh:
                results.append(json.load(fh))
    else:
        with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
            results = list(pool.map(lambda s: run_seed(exe, d, s, a.extra), seeds))
    head = SeedTable("wide-area", [Goal(*g) for g in GOALS])
    exact = SeedTable("wide-area, exact calibration", [Goal("diag_exact_calibration_" + k, op, v) for k, op, v in GOALS])
    drawing = SeedTable("wide-area, the drawing's laser placement (pass 1)",
                        [Goal("diag_drawing_placement_" + k, op, v) for k, op, v in GOALS])
    for s, r in zip(seeds, results):
        head.add(s, {k: v for k, v in r.items() if not isinstance(v, dict)})
        if all("diag_exact_calibration_" + k in r for k, _, _ in GOALS):
            exact.add(s, {k: v for k, v in r.items() if k.startswith("diag_exact_calibration_")})
        if all("diag_drawing_placement_" + k in r for k, _, _ in GOALS):
            drawing.add(s, {k: v for k, v in r.items() if k.startswith("diag_drawing_placement_")})
    res = head.summary()
    res["per_seed_detail"] = results
    if exact.rows:
        res["diag_exact_calibration"] = exact.summary()
    if drawing.rows:
        res["diag_drawing_placement"] = drawing.summary()
    res["command"] = "tools/rc experiment wide-area --seeds %s%s" % (a.seeds, (" -- " + " ".join(a.extra)) if a.extra else "")
    if a.collect:
        res["collected_from"] = d
    with open(a.out, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(head.text())
    if exact.rows:
        print(exact.text())
    if drawing.rows:
        print(drawing.text())
    print("written: %s (per seed: %s)" % (a.out, d))


if __name__ == "__main__":
    main()
