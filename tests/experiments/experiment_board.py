#!/usr/bin/env python3
"""The thermography paper's board experiment (issue 4, section 3): one 10 s scan of the rotating
laser (beta = 60 deg, 6 rpm) while the Kenaf climbs the block, every board point classified hot or
cold from the fused temperature and compared with the board's true pattern where its central beam
really hit. Runs tools/experiments/board (rc-experiment-board, in process: rc_simworld + renderer +
rc_fusion) and writes its JSON, plus out/experiments/board.png.

Keys: board_points, excluded, correct, fraction_correct, fraction_excluded,
fraction_correct_without_motion_compensation (and diagnostics). Deterministic for a seed.
Thermal mixed pixels (ThermalEdgeMode::Mixed, band 0.46 by default; `--mixed-band B` or
`--edge-mode blend|reject|nearest` as extra arguments) are excluded like mixed laser returns
(docs/fusion.md has the trade-off). Registration (docs/fusion.md, "Board: registration below
0.1 px"): the table angle from a local fit of the quantised encoder readings (`--joint-fit 0` to
compare), the temperature blended in time between the frames around each beam (`--time-blend 0`),
range smoothing over +-4 beams x +-1 line (`--smooth-half-beams 2` was the former window).
Diagnostics: `--odometry truth|wheel|gyro-period|true-rotation|true-translation`,
`--odometry-noise 0`, `--laser-noise 0`, `--encoder-res 0`; `diag_pixel_error_*` in the JSON."""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("RC_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "experiments", "board.json"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("extra", nargs="*", help="passed to rc-experiment-board (e.g. --chunk-s 0)")
    a = ap.parse_args()
    exe = os.path.join(a.build, "bin", "rc-experiment-board")
    if not os.path.exists(exe):
        sys.exit("%s is not built (tools/rc setup)" % exe)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    png = os.path.join(os.path.dirname(os.path.abspath(a.out)), "board.png")
    cmd = [exe, "--root", ROOT, "--out", a.out, "--png", png, "--seed", str(a.seed)] + a.extra
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stderr[-4000:])
        sys.exit("rc-experiment-board failed (exit %d)" % r.returncode)
    with open(a.out) as f:
        res = json.load(f)
    print(json.dumps(res, indent=2))
    print("picture: %s" % png)
    ok = res["fraction_correct"] >= 0.99 and res["fraction_excluded"] <= 0.10
    print("goal (fraction_correct >= 0.99, fraction_excluded <= 0.10): %s" % ("met" if ok else "NOT met"))


if __name__ == "__main__":
    main()
