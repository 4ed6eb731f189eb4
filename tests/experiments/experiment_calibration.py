#!/usr/bin/env python3
"""tools/rc experiment calibration: the calibration experiment (issue 4, section 1).

Runs BUILD/bin/rc-experiment-calibration (tools/experiments/calibration), which simulates the
nodding rig of etc/rigs/nodding.conf in front of the infrared board (etc/scenes/calib-board.scene)
over seeded noisy runs and calibrates: RGB and thermal intrinsics (Zhang), laser-camera extrinsics
(Tsai's linear method, then Levenberg-Marquardt with the board-plane constraint, correspondences
found automatically), the thermal camera's pan axis; and OpenCV's real chessboard photographs
(../shared/data/opencv-chessboard, skipped with a message when absent).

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
    cmd = [exe, "--root", root, "--out", args.out, "--runs", str(args.runs), "--yaml-dir", yaml_dir,
           "--real-data", os.environ.get("RC_SHARED_DATA", os.path.join(root, "..", "shared", "data")) + "/opencv-chessboard"]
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
    for key in ("extrinsic_translation_error_mm_linear", "extrinsic_rotation_error_deg_linear",
                "thermal_pan_translation_error_mm", "thermal_pan_rotation_error_deg",
                "thermal_pan_axis_angle_error_deg", "thermal_pan_axis_offset_error_mm",
                "opencv_fx", "opencv_fy", "opencv_cx", "opencv_cy", "opencv_reprojection_px"):
        if key in res:
            print(f"{key:45s} {res[key]:10.4f}")
    print(f"wrote {args.out} and {yaml_dir}/")


if __name__ == "__main__":
    main()
