#!/usr/bin/env python3
"""tools/demo.py pan_plan (what `tools/rc demo` commands the thermal camera's pan table with) and the
experiments' tracking pan (tools/experiments/common/pan_plan.hpp, BUILD/bin/rc-pan-plan) are the
same plan: the same range, cruise speed and delay for etc/rigs/rotating.conf, from several resting
angles and sweep periods; and the experiments' closed form is the simulated servo running that
plan (the demo's command) at stamps after it settles."""
import json
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))


class Status:  # rc::ThermalCamera's PanStatus fields pan_plan reads
    def __init__(self, keys, pan):
        self.minRad = float(keys["Rig.Thermal.PanMin"])
        self.maxRad = float(keys["Rig.Thermal.PanMax"])
        self.maxSpeedRadS = float(keys["Rig.Thermal.PanMaxSpeed"])
        self.panRad = pan


def main():
    exe = os.path.join(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"), "bin", "rc-pan-plan")
    try:
        import demo  # tools/demo.py (imports the Ice harness)
    except ImportError as e:
        print("skipped: tools/demo.py cannot be imported here (%s)" % e)
        sys.exit(77)
    rig = "rotating"
    keys = demo.rig_keys(rig)
    failures = 0
    for period in (5.0, 4.5, 6.0):
        for q0 in (0.0, 0.7, -1.2, 1.5707963268):
            py = demo.pan_plan("track", rig, period, Status(keys, q0))
            stamps = [py["delay_s"] + 12.0 + 0.41 * k for k in range(25)]
            out = subprocess.run([exe, "--rig", os.path.join(ROOT, "etc", "rigs", rig + ".conf"), "--period", repr(period),
                                  "--q0", repr(q0), "--stamps", ",".join(repr(t) for t in stamps)],
                                 check=True, stdout=subprocess.PIPE, text=True).stdout
            cc = json.loads(out)
            for k in ("min_rad", "max_rad", "speed_rad_s", "delay_s"):
                if abs(cc[k] - py[k]) > 1e-9:
                    print("FAIL period %g q0 %g: %s C++ %.12f demo.py %.12f" % (period, q0, k, cc[k], py[k]))
                    failures += 1
            for a in cc["angles"]:
                if a["t_s"] >= cc["settle_s"] and abs(a["servo_rad"] - a["steady_rad"]) > 2e-6:
                    print("FAIL period %g q0 %g t %.3f: servo %.9f closed form %.9f" %
                          (period, q0, a["t_s"], a["servo_rad"], a["steady_rad"]))
                    failures += 1
            print("period %.1f s, q0 %+.3f rad: speed %.6f rad/s, delay %.6f s (both)" % (period, q0, py["speed_rad_s"], py["delay_s"]))
    if failures:
        sys.exit(1)
    print("demo.py pan_plan == rc-pan-plan on 12 cases")


if __name__ == "__main__":
    main()
