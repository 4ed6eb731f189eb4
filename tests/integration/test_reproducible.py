"""The main job is reproducible: the demo's deployment (tools/demo.py: rcnode, simulator, laser3d,
camera, thermalcamera, differentialrobot, fusion and mapper as separate processes over Ice), ended
at a fixed simulated instant (--end-s) once the robot has had victim v1 in view for two sweeps, is
run three times on one seed, the third with the other core busy: a Python busy loop and, beside
it, the whole deployment again on another seed. Every run of the seed must find the same victims at
the same positions (1 cm) and make the same map (point count within 0.5 %, the same number of
fused sweeps), and drop nothing; the run on the other seed must differ from them by more than
those tolerances (so the comparison can fail).

Tolerances (issue 14 §5): positions 1 cm, map points 0.5 %. With the simulator's paced clock and
fusion waiting for every stream by stamp, the runs are in fact identical; the tolerances leave
room for floating-point differences only.
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# Simulated seconds: the robot drives along the corridor towards room A; v1 (lying at (4.0, 3.8) m)
# is in view from the sweep that starts 30 s in, so the two sweeps that end before 45 s see it.
END_S = 45
POSITION_TOL_M = 0.01
POINTS_TOL = 0.005


def start_demo(out, seed):
    """tools/demo.py into out, started (a Popen; its output in out.log)."""
    os.makedirs(out, exist_ok=True)
    log = open(out + ".log", "w")
    return subprocess.Popen([sys.executable, os.path.join(ROOT, "tools", "demo.py"), "--build", h.build_dir(),
                             "--out", out, "--seed", str(seed), "--end-s", str(END_S), "--without", "novelty",
                             # v1's two sweeps are reported (shipped: confirmed after 3 sweeps)
                             "--fusion-key", "Fusion.Victims.MinSightings=2",
                             "--max-minutes", "8"], stdout=log, stderr=subprocess.STDOUT)


def finish_demo(p, out):
    """Waits for a run; returns (summary, victims)."""
    try:
        code = p.wait(timeout=600)
    except subprocess.TimeoutExpired:
        p.kill()
        code = p.wait()
    if code != 0:
        with open(out + ".log") as f:
            raise AssertionError("demo failed (%d):\n%s" % (code, f.read()[-3000:]))
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out, "victims.json")) as f:
        victims = json.load(f)
    return summary, victims


def differences(a, b):
    """What differs beyond the tolerances between two runs (summary, victims): a list of texts."""
    (sa, va), (sb, vb) = a, b
    out = []
    if sa["sweeps_fused"] != sb["sweeps_fused"]:
        out.append("sweeps fused %d vs %d" % (sa["sweeps_fused"], sb["sweeps_fused"]))
    na, nb = sa["map_points"], sb["map_points"]
    if abs(na - nb) > POINTS_TOL * max(na, nb):
        out.append("map points %d vs %d (%.2f %%)" % (na, nb, 100.0 * abs(na - nb) / max(na, nb)))
    pa = {v["matches_truth"]: v["position_m"] for v in va["victims"] if v["matches_truth"]}
    pb = {v["matches_truth"]: v["position_m"] for v in vb["victims"] if v["matches_truth"]}
    if sorted(pa) != sorted(pb):
        out.append("victims found %s vs %s" % (sorted(pa), sorted(pb)))
    for name in sorted(set(pa) & set(pb)):
        d = math.dist(pa[name], pb[name])
        if d > POSITION_TOL_M:
            out.append("%s moved %.3f m" % (name, d))
    fa = len(va["victims"]) - len(pa)
    fb = len(vb["victims"]) - len(pb)
    if fa != fb:
        out.append("false positives %d vs %d" % (fa, fb))
    return out


class Reproducible(unittest.TestCase):
    def test_three_runs_of_one_seed_agree_and_another_seed_differs(self):
        if not os.path.exists(os.path.join(h.build_dir(), "bin", "fusion")):
            self.skipTest("the components are not built in %s" % h.build_dir())
        with tempfile.TemporaryDirectory(prefix="rc-repro-") as tmp:
            runs = []
            for i in range(2):
                out = os.path.join(tmp, "run%d" % i)
                runs.append(finish_demo(start_demo(out, 1), out))
            # The third run with the other core busy: a busy loop, and the other seed's run beside it.
            hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
            try:
                o2, os2 = os.path.join(tmp, "run2"), os.path.join(tmp, "seed2")
                p2, ps2 = start_demo(o2, 1), start_demo(os2, 2)
                runs.append(finish_demo(p2, o2))
                other = finish_demo(ps2, os2)
            finally:
                hog.kill()
                hog.wait()
            first = runs[0]
            self.assertIn("v1", [v["matches_truth"] for v in first[1]["victims"]],
                          "v1 must be in view by %d s simulated: %s" % (END_S, first[1]["victims"]))
            for i, r in enumerate(runs):
                print("run %d%s: %d sweeps, %d map points, victims %s, drops %d" % (
                    i, " (busy core)" if i == 2 else "", r[0]["sweeps_fused"], r[0]["map_points"],
                    {v["matches_truth"]: v["position_m"] for v in r[1]["victims"]}, r[0]["drops_total"]))
                self.assertEqual(r[0]["drops_total"], 0, "run %d dropped data: %s" % (i, r[0]["streams"]))
                self.assertEqual(r[0]["simulated_seconds"], first[0]["simulated_seconds"])
            for i in (1, 2):
                self.assertEqual(differences(first, runs[i]), [], "run %d against run 0" % i)
            # The comparison sees a real difference: another seed draws other noise (laser ranges,
            # odometry, thermal), so its map and victims differ beyond the tolerances.
            print("seed 2: %d sweeps, %d map points, victims %s" % (
                other[0]["sweeps_fused"], other[0]["map_points"],
                {v["matches_truth"]: v["position_m"] for v in other[1]["victims"]}))
            self.assertNotEqual(differences(first, other), [], "seed 2 gave the same result as seed 1")


if __name__ == "__main__":
    unittest.main()
