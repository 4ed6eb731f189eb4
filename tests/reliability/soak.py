"""Soak: the demo's deployment (rcnode, simulator with a driving Kenaf in the wide area, laser3d
sweeping continuously, camera, thermalcamera, differentialrobot, fusion) plus a laser3d on the
SCIP emulator and a camera playing a video file, run for --minutes simulated minutes while a fault
is injected every --fault-every simulated seconds, in a seeded order: a random component killed
(-9) and started again as a supervisor would, rcnode killed and started again, the SCIP link
dropped for 3 s, the video file's end. For each fault: when it was injected, when the component
served again and its data flowed (recovery time), and the data lost against what the fault's own
window explains (laser lines: 40 Hz x scale). Resident memory of every component is sampled
every 10 s. Writes JSON (tools/rc soak writes out/soak.json):

    tools/rc soak --minutes 60 [--speed 1] [--fault-every 180] [--seed 1]

Goals (in the JSON under "goals"): every fault recovered; no component's resident memory grows by
more than 5 % from minute 10 to the end (components restarted after minute 10 are measured from
their last start plus 10 % of the run, and said so)."""
import argparse
import json
import os
import random
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402

sys.path.insert(0, r.INTEGRATION)
from test_laser3d_scip import Emulator  # noqa: E402

import Ice  # noqa: E402
import rc  # noqa: E402
import RoboCompDifferentialRobot  # noqa: E402

LINE_HZ = 40.0


class LineCounter(rc.LaserLineTopic):
    """Counts laser3d's lines on LaserLines and the gaps in their sequence numbers."""

    def __init__(self):
        self.lock = threading.Lock()
        self.count = 0
        self.last_seq = None
        self.gaps = []  # (wall time, lines missing)
        self.last_wall = 0.0

    def pushLine(self, line, current=None):
        with self.lock:
            now = time.time()
            if self.last_seq is not None and line.seq > self.last_seq + 1:
                self.gaps.append((now, line.seq - self.last_seq - 1))
            # A restarted laser3d counts from 0 again: a new sequence, not a gap.
            self.last_seq = line.seq
            self.count += 1
            self.last_wall = now


class Soak:
    def __init__(self, args):
        self.args = args
        self.speed = args.speed
        self.s = s = h.Stack(sim_args=["--Simulator.Scene=scenes/wide-area.scene", "--Simulator.Robot=kenaf",
                                       "--Simulator.Path=scenes/wide-area-moving.path",
                                       "--Simulator.TimeScale=%g" % self.speed])
        self.emu = Emulator("tcp", s.dir)
        self.video = os.path.join(s.dir, "short.avi")
        subprocess.run([h.binary("test_make_video"), self.video, "50"], check=True)
        self.argv = {}
        self.eps = {}
        self.rss = {}
        self.starts = {}
        self.faults = []
        self.load = []  # (simulated s, 1-minute load average): the machine is shared

    # --- processes ---
    def start(self, name):
        s = self.s
        if name == "rcnode":
            s.start_rcnode()
            self.resubscribe()
        elif name == "simulator":
            s.start_simulator()
        elif name == "laser3d":
            s.start_laser3d(["--Laser3D.StartSweep=-0.7 0.7 0.6"], wait_ready=False)
        elif name == "laser3d_scip":
            ports = self.eps.setdefault(name, h.free_ports(3))
            argv = s.laser3d_argv(["--Laser3D.Driver=scip", "--Laser3D.Device=" + self.emu.device,
                                   "--Laser3D.Actuator=stepper", "--Laser3D.StartSweep=-0.5 0.5 1.0",
                                   "--Laser3D.Endpoints=" + s.ep(ports[0]),
                                   "--Laser3DExt.Endpoints=" + s.ep(ports[1]),
                                   "--CommonBehavior.Endpoints=" + s.ep(ports[2]),
                                   "--Laser3D.LineTopic=ScipLines", "--Laser3D.SweepTopic=ScipSweeps"])
            s.procs[name] = h.Proc(name, argv, os.path.join(s.dir, name + ".log"))
            s.wait_ping("laser3dext:" + s.ep(ports[1]), name)
        else:
            spec = {"camera": (["CameraSimple", "CameraExt"], ("CameraExt", "cameraext"), []),
                    "camera_file": (["CameraSimple", "CameraExt"], ("CameraExt", "cameraext"),
                                    ["--Camera.Driver=v4l2", "--Camera.Device=" + self.video, "--Camera.Loop=false",
                                     "--Camera.Topic=FileFrames"]),
                    "thermalcamera": (["ThermalCamera"], ("ThermalCamera", "thermalcamera"), []),
                    "differentialrobot": (["DifferentialRobot", "GenericBase"],
                                          ("DifferentialRobot", "differentialrobot"), ["--Base.Topic=Odometry"]),
                    "fusion": (["Fusion", "Subscriptions"], ("Fusion", "fusion"),
                               ["--Laser3DExtProxy=laser3dext:" + s.ep(s.l3dx_port), "--Fusion.OutputDir=" + s.dir])}
            adapters, ready, extra = spec[name]
            binary = "camera" if name == "camera_file" else name
            if name in self.eps:  # the same ports again, as a supervisor restarts it
                extra = extra + ["--%s.Endpoints=%s" % (a, e) for a, e in self.eps[name].items()]
            eps = self._start_component(binary, name, adapters, extra, ready)
            self.eps[name] = eps
        self.starts.setdefault(name, []).append(time.time())

    def _start_component(self, binary, name, adapters, extra, ready):
        s = self.s
        if name in self.eps:
            eps = self.eps[name]
        else:
            ports = h.free_ports(len(adapters) + 1)
            eps = {a: s.ep(p) for a, p in zip(adapters, ports)}
            eps["CommonBehavior"] = s.ep(ports[-1])
        sim = s.ep(s.sim_port)
        argv = [h.binary(binary), os.path.join(h.ROOT, "etc", binary + ".conf"),
                "--TopicManager.Proxy=" + s.topic_manager, "--Include=rigs/nodding.conf",
                "--SimCameraProxy=simcamera:" + sim, "--SimThermalProxy=simthermal:" + sim,
                "--SimBaseProxy=simbase:" + sim]
        argv += ["--%s.Endpoints=%s" % (a, e) for a, e in eps.items()] + list(extra)
        s.procs[name] = h.Proc(name, argv, os.path.join(s.dir, name + ".log"))
        adapter, identity = ready
        s.wait_ping("%s:%s" % (identity, eps[adapter]), name)
        return eps

    def resubscribe(self):
        """The test's own LaserLines subscriber (IceStorm is transient: again after each rcnode start)."""
        s = self.s
        if not hasattr(self, "adapter"):
            self.adapter = s.ic.createObjectAdapterWithEndpoints("SoakLines", "tcp -h 127.0.0.1")
            self.adapter.activate()
            self.lines = LineCounter()
            self.sub = self.adapter.addWithUUID(self.lines).ice_oneway()
        for _ in range(50):
            try:
                tm = __import__("IceStorm").TopicManagerPrx.checkedCast(s.proxy(s.topic_manager))
                try:
                    topic = tm.retrieve("LaserLines")
                except Exception:
                    topic = tm.create("LaserLines")
                topic.subscribeAndGetPublisher({}, self.sub)
                return
            except Ice.Exception:
                time.sleep(0.2)
        raise RuntimeError("cannot subscribe to LaserLines")

    def kill(self, name):
        self.s.procs[name].kill9()
        self.s.procs.pop(name).stop()

    # --- checks ---
    def serving(self, name):
        """The component answers and its data flows."""
        s = self.s
        try:
            if name == "laser3d":
                with self.lines.lock:
                    return time.time() - self.lines.last_wall < 0.5 and s.laser3dext().getStatus().hardwareOk
            if name == "laser3d_scip":
                ext = rc.Laser3DExtPrx.uncheckedCast(s.proxy("laser3dext:" + s.ep(self.eps[name][1])))
                st = ext.getStatus()
                return st.hardwareOk and st.sweeping
            if name in ("camera", "camera_file"):
                ext = rc.CameraExtPrx.uncheckedCast(s.proxy("cameraext:" + self.eps[name]["CameraExt"]))
                a = ext.getLastFrame().frameId
                time.sleep(0.3)
                return ext.getLastFrame().frameId > a
            if name == "thermalcamera":
                th = rc.ThermalCameraPrx.uncheckedCast(s.proxy("thermalcamera:" + self.eps[name]["ThermalCamera"]))
                a = th.getLastFrame().frameId
                time.sleep(0.3)
                return th.getLastFrame().frameId > a
            if name == "differentialrobot":
                b = RoboCompDifferentialRobot.DifferentialRobotPrx.uncheckedCast(
                    s.proxy("differentialrobot:" + self.eps[name]["DifferentialRobot"]))
                b.getBaseState()
                return True
            if name == "fusion":
                f = rc.FusionPrx.uncheckedCast(s.proxy("fusion:" + self.eps[name]["Fusion"]))
                a = f.getStatus().linesReceived
                time.sleep(0.3)
                return f.getStatus().linesReceived > a
            if name == "rcnode":
                return self.serving("laser3d") and self.serving("fusion")
        except Ice.Exception:
            return False
        return False

    def wait_serving(self, name, timeout):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if self.serving(name):
                return time.time() - t0
            time.sleep(0.05)
        return None

    def sample_rss(self, t_run):
        for name, p in list(self.s.procs.items()):
            if p.alive():
                self.rss.setdefault(name, []).append((round(t_run, 1), r.proc_rss_kib(p.p.pid)))
        with open("/proc/loadavg") as f:
            self.load.append((round(t_run, 1), float(f.read().split()[0])))

    # --- faults ---
    def inject(self, kind, rng):
        t0 = time.time()
        with self.lines.lock:
            n0 = self.lines.count
        entry = {"kind": kind, "at_s": None}
        if kind == "kill":
            name = rng.choice(["laser3d", "camera", "thermalcamera", "differentialrobot", "fusion"])
            entry["component"] = name
            self.kill(name)
            self.start(name)
            watch = name
        elif kind == "rcnode":
            self.kill("rcnode")
            self.start("rcnode")
            watch = "rcnode"
        elif kind == "scip_drop":
            self.emu.fault("drop:3")
            time.sleep(0.3)
            watch = "laser3d_scip"
        else:  # the video file's end (5 s of frames, no loop): wait for it to be reported; the camera reopens it
            watch = "camera_file"
            ext = rc.CameraExtPrx.uncheckedCast(self.s.proxy("cameraext:" + self.eps[watch]["CameraExt"]))
            entry["ended_seen"] = False
            while time.time() - t0 < 7 * h.TIME_SCALE and not entry["ended_seen"]:
                try:
                    ext.getLastFrame()
                except rc.HardwareFailed as e:
                    entry["ended_seen"] = "ended" in e.reason
                except Ice.Exception:
                    pass
                time.sleep(0.02)
        back = self.wait_serving(watch, 30 * h.TIME_SCALE)
        entry["window_s"] = round(time.time() - t0, 3)
        entry["recovered"] = back is not None
        entry["recovery_s"] = round(time.time() - t0, 3) if back is not None else None
        with self.lines.lock:
            gaps = [g for g in self.lines.gaps if g[0] >= t0]
            n1 = self.lines.count
        entry["laser_lines_received_in_window"] = n1 - n0
        entry["laser_lines_missing_in_window"] = sum(g[1] for g in gaps)
        # A laser3d or rcnode outage explains lines up to its window at 40 Hz (x speed); others none.
        explained = LINE_HZ * self.speed * entry["window_s"] if kind == "rcnode" or entry.get("component") == "laser3d" else 0
        entry["laser_lines_explained_by_window"] = round(explained)
        lost = entry["laser_lines_missing_in_window"]
        if kind == "rcnode" or entry.get("component") == "laser3d":
            lost = max(lost, round(LINE_HZ * self.speed * entry["window_s"]) - (n1 - n0))
        entry["laser_lines_lost"] = lost
        entry["loss_within_window"] = lost <= explained + 2
        return entry

    def run(self):
        a = self.args
        rng = random.Random(a.seed)
        for name in ("rcnode", "simulator", "laser3d", "camera", "thermalcamera", "differentialrobot", "fusion",
                     "laser3d_scip", "camera_file"):
            self.start(name)
        if not self.wait_serving("laser3d", 30):
            raise RuntimeError("laser3d did not start streaming")
        t_start = time.time()
        wall_total = a.minutes * 60.0 / self.speed
        next_fault = a.fault_every / self.speed
        next_rss = 0.0
        kinds = ["kill", "rcnode", "scip_drop", "video_end"]
        while True:
            t = time.time() - t_start
            if t >= wall_total:
                break
            if t >= next_rss:
                self.sample_rss(t * self.speed)
                next_rss += 10.0 / self.speed
            if t >= next_fault:
                kind = kinds[len(self.faults) % len(kinds)] if a.cycle else rng.choice(kinds)
                e = self.inject(kind, rng)
                e["at_s"] = round(t * self.speed, 1)
                self.faults.append(e)
                print("soak: %6.0f s %-9s %-17s recovered %s in %s s, lines lost %s (window explains %s)"
                      % (e["at_s"], kind, e.get("component", ""), e["recovered"], e["recovery_s"],
                         e["laser_lines_lost"], e["laser_lines_explained_by_window"]), file=sys.stderr)
                next_fault += a.fault_every / self.speed
            time.sleep(0.2)
        self.sample_rss((time.time() - t_start) * self.speed)
        return self.report()

    def report(self):
        a = self.args
        return analyse({"minutes": a.minutes, "speed": self.speed, "fault_every_s": a.fault_every, "seed": a.seed,
                        "faults": self.faults, "rss_kib": {n: s for n, s in self.rss.items()},
                        "load_average_1min": self.load})

    def close(self):
        self.emu.close()
        self.s.close()


def runs_of(name, faults, end_s):
    """The process runs of one component: [start, end) in simulated seconds of the soak, split where
    a fault killed and restarted it (kill of that component; rcnode's restart)."""
    cuts = sorted(f["at_s"] for f in faults
                  if (f["kind"] == "kill" and f.get("component") == name) or (f["kind"] == "rcnode" and name == "rcnode"))
    bounds = [0.0] + cuts + [end_s + 1.0]
    return list(zip(bounds[:-1], bounds[1:]))


def analyse(out):
    """Adds rss_growth_after_10_min and goals to a soak's raw record (faults, rss_kib).

    Memory: each process run of a component (split at the faults that restarted it) is measured
    from its own minute 10 (half the soak for one under 20 minutes) to its last
    sample; runs too short for that are listed as not measured. A component meets the goal if
    every measured run grew by at most 5 %."""
    faults = out["faults"]
    ten = min(600.0, 0.5 * out["minutes"] * 60.0)  # minute 10 of each run (half of a soak under 20 minutes)
    end_s = out["minutes"] * 60.0
    growth = {}
    for name, series in out["rss_kib"].items():
        runs = []
        for t0, t1 in runs_of(name, faults, end_s):
            # A sample taken at a fault's own time comes just before the kill: the old process's.
            pts = [(t, k) for t, k in series if (t0 < t or t0 == 0.0) and t <= t1 and not (t == t1 and t1 > end_s)]
            base = [(t, k) for t, k in pts if t >= t0 + ten]
            if len(base) < 2:
                runs.append({"from_start_s": t0, "measured": False, "samples": len(pts),
                             "why": "ran %.0f s, too short to measure from its minute 10" % ((pts[-1][0] - t0) if pts else 0)})
                continue
            g = (base[-1][1] - base[0][1]) / float(base[0][1])
            # Diagnostic only (not a goal): the growth over the measured span's second half. A leak
            # keeps growing there; buffers filling up to their bounds late (a lagging process) do not.
            half = [(t, k) for t, k in base if t >= 0.5 * (base[0][0] + base[-1][0])]
            g2 = (half[-1][1] - half[0][1]) / float(half[0][1]) if len(half) >= 2 else None
            runs.append({"from_start_s": t0, "measured": True, "from_s": base[0][0], "to_s": base[-1][0],
                         "rss_kib_from": base[0][1], "rss_kib_end": base[-1][1], "rss_kib_max": max(k for _, k in pts),
                         "growth": round(g, 4), "ok": g <= 0.05,
                         "growth_second_half": None if g2 is None else round(g2, 4)})
        measured = [r for r in runs if r["measured"]]
        growth[name] = {"measured": bool(measured), "runs": runs,
                        "ok": all(r["ok"] for r in measured) if measured else None,
                        "largest_growth": max((r["growth"] for r in measured), default=None)}
    out["rss_growth_after_10_min"] = growth
    load = [v for _, v in out.get("load_average_1min", [])]
    if load:
        load.sort()
        out["load_average_summary"] = {"min": load[0], "median": load[len(load) // 2], "max": load[-1]}
    out["goals"] = {
        "every_fault_recovered": all(f["recovered"] for f in faults),
        "loss_only_within_fault_windows": all(f["loss_within_window"] for f in faults),
        "memory_growth_at_most_5_percent": all(g["ok"] is not False for g in growth.values()),
    }
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=60.0, help="simulated minutes")
    ap.add_argument("--speed", type=float, default=1.0, help="simulator time scale")
    ap.add_argument("--fault-every", type=float, default=180.0, help="simulated seconds between faults")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cycle", action="store_true", help="faults in a fixed cycle instead of at random")
    ap.add_argument("--out", default=os.path.join(h.ROOT, "out", "soak.json"))
    ap.add_argument("--analyse", metavar="SOAK_JSON",
                    help="no run: recompute growth and goals of an earlier soak's record, written to --out")
    args = ap.parse_args()
    if args.analyse:
        with open(args.analyse) as f:
            out = analyse(json.load(f))
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
        print("soak: %s" % json.dumps(out["goals"]), file=sys.stderr)
        return 0 if all(out["goals"].values()) else 1
    soak = Soak(args)
    try:
        out = soak.run()
    finally:
        soak.close()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print("soak: %s" % json.dumps(out["goals"]), file=sys.stderr)
    return 0 if all(out["goals"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
