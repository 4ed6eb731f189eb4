#!/usr/bin/python3
"""Compare the victims of a demo run over Ice with rc-experiment-victims' in-process run on one building.

  compare_demo.py --path BUILDING.path --experiment EXP.json --demo DEMO_DIR [--demo DEMO_DIR2] [--json OUT]

Both runs' reported victims are matched to the experiment's truth (the visible body's centre, scene
frame) with the experiment's rule: within 1 m in the plane, nearest pairs first; the demo's positions
(map frame: the odometry frame at the robot's start pose) are moved into the scene frame by the
path's start pose. Prints a Markdown table per run and the figures beside each other
(docs/victims.md, "In process and over Ice").
"""
import argparse
import json
import math
import os


def start_pose(path):
    for line in open(path):
        w = line.split()
        if w and w[0] == "start":
            return float(w[1]), float(w[2]), float(w[3]) if len(w) > 3 else 0.0
    return 0.0, 0.0, 0.0


def match(truth, reports, match_m=1.0):
    """Nearest pairs first within match_m (plane): {truth index: report index}."""
    pairs = sorted((math.hypot(r[0] - t[0], r[1] - t[1]), i, j)
                   for i, t in enumerate(truth) for j, r in enumerate(reports))
    got, used_t, used_r = {}, set(), set()
    for d, i, j in pairs:
        if d < match_m and i not in used_t and j not in used_r:
            got[i] = j
            used_t.add(i)
            used_r.add(j)
    return got


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--path", required=True)
    ap.add_argument("--experiment", required=True)
    ap.add_argument("--demo", action="append", required=True)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    x0, y0, yaw = start_pose(a.path)
    c, s = math.cos(yaw), math.sin(yaw)
    ex = json.load(open(a.experiment))
    # The generator writes each victim's posture into the scene's comments ("#   victim v1: curled, ...").
    posture = {}
    scene = os.path.join(os.path.dirname(a.path), os.path.basename(a.path)[:-len(".path")] + ".scene")
    if os.path.exists(scene):
        for line in open(scene):
            w = line.split()
            if len(w) > 3 and w[:2] == ["#", "victim"]:
                posture[w[2].rstrip(":")] = w[3].rstrip(",")
    truth = [t["visible_centre"] for t in ex["truth"]]
    runs = {"in process": [f["position_m"] for f in ex["found"]]}
    figures = {"in process": {"map_points": ex.get("diag", {}).get("map_points"), "sweeps_fused": ex["sweeps_fused"],
                              "points_with_temperature": ex["thermal_coverage"]["points_with_temperature"],
                              "reachable_surface_seen": ex["thermal_coverage"]["reachable_surface_seen"],
                              "hot_threshold_c": ex["hot_threshold_c_median"]}}
    for k, d in enumerate(a.demo):
        vj = json.load(open(os.path.join(d, "victims.json")))
        sm = json.load(open(os.path.join(d, "summary.json")))
        name = "over Ice" + ("" if len(a.demo) == 1 else " #%d" % (k + 1))
        # map frame -> scene frame: p_scene = R(yaw) p_map + start
        runs[name] = [[c * v["position_m"][0] - s * v["position_m"][1] + x0,
                       s * v["position_m"][0] + c * v["position_m"][1] + y0, v["position_m"][2]] for v in vj["victims"]]
        tc = sm["thermal_coverage"]
        figures[name] = {"map_points": sm["map_points"], "sweeps_fused": sm["sweeps_fused"],
                         "points_with_temperature": tc["points_with_temperature"],
                         "reachable_surface_seen": tc["reachable_surface_seen"], "hot_threshold_c": vj["hot_threshold_c"],
                         "drops_total": sm["drops_total"], "simulated_seconds": sm["simulated_seconds"]}
    names = list(runs)
    out = {"building": os.path.basename(a.path), "truth": [], "false_positives": {}, "figures": figures}
    print("| victim | detectable | " + " | ".join("%s: found, error (m)" % n for n in names) + " | distance between the runs' reports (m) |")
    print("|---|---|" + "---|" * len(names) + "---|")
    m = {n: match(truth, runs[n]) for n in names}
    for i, t in enumerate(ex["truth"]):
        cells, pos = [], []
        for n in names:
            j = m[n].get(i)
            if j is None:
                cells.append("no")
                pos.append(None)
            else:
                r = runs[n][j]
                e = math.sqrt((r[0] - truth[i][0]) ** 2 + (r[1] - truth[i][1]) ** 2 + (r[2] - truth[i][2]) ** 2)
                cells.append("yes, %.3f" % e)
                pos.append(r)
        base = pos[0]
        dist = ["%.3f" % math.dist(base, p) if base is not None and p is not None else "–" for p in pos[1:]]
        print("| %s (%s) | %s | %s | %s |" % (t["name"], posture.get(t["name"]) or t.get("posture", "?"), "yes" if t["detectable"] else "no",
                                               " | ".join(cells), ", ".join(dist)))
        out["truth"].append({"name": t["name"], "detectable": t["detectable"],
                             "found": {n: pos[k] for k, n in enumerate(names)}})
    for n in names:
        fp = [runs[n][j] for j in range(len(runs[n])) if j not in m[n].values()]
        out["false_positives"][n] = fp
        print("false positives, %s: %d %s" % (n, len(fp), " ".join("(%.2f, %.2f, %.2f)" % tuple(p) for p in fp)))
    for n in names:
        print("%s: %s" % (n, json.dumps(figures[n])))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
