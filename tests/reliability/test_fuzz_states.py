"""Every operation of every interface of every component, in each state the robot goes through:
the simulator never started (peers never attached); a simulator without a moving base; attached
and idle; streaming (continuous sweep, the base driving, fusion fusing); mid-sweep; after stop();
the simulator killed (hardware gone); rcnode down; the simulator back; and SIGTERM while calls are
in flight. In each state every operation is called once with valid arguments and then
RC_FUZZ_STATE_CALLS (120; 1,000 under the label `heavy`) times with the random arguments of test_fuzz_calls.py.

What must hold: no process dies and none hangs (every call answers within its invocation
timeout); every refusal is a typed exception with a reason (UnknownUserException only on RoboComp
interfaces that declare no exception); in a state where the hardware is not attached every call
that needs it is refused with a text naming the state ("state never-attached", "state lost") and
what to start; after the simulator is back every component serves correct data again; on SIGTERM
every component exits with status 0 within 5 s while calls are in flight. The SCIP link drop
(laser3d's scip driver against tools/scip-emulator) and a video file's end (camera's v4l2 driver)
are their own cases below."""
import os
import random
import signal
import subprocess
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402
import test_fuzz_calls as fz  # noqa: E402

sys.path.insert(0, r.INTEGRATION)
from test_laser3d_scip import Emulator  # noqa: E402

import Ice  # noqa: E402
import numpy as np  # noqa: E402

import rc  # noqa: E402
import RoboCompGenericBase  # noqa: E402

# Random calls per state: 120 under ctest -L reliability, 1,000 under the label `heavy` (FuzzStatesHeavy).
CALLS = int(os.environ.get("RC_FUZZ_STATE_CALLS", "1000" if fz.HEAVY else "120"))
SEED = int(os.environ.get("RC_FUZZ_SEED", "8"))

# The desktop components' operations, beside test_fuzz_calls' table (same columns). save() writes
# only inside the component's output folder (the test's temporary folder here).
DESKTOP = [
    ("fusion", "fusion", rc.FusionPrx, "getStatus", "", 0.5, False),
    ("fusion", "fusion", rc.FusionPrx, "getLastSweep", "", 0.2, False),
    ("fusion", "fusion", rc.FusionPrx, "getSweep", "i", 0.5, False),
    ("fusion", "fusion", rc.FusionPrx, "getVictims", "", 0.5, False),
    ("fusion", "fusion", rc.FusionPrx, "save", "is", 1, False),
    ("fusion", "fusion", rc.FusionPrx, "setHotThreshold", "f", 1, False),
    ("mapper", "mapper", rc.MapperPrx, "getStatus", "", 0.5, False),
    ("mapper", "mapper", rc.MapperPrx, "getMap", "", 0.2, False),
    ("mapper", "mapper", rc.MapperPrx, "getPoses", "", 0.5, False),
    ("mapper", "mapper", rc.MapperPrx, "getLastReport", "", 0.5, False),
    ("mapper", "mapper", rc.MapperPrx, "save", "s", 1, False),
    ("mapper", "mapper", rc.MapperPrx, "reset", "", 0.2, False),
    ("novelty", "novelty", rc.NoveltyDetectorPrx, "setReference", "F", 1, False),
    ("novelty", "novelty", rc.NoveltyDetectorPrx, "setReferenceFromFile", "s", 1, False),
    ("novelty", "novelty", rc.NoveltyDetectorPrx, "captureReferenceFromMapper", "", 0.5, False),
    ("novelty", "novelty", rc.NoveltyDetectorPrx, "detect", "F", 0.5, False),
    ("novelty", "novelty", rc.NoveltyDetectorPrx, "detectFromMapper", "", 0.5, False),
    ("novelty", "novelty", rc.NoveltyDetectorPrx, "getLastReport", "", 0.5, False),
]
for _c in ("fusion", "mapper", "novelty"):
    DESKTOP += [row[:0] + (_c,) + row[1:] for row in fz.TABLE if row[0] == "laser3d" and row[1] == "commonbehavior"]
TABLE = fz.TABLE + DESKTOP
COMPONENTS = ["laser3d", "camera", "thermalcamera", "differentialrobot", "fusion", "mapper", "novelty"]


def _state():
    st = RoboCompGenericBase.TBaseState()
    for n in ("x", "correctedX", "z", "correctedZ", "alpha", "correctedAlpha", "advVx", "advVz", "rotV"):
        setattr(st, n, 0.0)
    st.isMoving = False
    return st


# One valid call per operation (the random ones test the arguments; these test the state).
VALID = {
    "moveToAndSweepAtSpeed": (-0.5, 0.5, 1.0, True, 1), "sweep": (-0.5, 0.5, 1.0, True, 1),
    "getSweep": (0,), "setPan": (0.2, 1.0), "takePanorama": (-0.1, 0.1, 2),
    "setSpeedBase": (100.0, 0.0), "setOdometer": (_state(),), "setOdometerPose": (0, 0, 0.0),
    "correctOdometer": (0, 0, 0.0), "setPeriod": (100,), "setParameterList": ({},),
    "setHotThreshold": (float("nan"),), "setReference": ([0.0, 0.0, 0.0] * 60,), "detect": ([0.0, 0.0, 0.0] * 60,),
    "setReferenceFromFile": ("absent.ply",), "getScans": (-1, 10), "getReadings": (0,), "getFrame": (-1, 10),
}
# The operations that need the hardware (the simulator here): refused, naming the state, while it
# is not attached. The desktop components serve from what they received and never need it.
NEEDS_HW = {
    "laser3d": {"moveToAndSweepAtSpeed", "stop", "sweep"},
    "camera": {"getImage", "getLastFrame"},
    "thermalcamera": {"getLastFrame", "setPan", "getPanStatus", "takePanorama"},
    "differentialrobot": {"getBaseState", "getBasePose", "setSpeedBase", "stopBase", "resetOdometer", "setOdometer",
                          "setOdometerPose", "correctOdometer"},
}


VALID_BY_COMPONENT = {
    ("fusion", "save"): (-1, "states.ply"), ("mapper", "save"): ("states.ply",),
    ("simulator", "moveTo"): (0.0, 0.5), ("simulator", "sweep"): (-0.3, 0.3, 0.5), ("simulator", "spin"): (0.5,),
    ("simulator", "setPan"): (0.0, 1.0), ("simulator", "setSpeed"): (0.0, 0.0),
    ("simulator", "getLaserPose"): (0,), ("simulator", "getRobotPose"): (0,),
    ("simulator", "getCameraPose"): ("rgb", 0), ("simulator", "distanceToSurfaces"): ([0.0, 0.0, 1.0],),
}


def valid_args(comp, name, op, kinds, gen):
    if (comp, op) in VALID_BY_COMPONENT:
        return VALID_BY_COMPONENT[(comp, op)]
    if op in VALID:
        return VALID[op]
    return tuple(gen.args(kinds)) if kinds else ()


def reason_of(e):
    return fz.reason_of(e)


class Robot:
    """rcnode, the embedded components, the desktop ones and (later) the simulator, on free ports."""

    def __init__(self):
        self.s = s = h.Stack(sim_args=["--Simulator.Scene=scenes/lab-room.scene"])
        self.eps = {}
        s.start_rcnode()
        s.procs["laser3d"] = h.Proc("laser3d", s.laser3d_argv(), os.path.join(s.dir, "laser3d.log"))
        s.wait_ping("laser3dext:" + s.ep(s.l3dx_port), "laser3d")
        self.eps["laser3d"] = {"laser3d": s.ep(s.l3d_port), "laser3dext": s.ep(s.l3dx_port),
                               "commonbehavior": s.ep(s.l3d_cb)}
        cam = s.start_component("camera", ["CameraSimple", "CameraExt"], ready_identity=("CameraExt", "cameraext"))
        self.eps["camera"] = {"camerasimple": cam["CameraSimple"], "cameraext": cam["CameraExt"],
                              "commonbehavior": cam["CommonBehavior"]}
        th = s.start_component("thermalcamera", ["ThermalCamera"], ready_identity=("ThermalCamera", "thermalcamera"))
        self.eps["thermalcamera"] = {"thermalcamera": th["ThermalCamera"], "commonbehavior": th["CommonBehavior"]}
        base = s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                                 ready_identity=("DifferentialRobot", "differentialrobot"))
        self.eps["differentialrobot"] = {"differentialrobot": base["DifferentialRobot"],
                                         "genericbase": base["GenericBase"], "commonbehavior": base["CommonBehavior"]}
        fu = s.start_component("fusion", ["Fusion", "Subscriptions"], ready_identity=("Fusion", "fusion"),
                               extra=["--Laser3DExtProxy=laser3dext:" + s.ep(s.l3dx_port),
                                      "--Fusion.OutputDir=" + s.dir])
        self.eps["fusion"] = {"fusion": fu["Fusion"], "commonbehavior": fu["CommonBehavior"]}
        mp = s.start_component("mapper", ["Mapper", "Subscriptions"], ready_identity=("Mapper", "mapper"),
                               extra=["--Mapper.OutputDir=" + s.dir])
        self.eps["mapper"] = {"mapper": mp["Mapper"], "commonbehavior": mp["CommonBehavior"]}
        nv = s.start_component("novelty", ["Novelty"], ready_identity=("Novelty", "novelty"),
                               extra=["--MapperProxy=mapper:" + mp["Mapper"], "--Novelty.DataDir=" + s.dir])
        self.eps["novelty"] = {"novelty": nv["Novelty"], "commonbehavior": nv["CommonBehavior"]}
        self.eps["simulator"] = {n: s.ep(s.sim_port) for n in ("simlaser", "simactuator", "simcamera", "simthermal",
                                                               "simbase", "simcontrol")}
        self.eps["simulator"]["commonbehavior"] = s.ep(s.sim_cb)
        self.prx = {}
        for comp, name, klass, *_ in TABLE:
            if (comp, name) not in self.prx:
                p = s.proxy("%s:%s" % (name, self.eps[comp][name])).ice_invocationTimeout(fz.TIMEOUT_MS)
                self.prx[(comp, name)] = klass.uncheckedCast(p)

    def start_simulator(self, robot):
        self.s.start_simulator(["--Simulator.Robot=" + robot])

    def kill(self, name):
        self.s.procs[name].kill9()
        self.s.procs.pop(name).stop()


class Caller:
    """Calls operations and sorts the outcomes; failures are what a client must never see."""

    def __init__(self, robot, rng, names):
        self.robot = robot
        self.gen = fz.Gen(rng, names)
        self.rng = rng
        self.failures, self.hangs, self.missing_state = [], [], []
        self.counts = {"ok": 0, "typed": 0, "unknown_user": 0}

    def call(self, row, args, state, expect_refusal=None):
        comp, name, klass, op, kinds, _, robocomp = row
        prx = self.robot.prx[(comp, name)]
        if (comp, op) in fz.SLOW_TIMEOUT_MS:
            prx = prx.ice_invocationTimeout(fz.SLOW_TIMEOUT_MS[(comp, op)](list(args)))
        shown = "[%s] %s %s.%s(%s)" % (state, comp, name, op, ", ".join(repr(a)[:30] for a in args))
        text = None
        try:
            getattr(prx, op)(*args)
            self.counts["ok"] += 1
        except Ice.UserException as e:
            self.counts["typed"] += 1
            text = reason_of(e)
            if not text:
                self.failures.append("%s -> %s without a reason" % (shown, e.ice_id()))
        except Ice.UnknownUserException as e:
            self.counts["unknown_user"] += 1
            text = e.unknown
            if not robocomp:
                self.failures.append("%s -> UnknownUserException on an interface that declares its exceptions: %s"
                                     % (shown, e.unknown[:200]))
            elif not e.unknown:
                self.failures.append("%s -> UnknownUserException without a reason" % shown)
        except Ice.InvocationTimeoutException:
            self.hangs.append(shown)
        except (Ice.UnknownException, Ice.UnknownLocalException) as e:
            self.failures.append("%s -> %s: %s" % (shown, type(e).__name__, e.unknown[:300]))
        except Ice.LocalException as e:
            proc = self.robot.s.procs.get(comp)
            self.failures.append("%s -> %s (process alive: %s)" % (shown, type(e).__name__, proc and proc.alive()))
        if expect_refusal:
            if text is None or expect_refusal not in text or not ("start " in text or "connect " in text):
                self.missing_state.append("%s -> %r (wanted a refusal naming '%s' and what to start)"
                                          % (shown, text and text[:300], expect_refusal))
        return text

    def round(self, state, components, hw_state=None):
        """Each operation of `components` once with valid arguments, then CALLS random calls."""
        rows = [row for row in TABLE if row[0] in components]
        for row in rows:
            comp, name, _, op = row[:4]
            want = hw_state if hw_state and op in NEEDS_HW.get(comp, ()) else None
            self.call(row, valid_args(comp, name, op, row[4], self.gen), state, want)
        weights = [row[5] for row in rows]
        for _ in range(CALLS):
            row = self.rng.choices(rows, weights)[0]
            self.call(row, self.gen.args(row[4]), state)
        for comp in components:
            p = self.robot.s.procs.get(comp)
            if p is not None and not p.alive():
                self.failures.append("[%s] %s died:\n%s" % (state, comp, p.text()[-3000:]))

    def report(self, test):
        print("\n%d returned, %d typed exceptions, %d UnknownUserException (RoboComp interfaces)"
              % (self.counts["ok"], self.counts["typed"], self.counts["unknown_user"]))
        for title, items in (("FAILURES", self.failures), ("HANGS", self.hangs),
                             ("REFUSALS WITHOUT STATE", self.missing_state)):
            print("%s: %d" % (title, len(items)))
            for x in items[:25]:
                print("  " + x[:400])
        test.assertEqual(self.failures, [], "untyped or reason-less errors, or a crash")
        test.assertEqual(self.hangs, [], "calls that did not return")
        test.assertEqual(self.missing_state, [], "refusals that do not name the state and what to start")


class FuzzStates(unittest.TestCase):
    def test_every_state(self):
        robot = Robot()
        self.addCleanup(robot.s.close)
        s, p = robot.s, robot.prx
        names = []
        for comp in COMPONENTS:
            names += list(p[(comp, "commonbehavior")].getParameterList().keys())
        c = Caller(robot, random.Random(SEED), names)
        embedded = ["laser3d", "camera", "thermalcamera", "differentialrobot"]
        desktop = ["fusion", "mapper", "novelty"]

        # 1. The simulator never started: nothing attached.
        time.sleep(0.5)
        c.round("never attached", COMPONENTS, "state never-attached")

        # 2. A simulator without a moving base: the cameras and the laser attach, the base says why not.
        robot.start_simulator("none")
        s.wait_for(lambda: p[("laser3d", "laser3dext")].getStatus().hardwareOk, 15, "laser3d to attach")
        # The base retries with back-off (up to 5 s): wait for its next look at the simulator.
        s.wait_for(lambda: self._no_base(p[("differentialrobot", "differentialrobot")]), 10,
                   "differentialrobot to see a simulator without a base")
        text = c.call([r for r in TABLE if r[3] == "resetOdometer"][0], (), "no base", "state never-attached")
        self.assertIn("Simulator.Robot", text or "")
        c.round("no base", ["differentialrobot"], "state never-attached")
        robot.kill("simulator")

        # 3. Attached and idle.
        robot.start_simulator("robex")
        s.wait_for(lambda: p[("laser3d", "laser3dext")].getStatus().hardwareOk, 15, "laser3d to attach")
        s.wait_for(lambda: p[("camera", "cameraext")].getLastFrame() is not None, 15, "a camera frame")
        s.wait_for(lambda: p[("thermalcamera", "thermalcamera")].getLastFrame() is not None, 15, "a thermal frame")
        s.wait_for(lambda: p[("differentialrobot", "differentialrobot")].getBaseState() is not None, 15, "the base")
        sim = ["simulator"]
        c.round("attached, idle", COMPONENTS + sim)

        # 4. Streaming: a continuous sweep, the base driving, fusion fusing.
        ext = p[("laser3d", "laser3dext")]
        ext.sweep(-0.6, 0.6, 1.2, False, 0)
        p[("differentialrobot", "differentialrobot")].setSpeedBase(100, 0)
        c.round("streaming", COMPONENTS + sim)
        # 5. Mid-sweep: a once-sweep under way.
        ext.sweep(-0.6, 0.6, 0.6, True, 1)
        s.wait_for(lambda: ext.getStatus().sweeping, 10, "the sweep to start")
        c.round("mid-sweep", ["laser3d"])
        # 6. After stop().
        ext.stop()
        p[("differentialrobot", "differentialrobot")].stopBase()
        c.round("after stop", embedded)

        # 7. Hardware gone: the simulator killed.
        robot.kill("simulator")
        s.wait_for(lambda: not ext.getStatus().hardwareOk, 10, "laser3d to notice")
        for comp, op in (("camera", "cameraext"), ("thermalcamera", "thermalcamera"),
                         ("differentialrobot", "differentialrobot")):
            s.wait_for(lambda: self._refused(p[(comp, op)]), 10, "%s to notice" % comp)
        c.round("simulator killed", COMPONENTS, "state lost")

        # 8. rcnode down (and the simulator still down): calls are served as before.
        robot.kill("rcnode")
        c.round("rcnode down", COMPONENTS, "state lost")

        # 9. Everything back: correct data again.
        s.start_rcnode()
        robot.start_simulator("robex")
        self.check_correct(robot)
        c.round("back", COMPONENTS + sim)
        self.check_correct(robot)

        # 10. SIGTERM while calls are in flight: every component exits cleanly, no call hangs.
        self.sigterm_in_flight(robot, c, embedded + desktop)
        c.report(self)

    @staticmethod
    def _no_base(base):
        try:
            base.resetOdometer()
            return False
        except RoboCompGenericBase.HardwareFailedException as e:
            return "Simulator.Robot" in e.what

    @staticmethod
    def _refused(prx):
        try:
            prx.getLastFrame() if hasattr(prx, "getLastFrame") else prx.getBaseState()
            return False
        except (rc.HardwareFailed, RoboCompGenericBase.HardwareFailedException) as e:
            return "state lost" in reason_of(e)

    def check_correct(self, robot):
        s, p = robot.s, robot.prx
        ext = p[("laser3d", "laser3dext")]
        s.wait_for(lambda: ext.getStatus().hardwareOk, 15, "laser3d to attach again")
        sw, _ = fz.one_sweep(self, s, ext)
        # lab-room: the robot stands in a free square |x|, |y| < 1 m of an 8 m x 6 m room.
        rng_m = np.asarray(sw.rangesM)
        self.assertTrue(1.0 < np.median(rng_m[rng_m > 0]) < 6.0, "ranges of the room")
        cam = p[("camera", "cameraext")]
        s.wait_for(lambda: cam.getLastFrame() is not None, 15, "an RGB frame")
        # A frame made after this point, not one kept from before the restart.
        first = cam.getLastFrame().frameId
        s.wait_for(lambda: cam.getLastFrame().frameId != first, 5, "a new RGB frame")
        f = cam.getLastFrame()
        self.assertEqual(len(f.bgr), 640 * 480 * 3)
        self.assertGreater(np.frombuffer(f.bgr, dtype=np.uint8).std(), 5, "a rendered scene, not a blank image")
        th = p[("thermalcamera", "thermalcamera")]
        s.wait_for(lambda: th.getLastFrame() is not None, 15, "a thermal frame")
        th.setPan(0.3, 1.0)
        seen = {}

        def at_new_pan():
            seen["status"], seen["frame pan"] = th.getPanStatus(), th.getLastFrame().panRad
            return not seen["status"].moving and abs(seen["frame pan"] - 0.3) < 0.02
        try:
            s.wait_for(at_new_pan, 10, "a thermal frame at the new pan")
        except AssertionError as e:
            raise AssertionError("%s (last seen: %s)" % (e, seen)) from None
        t = np.asarray(th.getLastFrame().temperatureC)
        self.assertEqual(len(t), 320 * 240)
        self.assertTrue(np.all(np.isfinite(t)))
        self.assertTrue(10 < np.median(t) < 30, "room temperature, got %.1f" % np.median(t))
        base = p[("differentialrobot", "differentialrobot")]
        s.wait_for(lambda: self._answers(base), 15, "the base")
        base.resetOdometer()
        base.setSpeedBase(200, 0)
        s.wait_for(lambda: base.getBaseState().z > 50, 10, "the base to drive 5 cm forward")
        base.stopBase()
        st = base.getBaseState()
        self.assertLess(abs(st.x), 20, "straight ahead: RoboComp's x stays near 0 mm")

    @staticmethod
    def _answers(base):
        try:
            base.getBaseState()
            return True
        except RoboCompGenericBase.HardwareFailedException:
            return False

    def sigterm_in_flight(self, robot, caller, components):
        s = robot.s
        outcomes = {}

        def hammer(comp, stop):
            rows = [row for row in TABLE if row[0] == comp and row[3] not in ("takePanorama",)]
            rng = random.Random(len(comp))
            gen = fz.Gen(rng, [])
            while not stop.is_set():
                row = rng.choice(rows)
                prx = robot.prx[(comp, row[1])]
                try:
                    getattr(prx, row[3])(*valid_args(comp, row[1], row[3], row[4], gen))
                    outcomes.setdefault(comp, set()).add("ok")
                except Ice.InvocationTimeoutException:
                    caller.hangs.append("[SIGTERM] %s.%s" % (comp, row[3]))
                except (Ice.UserException, Ice.UnknownUserException):
                    # Before UnknownException: in Python, UnknownUserException is one of its subclasses.
                    outcomes.setdefault(comp, set()).add("typed")
                except (Ice.UnknownException, Ice.UnknownLocalException) as e:
                    caller.failures.append("[SIGTERM] %s.%s -> %s: %s" % (comp, row[3], type(e).__name__,
                                                                         e.unknown[:200]))
                except Ice.LocalException:
                    # The process has gone (connection refused or closed): expected once it exits.
                    outcomes.setdefault(comp, set()).add("gone")
                    time.sleep(0.01)

        for comp in components:
            stop = threading.Event()
            threads = [threading.Thread(target=hammer, args=(comp, stop)) for _ in range(3)]
            for t in threads:
                t.start()
            time.sleep(0.3)
            proc = s.procs[comp]
            t0 = time.time()
            proc.p.send_signal(signal.SIGTERM)
            try:
                code = proc.p.wait(5 * h.TIME_SCALE)
            except subprocess.TimeoutExpired:
                code = None
            took = time.time() - t0
            stop.set()
            for t in threads:
                t.join()
            print("SIGTERM %-17s exit %s after %.2f s; calls meanwhile: %s"
                  % (comp, code, took, ",".join(sorted(outcomes.get(comp, ())))))
            if code != 0:
                caller.failures.append("[SIGTERM] %s exited with %s (%.1f s):\n%s" % (comp, code, took,
                                                                                  proc.text()[-2000:]))
            s.procs.pop(comp).stop()


class FuzzStatesHeavy(FuzzStates):
    """The same with 1,000 random calls per state (ctest -L heavy)."""


class ScipDropAndVideoEnd(unittest.TestCase):
    """The two hardware faults that only real drivers have, each in every state it passes through."""

    def rows(self, comp):
        return [row for row in fz.TABLE if row[0] == comp]

    def test_scip_link_dropped(self):
        s = h.Stack()
        self.addCleanup(s.close)
        emu = Emulator("tcp", s.dir)
        self.addCleanup(emu.close)
        s.start_rcnode()
        s.start_laser3d(["--Laser3D.Driver=scip", "--Laser3D.Device=" + emu.device, "--Laser3D.Actuator=stepper"])
        robot = _Single(s, "laser3d", {"laser3d": s.ep(s.l3d_port), "laser3dext": s.ep(s.l3dx_port),
                                       "commonbehavior": s.ep(s.l3d_cb)})
        c = Caller(robot, random.Random(SEED), [])
        ext = s.laser3dext()
        c.round("scip attached", ["laser3d"])
        ext.sweep(-0.5, 0.5, 1.0, False, 0)
        c.round("scip streaming", ["laser3d"])
        emu.fault("drop:3")
        s.wait_for(lambda: not ext.getStatus().hardwareOk, 5, "laser3d to notice the drop")
        c.round("scip dropped", ["laser3d"], "state lost")
        s.wait_for(lambda: ext.getStatus().hardwareOk, 20, "laser3d to reconnect")
        done = ext.getStatus().sweepsDone
        ext.sweep(-0.5, 0.5, 1.0, False, 0)
        s.wait_for(lambda: ext.getStatus().sweepsDone >= done + 1, 20, "a sweep after the reconnect")
        sw = ext.getLastSweep()
        self.assertGreaterEqual(sw.lines, 40)
        self.assertEqual(sw.beams, 1081)
        c.report(self)

    def test_video_file_ended(self):
        s = h.Stack()
        self.addCleanup(s.close)
        video = os.path.join(s.dir, "short.avi")
        subprocess.run([h.binary("test_make_video"), video, "5"], check=True)
        s.start_rcnode()
        eps = s.start_component("camera", ["CameraSimple", "CameraExt"], ready_identity=("CameraExt", "cameraext"),
                                extra=["--Camera.Driver=v4l2", "--Camera.Device=" + video, "--Camera.Loop=false",
                                       "--Camera.Fps=10"])
        robot = _Single(s, "camera", {"camerasimple": eps["CameraSimple"], "cameraext": eps["CameraExt"],
                                      "commonbehavior": eps["CommonBehavior"]})
        c = Caller(robot, random.Random(SEED), [])
        ext = robot.prx[("camera", "cameraext")]
        s.wait_for(lambda: ext.getLastFrame() is not None, 10, "a first frame")
        c.round("video playing", ["camera"])
        # Five frames at 10 fps: the file ends within a second; the camera reports it, then opens it again.
        seen_end = []

        def ended():
            try:
                ext.getLastFrame()
                return False
            except rc.HardwareFailed as e:
                seen_end.append(e.reason)
                return "ended" in e.reason
        s.wait_for(ended, 10, "the end of the video to be reported")
        print("\nvideo end: %s" % seen_end[-1])
        self.assertIn("state lost", seen_end[-1])
        c.round("video ended", ["camera"])
        s.wait_for(lambda: ext.getLastFrame() is not None, 10, "frames again after reopening the file")
        f = ext.getLastFrame()
        self.assertEqual(len(f.bgr), 640 * 480 * 3)
        c.report(self)


class _Single:
    def __init__(self, s, comp, eps):
        self.s = s
        self.prx = {}
        for row in fz.TABLE:
            if row[0] == comp and (comp, row[1]) not in self.prx:
                p = s.proxy("%s:%s" % (row[1], eps[row[1]])).ice_invocationTimeout(fz.TIMEOUT_MS)
                self.prx[(comp, row[1])] = row[2].uncheckedCast(p)


if __name__ == "__main__":
    unittest.main(verbosity=2)
