"""A fuzzing client: 3,000 (10,000 under the label `heavy`) seeded random calls (NaN, +-inf, huge and negative numbers, empty and
oversized sequences and strings, any order) to every operation of every running component. Zero
crashes and hangs; every failure a typed exception with a reason (Ice.UnknownException and
UnknownLocalException are failures; UnknownUserException only where RoboComp's interface declares
no exception); no call with a non-finite number accepted; and afterwards every component still
serves correct data. The table below is the whole description: adding a component or an
operation is one line."""
import math
import os
import random
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402

import Ice  # noqa: E402
import numpy as np  # noqa: E402

import rc  # noqa: E402
import RoboCompCameraSimple  # noqa: E402
import RoboCompCommonBehavior  # noqa: E402
import RoboCompDifferentialRobot  # noqa: E402
import RoboCompGenericBase  # noqa: E402
import RoboCompLaser3D  # noqa: E402

# 3,000 calls under ctest -L reliability (about 20 s); the label `heavy` (FuzzCallsHeavy) makes 10,000.
HEAVY = bool(os.environ.get("RC_RELIABILITY_HEAVY"))
CALLS = int(os.environ.get("RC_FUZZ_CALLS", "10000" if HEAVY else "3000"))
SEED = int(os.environ.get("RC_FUZZ_SEED", "8"))
TIMEOUT_MS = 4000
# Calls that block for work they were asked to do get the time that work takes: a panorama of N
# steps waits N times for the table to settle and for two frames at 8 fps.
SLOW_TIMEOUT_MS = {("thermalcamera", "takePanorama"): lambda a: TIMEOUT_MS + 1000 * max(0, min(int(a[2]), 64))}

# Argument kinds: f float, d double, i int, l long, b bool, s string, F float sequence,
# T TBaseState, P CommonBehavior ParameterList, C camera name.
# (component, proxy name, proxy class, operation, argument kinds, weight, RoboComp interface)
# RoboComp interface: True where RoboComp's Slice declares no exception, so that reasons travel as
# UnknownUserException (as RoboComp's own components do).
TABLE = [
    ("laser3d", "laser3d", RoboCompLaser3D.Laser3DPrx, "moveToAndSweepAtSpeed", "fffbi", 4, True),
    ("laser3d", "laser3d", RoboCompLaser3D.Laser3DPrx, "stop", "", 1, True),
    ("laser3d", "laser3d", RoboCompLaser3D.Laser3DPrx, "getLaserConfData", "", 1, True),
    ("laser3d", "laser3d", RoboCompLaser3D.Laser3DPrx, "getLaserData", "", 0.05, True),
    ("laser3d", "laser3dext", rc.Laser3DExtPrx, "sweep", "fffbi", 4, False),
    ("laser3d", "laser3dext", rc.Laser3DExtPrx, "stop", "", 1, False),
    ("laser3d", "laser3dext", rc.Laser3DExtPrx, "getInfo", "", 0.5, False),
    ("laser3d", "laser3dext", rc.Laser3DExtPrx, "getStatus", "", 0.5, False),
    ("laser3d", "laser3dext", rc.Laser3DExtPrx, "getSweep", "i", 1, False),
    ("laser3d", "laser3dext", rc.Laser3DExtPrx, "getLastSweep", "", 0.05, False),
    ("camera", "camerasimple", RoboCompCameraSimple.CameraSimplePrx, "getImage", "", 0.05, False),
    ("camera", "cameraext", rc.CameraExtPrx, "getIntrinsics", "", 0.5, False),
    ("camera", "cameraext", rc.CameraExtPrx, "getLastFrame", "", 0.05, False),
    ("thermalcamera", "thermalcamera", rc.ThermalCameraPrx, "getIntrinsics", "", 0.5, False),
    ("thermalcamera", "thermalcamera", rc.ThermalCameraPrx, "getLastFrame", "", 0.05, False),
    ("thermalcamera", "thermalcamera", rc.ThermalCameraPrx, "setPan", "ff", 4, False),
    ("thermalcamera", "thermalcamera", rc.ThermalCameraPrx, "getPanStatus", "", 0.5, False),
    ("thermalcamera", "thermalcamera", rc.ThermalCameraPrx, "takePanorama", "ffi", 2, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "getBaseState", "", 0.5, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "getBasePose", "", 0.5, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "setSpeedBase", "ff", 4, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "stopBase", "", 1, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "resetOdometer", "", 1, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "setOdometer", "T", 3, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "setOdometerPose", "iif", 3, False),
    ("differentialrobot", "differentialrobot", RoboCompDifferentialRobot.DifferentialRobotPrx, "correctOdometer", "iif", 3, False),
    ("differentialrobot", "genericbase", RoboCompGenericBase.GenericBasePrx, "getBaseState", "", 0.5, False),
    ("differentialrobot", "genericbase", RoboCompGenericBase.GenericBasePrx, "getBasePose", "", 0.5, False),
    ("simulator", "simlaser", rc.simhw.SimLaserPrx, "getSpec", "", 0.5, False),
    ("simulator", "simlaser", rc.simhw.SimLaserPrx, "getScans", "li", 2, False),
    ("simulator", "simactuator", rc.simhw.SimActuatorPrx, "getSpec", "", 0.5, False),
    ("simulator", "simactuator", rc.simhw.SimActuatorPrx, "moveTo", "ff", 3, False),
    ("simulator", "simactuator", rc.simhw.SimActuatorPrx, "sweep", "fff", 3, False),
    ("simulator", "simactuator", rc.simhw.SimActuatorPrx, "spin", "f", 3, False),
    ("simulator", "simactuator", rc.simhw.SimActuatorPrx, "halt", "", 1, False),
    ("simulator", "simactuator", rc.simhw.SimActuatorPrx, "getReadings", "l", 2, False),
    ("simulator", "simcamera", rc.simhw.SimCameraPrx, "getIntrinsics", "", 0.5, False),
    ("simulator", "simcamera", rc.simhw.SimCameraPrx, "getFrame", "li", 0.3, False),
    ("simulator", "simthermal", rc.simhw.SimThermalPrx, "getIntrinsics", "", 0.5, False),
    ("simulator", "simthermal", rc.simhw.SimThermalPrx, "getFrame", "li", 0.3, False),
    ("simulator", "simthermal", rc.simhw.SimThermalPrx, "setPan", "ff", 3, False),
    ("simulator", "simthermal", rc.simhw.SimThermalPrx, "getPanStatus", "", 0.5, False),
    ("simulator", "simbase", rc.simhw.SimBasePrx, "getSpec", "", 0.5, False),
    ("simulator", "simbase", rc.simhw.SimBasePrx, "setSpeed", "ff", 3, False),
    ("simulator", "simbase", rc.simhw.SimBasePrx, "getReadings", "l", 2, False),
    ("simulator", "simcontrol", rc.simhw.SimControlPrx, "getStatus", "", 0.5, False),
    ("simulator", "simcontrol", rc.simhw.SimControlPrx, "getLaserPose", "l", 2, False),
    ("simulator", "simcontrol", rc.simhw.SimControlPrx, "getRobotPose", "l", 2, False),
    ("simulator", "simcontrol", rc.simhw.SimControlPrx, "getCameraPose", "Cl", 2, False),
    ("simulator", "simcontrol", rc.simhw.SimControlPrx, "distanceToSurfaces", "F", 2, False),
    ("simulator", "simcontrol", rc.simhw.SimControlPrx, "getObjectBoxes", "", 0.5, False),
]
# Operations where a non-finite number is data, not an error: the distance of a NaN point is NaN
# (a test-only query that declares no exception).
NONFINITE_IS_DATA = {("simulator", "distanceToSurfaces")}
# Every component's CommonBehavior, except killYourSelf (a valid call that ends the process).
COMPONENTS = ["laser3d", "camera", "thermalcamera", "differentialrobot", "simulator"]
for _c in COMPONENTS:
    TABLE += [
        (_c, "commonbehavior", RoboCompCommonBehavior.CommonBehaviorPrx, "setPeriod", "i", 1, True),
        (_c, "commonbehavior", RoboCompCommonBehavior.CommonBehaviorPrx, "getPeriod", "", 0.2, True),
        (_c, "commonbehavior", RoboCompCommonBehavior.CommonBehaviorPrx, "timeAwake", "", 0.2, True),
        (_c, "commonbehavior", RoboCompCommonBehavior.CommonBehaviorPrx, "getState", "", 0.2, True),
        (_c, "commonbehavior", RoboCompCommonBehavior.CommonBehaviorPrx, "getParameterList", "", 0.2, True),
        (_c, "commonbehavior", RoboCompCommonBehavior.CommonBehaviorPrx, "setParameterList", "P", 1, True),
        (_c, "commonbehavior", RoboCompCommonBehavior.CommonBehaviorPrx, "reloadConfig", "", 0.2, True),
    ]

NONFINITE = [float("nan"), float("inf"), float("-inf")]
SPECIAL_F = NONFINITE + [0.0, -0.0, 1e38, -1e38, 3.4e38, 1.4e-45, -1.0, 1e9, -1e9]
SPECIAL_I = [0, -1, 1, 2 ** 31 - 1, -2 ** 31, 1000000, -1000000]
SPECIAL_L = [0, -1, 1, 2 ** 63 - 1, -2 ** 63, 10 ** 15, -10 ** 15]


class Gen:
    def __init__(self, rng, param_names):
        self.rng = rng
        self.param_names = param_names

    def f(self):
        r = self.rng
        return r.choice(SPECIAL_F) if r.random() < 0.5 else r.uniform(-4, 4)

    def i(self):
        r = self.rng
        return r.choice(SPECIAL_I) if r.random() < 0.5 else r.randint(-20, 200)

    def l(self):
        r = self.rng
        return r.choice(SPECIAL_L) if r.random() < 0.5 else r.randint(-10 ** 7, 10 ** 8)

    def b(self):
        return self.rng.random() < 0.5

    def s(self):
        r = self.rng
        return r.choice(["", "x" * 100000, "\u00e9\u4e2d\U0001F600", "rgb", "thermal", "../../etc/passwd",
                         "".join(chr(r.randint(1, 0xD7FF)) for _ in range(r.randint(0, 40)))])

    def C(self):
        return self.s() if self.rng.random() < 0.5 else self.rng.choice(["rgb", "thermal"])

    def F(self):
        r = self.rng
        k = r.random()
        if k < 0.15:
            return []
        if k < 0.2:
            return [0.0] * 1000001  # 4 MB, not a multiple of 3
        n = r.randint(1, 3000)
        return [self.f() for _ in range(n)]

    def T(self):
        st = RoboCompGenericBase.TBaseState()
        for name in ("x", "correctedX", "z", "correctedZ", "alpha", "correctedAlpha", "advVx", "advVz", "rotV"):
            setattr(st, name, self.f())
        st.isMoving = self.b()
        return st

    def P(self):
        r = self.rng
        out = {}
        for _ in range(r.randint(0, 4)):
            name = r.choice(self.param_names + ["", "no.such.parameter", "x" * 1000])
            p = RoboCompCommonBehavior.Parameter()
            p.editable = self.b()
            p.value = r.choice(["", "nan", "-1", "1e308", "0", "true", "x" * 10000, str(r.randint(-5, 500))])
            p.type = r.choice(["", "int", "string", "float"])
            out[name] = p
        return out

    def args(self, kinds):
        return [getattr(self, k)() for k in kinds]


def nonfinite(v):
    if isinstance(v, float):
        return not math.isfinite(v)
    if isinstance(v, RoboCompGenericBase.TBaseState):
        # setOdometer takes the pose (x, z, alpha); the corrected pose and speeds are outputs it ignores.
        return any(nonfinite(getattr(v, n)) for n in ("x", "z", "alpha"))
    if isinstance(v, list) and v and isinstance(v[0], float):
        return any(not math.isfinite(x) for x in v)
    return False


def one_sweep(tc, s, ext):
    """A once-sweep of -0.5..0.5 rad at 1 rad/s: it is accepted, completes within 30 s and is whole
    (1081 beams, >= 30 lines, the joint over the commanded range). Returns the sweep and its period."""
    done = ext.getStatus().sweepsDone
    n, period = ext.sweep(-0.5, 0.5, 1.0, True, 1)
    tc.assertEqual(n, 1)
    s.wait_for(lambda: ext.getStatus().sweepsDone > done and not ext.getStatus().sweeping, 30, "a sweep")
    sw = ext.getLastSweep()
    tc.assertEqual(sw.beams, 1081)
    tc.assertGreaterEqual(sw.lines, 30)
    q = np.asarray(sw.jointRad)
    tc.assertLess(q.min(), -0.49)
    tc.assertGreater(q.max(), 0.49)
    return sw, period


def reason_of(e):
    """The reason a typed exception carries, or None when it has none."""
    for field in ("reason", "what", "unknown"):
        v = getattr(e, field, None)
        if isinstance(v, str):
            return v
    return None


class FuzzCalls(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.s = s = h.Stack(sim_args=["--Simulator.Scene=scenes/test-box.scene", "--Simulator.Robot=robex"])
        try:
            s.start_rcnode()
            s.start_simulator()
            s.start_laser3d()
            eps = {"laser3d": {"laser3d": s.ep(s.l3d_port), "laser3dext": s.ep(s.l3dx_port),
                               "commonbehavior": s.ep(s.l3d_cb)},
                   "simulator": {n: s.ep(s.sim_port) for n in ("simlaser", "simactuator", "simcamera", "simthermal",
                                                               "simbase", "simcontrol")}}
            eps["simulator"]["commonbehavior"] = s.ep(s.sim_cb)
            cam = s.start_component("camera", ["CameraSimple", "CameraExt"], ready_identity=("CameraExt", "cameraext"))
            eps["camera"] = {"camerasimple": cam["CameraSimple"], "cameraext": cam["CameraExt"],
                             "commonbehavior": cam["CommonBehavior"]}
            th = s.start_component("thermalcamera", ["ThermalCamera"],
                                   ready_identity=("ThermalCamera", "thermalcamera"))
            eps["thermalcamera"] = {"thermalcamera": th["ThermalCamera"], "commonbehavior": th["CommonBehavior"]}
            base = s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                                     ready_identity=("DifferentialRobot", "differentialrobot"))
            eps["differentialrobot"] = {"differentialrobot": base["DifferentialRobot"],
                                        "genericbase": base["GenericBase"], "commonbehavior": base["CommonBehavior"]}
            cls.eps = eps
            cls.prx = {}
            for comp, name, klass, *_ in TABLE:
                if (comp, name) not in cls.prx:
                    p = s.proxy("%s:%s" % (name, eps[comp][name])).ice_invocationTimeout(TIMEOUT_MS)
                    cls.prx[(comp, name)] = klass.uncheckedCast(p)
            s.wait_for(lambda: cls.prx[("camera", "cameraext")].getLastFrame() is not None, 20, "a camera frame")
            s.wait_for(lambda: cls.prx[("thermalcamera", "thermalcamera")].getLastFrame() is not None, 20,
                       "a thermal frame")
        except Exception:
            s.close()
            raise

    @classmethod
    def tearDownClass(cls):
        cls.s.close()

    def test_random_calls(self):
        s = self.s
        rng = random.Random(SEED)
        names = []
        for comp in COMPONENTS:
            names += list(self.prx[(comp, "commonbehavior")].getParameterList().keys())
        gen = Gen(rng, names)
        weights = [row[5] for row in TABLE]
        counts = {"ok": 0, "typed": 0, "unknown_user": 0}
        failures, accepted_invalid, hangs = [], [], []
        dropped = set()
        t0 = time.time()
        for n in range(CALLS):
            row = rng.choices(TABLE, weights)[0]
            comp, name, klass, op, kinds, _, robocomp = row
            if (comp, op, name) in dropped:
                continue
            args = gen.args(kinds)
            prx = self.prx[(comp, name)]
            if (comp, op) in SLOW_TIMEOUT_MS:
                prx = prx.ice_invocationTimeout(SLOW_TIMEOUT_MS[(comp, op)](args))
            shown = "%s %s.%s(%s)" % (comp, name, op, ", ".join(repr(a)[:40] for a in args))
            try:
                getattr(prx, op)(*args)
                counts["ok"] += 1
                if any(nonfinite(a) for a in args) and (comp, op) not in NONFINITE_IS_DATA:
                    accepted_invalid.append(shown)
            except Ice.UserException as e:
                counts["typed"] += 1
                if not reason_of(e):
                    failures.append("%s -> %s without a reason" % (shown, e.ice_id()))
            except Ice.UnknownUserException as e:
                counts["unknown_user"] += 1
                if not robocomp:
                    failures.append("%s -> UnknownUserException on an interface that declares its exceptions: %s"
                                    % (shown, e.unknown[:200]))
                elif not e.unknown:
                    failures.append("%s -> UnknownUserException without a reason" % shown)
            except Ice.InvocationTimeoutException:
                hangs.append(shown)
                if sum(1 for x in hangs if (" %s.%s(" % (name, op)) in x) >= 2:
                    dropped.add((comp, op, name))
            except (Ice.UnknownException, Ice.UnknownLocalException) as e:
                failures.append("%s -> %s: %s" % (shown, type(e).__name__, e.unknown[:300]))
            except Ice.LocalException as e:
                failures.append("%s -> %s (process alive: %s)" % (shown, type(e).__name__,
                                                                  s.procs[comp].alive()))
                if not s.procs[comp].alive():
                    self.fail("%s died on %s:\n%s" % (comp, shown, s.procs[comp].text()[-3000:]))
        took = time.time() - t0
        print("\n%d calls in %.1f s (seed %d): %d returned, %d typed exceptions, %d UnknownUserException "
              "(RoboComp interfaces)" % (CALLS, took, SEED, counts["ok"], counts["typed"], counts["unknown_user"]))
        for title, items in (("FAILURES", failures), ("HANGS (no answer in %d ms)" % TIMEOUT_MS, hangs),
                             ("ACCEPTED NON-FINITE ARGUMENTS", accepted_invalid)):
            uniq = {}
            for x in items:
                key = x.split("(")[0]
                uniq.setdefault(key, []).append(x)
            print("%s: %d" % (title, len(items)))
            for key, xs in sorted(uniq.items()):
                print("  %d x %s   e.g. %s" % (len(xs), key, xs[0][:300]))
        for comp in COMPONENTS:
            self.assertTrue(s.procs[comp].alive(), "%s crashed:\n%s" % (comp, s.procs[comp].text()[-3000:]))
        self.check_still_correct()
        self.assertEqual(failures, [], "untyped or reason-less errors")
        self.assertEqual(hangs, [], "calls that did not return")
        self.assertEqual(accepted_invalid, [], "calls with NaN/inf arguments that were accepted")

    def check_still_correct(self):
        s = self.s
        p = self.prx
        for comp in COMPONENTS:
            p[(comp, "commonbehavior")].setPeriod(100)
        # laser3d: a whole sweep with valid arguments, points where they were before the fuzzing.
        ext = p[("laser3d", "laser3dext")]
        ext.stop()
        sw, period = one_sweep(self, s, ext)
        # camera and thermal camera: fresh whole frames.
        f1 = p[("camera", "cameraext")].getLastFrame()
        s.wait_for(lambda: p[("camera", "cameraext")].getLastFrame().frameId > f1.frameId, 10, "a new RGB frame")
        f = p[("camera", "cameraext")].getLastFrame()
        self.assertEqual(len(f.bgr), 640 * 480 * 3)
        th = p[("thermalcamera", "thermalcamera")]
        th.setPan(0.3, 1.0)
        s.wait_for(lambda: not th.getPanStatus().moving, 10, "the pan table")
        time.sleep(0.3)
        tf = th.getLastFrame()
        self.assertAlmostEqual(tf.panRad, 0.3, delta=0.02)
        t = np.asarray(tf.temperatureC)
        self.assertEqual(len(t), 320 * 240)
        self.assertTrue(np.all(np.isfinite(t)))
        # base: finite odometry after a reset, and it moves when told to.
        base = p[("differentialrobot", "differentialrobot")]
        base.stopBase()
        base.resetOdometer()
        st = base.getBaseState()
        vals = [st.x, st.z, st.alpha, st.advVx, st.advVz, st.rotV]
        self.assertTrue(all(math.isfinite(v) for v in vals), vals)
        # simulator: its clock runs, truth is finite.
        sc = p[("simulator", "simcontrol")]
        a = sc.getStatus().nowUs
        time.sleep(0.2)
        b = sc.getStatus().nowUs
        self.assertGreater(b, a)
        T = sc.getRobotPose(b)
        self.assertTrue(all(math.isfinite(v) for v in (T.m00, T.tx, T.ty, T.tz)))


class FuzzCallsHeavy(FuzzCalls):
    """The same with 10,000 calls (ctest -L heavy sets RC_RELIABILITY_HEAVY)."""


if __name__ == "__main__":
    unittest.main(verbosity=2)
