#!/usr/bin/env python3
"""tools/rc bench registration -> out/bench/registration.json (issue 5, section 4).

Runs BUILD/bin/bench_registration (one simulated lab-room sweep pair, ~100k points each, same
voxel, normals, maximum correspondence distance and iteration cap for everyone, one thread):
once as installed (PCL's FLANN with GCC's libgomp: pcl_*_ms_plain) and once with LLVM's OpenMP
runtime preloaded (libomp.so.5 from libomp5-14: pcl_*_ms); the speedups use the latter.
Key real_pair: the real LiDAR pair of ../shared/data/lidar-pair, each method's whole process with
rc-register's defaults (read, voxel from the data, down-sample, normals/covariances, tree, align;
one thread; CPU seconds, median of >= 5), its pose error, and small_gicp's figures beside them.
*_ms are process CPU times of one-thread runs (on this shared machine wall times mostly measure
the other users; *_wall_ms are given too); ours_p2plane_ms_2threads is wall time.
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def libomp():
    try:
        out = subprocess.run(["dpkg", "-L", "libomp5-14"], stdout=subprocess.PIPE, text=True).stdout
        for line in out.split():
            if line.endswith("/libomp.so.5"):
                return os.path.realpath(line)
    except OSError:
        pass
    for p in ("/usr/lib/llvm-14/lib/libomp.so.5", "/usr/lib/x86_64-linux-gnu/libomp.so.5"):
        if os.path.exists(p):
            return os.path.realpath(p)
    return None


def run(exe, args, env_extra=None):
    env = dict(os.environ)
    env.pop("LD_PRELOAD", None)
    env["OMP_NUM_THREADS"] = "1"
    if env_extra:
        env.update(env_extra)
    r = subprocess.run([exe] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        sys.exit("bench registration: %s failed (exit %d)" % (exe, r.returncode))
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench", "registration.json"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--voxel", default="0.05")
    ap.add_argument("--max-distance", default="0.3")
    ap.add_argument("--iterations", default="50")
    ap.add_argument("--real-pair", help="folder of the real LiDAR pair (default ../shared/data/lidar-pair)")
    args = ap.parse_args()
    exe = os.path.join(args.build, "bin", "bench_registration")
    if not os.access(exe, os.X_OK):
        sys.exit("bench registration: %s is missing (build target bench_registration; needs libpcl-dev)" % exe)
    common = ["--scene", os.path.join(ROOT, "etc", "scenes", "lab-room.scene"), "--voxel", args.voxel,
              "--max-distance", args.max_distance, "--iterations", args.iterations]
    # Ours and PCL as installed.
    plain = run(exe, common + ["--repeat", str(args.repeat)])
    omp = libomp()
    res = {k: v for k, v in plain.items() if not k.startswith("pcl_")}
    for k, v in plain.items():
        if k.startswith("pcl_"):
            res[k.replace("_ms", "_ms_plain", 1) if k.endswith("_ms") else k + "_plain"] = v
    if omp:
        best = run(exe, common + ["--repeat", str(args.repeat), "--skip-ours"], {"LD_PRELOAD": omp})
        for k, v in best.items():
            if k.startswith("pcl_"):
                res[k] = v
        res["libomp"] = omp
    else:
        print("bench registration: libomp.so.5 (libomp5-14) not found; pcl_*_ms are the plain runs", file=sys.stderr)
        for k, v in plain.items():
            if k.startswith("pcl_"):
                res[k] = v
    # Two threads: wall time (CPU time adds both threads up).
    res["ours_p2plane_ms_2threads"] = res.pop("ours_p2plane_2threads_wall_ms")
    res["ours_p2plane_cpu_ms_2threads"] = res.pop("ours_p2plane_2threads_ms")
    res["speedup_p2p"] = round(res["pcl_p2p_ms"] / res["ours_p2p_ms"], 3)
    res["speedup_p2plane"] = round(res["pcl_p2plane_ms"] / res["ours_p2plane_ms"], 3)
    res["speedup_p2p_plain"] = round(res["pcl_p2p_ms_plain"] / res["ours_p2p_ms"], 3)
    res["speedup_p2plane_plain"] = round(res["pcl_p2plane_ms_plain"] / res["ours_p2plane_ms"], 3)
    # The real LiDAR pair (../shared/data/lidar-pair): whole process with rc-register's defaults.
    pair = os.path.join(os.path.dirname(ROOT), "shared", "data", "lidar-pair")
    if args.real_pair:
        pair = args.real_pair
    if os.path.exists(os.path.join(pair, "source.ply")):
        rp = run(exe, ["--real-pair", pair, "--repeat", str(max(args.repeat, 5))])
        rp["small_gicp_reference"] = {"gicp": {"rotation_error_deg": 0.057, "translation_error_mm": 0.2, "seconds": 0.12},
                                      "p2plane": {"rotation_error_deg": 0.085, "translation_error_mm": 11.9},
                                      "p2p": {"rotation_error_deg": 0.35, "translation_error_mm": 49}}
        g, q = rp["gicp"], rp["p2plane"]
        rp["goals"] = {"gicp within 0.1 deg and 5 mm": g["rotation_error_deg"] <= 0.1 and g["translation_error_mm"] <= 5,
                       "p2plane within 0.1 deg and 12 mm": q["rotation_error_deg"] <= 0.1 and q["translation_error_mm"] <= 12,
                       "gicp whole process <= 0.12 s (CPU, one thread)": g["seconds"] <= 0.12}
        res["real_pair"] = rp
    else:
        print("bench registration: %s absent; no real_pair" % pair, file=sys.stderr)
    try:
        res["load_average_1min"] = os.getloadavg()[0]
    except OSError:
        pass
    res["cpus"] = os.cpu_count()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
