#!/usr/bin/env python3
"""The victims experiment (issue 15, section 2): generated buildings nobody tuned for
(rc::sim::generateBuilding, docs/scenes.md "Generated buildings"), the shipped pipeline on each,
scored against what was placed.

Per building, tools/experiments/victims (rc-experiment-victims, in process: the simulated robot on
the building's path, the rotating laser, the panning thermal camera, rc::fusion::StreamFusion with
the library defaults = etc/fusion.conf, the desktop's mapper; the victims placed as tools/demo.py
places the fusion component's victims). docs/victims.md says how it compares with the demo over Ice.

A victim is detectable when >= 20 % of its surface was inside a thermal frame at <= 8 m and
<= 45 deg incidence with a clear line of sight; the others are listed apart. Positions are compared
with the centre of the visible body (docs/victims.md, "The victims experiment").

`--scenes A..B` (default 1..30; the detector was tuned on 1001..1030) writes
out/experiments/victims.json: per building (seedtable.py's per_seed, mean, worst, goals met) and in
total (recall of the detectable, precision, false positives per building, position error median and
95th percentile, time from the first thermal frame that saw a victim to its report), the
non-detectable victims listed apart, and a picture sheet per building in out/experiments/victims/.
Goals over the buildings: recall >= 0.95 of the detectable, <= 0.05 false positives per building,
95th-percentile position error <= 0.20 m. One building takes minutes (`--jobs N` only on an idle
machine)."""
import argparse
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seedtable import Goal, SeedTable, SeedsError, parse_seeds  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
GOAL_RECALL, GOAL_FP_PER_BUILDING, GOAL_P95_M, GOAL_COVERAGE = 0.95, 0.05, 0.20, 0.80


def percentile(xs, q):
    if not xs:
        return None
    xs = sorted(xs)
    k = q * (len(xs) - 1)
    a = int(math.floor(k))
    b = min(len(xs) - 1, a + 1)
    return xs[a] + (k - a) * (xs[b] - xs[a])


def run_building(exe, d, seed, extra, show, replay):
    out = os.path.join(d, "building-%d.json" % seed)
    cmd = [exe, "--root", ROOT, "--out", out, "--seed", str(seed),
           "--sheet", os.path.join(d, "building-%d.png" % seed)] + (["--replay", d] if replay else ["--work", d]) + extra
    t0 = time.time()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    tail = []
    for line in p.stderr:
        tail = (tail + [line])[-40:]
        if line.startswith("victims: seed"):
            show(seed, line.split(": ", 2)[-1].strip(), time.time() - t0)
    if p.wait() != 0:
        sys.stderr.write("".join(tail))
        raise RuntimeError("rc-experiment-victims --seed %d failed (exit %d)" % (seed, p.returncode))
    with open(out) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("RC_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "victims.json"))
    ap.add_argument("--scenes", default="1..30", help="building seeds (tuning used 1001..1030)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="buildings run at once (only on an idle machine; 0: one per core). Each building's "
                         "simulation runs on a second thread beside its pipeline, but a third of its CPU time is "
                         "serial (building, replay, coverage), so one building keeps about 1.4 cores busy: "
                         "--jobs 2 keeps both cores of a 2-core machine busy")
    ap.add_argument("--replay", action="store_true",
                    help="score the buildings' earlier runs again (their evidence in out/experiments/victims/) "
                         "without simulating: the same victims for the same settings, in seconds")
    ap.add_argument("--collect", action="store_true",
                    help="only gather the buildings' JSON files already in the folder (runs made earlier)")
    ap.add_argument("--dir", default=None, help="where the per-building files go (default: OUT's folder/victims)")
    ap.add_argument("extra", nargs="*", help="passed to rc-experiment-victims")
    a, unknown = ap.parse_known_args()
    a.extra = unknown + a.extra  # study options (rc-experiment-victims' --min-mean-c C, ...)
    try:
        seeds = parse_seeds(a.scenes)
    except SeedsError as e:
        sys.exit(str(e).replace("--seeds", "--scenes"))
    exe = os.path.join(a.build, "bin", "rc-experiment-victims")
    if not os.path.exists(exe):
        sys.exit("%s is not built (tools/rc build)" % exe)
    d = a.dir or os.path.join(os.path.dirname(os.path.abspath(a.out)), "victims")
    os.makedirs(d, exist_ok=True)
    tty = sys.stdout.isatty()
    last = {}

    def show(seed, text, s):
        if tty:
            sys.stdout.write("\rvictims: building %d: %s (%.0f s)   " % (seed, text, s))
            sys.stdout.flush()
        elif time.time() - last.get(seed, 0) > 30:
            print("victims: building %d: %s (%.0f s)" % (seed, text, s), flush=True)
            last[seed] = time.time()

    results = {}

    def one(seed):
        if a.collect:
            with open(os.path.join(d, "building-%d.json" % seed)) as f:
                r = json.load(f)
        else:
            r = run_building(exe, d, seed, a.extra, show, a.replay)
        results[seed] = r
        if tty:
            sys.stdout.write("\n")
        print("victims: building %d done in %.0f s (%.0f CPU s): %d victims, %d detectable, %d found, %d false, p95 %s m"
              % (seed, r["wall_s"], r.get("cpu_s", float("nan")), r["victims_true"], r["victims_detectable"], r["detectable_found"],
                 r["false_positives"], "-" if r["position_error_p95_m"] is None else "%.3f" % r["position_error_p95_m"]),
              flush=True)
        return r

    t0 = time.time()
    if not a.replay and not a.collect:
        # The robot's calibration first, once (the buildings then read it from the folder).
        subprocess.run([exe, "--root", ROOT, "--seed", str(seeds[0]), "--work", d, "--calibrate-only"] + a.extra,
                       check=True, stdout=subprocess.DEVNULL)
    with ThreadPoolExecutor(max_workers=max(1, a.jobs if a.jobs > 0 else (os.cpu_count() or 1))) as pool:
        list(pool.map(one, seeds))

    # Per building (seedtable): a building without detectable victims has recall 1 (nothing to
    # miss) and position errors 0 (nothing to place); the totals below pool the victims instead.
    table = SeedTable("victims", [Goal("recall", ">=", GOAL_RECALL), Goal("false_positives", "<=", 0),
                                  Goal("position_error_p95_m", "<=", GOAL_P95_M)])
    det = found = reported = fp = 0
    cov_cells = cov_seen = 0.0
    cov_per = []
    errors, lats, nondet = [], [], []
    kf_errors, kf_found, kf_fp = [], 0, 0  # the keyframe placement (diagnostic; docs/victims.md)
    for s in seeds:
        r = results[s]
        row = {k: v for k, v in r.items() if not isinstance(v, (dict, list)) and k not in ("scene", "last_error")}
        row["recall"] = 1.0 if r["recall"] is None else r["recall"]
        row["position_error_p95_m"] = 0.0 if r["position_error_p95_m"] is None else r["position_error_p95_m"]
        row["position_error_median_m"] = 0.0 if r["position_error_median_m"] is None else r["position_error_median_m"]
        row["precision"] = 1.0 if r["precision"] is None else r["precision"]
        cov = r.get("thermal_coverage") or {}
        row["thermal_coverage_reachable"] = cov.get("reachable_surface_seen")
        row["thermal_coverage_points"] = cov.get("points_with_temperature")
        table.add(s, {k: v for k, v in row.items() if v is not None})
        det += r["victims_detectable"]
        found += r["detectable_found"]
        reported += r["reported"]
        fp += r["false_positives"]
        errors += r["position_errors_m"]
        kp = r.get("keyframe_placement") or {}
        kf_errors += kp.get("position_errors_m", [])
        kf_found += kp.get("detectable_found", 0)
        kf_fp += kp.get("false_positives", 0)
        lats += r["latencies_s"]
        cov = r.get("thermal_coverage") or {}
        if cov.get("reachable_cells") and cov.get("reachable_surface_seen") is not None:
            cov_cells += cov["reachable_cells"]
            cov_seen += cov["reachable_cells"] * cov["reachable_surface_seen"]
            cov_per.append(cov["reachable_surface_seen"])
        for t in r["truth"]:
            if not t["detectable"]:
                nondet.append({"building": s, "name": t["name"], "posture": t["posture"],
                               "body_length_m": t["body_length_m"], "covered_fraction": t["covered_fraction"],
                               "thermal_seen_share": round(t["thermal_seen_share"], 3), "found": t["found"]})
    res = table.summary()
    total = {
        "buildings": len(seeds), "victims_true": sum(results[s]["victims_true"] for s in seeds),
        "victims_detectable": det, "detectable_found": found, "reported": reported, "false_positives": fp,
        "recall": found / det if det else None,
        "precision": (reported - fp) / reported if reported else None,
        "false_positives_per_building": fp / len(seeds),
        "position_error_median_m": percentile(errors, 0.5), "position_error_p95_m": percentile(errors, 0.95),
        "position_error_max_m": max(errors) if errors else None,
        "keyframe_placement": {"recall": kf_found / det if det else None, "false_positives": kf_fp,
                               "position_error_median_m": percentile(kf_errors, 0.5),
                               "position_error_p95_m": percentile(kf_errors, 0.95)},
        "latency_median_s": percentile(lats, 0.5), "latency_p95_s": percentile(lats, 0.95),
        "latency_max_s": max(lats) if lats else None,
        "wall_s_per_building_mean": sum(results[s]["wall_s"] for s in seeds) / len(seeds),
        # What the buildings cost (each run's getrusage: every thread's CPU time, calibration included
        # where it ran); with --replay, what the re-scoring cost.
        "cpu_s_total": sum(results[s].get("cpu_s", 0.0) for s in seeds),
        "cpu_s_per_building_mean": sum(results[s].get("cpu_s", 0.0) for s in seeds) / len(seeds),
        "cpu_s_per_building_max": max(results[s].get("cpu_s", 0.0) for s in seeds),
        "cpu_s_per_simulated_s": (sum(results[s].get("cpu_s", 0.0) for s in seeds) /
                                  max(1e-9, sum(results[s].get("simulated_s", 0.0) for s in seeds))),
        "thermal_coverage_reachable": cov_seen / cov_cells if cov_cells else None,
        "thermal_coverage_reachable_min": min(cov_per) if cov_per else None,
        "rig": sorted({results[s].get("rig", "-") for s in seeds}),
        "pan": sorted({results[s].get("pan", "-") for s in seeds}),
    }
    total["goals"] = [
        {"key": "recall", "op": ">=", "value": GOAL_RECALL, "value_measured": total["recall"],
         "met": total["recall"] is not None and total["recall"] >= GOAL_RECALL},
        {"key": "false_positives_per_building", "op": "<=", "value": GOAL_FP_PER_BUILDING,
         "value_measured": total["false_positives_per_building"],
         "met": total["false_positives_per_building"] <= GOAL_FP_PER_BUILDING},
        {"key": "position_error_p95_m", "op": "<=", "value": GOAL_P95_M, "value_measured": total["position_error_p95_m"],
         "met": total["position_error_p95_m"] is not None and total["position_error_p95_m"] <= GOAL_P95_M},
        {"key": "thermal_coverage_reachable", "op": ">=", "value": GOAL_COVERAGE,
         "value_measured": total["thermal_coverage_reachable"],
         "met": total["thermal_coverage_reachable"] is not None and total["thermal_coverage_reachable"] >= GOAL_COVERAGE}]
    total["goals_met"] = all(g["met"] for g in total["goals"])
    res["total"] = total
    res["not_detectable"] = nondet
    res["per_building_detail"] = [results[s] for s in seeds]
    res["command"] = "tools/rc experiment victims --scenes %s%s" % (
        a.scenes, " --replay" if a.replay else " --collect" if a.collect else "")
    res["wall_s"] = round(time.time() - t0, 1)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)  # a fresh checkout has no out/
    with open(a.out, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(table.text())
    print("total over %d buildings: recall %s of %d detectable, precision %s, %.3f false per building, position "
          "error median %s m, p95 %s m; latency median %s s, max %s s; %d not detectable; thermal coverage %s "
          "of the reachable surface (worst building %s); goals %s"
          % (len(seeds), total["recall"], det, total["precision"], total["false_positives_per_building"],
             total["position_error_median_m"], total["position_error_p95_m"], total["latency_median_s"],
             total["latency_max_s"], len(nondet), total["thermal_coverage_reachable"],
             total["thermal_coverage_reachable_min"], "met" if total["goals_met"] else "NOT met"))
    print("wrote %s and the sheets in %s" % (a.out, d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
