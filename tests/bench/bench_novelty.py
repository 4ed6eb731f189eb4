#!/usr/bin/env python3
"""tools/rc bench novelty -> out/bench/novelty.json.

Our whole detection (voxel pyramid, EM, EMD, segmentation, clustering) on pairs of 1e4, 1e5 and
1e6 points (novelty-empty vs novelty-box, 1 cm noise, a 0.2-0.5 deg / 1-2 cm registration error),
on one thread (seconds_one_thread_*) and on all threads (seconds_all_threads_*), against PCL's
OctreePointCloudChangeDetector at the same voxel (5 cm) on the same pairs, which is single-threaded
(pcl_seconds_one_thread_*; warm, the one of its two ways to bound the octree with less CPU time). The process runs
with LLVM's libomp preloaded (docs/architecture.md, "Threads of a component"; PCL's libraries link
libgomp, its octree code has no OpenMP region). Writes figures; never fails on speed.
"""
import argparse
import json
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    exe = os.path.join(args.build, "bin", "bench_novelty")
    if not os.path.exists(exe):
        print("bench_novelty: not built (needs PCL)", file=sys.stderr)
        return 1
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    cmd = [exe, "--scenes", os.path.join(root, "etc", "scenes"), "--cache", os.path.join(out_dir, "novelty_cache"),
           "--out", args.out, "--repeats", str(args.repeats)]
    env = dict(os.environ)
    libomp = "/usr/lib/x86_64-linux-gnu/libomp.so.5"
    if os.path.exists(libomp):
        env["LD_PRELOAD"] = libomp
    r = subprocess.run(cmd, env=env)
    if r.returncode != 0:
        return r.returncode
    with open(args.out) as f:
        d = json.load(f)
    d["nproc"] = os.cpu_count()
    d["ld_preload"] = env.get("LD_PRELOAD", "")
    try:
        d["loadavg_at_end"] = os.getloadavg()[0]
    except OSError:
        pass
    with open(args.out, "w") as f:
        json.dump(d, f, indent=2)
        f.write("\n")
    print(json.dumps({k: d[k] for k in ("seconds_one_thread_1e4", "seconds_one_thread_1e5", "seconds_one_thread_1e6",
                                        "cpu_seconds_one_thread_1e6", "seconds_all_threads_1e6",
                                        "cpu_seconds_all_threads_1e6", "f1_1e6", "pcl_seconds_one_thread_1e6",
                                        "pcl_cpu_seconds_one_thread_1e6", "pcl_bounds_1e6", "pcl_f1_1e6", "loadavg_at_end") if k in d}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
