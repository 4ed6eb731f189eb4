"""tools/rc bench fusion -> out/bench/fusion.json

The fusion component's per-sweep work on one real simulated sweep, on one core, CPU time: what
StreamFusion::process runs on an assembled sweep (rc::fusion::fuseSweep: range smoothing, chunked
fusion with rc::fusion::Fuser, partial footprints, binarisation, the time blend), configured by
etc/fusion.conf (read by the component's own reader over the library's defaults; frame pruning
off, as shipped).

points_per_s            points / CPU second of fuseSweep, median of --reps warm runs (one untimed
                        run first), the shipped configuration
points_per_s_best_run   the same from the fastest run (the least disturbed on a shared machine)
step_seconds            each step of fuseSweep timed on its own (median of --reps)
baseline_points_per_s   the same steps on the same data with the OpenCV fusion of
                        tests/unit/fusion/baseline (Projection::Culled: per image the points culled
                        by depth and frustum first, cv::projectPoints with distortion on the points
                        in view only, the same depth-buffer occlusion rule, validity rules and best
                        view) in place of the Fuser; warm, median of as many runs
ratio                   baseline CPU seconds / fast CPU seconds (medians)
agreement               the fast and the baseline outputs (baseline::Tolerance)
diagnostics             the former figures, not the shipped configuration: Fuser::fuse alone on
                        the whole sweep at once with the bench's former rules, with frame pruning
                        (diag_pruned_points_per_s) and without (diag_exact_points_per_s), against
                        the naive baseline (every point through cv::projectPoints for every image,
                        timed once: diag_naive_baseline_ratio) and the culled one on the whole sweep
kernels                 the Fuser's kernel set (--kernels auto|generic|avx512)
data                    scene, sweep size, images, robot travel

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
    ap.add_argument("--config", default=os.path.join(ROOT, "etc", "fusion.conf"), help="the fusion component's config")
    ap.add_argument("--prune-m", type=float, default=0.10, help="diagnostic run: frame_prune_translation_m")
    ap.add_argument("--prune-deg", type=float, default=3.0, help="diagnostic run: frame_prune_rotation_rad in degrees")
    ap.add_argument("--no-diag", action="store_true", help="without the diagnostics")
    ap.add_argument("--kernels", choices=("auto", "generic", "avx512"), default="auto",
                    help="the Fuser's kernel set (rc::fusion::FuserKernels)")
    args = ap.parse_args()
    exe = os.path.join(args.build, "bin", "bench_fusion")
    if not os.path.exists(exe):
        sys.exit("bench fusion: %s is missing (build the target bench_fusion)" % exe)
    t0 = time.time()
    # One core: pin the process to the first CPU it may use.
    cmd = [exe, args.scene, "--config", args.config, "--reps", str(args.reps), "--prune-m", str(args.prune_m),
           "--prune-deg", str(args.prune_deg), "--kernels", args.kernels] + (["--no-diag"] if args.no_diag else [])
    try:
        cpus = sorted(os.sched_getaffinity(0))
        cmd = ["taskset", "-c", str(cpus[0])] + cmd
    except (AttributeError, OSError):
        pass
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.stderr.write(res.stderr)
        sys.exit("bench fusion: bench_fusion failed (%d)" % res.returncode)
    out = json.loads(res.stdout)
    out["load_average_1min"] = os.getloadavg()[0]
    out["wall_seconds"] = round(time.time() - t0, 1)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
        f.write("\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
