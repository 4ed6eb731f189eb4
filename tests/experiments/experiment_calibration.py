#!/usr/bin/env python3
"""tools/rc experiment calibration: the calibration experiment (issue 4, section 1).

Runs BUILD/bin/rc-experiment-calibration (tools/experiments/calibration), which simulates the
nodding rig of etc/rigs/nodding.conf in front of the infrared board (etc/scenes/calib-board.scene)
over seeded noisy runs and calibrates: RGB and thermal intrinsics (Zhang), laser-camera extrinsics
(Tsai's linear method, then Levenberg-Marquardt with the board-plane constraint, correspondences
found automatically), the thermal camera's pan axis; the thermal board as a hand-held one looks
(partial views, low contrast, noise, a warm hand, both polarities, 8/16-bit: thermal_hard_*);
OpenCV's real chessboard photographs (../shared/data/opencv-chessboard) and the real thermal views
of a coded board (../shared/data/thermal-board: thermal_real_*), each skipped with a message when
absent.

Writes --out (JSON, keys in docs/calibration.md) and the calibration files of the first run
(OpenCV YAML) beside it in <out dir>/calibration/.
"""
import argparse
import json
import os
import subprocess
import sys

GOALS = {
    "extrinsic_translation_error_mm_refined": 5.0,
    "extrinsic_rotation_error_deg_refined": 0.2,
    "rgb_reprojection_px": 0.5,
    "thermal_reprojection_px": 0.5,
}
# Issue 16 on the real thermal views: (key, goal, True if the value must be at least the goal).
THERMAL_REAL_GOALS = [
    ("thermal_real_found", 0.9, True),
    ("thermal_real_reprojection_px", 0.5, False),
    ("thermal_real_half_spread_pct", 1.0, False),
    ("thermal_real_half_spread_pct_max", 1.0, False),  # every split within 1 %, not only the median
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", required=True, help="build tree (with bin/rc-experiment-calibration)")
    ap.add_argument("--out", required=True, help="JSON file to write")
    ap.add_argument("--runs", type=int, default=3, help="seeded runs (default 3)")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    exe = os.path.join(args.build, "bin", "rc-experiment-calibration")
    if not os.access(exe, os.X_OK):
        sys.exit(f"experiment_calibration: {exe} is missing; build the target rc-experiment-calibration")
    out_dir = os.path.dirname(os.path.abspath(args.out))
    yaml_dir = os.path.join(out_dir, "calibration")
    os.makedirs(out_dir, exist_ok=True)
    shared = os.environ.get("RC_SHARED_DATA", os.path.join(root, "..", "shared", "data"))
    cmd = [exe, "--root", root, "--out", args.out, "--runs", str(args.runs), "--yaml-dir", yaml_dir,
           "--real-data", os.path.join(shared, "opencv-chessboard"), "--thermal-real", os.path.join(shared, "thermal-board")]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in proc.stderr.splitlines():
        if " rc info: " not in line:
            print(line, file=sys.stderr)
    if proc.returncode != 0:
        sys.exit(f"experiment_calibration: driver failed ({proc.returncode})")
    with open(args.out) as f:
        res = json.load(f)
    if "opencv_skipped" in res:
        print("real chessboard set absent: opencv_* keys skipped", file=sys.stderr)
    for key, goal in GOALS.items():
        v = res[key]
        print(f"{key:45s} {v:10.4f}  goal <= {goal}  {'ok' if v <= goal else 'MISSED'}")
    if "thermal_real_skipped" in res:
        print("real thermal views absent: thermal_real_* keys skipped", file=sys.stderr)
    else:
        for key, goal, at_least in THERMAL_REAL_GOALS:
            v = res[key]
            ok = v >= goal if at_least else v <= goal
            print(f"{key:45s} {v:10.4f}  goal {'>=' if at_least else '<='} {goal}  {'ok' if ok else 'MISSED'}")
    for key in ("extrinsic_translation_error_mm_linear", "extrinsic_rotation_error_deg_linear",
                "thermal_pan_translation_error_mm", "thermal_pan_rotation_error_deg",
                "thermal_pan_axis_angle_error_deg", "thermal_pan_axis_offset_error_mm",
                "opencv_fx", "opencv_fy", "opencv_cx", "opencv_cy", "opencv_reprojection_px",
                "thermal_hard_found", "thermal_hard_reprojection_px", "thermal_hard_fx_relative_error",
                "thermal_real_identified", "thermal_real_fx",
                "thermal_real_fy", "thermal_real_cx", "thermal_real_cy"):
        if key in res:
            print(f"{key:45s} {res[key]:10.4f}")
    if "thermal_real_saddle_corners" in res:
        s = res["thermal_real_saddle_corners"]
        print(f"{'thermal_real_saddle_corners (before)':45s} {s['reprojection_px']:.4f} px, half-split "
              f"{s['half_spread_pct']:.3f} % median, {s['half_spread_pct_max']:.3f} % worst")
    print(f"wrote {args.out} and {yaml_dir}/")


if __name__ == "__main__":
    main()
