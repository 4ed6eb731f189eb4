"""tools/rc bench load -> out/bench/load.json

16 clients (separate connections) fetch laser3d's whole last sweep (rc.Laser3DExt.getLastSweep,
200 lines x 1081 beams, 2.6 MB) at 40 Hz each for 60 s while laser3d keeps sweeping:
calls, errors, p50_ms, p99_ms (and p90, max, late calls, achieved rate, MB/s), laser3d's CPU and
its line rate meanwhile (does serving starve acquisition?). Measures; never fails on speed.
"""
import argparse
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "integration"))
import rcharness as h  # noqa: E402

h.load_slice()
import rc  # noqa: E402


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=h.build_dir())
    ap.add_argument("--out", required=True)
    ap.add_argument("--clients", type=int, default=16)
    ap.add_argument("--rate", type=float, default=40.0)
    ap.add_argument("--seconds", type=float, default=60.0)
    a = ap.parse_args()
    os.environ["RC_BUILD_DIR"] = a.build
    result = {"command": "tools/rc bench load", "machine_cores": os.cpu_count()}
    with h.Stack(sim_args=["--Simulator.Camera.Enabled=false", "--Simulator.Thermal.Enabled=false"]) as s:
        s.start_all()
        ext = s.laser3dext()
        ext.sweep(-1.0, 1.0, 0.4, False, 0)  # 5.04 s per sweep: ~200 lines
        s.wait_for(lambda: ext.getStatus().sweepsDone >= 1, 40, "the first sweep")
        pid = s.procs["laser3d"].p.pid
        l0, c0, t0 = ext.getStatus().linesReceived, cpu_seconds(pid), time.time()
        print("bench load: %d clients x %.0f Hz for %.0f s ..." % (a.clients, a.rate, a.seconds), file=sys.stderr)
        out = subprocess.run([os.path.join(a.build, "bin", "bench_load"), "laser3dext:" + s.ep(s.l3dx_port),
                              str(a.clients), str(a.rate), str(a.seconds)], capture_output=True, text=True,
                             timeout=a.seconds * 3 + 60)
        if out.returncode != 0:
            sys.exit("bench_load failed: " + out.stderr)
        l1, c1, t1 = ext.getStatus().linesReceived, cpu_seconds(pid), time.time()
        result.update(json.loads(out.stdout))
        sw = ext.getLastSweep()
        result["sweep_lines"] = sw.lines
        result["sweep_bytes"] = len(sw.rangesM) * 12 + sw.lines * 16
        result["laser3d_cpu_fraction"] = round((c1 - c0) / (t1 - t0), 3)
        result["laser3d_line_rate_hz_meanwhile"] = round((l1 - l0) / (t1 - t0), 2)
        result["laser3d_alive"] = s.procs["laser3d"].alive()
        ext.stop()
    result["goals"] = {"errors": 0}
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result, indent=2))
    print("wrote " + a.out, file=sys.stderr)


if __name__ == "__main__":
    main()
