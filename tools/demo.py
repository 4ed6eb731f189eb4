"""tools/rc demo: the main job, end to end over Ice.

The wide-area rescue scenario (etc/scenes/wide-area.scene: three rooms, a corridor, three victims,
warm machinery): on the "board" side rcnode, the simulator, laser3d (rotating table, beta = 60 deg,
scanning continuously), camera, thermalcamera (its pan table tracking the laser's scan every other
sweep: docs/thermal-coverage.md) and differentialrobot; on
the "desktop" side fusion, mapper and novelty, each a separate process. The robot drives the whole
floor without stopping (etc/scenes/demo-wide-area.path); every sweep is fused with colour and
temperature, registered into the map, and the victims are found in the binarised map. At the end:

  out/demo/map.ply, map_binarised.ply           the map (colour, temperature), hot/cold
  out/demo/top_temperature.png, top_height.png, top_binarised.png   top views at 2 cm/px, victims numbered
  out/demo/oblique.png, coverage.png             the map in perspective (temperature; thermal coverage)
  out/demo/victims/                              per victim: the thermal frames that saw it, its 3D cluster
  out/demo/victims.json                          per victim: position, extent, peak temperature
  out/demo/report.md                             what ran, figures, thermal coverage, victims against the truth
  out/demo/logs/                                 every component's log

Options: --scenario NAME (a path in etc/scenes: wide-area, corridor, lab-room, board, ...), --seed N,
--realtime (1x; default: as fast as this machine keeps up with), --gui (the manager on the same run),
--end-s S (end S simulated seconds after the start), --save-sweeps (every fused sweep as PLY).

A run is reproducible: the simulator starts paused at an exact stamp, its clock holds while a
sensor lags, fusion waits for every stream by stamp, and the run ends at a simulated instant, so the
same seed gives the same fused sweeps, map and victims whatever the machine's load. report.md lists
what the sensors made, what arrived, and every drop by the component that made it.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

root = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(root, "tests", "integration"))
sys.path.insert(0, os.path.join(root, "tools", "py"))
import rcharness as h  # noqa: E402
import rcimage  # noqa: E402

import numpy as np  # noqa: E402

SCENARIOS = {
    # name: (path file in etc/scenes, rig, laser sweep (min, max, speed) in table/tilt angle)
    "wide-area": ("demo-wide-area.path", "rotating", (0.0, math.pi, 2 * math.pi * 6 / 60)),
    "corridor": ("corridor.path", "rotating", (0.0, math.pi, 2 * math.pi * 6 / 60)),
    "board": ("board.path", "rotating", (0.0, math.pi, 2 * math.pi * 6 / 60)),
    "lab-room": ("lab-room-31.path", "nodding", (-1.2, 1.2, 0.5)),
    "novelty-box": ("novelty-box.path", "nodding", (-1.2, 1.2, 0.5)),
}


def say(*a):
    print("demo:", *a, flush=True)


def read_path(name):
    """Start pose (x, y, yaw), waypoints and the scene/robot of a .path file (in etc/scenes, or a path)."""
    text = open(os.path.join(root, "etc", "scenes", name)).read()
    scene, robot, start, pts = None, "kenaf", (0.0, 0.0, 0.0), []
    for line in text.splitlines():
        w = line.split("#")[0].split()
        if not w:
            continue
        if w[0] == "scene":
            scene = w[1]
        elif w[0] == "robot":
            robot = w[1]
        elif w[0] == "start":
            yaw = w[3] if len(w) > 3 else "0"
            start = (float(w[1]), float(w[2]),
                     math.radians(float(yaw[:-3])) if yaw.endswith("deg") else float(yaw.rstrip("rad") or 0))
        elif w[0] == "waypoint":
            pts.append((float(w[1]), float(w[2])))
    return scene, robot, start, pts


def read_victims(scene):
    """The scene's true victims: name, x, y, posture."""
    out = []
    for line in open(scene if scene.endswith(".scene") else os.path.join(root, "etc", "scenes", scene + ".scene")):
        w = line.split("#")[0].split()
        if len(w) >= 5 and w[0] == "victim" and w[2] == "pose":
            out.append({"name": w[1], "x": float(w[3]), "y": float(w[4]),
                        "posture": w[w.index("posture") + 1] if "posture" in w else ""})
    return out


def arrival_us(sim, now_us):
    """When the robot came to rest: the earliest stamp of the last 50 s whose true pose is the
    robot's pose at now_us (within 1 mm), to 1 ms, rounded up to a whole second (so that runs
    whose searches start at different instants agree)."""
    def at(t):
        p = sim.getRobotPose(t)
        return (p.tx, p.ty, p.tz)
    end = at(now_us)

    def still(t):
        try:
            return math.dist(at(t), end) < 1e-3
        except Exception:  # outside the kept history: count as moving
            return False
    lo, hi = now_us - 1_000_000, now_us
    while now_us - lo < 50_000_000 and still(lo):
        hi, lo = lo, lo - 1_000_000
    while hi - lo > 1_000:
        mid = (lo + hi) // 2
        if still(mid):
            hi = mid
        else:
            lo = mid
    return -(-hi // 1_000_000) * 1_000_000


def mat4(p):
    return np.array([[p.m00, p.m01, p.m02, p.tx], [p.m10, p.m11, p.m12, p.ty], [p.m20, p.m21, p.m22, p.tz],
                     [0.0, 0.0, 0.0, 1.0]])


def pose_xy_yaw(p):
    return p.tx, p.ty, math.atan2(p.m10, p.m00)


def write_ply(path, xyz, rgb=None, temperature=None):
    """Binary little-endian PLY with x y z, optional red green blue and a float temperature."""
    n = len(xyz)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if rgb is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    if temperature is not None:
        fields += [("temperature", "<f4")]
    a = np.zeros(n, dtype=fields)
    a["x"], a["y"], a["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    if rgb is not None:
        a["red"], a["green"], a["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    if temperature is not None:
        a["temperature"] = temperature
    types = {"<f4": "float", "u1": "uchar"}
    with open(path, "wb") as f:
        f.write(b"ply\nformat binary_little_endian 1.0\ncomment rc-map 1 (tools/rc demo)\n")
        f.write(("element vertex %d\n" % n).encode())
        for name, t in fields:
            f.write(("property %s %s\n" % (types[t], name)).encode())
        f.write(b"end_header\n")
        f.write(a.tobytes())


def rig_keys(rig):
    """The Rig.* keys of etc/rigs/RIG.conf as a dict of strings."""
    keys = {}
    for line in open(os.path.join(root, "etc", "rigs", rig + ".conf")):
        line = line.split("#")[0].strip()
        if "=" in line:
            k, v = line.split("=", 1)
            keys[k.strip()] = v.strip()
    return keys


def pan_plan(mode, rig, period_s, status):
    """The thermal pan table's pattern (docs/thermal-coverage.md).

    track (rotating rig): the laser's scan plane, tilted by beta about the turning table, crosses
    the horizon in front of the robot at azimuth (table angle mod pi) - 90 deg, moving from -90 to
    +90 deg once per sweep (half a turn). The pan table swings over its whole range with legs that
    last exactly one sweep, and starts late enough that every leg towards +90 deg runs with that
    crossing: the thermal camera then looks where the laser scans at the moment it scans there, so
    fusion's short time window around each chunk of lines finds a frame on it, every other sweep,
    over the whole front half. The legs back cross the laser once.
    swing: the old pattern, +-69 deg at 1 rad/s, unrelated to the laser."""
    if mode == "swing" or rig != "rotating":
        return {"mode": "swing", "min_rad": -1.2, "max_rad": 1.2, "speed_rad_s": 1.0, "delay_s": 0.0,
                "text": "swinging +-69 deg at 1 rad/s"}
    keys = rig_keys(rig)
    accel = float(keys["Rig.Thermal.PanMaxAccel"])
    table_accel = float(keys["Rig.Actuator.MaxAccel"])
    lo, hi = float(status.minRad), float(status.maxRad)
    D, P = hi - lo, period_s
    # Rest-to-rest legs of D/v + v/accel (trapezoids) that last exactly P.
    disc = P * P - 4 * D / accel
    if disc <= 0:
        raise RuntimeError("the pan table cannot swing %.2f rad in %.2f s" % (D, P))
    v = 0.5 * accel * (P - math.sqrt(disc))
    if v > status.maxSpeedRadS:
        raise RuntimeError("tracking needs %.2f rad/s, above the pan table's %.2f" % (v, status.maxSpeedRadS))
    omega = math.pi / P
    # From rest at the current angle the table first goes to the farther end (hi on a tie): a leg
    # of L1, then down to lo, arriving at delay + L1 + P. The table angle then must be lo + pi/2
    # (mod pi), with the laser table's angle omega * (t - omega / (2 table_accel)) from 0.
    q0 = float(status.panRad)
    first = hi if abs(hi - q0) >= abs(lo - q0) else lo
    dist = abs(first - q0)
    L1 = dist / v + v / accel if dist >= v * v / accel else 2 * math.sqrt(dist / accel)
    tau = omega / (2 * table_accel)
    base = (lo + math.pi / 2) / omega + tau - L1 - (P if first == hi else 0.0)
    delay = base - math.floor(base / P) * P
    return {"mode": "track", "min_rad": lo, "max_rad": hi, "speed_rad_s": v, "delay_s": delay,
            "text": "tracking the laser's front crossing: %.0f..%.0f deg at %.4f rad/s (legs of %.2f s, one sweep), "
                    "started %.3f s after the laser" % (math.degrees(lo), math.degrees(hi), v, P, delay)}


def pan_offsets(sim, stamps_us):
    """At each stamp, the azimuth (robot frame, deg) of the laser scan plane's crossing of the
    horizon in front of the robot minus that of the thermal camera's optical axis."""
    out = []
    for t in stamps_us:
        try:
            R = mat4(sim.getRobotPose(t))[:3, :3]
            n = R.T @ mat4(sim.getLaserPose(t))[:3, 2]
            z = R.T @ mat4(sim.getCameraPose("thermal", t))[:3, 2]
        except Exception:  # outside the kept history
            continue
        d = np.cross(n, [0.0, 0.0, 1.0])
        if d[0] < 0:
            d = -d
        diff = math.degrees(math.atan2(d[1], d[0]) - math.atan2(z[1], z[0]))
        out.append((diff + 180.0) % 360.0 - 180.0)
    return out


def thermal_store(stack, rc):
    """Subscribes to ThermalFrames and keeps every frame with something warm in it (max >= 27 degC,
    quantised to 0.25 degC), so that the report can show the frames that saw each victim; locate()
    adds each kept frame's true optical pose (the simulator's, scene frame) while it is in the
    simulator's history."""
    import threading
    import IceStorm

    class Store(rc.ThermalFrameTopic):
        def __init__(self):
            self.lock = threading.Lock()
            self.kept = []

        def pushFrame(self, f, current=None):
            t = np.asarray(f.temperatureC, dtype=np.float32)
            if not len(t) or not np.nanmax(t) >= 27.0:
                return
            k = f.intrinsics
            q = np.clip(np.round((np.nan_to_num(t, nan=0.0) - 10.0) * 4.0), 0, 255).astype(np.uint8)
            with self.lock:
                self.kept.append({"stamp_us": f.stampUs, "id": f.frameId, "w": k.width, "h": k.height,
                                  "K": (k.fx, k.fy, k.cx, k.cy), "pan_rad": f.panRad, "q": q, "pose": None})

        def locate(self, sim):
            with self.lock:
                todo = [f for f in self.kept if f["pose"] is None and not f.get("lost")]
            for f in todo:
                try:
                    f["pose"] = mat4(sim.getCameraPose("thermal", f["stamp_us"]))
                except Exception:
                    f["lost"] = True

    store = Store()
    adapter = stack.ic.createObjectAdapterWithEndpoints("", "tcp -h 127.0.0.1")
    prx = adapter.addWithUUID(store)
    tm = IceStorm.TopicManagerPrx.checkedCast(stack.proxy(stack.topic_manager))
    try:
        topic = tm.retrieve("ThermalFrames")
    except IceStorm.NoSuchTopic:
        topic = tm.create("ThermalFrames")
    topic.subscribeAndGetPublisher({}, prx)
    adapter.activate()
    return store


def write_pictures(out, xyz, temp, hot, hot_c, brgb, cov_class, poses, truth, victims, placed, T_map_scene, frames):
    """Every picture of the run (tools/py/demo_pictures.py) into OUT and OUT/victims; returns
    what the report shows: {"victims": [{"id", "frames": [(file, text)], "cluster": file}]}."""
    import demo_pictures as dp
    res = 0.02
    marks = [(v.id, placed[v.id][0], placed[v.id][1], v.peakC) for v in victims]
    rings = [(t["x_map"], t["y_map"]) for t in truth]
    n_seen = int(np.isfinite(temp).sum())
    img, tf = dp.top_view(xyz, temp, res)
    img = dp.decorate_top(img, tf, res, "THERMOGRAPHY MAP FROM ABOVE  (2 CM/PX)", marks, rings,
                          note="COLOUR: TEMPERATURE WHERE MEASURED (%.0f%% OF POINTS). GREY: NOT MEASURED  DARK = TALL. "
                               "CYAN: VICTIMS FOUND (PEAK C). WHITE RINGS: TRUE VICTIMS." % (100.0 * n_seen / max(len(xyz), 1)))
    rcimage.write_png(os.path.join(out, "top_temperature.png"), img)
    # Coverage in 3D (reachable surface is mostly walls, which a top view shows edge-on).
    ccol = np.full((len(xyz), 3), 150.0)
    ccol[cov_class == 1] = (70, 200, 90)
    ccol[cov_class == 2] = (255, 0, 220)
    rcimage.write_png(os.path.join(out, "coverage.png"), dp.oblique_view(
        xyz, temp, colours=ccol, title="THERMAL COVERAGE. GREEN: REACHABLE AND MEASURED. MAGENTA: REACHABLE "
                                       "(6 M  45 DEG) AND NOT MEASURED. GREY: OUT OF REACH"))
    img, tf = dp.top_view(xyz, np.full(len(xyz), np.nan), res, mode="structure")
    for k in poses:  # the keyframes' path
        cx, cy = tf(k.worldFromRobot.tx, k.worldFromRobot.ty)
        dp.disc(img, cx, cy, 5, (255, 255, 255))
        dp.disc(img, cx, cy, 3, (0, 120, 255))
    img = dp.decorate_top(img, tf, res, "STRUCTURE FROM ABOVE", marks, rings, legend=False,
                          note="SHADED BY HEIGHT (DARK = TALL). BLUE DOTS: THE MAPPER KEYFRAMES (ROBOT PATH).")
    rcimage.write_png(os.path.join(out, "top_height.png"), img)
    binar = np.where(hot, 36.0, np.where(np.isfinite(temp), 18.0, np.nan))
    img, tf = dp.top_view(xyz, binar, res)
    img = dp.decorate_top(img, tf, res, "BINARISED MAP: HOT >= %.1f C" % hot_c, marks, rings, legend=False,
                          note="RED: HOT. BLUE: MEASURED AND NOT HOT. GREY: NOT MEASURED.")
    rcimage.write_png(os.path.join(out, "top_binarised.png"), img)
    vmarks = [(v.id, placed[v.id][0], placed[v.id][1], placed[v.id][2], v.peakC) for v in victims]
    for name, direction, side in (("oblique.png", (-0.45, -0.9), "SOUTH-WEST"), ("oblique_ne.png", (0.45, 0.9), "NORTH-EAST")):
        rcimage.write_png(os.path.join(out, name), dp.oblique_view(
            xyz, temp, victims=vmarks, direction=direction,
            title="THERMOGRAPHY MAP FROM THE %s  CEILING CUT AWAY. COLOUR: TEMPERATURE (C  SCALE OF THE TOP VIEW). "
                  "GREY: NOT MEASURED" % side))

    vdir = os.path.join(out, "victims")
    os.makedirs(vdir, exist_ok=True)
    for name in os.listdir(vdir):  # a previous run's pictures
        if re.match(r"victim_\d+_(frame_\d+|cluster)\.png$", name):
            os.remove(os.path.join(vdir, name))
    T_scene_map = np.linalg.inv(T_map_scene)
    shown = []
    for v in victims:
        c_map = np.asarray(placed[v.id], dtype=np.float64)
        half = np.array([v.sizeX, v.sizeY, v.sizeZ]) / 2
        c_scene = (T_scene_map @ np.append(c_map, 1.0))[:3]
        r = max(half[0], half[1])
        crops = []
        for f in frames.kept:
            if f["pose"] is None:
                continue
            got = dp.frame_crop(f, c_scene, (r, r, half[2]))
            if got and got[1] <= 8.0 and got[2] >= 28.0:
                crops.append((got[1], f["stamp_us"], got[0], got[2], got[3]))
        # Shown: the frame that saw most of it (warm pixels in its box), and the first and the last
        # of those that saw at least half as much.
        chosen = []
        if crops:
            best = max(crops, key=lambda c: c[4])
            chosen.append(best)
            good = sorted((c for c in crops if c[4] >= 0.5 * best[4]), key=lambda c: c[1])
            for c in (good[:1] + good[-1:]):
                if all(abs(c[1] - d[1]) > 1_000_000 for d in chosen):
                    chosen.append(c)
        files = []
        for k, (dist, stamp, img, peak, _) in enumerate(sorted(chosen, key=lambda c: c[1])):
            head = "V%d  T %.1f S  %.1f M  PEAK %.1f C" % (v.id, stamp / 1e6, dist, peak)
            sub = "WHOLE FRAME (BOX: THE VICTIM) AND THE BOX ENLARGED"
            # Wide enough for both lines (8 px a character at scale 2), so neither is cut off.
            top = np.full((34, max(img.shape[1], 8 * max(len(head), len(sub)) + 12), 3), 24, dtype=np.uint8)
            rcimage.draw_text(top, 6, 4, head, scale=2)
            rcimage.draw_text(top, 6, 18, sub, (190, 190, 190), scale=2)
            pad = np.full((img.shape[0], top.shape[1], 3), 24, dtype=np.uint8)
            pad[:, :img.shape[1]] = img
            name = "victim_%d_frame_%d.png" % (v.id, k + 1)
            rcimage.write_png(os.path.join(vdir, name), np.concatenate([top, pad], axis=0))
            files.append(("victims/" + name, "frame at %.1f s, %.1f m away, peak %.1f C" % (stamp / 1e6, dist, peak)))
        cname = "victim_%d_cluster.png" % v.id
        near_kf = min(poses, key=lambda k: math.hypot(k.worldFromRobot.tx - c_map[0], k.worldFromRobot.ty - c_map[1]),
                      default=None)
        toward = None if near_kf is None else (near_kf.worldFromRobot.tx, near_kf.worldFromRobot.ty)
        rcimage.write_png(os.path.join(vdir, cname), dp.cluster_views(
            xyz, temp, c_map, half, toward_xy=toward, title="V%d  PEAK %.1f C  MEAN %.1f C  %d POINTS  GREY: NOT MEASURED"
                                          % (v.id, v.peakC, v.meanC, v.points)))
        shown.append({"id": v.id, "frames": files, "frames_seen": len(crops), "cluster": "victims/" + cname})
    return {"victims": shown}


class Progress:
    """One line on a terminal (a bar), a line every few seconds otherwise."""

    def __init__(self):
        self.tty = sys.stdout.isatty()
        self.last = 0.0

    def show(self, frac, text):
        now = time.time()
        if self.tty:
            n = int(30 * min(max(frac, 0), 1))
            sys.stdout.write("\rdemo: [%s%s] %3.0f%% %s   " % ("#" * n, "." * (30 - n), 100 * frac, text))
            sys.stdout.flush()
        elif now - self.last > 5:
            say("%3.0f%% %s" % (100 * frac, text))
            self.last = now

    def done(self):
        if self.tty:
            sys.stdout.write("\n")


def manager_file(path, s, eps):
    """An rcmanager XML naming the running components (no up commands: they already run)."""
    xml = ['<?xml version="1.0" encoding="UTF-8"?>\n<rcmanager>\n']
    for i, (alias, ep) in enumerate(eps.items()):
        xml.append(' <node alias="%s" endpoint="%s">\n  <workingDir path="$RC_ROOT" />\n'
                   '  <upCommand command="" />\n  <downCommand command="" />\n'
                   '  <xpos value="%d" />\n  <ypos value="%d" />\n  <radius value="10.0" />\n </node>\n'
                   % (alias, ep, 150 * (i // 4), 70 * (i % 4)))
    xml.append("</rcmanager>\n")
    with open(path, "w") as f:
        f.write("".join(xml))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=h.build_dir())
    ap.add_argument("--out", default=os.path.join(root, "out", "demo"))
    ap.add_argument("--scenario", default="wide-area", help="one of: " + ", ".join(SCENARIOS))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--path-file", default=None,
                    help="run the scenario's rig on another building: a .path file whose scene (NAME.scene) lies "
                         "next to it, e.g. one of tools/rc scene generate (the victims experiment compares with it)")
    ap.add_argument("--realtime", action="store_true", help="run at 1x (default: faster, see --time-scale)")
    ap.add_argument("--time-scale", type=float, default=None,
                    help="simulated seconds per second (default 2 on 2 cores, 1 with --realtime)")
    ap.add_argument("--gui", action="store_true", help="open the manager on the run")
    ap.add_argument("--max-minutes", type=float, default=15, help="give up after this long")
    ap.add_argument("--end-s", type=float, default=None,
                    help="end the run this many simulated seconds after the start, wherever the robot is "
                         "(default: two sweeps after the robot reached the end of its path)")
    ap.add_argument("--save-sweeps", action="store_true",
                    help="fusion writes every fused sweep as PLY into OUT/fusion/sweeps (to compare runs)")
    ap.add_argument("--table-rpm", type=float, default=None,
                    help="the rotating laser table's speed (default: the scenario's, 6 rpm as the paper)")
    ap.add_argument("--fusion-key", action="append", default=[], metavar="KEY=VALUE",
                    help="a fusion key for this run (e.g. Fusion.ThermalFallbackSeconds=2.5; docs/fusion.md, Keys)")
    ap.add_argument("--pan", default="track", choices=["track", "swing"],
                    help="the thermal pan pattern: track the laser's scan (default) or the old free swing")
    ap.add_argument("--without", action="append", default=[], choices=["novelty"],
                    help="leave a desktop component out")
    a = ap.parse_args()
    if a.scenario not in SCENARIOS:
        print("demo: unknown scenario '%s' (have: %s)" % (a.scenario, ", ".join(SCENARIOS)), file=sys.stderr)
        return 2
    path_file, rig, (smin, smax, sspeed) = SCENARIOS[a.scenario]
    if a.table_rpm is not None and rig == "rotating":
        sspeed = 2 * math.pi * a.table_rpm / 60
    if a.path_file:
        path_file = os.path.abspath(a.path_file)
    scene, robot, start, waypoints = read_path(path_file)
    scene_arg = "scenes/%s.scene" % scene
    if a.path_file:
        scene = os.path.join(os.path.dirname(path_file), scene + ".scene")
        scene_arg = scene
    scale = a.time_scale or (1.0 if a.realtime else (2.0 if os.cpu_count() <= 2 else 3.0))
    os.environ["RC_BUILD_DIR"] = a.build
    os.makedirs(a.out, exist_ok=True)
    logs = os.path.join(a.out, "logs")
    os.makedirs(logs, exist_ok=True)
    fusion_dir = os.path.join(a.out, "fusion")
    os.makedirs(fusion_dir, exist_ok=True)
    legs = [start[:2]] + waypoints
    path_len = sum(math.dist(legs[i], legs[i + 1]) for i in range(len(legs) - 1))
    t0 = time.time()
    sim_args = ["--Simulator.Scene=" + scene_arg, "--Simulator.Robot=" + robot,
                "--Simulator.Path=" + (path_file if a.path_file else "scenes/" + path_file),
                "--Simulator.TimeScale=%g" % scale,
                "--Simulator.Seed=%d" % a.seed,
                # Paused until every component runs and the sensors' patterns are set, so the run
                # does not depend on how long the start took (docs/simulation.md).
                "--Simulator.StartPaused=true"]
    gui = None
    with h.Stack(workdir=logs, sim_args=sim_args, rig=rig) as s:
        say("scenario %s: scene %s, robot %s, path %s (%.1f m), %s rig, time scale %gx, seed %d"
            % (a.scenario, scene, robot, path_file, path_len, rig, scale, a.seed))
        say("board side: rcnode, simulator, laser3d, camera, thermalcamera, differentialrobot")
        s.start_rcnode()
        s.start_simulator()
        s.start_laser3d()
        cam = s.start_component("camera", ["CameraSimple", "CameraExt"], ready_identity=("CameraExt", "cameraext"))
        th = s.start_component("thermalcamera", ["ThermalCamera"], ready_identity=("ThermalCamera", "thermalcamera"))
        dr = s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                               ready_identity=("DifferentialRobot", "differentialrobot"))
        say("desktop side: fusion, mapper, novelty")
        fu = s.start_component("fusion", ["Fusion", "Subscriptions"], ready_identity=("Fusion", "fusion"),
                               extra=["--Laser3DExtProxy=laser3dext:" + s.ep(s.l3dx_port),
                                      "--Fusion.OutputDir=" + fusion_dir] + ["--" + k for k in a.fusion_key]
                               + (["--Fusion.SaveDir=" + os.path.join(fusion_dir, "sweeps")] if a.save_sweeps else []))
        mp = s.start_component("mapper", ["Mapper", "Subscriptions"], ready_identity=("Mapper", "mapper"),
                               extra=["--Mapper.OutputDir=" + os.path.join(a.out, "mapper")])
        nv = None
        if "novelty" not in a.without:
            nv = s.start_component("novelty", ["Novelty"], ready_identity=("Novelty", "novelty"),
                                   extra=["--MapperProxy=mapper:" + mp["Mapper"]])
        import rc
        sim = s.simcontrol()
        frames = thermal_store(s, rc)
        ext = s.laser3dext()
        thermal = rc.ThermalCameraPrx.uncheckedCast(s.proxy("thermalcamera:" + th["ThermalCamera"]))
        fusion = rc.FusionPrx.uncheckedCast(s.proxy("fusion:" + fu["Fusion"]).ice_timeout(20000))
        mapper = rc.MapperPrx.uncheckedCast(s.proxy("mapper:" + mp["Mapper"]).ice_timeout(20000))
        novelty = nv and rc.NoveltyDetectorPrx.uncheckedCast(
            s.proxy("novelty:" + nv["Novelty"]).ice_timeout(60000))
        if a.gui:
            eps = {n: "commonbehavior:" + e["CommonBehavior"] for n, e in
                   (("camera", cam), ("thermalcamera", th), ("differentialrobot", dr), ("fusion", fu),
                    ("mapper", mp), ("novelty", nv)) if e}
            eps["laser3d"] = "commonbehavior:" + s.ep(s.l3d_cb)
            mf = os.path.join(logs, "demo-manager.xml")
            manager_file(mf, s, eps)
            gui = subprocess.Popen([os.path.join(a.build, "bin", "rc-manager"), mf, "--out", logs,
                                    "--laser", "laser3dext:" + s.ep(s.l3dx_port),
                                    "--camera", "cameraext:" + cam["CameraExt"],
                                    "--thermal", "thermalcamera:" + th["ThermalCamera"],
                                    "--odometry", "differentialrobot:" + dr["DifferentialRobot"],
                                    "--fusion", "fusion:" + fu["Fusion"], "--mapper", "mapper:" + mp["Mapper"],
                                    "--novelty", "novelty:" + nv["Novelty"] if nv else ""])
            say("manager opened (pid %d)" % gui.pid)

        # Scan continuously while driving; the thermal camera's pan table swings side to side
        # (timed by the table, in simulated time). Then the simulated time starts.
        _, period = ext.sweep(smin, smax, sspeed, False, 0)
        say("laser sweeping continuously, %.1f s per sweep (simulated)" % period)
        start_us = sim.getStatus().nowUs
        pan = pan_plan(a.pan, rig, period, thermal.getPanStatus())
        if pan["delay_s"] > 0:
            # The table starts its pattern at an exact simulated instant: pause there, command it.
            sim.pauseAt(start_us + int(round(pan["delay_s"] * 1e6)))
            sim.setPaused(False)
            s.wait_for(lambda: sim.getStatus().nowUs >= start_us + int(round(pan["delay_s"] * 1e6)), 120,
                       "the pause before the pan pattern")
        thermal.sweepPan(pan["min_rad"], pan["max_rad"], pan["speed_rad_s"])
        say("thermal pan: %s" % pan["text"])
        end_at_us = None if a.end_s is None else start_us + int(round(a.end_s * 1e6))
        if end_at_us is not None:
            sim.pauseAt(end_at_us)
        sim.setPaused(False)

        progress = Progress()
        travelled, last_xy, still_since, end_reason = 0.0, None, None, "path finished"
        first_ref = False
        deadline = t0 + a.max_minutes * 60
        # The true path (for the thermal coverage: where the camera could have looked from) every
        # 0.25 s of simulated time, and the pan's offset from the laser's scan once a second.
        path_us, path_T, offsets = [], [], []
        next_path_us, next_offset_us = start_us, start_us + 1_000_000

        def sample_path(until_us):
            nonlocal next_path_us, next_offset_us
            while next_path_us <= until_us:
                try:
                    path_T.append(mat4(sim.getRobotPose(next_path_us)))
                    path_us.append(next_path_us)
                except Exception:  # outside the kept history (not on a run that polls)
                    pass
                next_path_us += 250_000
            stamps = []
            while next_offset_us <= until_us:
                stamps.append(next_offset_us)
                next_offset_us += 1_000_000
            offsets.extend(pan_offsets(sim, stamps))
            frames.locate(sim)
        while True:
            st = sim.getStatus()
            sample_path(st.nowUs)
            x, y, _ = pose_xy_yaw(sim.getRobotPose(st.nowUs))  # true pose, scene frame
            if last_xy is not None:
                travelled += math.dist(last_xy, (x, y))
            moved = last_xy is None or math.dist(last_xy, (x, y)) > 1e-4
            last_xy = (x, y)
            fs = fusion.getStatus()
            ms = mapper.getStatus()
            if novelty and not first_ref and ms.mapPoints > 0:
                try:
                    novelty.captureReferenceFromMapper()
                    first_ref = True
                except rc.NotAvailable:
                    pass
            end_dist = math.dist((x, y), legs[-1])
            progress.show(min(travelled / path_len, 1.0),
                          "robot (%.1f, %.1f) m, %d sweeps fused, %d keyframes, map %d points"
                          % (x, y, fs.sweepsFused, ms.keyframes, ms.mapPoints))
            if end_at_us is not None and st.nowUs >= end_at_us:
                end_reason = "reached the end instant (--end-s %g)" % a.end_s
                break
            if end_at_us is None and end_dist < 0.05 and not moved:
                # The path is done. The run ends two sweeps after the robot stopped, at an instant
                # of simulated time found from the true pose history, so every run of a seed ends
                # at the same instant whatever the machine's timing.
                stop_us = arrival_us(sim, st.nowUs) + int(2 * period * 1e6)
                if stop_us > st.nowUs:
                    sim.pauseAt(stop_us)
                    s.wait_for(lambda: sim.getStatus().nowUs >= stop_us, 600, "the simulation to reach its end")
                    st = sim.getStatus()
                    sample_path(st.nowUs)
                    break
                end_reason = "path finished (seen late: the end instant depends on timing)"
                break
            if time.time() > deadline:
                end_reason = "stopped after %.0f minutes (--max-minutes)" % a.max_minutes
                break
            for name, p in s.procs.items():
                if not p.alive():
                    progress.done()
                    print("demo: %s died; last log lines:\n%s" % (name, "\n".join(p.text().splitlines()[-15:])),
                          file=sys.stderr)
                    return 1
            time.sleep(0.5)
        progress.done()
        # The laser keeps its command until the results are read: stopping it now would end the
        # sweep in progress early (its lines after the stop close it), and whether laser3d had
        # caught up with the end instant by then would decide whether that partial sweep is fused.
        # First laser3d takes every line up to the end instant (all but the last few, which its
        # joint fit holds), then fusion fuses every sweep laser3d completed (it waits for each
        # stream by stamp), then the mapper works off its queue (it may run behind the sensors on a
        # loaded machine; it drops nothing unless its queue overflows).
        l0, quiet_since = -1, time.time()
        while time.time() - quiet_since < 3 * h.TIME_SCALE:
            n = ext.getStatus().linesReceived
            if n != l0:
                l0, quiet_since = n, time.time()
            time.sleep(0.25)
        sweeps_done = ext.getStatus().sweepsDone

        def fused_all():
            f = fusion.getStatus()
            gone = sum(f.drops.get(k, 0) for k in ("sweepsOverflow", "sweepsNoOdometry", "sweepsFailed"))
            return f.sweepsFused + gone >= sweeps_done
        # A sweep laser3d completed before fusion's first line (none, normally) is never fused: after
        # 30 s without a new one the wait ends anyway.
        n0, quiet_since = -1, time.time()
        while not fused_all() and time.time() - quiet_since < 30 * h.TIME_SCALE:
            n = fusion.getStatus().sweepsFused
            if n != n0:
                n0, quiet_since = n, time.time()
            time.sleep(0.25)
        n0 = fusion.getStatus().sweepsFused
        s.wait_for(lambda: mapper.getStatus().sweepsReceived >= n0, 60, "the mapper to take the last sweep")

        def mapped():
            m = mapper.getStatus()
            return m.sweepsMapped + m.sweepsDropped >= m.sweepsReceived and m.sweepsQueued == 0
        s.wait_for(mapped, 600, "the mapper to map its queued sweeps")
        run_s = time.time() - t0
        say("%s: %.1f m driven, %.0f s simulated in %.0f s" % (end_reason, travelled, st.nowUs / 1e6, run_s))

        m = mapper.getMap()
        xyz = np.asarray(m.xyz, dtype=np.float32).reshape(-1, 3)
        rgb = np.asarray(bytearray(m.rgb), dtype=np.uint8).reshape(-1, 3) if len(m.rgb) else None
        temp = np.asarray(m.temperatureC, dtype=np.float32)
        hot_c = fusion.getStatus().hotThresholdC
        if not math.isfinite(hot_c):  # automatic per sweep: the binarised map uses the usual 30 degC
            hot_c = 30.0
        live = fusion.getVictims()  # the live tracker's, odometry frame (the keyframe placement's input)
        poses = mapper.getPoses()
        # The victims in the map frame: fusion's tracker over every sweep's evidence, each sweep moved by
        # its own mapper correction (docs/victims.md, "Placement in the map").
        sweep_poses = mapper.getSweepPoses()
        victims = fusion.getVictimsPlaced(sweep_poses)
        boxes = {b.name: b for b in sim.getObjectBoxes()}
        try:
            nov = novelty.detectFromMapper() if novelty else None
        except Exception as e:  # reported, not fatal
            nov = None
            say("novelty detection: %s" % e)
        fstat, mstat = fusion.getStatus(), mapper.getStatus()
        sstat, lstat = sim.getStatus(), ext.getStatus()
        ext.stop()

    if gui is not None:
        gui.terminate()
    # --- files ---
    write_ply(os.path.join(a.out, "map.ply"), xyz, rgb, temp)
    # --- thermal coverage (rc-thermal-coverage over the map and the true path in the map frame) ---
    c0, s0 = math.cos(start[2]), math.sin(start[2])
    T_map_scene = np.array([[c0, s0, 0.0, -(c0 * start[0] + s0 * start[1])],
                            [-s0, c0, 0.0, s0 * start[0] - c0 * start[1]], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    path_file_map = os.path.join(a.out, "path_map.txt")
    with open(path_file_map, "w") as f:
        f.write("# T_map_robot (true path, every 0.25 s simulated), 3 x 4 row by row\n")
        for T in path_T:
            f.write(" ".join("%.6f" % v for v in (T_map_scene @ T)[:3].ravel()) + "\n")
    classes_file = os.path.join(a.out, "coverage_classes.u8")
    cov = json.loads(subprocess.run(
        [os.path.join(a.build, "bin", "rc-thermal-coverage"), os.path.join(a.out, "map.ply"),
         "--rig", os.path.join(root, "etc", "rigs", rig + ".conf"), "--poses", path_file_map,
         "--classes", classes_file], check=True, capture_output=True, text=True).stdout)
    cov_class = np.fromfile(classes_file, dtype=np.uint8)
    off = np.abs(np.array(offsets)) if offsets else np.array([np.nan])
    thermal_coverage = {
        "points_with_temperature": round(cov["points_fraction"], 4),
        "reachable_surface_seen": round(cov["reachable_fraction"], 4),
        "reachable_cells": cov["reachable_cells"], "reachable_seen_cells": cov["reachable_seen_cells"],
        "cells": cov["cells"], "cell_m": cov["cell_m"], "max_range_m": cov["max_range_m"],
        "max_incidence_deg": cov["max_incidence_deg"], "viewpoints": cov["viewpoints_used"],
        "temperature_rule": "a map voxel's own points' temperature, or where they had none an observed voxel's "
                            "of the same surface element (mapper surface rule: 3 cm along the normal, 1.5 cm across)",
        "pan": pan["mode"], "pan_text": pan["text"],
        "laser_crossing_in_thermal_frame": round(float(np.mean(off <= 0.5 * cov["hfov_deg"])), 3),
        "pan_offset_median_deg": round(float(np.median(off)), 1),
    }
    hot = np.isfinite(temp) & (temp >= hot_c)
    cold = np.isfinite(temp) & ~hot
    brgb = np.full((len(xyz), 3), 128, dtype=np.uint8)
    brgb[hot] = (255, 40, 30)
    brgb[cold] = (40, 90, 255)
    write_ply(os.path.join(a.out, "map_binarised.ply"), xyz, brgb, temp)
    # The map is in the odometry frame, which starts at the robot's start pose: the scene's victims
    # go into that frame to be compared.
    # The truth: the centre of each victim's primitives (the simulator's bounds), in that frame.
    truth = read_victims(scene)
    for t in truth:
        b = boxes.get(t["name"])
        if b is not None:
            t["x"], t["y"], t["z"] = 0.5 * (b.minX + b.maxX), 0.5 * (b.minY + b.maxY), 0.5 * (b.minZ + b.maxZ)
            t["size_m"] = [round(b.maxX - b.minX, 3), round(b.maxY - b.minY, 3), round(b.maxZ - b.minZ, 3)]
        dx, dy = t["x"] - start[0], t["y"] - start[1]
        t["x_map"], t["y_map"] = round(c0 * dx + s0 * dy, 3), round(-s0 * dx + c0 * dy, 3)
        t["z_map"] = round(t.get("z", float("nan")), 3)
    # The victims come placed in the map frame (getVictimsPlaced: every sweep's evidence moved by that
    # sweep's own mapper correction). The former placement, kept as a diagnostic: the live tracker's
    # victims (odometry frame) each moved by T_map * T_odometry^-1 of the keyframe nearest in time to
    # the median sweep that saw it.
    placed = {v.id: np.array([v.x, v.y, v.z]) for v in victims}
    kf = sorted(poses, key=lambda k: k.stampUs)
    keyframe_placed = {}
    for v in live:
        p = np.array([v.x, v.y, v.z, 1.0])
        if kf and len(v.seenStampsUs):
            stamp = sorted(v.seenStampsUs)[len(v.seenStampsUs) // 2]
            k = min(kf, key=lambda k: abs(k.stampUs - stamp))
            p = mat4(k.worldFromRobot) @ np.linalg.inv(mat4(k.worldFromRobotOdometry)) @ p
        keyframe_placed[v.id] = p[:3]
    pictures = write_pictures(a.out, xyz, temp, hot, hot_c, brgb, cov_class, poses, truth, victims, placed,
                              T_map_scene, frames)
    # --- victims against the truth (matched within 1 m in the plane; the error is 3D) ---
    found, used = [], set()
    for t in truth:
        best = None
        for v in victims:
            q = placed[v.id]
            d = math.hypot(q[0] - t["x_map"], q[1] - t["y_map"])
            if v.id not in used and d < 1.0 and (best is None or d < best[0]):
                best = (d, v)
        if best:
            v = best[1]
            used.add(v.id)
            q = placed[v.id]
            e3 = math.sqrt(best[0] ** 2 + (q[2] - t["z_map"]) ** 2) if math.isfinite(t["z_map"]) else best[0]
            row = {"truth": t["name"], "error_m": round(e3, 3), "error_xy_m": round(best[0], 3), "id": v.id,
                   "error_keyframe_placement_m": None, "error_odometry_frame_m": None}
            # The live tracker's victim nearest to the truth (within 1 m, plane): the keyframe
            # placement's error and the odometry frame's (no correction), diagnostics.
            lv = min(live, key=lambda w: math.hypot(keyframe_placed[w.id][0] - t["x_map"], keyframe_placed[w.id][1] - t["y_map"]),
                     default=None)
            if lv is not None:
                q = keyframe_placed[lv.id]
                dk = math.hypot(q[0] - t["x_map"], q[1] - t["y_map"])
                if dk < 1.0:
                    ek = math.sqrt(dk ** 2 + (q[2] - t["z_map"]) ** 2) if math.isfinite(t["z_map"]) else dk
                    row["error_keyframe_placement_m"] = round(ek, 3)
                    row["error_odometry_frame_m"] = round(math.hypot(lv.x - t["x_map"], lv.y - t["y_map"]), 3)
            found.append(row)
    # docs/victims.md, "victims.json" (the victims experiment writes the same fields).
    vj = [{"id": v.id, "position_m": [round(float(c), 3) for c in placed[v.id]],
           "extent_m": [round(v.sizeX, 3), round(v.sizeY, 3), round(v.sizeZ, 3)],
           "body_extent_m": [round(v.lengthM, 3), round(v.widthM, 3), round(v.heightM, 3)],
           "posture": v.posture, "peak_c": round(v.peakC, 2), "mean_c": round(v.meanC, 2),
           "confidence": {"value": round(v.confidence, 3), "temperature": round(v.confidenceTemperature, 3),
                          "shape": round(v.confidenceShape, 3), "evidence": round(v.confidenceEvidence, 3)},
           "points": v.points, "seen_stamps_us": list(v.seenStampsUs),
           "evidence": {"sweeps": len(v.seenStampsUs), "thermal_frame_ids": list(v.thermalFrameIds),
                        "hot_points": v.points, "body_points": v.bodyPoints},
           "matches_truth": next((f["truth"] for f in found if f["id"] == v.id), None)} for v in victims]
    with open(os.path.join(a.out, "victims.json"), "w") as f:
        json.dump({"scenario": a.scenario, "seed": a.seed, "hot_threshold_c": round(hot_c, 2),
                   "placement": "every sweep's own mapper correction (fusion getVictimsPlaced over mapper getSweepPoses)",
                   "sweeps_placed": len(sweep_poses),
                   "victims": vj, "truth": truth,
                   "keyframe_placement": [
                       {"live_id": v.id, "position_m": [round(float(c), 3) for c in keyframe_placed[v.id]],
                        "position_odometry_frame_m": [round(v.x, 3), round(v.y, 3), round(v.z, 3)],
                        "seen_stamps_us": list(v.seenStampsUs)} for v in live]}, f, indent=2)
    false_pos = len(victims) - len(found)
    max_err = max((f["error_m"] for f in found), default=None)
    summary = {
        "scenario": a.scenario, "seed": a.seed, "time_scale": scale, "seconds": round(run_s, 1),
        "simulated_seconds": round(st.nowUs / 1e6, 1), "driven_m": round(travelled, 2),
        "sweeps_fused": fstat.sweepsFused, "keyframes": mstat.keyframes, "loop_closures": mstat.loopClosures,
        "map_points": len(xyz), "victims_true": len(truth), "victims_found": len(found),
        "false_positives": false_pos, "max_position_error_m": max_err,
        "max_position_error_xy_m": max((f["error_xy_m"] for f in found), default=None),
        "max_position_error_keyframe_placement_m": max((f["error_keyframe_placement_m"] for f in found
                                                        if f["error_keyframe_placement_m"] is not None), default=None),
        "max_position_error_odometry_frame_m": max((f["error_odometry_frame_m"] for f in found
                                                    if f["error_odometry_frame_m"] is not None), default=None),
        "novelties": None if nov is None else len(nov.novelties),
        "thermal_coverage": thermal_coverage,
        # What the simulated sensors made (the simulator's counts), what reached laser3d and fusion,
        # and every drop by the component that made it (docs/fusion.md, "Drops").
        "streams": {
            "laser_lines_made": sstat.scansProduced,
            "laser_lines_received_laser3d": lstat.linesReceived,
            # Not dropped: laser3d's line assembly holds the last lines at the end instant (its joint
            # fit waits for encoder readings up to Laser3D.JointFit's half window past each line).
            "laser_lines_held_in_laser3d_at_end": sstat.scansProduced - lstat.linesReceived,
            "laser_lines_received": fstat.linesReceived,
            "thermal_frames_made": sstat.thermalFramesMade,
            "thermal_frames_received": fstat.thermalFramesReceived,
            "rgb_frames_made": sstat.rgbFramesMade,
            "rgb_frames_received": fstat.rgbFramesReceived,
            "simulator_frames_skipped": sstat.framesSkipped,
            "simulator_scans_expired": sstat.scansExpired,
            "simulator_frames_expired": sstat.framesExpired,
            "simulator_held_s": round(sstat.heldUs / 1e6, 2),
            "fusion_drops": dict(sorted(fstat.drops.items())),
            "mapper_sweeps_dropped": mstat.sweepsDropped,
        },
    }
    summary["drops_total"] = (sum(fstat.drops.values()) + mstat.sweepsDropped + sstat.framesSkipped
                              + sstat.scansExpired + sstat.framesExpired)
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    rep = ["# rc3d demo: %s" % a.scenario, "",
           "Run `tools/rc demo --scenario %s --seed %d` (time scale %gx) on %d cores: **%.0f s** wall for "
           "%.0f s simulated." % (a.scenario, a.seed, scale, os.cpu_count(), run_s, st.nowUs / 1e6), "",
           "## What ran", "",
           "| side | processes |", "|---|---|",
           "| board | rcnode (IceStorm), simulator (scene `%s`, robot `%s`, path `%s`), laser3d (%s rig), "
           "camera, thermalcamera (pan table %s), differentialrobot |" % (scene, robot, path_file, rig, pan["text"]),
           "| desktop | fusion, mapper, novelty |", "",
           "Each is a separate process talking Ice on loopback; logs in `logs/`.", "",
           "## Figures", "", "| | |", "|---|---|"]
    for k, v in summary.items():
        if k not in ("streams", "thermal_coverage"):
            rep.append("| %s | %s |" % (k, v))
    tc = thermal_coverage
    rep += ["", "## Thermal coverage", "",
            "| measure | value |", "|---|---|",
            "| map points carrying a temperature | **%.1f %%** of %d |" % (100 * tc["points_with_temperature"], len(xyz)),
            "| reachable surface carrying one | **%.1f %%** (%d of %d cells of %.0f cm) |" % (
                100 * tc["reachable_surface_seen"], tc["reachable_seen_cells"], tc["reachable_cells"],
                100 * tc["cell_m"]),
            "| thermal pan | %s |" % tc["pan_text"],
            "| laser's front crossing inside the thermal frame | %.0f %% of the time (median offset %.1f deg) |" % (
                100 * tc["laser_crossing_in_thermal_frame"], tc["pan_offset_median_deg"]), "",
            "Reachable: a %.0f cm surface cell the thermal camera could have seen from the robot's path by turning "
            "its pan table (within %.0f m, at most %.0f deg incidence, inside the field of view, not hidden by "
            "another cell of the map); it counts as seen when half its points carry a temperature "
            "(rc-thermal-coverage, rc::fusion::thermalCoverage). A map point's temperature is that of its own "
            "laser points, or, where they had none (another sweep's points of the same surface, a voxel off "
            "along its normal, while the camera looked elsewhere), that of an observed voxel of the same "
            "surface element: within 3 cm along the surface normal and 1.5 cm across (the mapper's surface "
            "rule, docs/thermal-coverage.md). `coverage.png` shows the reachable cells "
            "seen (green) and not seen (magenta)." % (100 * tc["cell_m"], tc["max_range_m"],
                                                                   tc["max_incidence_deg"])]
    sm = summary["streams"]
    fd = sm["fusion_drops"]
    rep += ["", "## Streams: what was made, what arrived, what was dropped", "",
            "Made = counted by the simulator; received = counted by fusion (lines also by laser3d). Missed = "
            "a gap in the sender's counter (never received); late = arrived after its sweep was fused; out "
            "of order = a stamp not after the last one kept (docs/fusion.md, Drops).", "",
            "| stream | made | received | missed | late | out of order |", "|---|---|---|---|---|---|",
            "| laser lines | %d | %d (laser3d %d) | %d | %d | %d |" % (
                sm["laser_lines_made"], sm["laser_lines_received"], sm["laser_lines_received_laser3d"],
                fd.get("linesMissed", 0), fd.get("linesLate", 0), fd.get("linesOutOfOrder", 0)),
            "| thermal frames | %d | %d | %d | %d | %d |" % (
                sm["thermal_frames_made"], sm["thermal_frames_received"], fd.get("thermalMissed", 0),
                fd.get("thermalLate", 0), fd.get("thermalOutOfOrder", 0)),
            "| RGB frames | %d | %d | %d | %d | %d |" % (
                sm["rgb_frames_made"], sm["rgb_frames_received"], fd.get("rgbMissed", 0),
                fd.get("rgbLate", 0), fd.get("rgbOutOfOrder", 0)),
            "| odometry | | %d | %d | %d | |" % (fstat.odometryReceived, fd.get("odometryMissed", 0),
                                               fd.get("odometryLate", 0)),
            "", "| component | drop | count |", "|---|---|---|",
            "| simulator | frames not rendered in time | %d |" % sm["simulator_frames_skipped"],
            "| simulator | laser scans expired unread (laser3d fell behind) | %d |" % sm["simulator_scans_expired"],
            "| simulator | camera frames expired unread (a camera component fell behind) | %d |"
            % sm["simulator_frames_expired"]]
    rep += ["| fusion | %s | %d |" % (k, v) for k, v in fd.items()]
    rep += ["| mapper | fused sweeps its full queue lost | %d |" % sm["mapper_sweeps_dropped"], "",
            "**%d drops in all.** Laser lines made but not received: %d, the last %.3f s of lines, held in "
            "laser3d's line assembly at the end instant (the joint angle of a line is fitted to the encoder "
            "readings of 0.15 s either side, which the paused simulation does not make); not dropped. The "
            "simulator held its clock %.1f s (simulated) waiting for the sensors."
            % (summary["drops_total"], sm["laser_lines_held_in_laser3d_at_end"],
               sm["laser_lines_held_in_laser3d_at_end"] * 0.025, sm["simulator_held_s"])]
    if fd.get("sweepsTimedOut", 0):
        rep += ["", "Fusion's last report: \"%s\" (sweep %d was the last fused: a sweep cut by the end instant "
                "waits for streams that stopped with the simulation)." % (fstat.lastError, fstat.lastSweepId)]
    rep += ["", "## Victims", "",
            "Positions in the map frame (origin at the robot's start pose): fusion's tracker over every "
            "sweep's victim evidence, each sweep moved by its own mapper correction (getVictimsPlaced, %d "
            "sweep poses). Truth: the centre of each victim's body (the bounds of its primitives). Errors in "
            "3D and in the plane; for comparison, the live tracker's victim moved by the correction of one "
            "keyframe (the former placement, 3D) and without any correction (odometry frame, plane)." % len(sweep_poses), "",
            "| truth | posture | found as | error (m) | in the plane | one keyframe's correction | odometry frame |",
            "|---|---|---|---|---|---|---|"]
    for t in truth:
        f = next((f for f in found if f["truth"] == t["name"]), None)

        def cell(k):
            return "-" if not f or f[k] is None else f[k]
        rep.append("| %s (%.2f, %.2f) | %s | %s | %s | %s | %s | %s |" % (
            t["name"], t["x_map"], t["y_map"], t["posture"], "V%d" % f["id"] if f else "**missed**",
            cell("error_m"), cell("error_xy_m"), cell("error_keyframe_placement_m"), cell("error_odometry_frame_m")))
    for v in victims:
        if v.id not in used:
            q = placed[v.id]
            rep.append("| - | - | V%d at (%.2f, %.2f), %.1f C: **false positive** | - | - | - | - |" % (v.id, q[0], q[1], v.peakC))
    rep += ["", "## Pictures", "",
            "Top views at 2 cm per pixel: the structure shaded by height (walls and tall things dark), the "
            "temperature colour where measured, victims found as numbered cyan markers with their peak "
            "temperature, the true victims as white rings.", "",
            "![temperature](top_temperature.png)", "",
            "![structure](top_height.png)", "", "![binarised](top_binarised.png)", "",
            "The whole map in perspective, ceiling cut away, temperature-coloured:", "",
            "![oblique](oblique.png)", "", "![oblique from the north-east](oblique_ne.png)", "",
            "Thermal coverage (section Thermal coverage): green reachable and measured, magenta reachable and "
            "not measured, grey out of the camera's reach:", "", "![coverage](coverage.png)", "",
            "## Each victim: the thermal frames that saw it, and its 3D cluster", ""]
    for vp in pictures["victims"]:
        rep += ["### V%d" % vp["id"], "",
                "%d thermal frames saw it (within 8 m, warm in its box); shown: the one that saw most of it, and "
                "the first and the last of those that saw at least half as much." % vp["frames_seen"], ""]
        rep += ["![V%d %s](%s)" % (vp["id"], text, f) for f, text in vp["frames"]]
        rep += ["", "![V%d cluster](%s)" % (vp["id"], vp["cluster"]), ""]
    rep += ["Open `map.ply` / `map_binarised.ply` in CloudCompare or MeshLab (float `temperature` property).", ""]
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(rep))
    say("victims: %d of %d found, %d false, max error %s m" % (len(found), len(truth), false_pos, max_err))
    say("map: %d points -> %s/map.ply, pictures and report.md in %s" % (len(xyz), a.out, a.out))
    say("took %.0f s" % (time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
