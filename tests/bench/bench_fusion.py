"""tools/rc bench fusion -> out/bench/fusion.json

The per-point fusion work of one real simulated sweep on one core: pose interpolation per beam,
points, mixed edges, normals, projection into every thermal and RGB image, the depth-buffer
occlusion test, the validity rules, best-view selection and sampling.

points_per_s            points / CPU second of rc::fusion::Fuser::fuse (median of --reps runs) with
                        near-duplicate frame pruning (FusionConfig::frame_prune_translation_m =
                        0.10 m, frame_prune_rotation_rad = 3 deg: images whose camera pose is that
                        close to an already used one of the same camera are skipped)
points_per_s_best_run   the same from the fastest run (the least disturbed on a shared machine)
exact_points_per_s      the same without pruning (every image used)
baseline_points_per_s   the same work on the same data the straightforward OpenCV way, every image
                        (tests/unit/fusion/baseline: per-point slerp, cv::projectPoints per image
                        over the sweep, the same occlusion and validity rules)
ratio, exact_ratio      baseline CPU seconds / pruned (exact) CPU seconds
agreement               how often the exact run and the baseline agree (flags, frame, values), and
                        whether that is within the baseline's stated tolerance
kernels                 the Fuser's kernel set (--kernels auto|generic|avx512; data.kernels)
pruned_vs_exact         how the pruned output differs from the exact one: identical flags and
                        thermal frame, temperature and colour differences (max, mean, p99)
data                    scene, sweep size, images, projections per point, robot travel;
                        fast_run_seconds: every timed run in order (this machine's speed changes
                        by about a third from one moment to the next: it shows here)

Data: the thermography rig (UTM-30LX tilted 60 deg, table at 6 rpm, one 360 deg sweep in 10 s)
on the Kenaf driving along the wide-area corridor, RGB 640 x 480 at 10 fps and thermal
320 x 240 on its panning table at 8 fps, rendered by libs/simulation (bench_fusion.cpp).
Benchmarks measure; nothing here fails on a machine's speed.
"""
import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench", "fusion.json"))
    ap.add_argument("--scene", default=os.path.join(ROOT, "etc", "scenes", "wide-area.scene"))
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--prune-m", type=float, default=0.10, help="frame_prune_translation_m (0: off)")
    ap.add_argument("--prune-deg", type=float, default=3.0, help="frame_prune_rotation_rad in degrees")
    ap.add_argument("--kernels", choices=("auto", "generic", "avx512"), default="auto",
                    help="the Fuser's kernel set (rc::fusion::FuserKernels)")
    args = ap.parse_args()
    exe = os.path.join(args.build, "bin", "bench_fusion")
    if not os.path.exists(exe):
        sys.exit("bench fusion: %s is missing (build the target bench_fusion)" % exe)
    t0 = time.time()
    # One core: pin the process to the first CPU it may use.
    cmd = [exe, args.scene, "--reps", str(args.reps), "--prune-m", str(args.prune_m), "--prune-deg", str(args.prune_deg),
           "--kernels", args.kernels]
    try:
        cpus = sorted(os.sched_getaffinity(0))
        cmd = ["taskset", "-c", str(cpus[0])] + cmd
    except (AttributeError, OSError):
        pass
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.stderr.write(res.stderr)
        sys.exit("bench fusion: bench_fusion failed (%d)" % res.returncode)
    raw = json.loads(res.stdout)
    top = ("points_per_s", "points_per_s_best_run", "exact_points_per_s", "baseline_points_per_s", "ratio",
           "exact_ratio", "agreement", "pruned_vs_exact")
    out = {
        "points_per_s": raw["points_per_s"],
        "points_per_s_best_run": raw["points_per_s_best_run"],
        "exact_points_per_s": raw["exact_points_per_s"],
        "baseline_points_per_s": raw["baseline_points_per_s"],
        "ratio": raw["ratio"],
        "exact_ratio": raw["exact_ratio"],
        "goal_points_per_s": 1e7,
        "goal_ratio": 3.0,
        "agreement": raw["agreement"],
        "pruned_vs_exact": raw["pruned_vs_exact"],
        "data": {k: v for k, v in raw.items() if k not in top},
        "load_average": os.getloadavg()[0],
        "wall_seconds": round(time.time() - t0, 1),
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
        f.write("\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
