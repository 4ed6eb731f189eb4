"""laser3d over Ice on loopback, with rcnode and the simulator as separate processes, called as
RoboComp's and the project's clients would call it."""
import math
import os
import subprocess
import sys
import threading
import time
import types
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402
import numpy as np  # noqa: E402

h.load_slice()
import rc  # noqa: E402
import RoboCompLaser3D  # noqa: E402
import RoboCompCommonBehavior  # noqa: E402


class LineCounter(rc.LaserLineTopic):
    def __init__(self):
        self.lines = []
        self.lock = threading.Lock()

    def pushLine(self, line, current=None):
        with self.lock:
            self.lines.append((line.stampUs, line.seq, line.sweepId, len(line.rangesM), len(line.jointRad),
                               line.jointRad[0] if len(line.jointRad) else float("nan")))


def wait_sweeps(test, ext, n, timeout):
    t0 = time.time()
    while time.time() - t0 < timeout:
        st = ext.getStatus()
        if st.sweepsDone >= n and not st.sweeping:
            return st
        time.sleep(0.1)
    test.fail("no %d sweep(s) after %.0f s: %s" % (n, timeout, ext.getStatus()))


class Laser3DStack(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.s = h.Stack().start_all()

    @classmethod
    def tearDownClass(cls):
        cls.s.close()

    def test_1_sweep_points_on_scene_surfaces(self):
        ext = self.s.laser3dext()
        info = ext.getInfo()
        self.assertEqual(info.beams, 1081)
        self.assertAlmostEqual(info.angleStepRad, math.radians(0.25), places=6)
        self.assertEqual(info.kinematics.kind, "nodding")
        n, period = ext.sweep(-1.0, 1.0, 0.5, True, 1)
        self.assertEqual(n, 1)
        # nodding: (max - min) / speed + speed / accel (accel 10 rad/s^2 in etc/rigs/nodding.conf)
        self.assertAlmostEqual(period, 2.0 / 0.5 + 0.5 / 10.0, places=4)
        wait_sweeps(self, ext, 1, 30)
        sw = ext.getLastSweep()
        # 4.05 s at 40 lines/s: 162 lines, give or take the acceleration at both ends.
        self.assertGreaterEqual(sw.lines, 150)
        self.assertLessEqual(sw.lines, 170)
        self.assertEqual(sw.beams, 1081)
        self.assertEqual(len(sw.rangesM), sw.lines * sw.beams)
        q = np.asarray(sw.jointRad).reshape(sw.lines, sw.beams)
        self.assertLess(q.min(), -0.98)
        self.assertGreater(q.max(), 0.98)
        stamps = np.diff(np.asarray(sw.lineStampsUs))
        self.assertTrue(np.all(stamps == 25000), "lines are 25 ms apart")
        # Points in the world: T_world_robot (identity in etc/simulator.conf) * T_robot_head (rig file).
        ph = h.sweep_points_head(sw, info)
        T = h.xyzrpy(*[float(v) for v in h.rig_value("nodding", "Rig.RobotFromHead").split()])
        pw = (T[:3, :3] @ ph.T).T + T[:3, 3]
        self.assertGreater(len(pw), 0.8 * sw.lines * sw.beams)
        d = np.asarray(self.s.simcontrol().distanceToSurfaces(pw.astype(np.float32).reshape(-1).tolist()))
        rms = float(np.sqrt(np.mean(d ** 2)))
        med = float(np.median(d))
        within = float(np.mean(d < 0.03))
        print("\nsweep: %d lines, %d points, RMS distance to the true surfaces %.4f m, median %.4f m, "
              "%.1f %% within 3 cm" % (sw.lines, len(pw), rms, med, 100 * within))
        # Noise sigma is 10 mm: the median |N(0, s)| is 0.674 s = 6.7 mm; mixed edge returns are few.
        self.assertLess(med, 0.010)
        self.assertGreater(within, 0.97)
        self.assertLess(rms, 0.06)

    def test_2_line_stream_over_icestorm(self):
        ext = self.s.laser3dext()
        adapter = self.s.ic.createObjectAdapterWithEndpoints("", "tcp -h 127.0.0.1")
        counter = LineCounter()
        sub = adapter.addWithUUID(counter)
        adapter.activate()
        import IceStorm
        tm = IceStorm.TopicManagerPrx.checkedCast(self.s.proxy(self.s.topic_manager))
        topic = tm.retrieve("LaserLines")
        topic.subscribeAndGetPublisher({"reliability": "ordered"}, sub)
        try:
            ext.sweep(-1.2, 1.2, 1.0, False, 0)
            time.sleep(3.0 * h.TIME_SCALE)  # 3 s of lines (the simulator runs TIME_SCALE times slower)
            with counter.lock:
                lines = list(counter.lines)
            self.assertGreater(len(lines), 100)
            stamps = np.array([l[0] for l in lines])
            seqs = np.array([l[1] for l in lines])
            self.assertTrue(np.all(np.diff(seqs) == 1), "no line lost or reordered")
            rate = 1e6 * (len(stamps) - 1) / (stamps[-1] - stamps[0])
            self.assertAlmostEqual(rate, 40.0, delta=0.5)
            self.assertTrue(all(l[3] == 1081 and l[4] == 1081 for l in lines))
            self.assertTrue(any(l[2] >= 0 for l in lines), "lines inside a sweep carry its id")
        finally:
            topic.unsubscribe(sub)
            ext.stop()
            adapter.destroy()

    def test_3_bad_calls_get_typed_errors_and_state_is_kept(self):
        ext = self.s.laser3dext()
        l3d = self.s.laser3d()
        ext.sweep(-0.5, 0.5, 0.5, False, 0)
        time.sleep(0.3)
        before = ext.getStatus()
        nan, inf = float("nan"), float("inf")
        cases = [
            ((nan, 1.0, 0.5, True, 1), "minAng"), ((-1.0, nan, 0.5, True, 1), "maxAng"),
            ((-1.0, 1.0, nan, True, 1), "speed"), ((-inf, 1.0, 0.5, True, 1), "minAng"),
            ((-1.0, inf, 0.5, True, 1), "maxAng"), ((1.0, -1.0, 0.5, True, 1), "minAng"),
            ((-3.0, 1.0, 0.5, True, 1), "minAng"), ((-1.0, 3.0, 0.5, True, 1), "maxAng"),
            ((-1.0, 1.0, 0.0, True, 1), "speed"), ((-1.0, 1.0, -1.0, True, 1), "speed"),
            ((-1.0, 1.0, 50.0, True, 1), "speed"), ((-1.0, 1.0, 0.5, True, 0), "numScans"),
            ((-1.0, 1.0, 0.5, True, -5), "numScans"),
        ]
        for args, arg in cases:
            with self.assertRaises(rc.InvalidArgument, msg=str(args)) as cm:
                ext.sweep(*args)
            self.assertEqual(cm.exception.argument, arg)
            self.assertTrue(cm.exception.reason)
            # RoboComp's interface declares no exception: the reason comes as UnknownUserException.
            with self.assertRaises(Ice.UnknownUserException, msg=str(args)) as cm2:
                l3d.moveToAndSweepAtSpeed(*args)
            self.assertIn(arg, cm2.exception.unknown)
        time.sleep(0.2)
        after = ext.getStatus()
        self.assertTrue(after.sweeping)
        self.assertAlmostEqual(after.minAngRad, before.minAngRad)
        self.assertAlmostEqual(after.maxAngRad, before.maxAngRad)
        self.assertAlmostEqual(after.speedRadS, before.speedRadS)
        self.assertGreater(after.linesReceived, before.linesReceived)
        ext.stop()
        self.assertTrue(self.s.procs["laser3d"].alive())

    def test_4_robocomp_client(self):
        """A client that knows only RoboComp's Laser3D.ice (mm, rad)."""
        l3d = self.s.laser3d()
        conf = l3d.getLaserConfData()
        self.assertEqual(conf.maxMeasures, 1081)
        self.assertEqual(conf.maxRange, 30000)
        self.assertEqual(conf.minRange, 23)
        self.assertAlmostEqual(conf.angleRes, 0.00436332, places=7)
        self.assertAlmostEqual(conf.angleIni, -2.356194, places=5)
        n, period = l3d.moveToAndSweepAtSpeed(-0.6, 0.6, 0.6, True, 2)
        self.assertEqual(n, 2)
        self.assertAlmostEqual(period, 1.2 / 0.6 + 0.6 / 10, places=4)
        wait_sweeps(self, self.s.laser3dext(), 2, 30)
        data = l3d.getLaserData()
        self.assertGreater(len(data.vector), 60 * 1081)
        self.assertEqual(len(data.vector) % 1081, 0)
        ranges = np.array([m.range for m in data.vector[:5000]])
        self.assertTrue(np.all((ranges == 0) | ((ranges >= 23) & (ranges <= 30000))))
        self.assertGreater(np.mean(ranges > 0), 0.9)
        tilts = np.array([m.tiltAngle for m in data.vector])
        self.assertLess(tilts.min(), -0.58)
        self.assertGreater(tilts.max(), 0.58)
        sweeps = np.array([m.sweepAngle for m in data.vector[:1081]])
        self.assertAlmostEqual(sweeps[0], -math.radians(135), places=5)
        self.assertAlmostEqual(sweeps[-1], math.radians(135), places=5)
        self.assertGreater(int(data.timeStamp), 0)
        # continuous: nScans is -1
        n, _ = l3d.moveToAndSweepAtSpeed(-0.6, 0.6, 0.6, False, 0)
        self.assertEqual(n, -1)
        l3d.stop()

    def test_5_common_behavior(self):
        cb = self.s.commonbehavior("laser3d")
        self.assertEqual(cb.getState(), RoboCompCommonBehavior.State.Running)
        self.assertGreaterEqual(cb.timeAwake(), 0)
        cb.setPeriod(50)
        self.assertEqual(cb.getPeriod(), 50)
        with self.assertRaises(Ice.UnknownUserException):
            cb.setPeriod(0)
        params = cb.getParameterList()
        self.assertEqual(params["Laser3D.Driver"].value, "sim")
        self.assertFalse(params["Laser3D.Driver"].editable)

    def test_6_cpp_client(self):
        """The same over Ice from C++ (tests/integration/laser3d_client.cpp)."""
        exe = os.path.join(h.build_dir(), "bin", "test_laser3d_client")
        env = dict(os.environ, RC_LASER3D="laser3d:" + self.s.ep(self.s.l3d_port),
                   RC_LASER3DEXT="laser3dext:" + self.s.ep(self.s.l3dx_port))
        out = subprocess.run([exe], env=env, capture_output=True, text=True, timeout=120)
        print(out.stdout[-2000:], out.stderr[-2000:])
        self.assertEqual(out.returncode, 0)


class RotatingRig(unittest.TestCase):
    """The thermography paper's rig: the laser tilted by beta = 60 deg on a turning table."""

    def test_rotating_sweep_points_on_scene_surfaces(self):
        with h.Stack(rig="rotating") as s:
            s.start_all()
            ext = s.laser3dext()
            info = ext.getInfo()
            self.assertEqual(info.kinematics.kind, "rotating")
            # 60 rpm over a whole turn: 1 s per sweep, 40 lines.
            n, period = ext.sweep(0.0, 2 * math.pi, 2 * math.pi, True, 2)
            self.assertEqual(n, 2)
            self.assertAlmostEqual(period, 1.0, places=4)
            wait_sweeps(self, ext, 2, 30)
            sw = ext.getLastSweep()
            self.assertGreaterEqual(sw.lines, 38)
            self.assertLessEqual(sw.lines, 42)
            q = np.asarray(sw.jointRad)
            self.assertGreaterEqual(q.min(), 0.0)
            self.assertLess(q.max(), 2 * math.pi)
            ph = h.sweep_points_head(sw, info)
            T = h.xyzrpy(*[float(v) for v in h.rig_value("rotating", "Rig.RobotFromHead").split()])
            pw = (T[:3, :3] @ ph.T).T + T[:3, 3]
            d = np.asarray(s.simcontrol().distanceToSurfaces(pw.astype(np.float32).reshape(-1).tolist()))
            print("\nrotating sweep: %d lines, %d points, RMS %.4f m, median %.4f m"
                  % (sw.lines, len(pw), float(np.sqrt(np.mean(d ** 2))), float(np.median(d))))
            self.assertLess(float(np.median(d)), 0.010)
            self.assertGreater(float(np.mean(d < 0.03)), 0.97)


class SimMultiEcho(unittest.TestCase):
    """Simulator.Laser.MultiEcho: the simulated laser's echoes through laser3d's sim driver."""

    def test_echoes_lie_on_the_scene_surfaces(self):
        with h.Stack() as s:
            s.start_rcnode()
            s.start_simulator(["--Simulator.Laser.MultiEcho=1"])
            s.start_laser3d()
            ext = s.laser3dext()
            info = ext.getInfo()
            ext.sweep(-1.0, 1.0, 1.0, True, 1)
            wait_sweeps(self, ext, 1, 30)
            sw = ext.getLastSweep()
            L, B = sw.lines, sw.beams
            n = np.frombuffer(bytes(sw.echoCounts), dtype=np.uint8).reshape(L, B)
            er = np.asarray(sw.echoRangesM).reshape(L, B, 3)
            r = np.asarray(sw.rangesM).reshape(L, B)
            self.assertEqual(len(sw.echoIntensities), L * B * 3)
            # Every return is one of its beam's echoes (the strongest), to the bit; echoes nearest first.
            hit = r > 0
            self.assertTrue(np.all(n[hit] >= 1))
            self.assertTrue(np.all(np.any(er[hit] == r[hit][:, None], axis=1)))
            two = n >= 2
            self.assertTrue(np.all(er[two][:, 1] > er[two][:, 0]))
            self.assertTrue(np.all(er[n < 2][:, 1] == 0))
            # The other echoes are real surfaces too (range noise 1 cm): the far side of depth edges.
            self.assertGreater(int(two.sum()), 10, "depth edges in the lab room give second echoes")
            other = np.where(er[:, :, 0] == r, er[:, :, 1], er[:, :, 0]) * two
            ph = h.sweep_points_head(types.SimpleNamespace(
                rangesM=other.reshape(-1), jointRad=sw.jointRad, lines=L, beams=B,
                angleMinRad=sw.angleMinRad, angleStepRad=sw.angleStepRad), info)
            T = h.xyzrpy(*[float(v) for v in h.rig_value("nodding", "Rig.RobotFromHead").split()])
            pw = (T[:3, :3] @ ph.T).T + T[:3, 3]
            d = np.asarray(s.simcontrol().distanceToSurfaces(pw.astype(np.float32).reshape(-1).tolist()))
            print("\nmulti-echo sweep: %d beams with a second echo, its other echo %.4f m median from the "
                  "surfaces" % (int(two.sum()), float(np.median(d))))
            self.assertLess(float(np.median(d)), 0.02)
            ext.stop()

    def test_off_by_default(self):
        with h.Stack() as s:
            s.start_rcnode()
            s.start_simulator()
            s.start_laser3d()
            ext = s.laser3dext()
            ext.sweep(-0.2, 0.2, 1.0, True, 1)
            wait_sweeps(self, ext, 1, 30)
            sw = ext.getLastSweep()
            self.assertEqual(len(sw.echoCounts), 0)
            self.assertEqual(len(sw.echoRangesM), 0)


class Laser3DLifecycle(unittest.TestCase):
    """Start-up without its servers, missing config keys, clean shutdown."""

    def test_starts_without_rcnode_and_simulator_then_attaches(self):
        with h.Stack() as s:
            s.start_laser3d(wait_ready=False)
            ext = s.laser3dext()
            s.wait_for(lambda: "start the simulator" in s.procs["laser3d"].text(), 10, "the first connection attempt")
            st = ext.getStatus()
            self.assertFalse(st.hardwareOk)
            with self.assertRaises(rc.HardwareFailed) as cm:
                ext.sweep(-0.5, 0.5, 0.5, True, 1)
            self.assertIn("simulator", cm.exception.reason)
            time.sleep(0.6)
            log = s.procs["laser3d"].text()
            self.assertIn("TopicManager.Proxy", log)
            self.assertIn("start rcnode", log)
            self.assertIn("start the simulator", log)
            # Now bring up what it needs: it attaches by itself.
            s.start_rcnode()
            s.start_simulator()
            s.wait_for(lambda: ext.getStatus().hardwareOk, 15, "laser3d to reach the simulator")
            s.wait_for(lambda: "topic LaserLines: IceStorm reachable again" in s.procs["laser3d"].text(), 15,
                       "laser3d to reach IceStorm")
            ext.sweep(-0.5, 0.5, 1.0, True, 1)
            wait_sweeps(self, ext, 1, 20)
            self.assertEqual(s.stop("laser3d"), 0, "SIGTERM gives a clean exit")

    def test_missing_key_is_one_clear_line(self):
        with h.Stack() as s:
            conf = os.path.join(s.dir, "broken.conf")
            with open(os.path.join(h.ROOT, "etc", "laser3d.conf")) as f:
                text = "".join(l for l in f if not l.startswith("Laser3DExt.Endpoints"))
            text = text.replace("Include=rigs/nodding.conf", "Include=%s/etc/rigs/nodding.conf" % h.ROOT)
            with open(conf, "w") as f:
                f.write(text)
            argv = [h.binary("laser3d"), conf, "--Laser3D.Endpoints=" + s.ep(s.l3d_port),
                    "--CommonBehavior.Endpoints=" + s.ep(s.l3d_cb)]
            out = subprocess.run(argv, capture_output=True, text=True, timeout=20)
            self.assertEqual(out.returncode, 2)
            errors = [l for l in out.stderr.splitlines() if " error: " in l]
            self.assertEqual(len(errors), 1, out.stderr)
            self.assertIn("Laser3DExt.Endpoints", errors[0])

    def test_start_sweep_key_scans_without_a_command(self):
        # Laser3D.StartSweep: a (supervised) laser3d goes back to scanning by itself.
        with h.Stack() as s:
            s.start_rcnode()
            s.start_simulator()
            s.start_laser3d(["--Laser3D.StartSweep=-0.5 0.5 1.0"])
            ext = s.laser3dext()
            s.wait_for(lambda: ext.getStatus().sweepsDone >= 2, 20, "two sweeps nobody asked for over Ice")
            st = ext.getStatus()
            self.assertTrue(st.sweeping and st.continuous)
            self.assertAlmostEqual(st.minAngRad, -0.5, places=5)
            self.assertAlmostEqual(st.maxAngRad, 0.5, places=5)
            q = np.asarray(ext.getLastSweep().jointRad)
            self.assertLess(q.min(), -0.48)
            self.assertGreater(q.max(), 0.48)
            s.stop("laser3d")
            out = subprocess.run(s.laser3d_argv(["--Laser3D.StartSweep=-0.5 fast"]), capture_output=True,
                                 text=True, timeout=20)
            self.assertEqual(out.returncode, 2)
            self.assertIn("Laser3D.StartSweep", out.stderr)
            self.assertIn("MIN MAX SPEED", out.stderr)

    def test_no_config_file(self):
        out = subprocess.run([h.binary("laser3d")], capture_output=True, text=True, timeout=20)
        self.assertEqual(out.returncode, 2)
        self.assertIn("--Ice.Config=etc/laser3d.conf", out.stderr)
        out = subprocess.run([h.binary("laser3d"), "/nonexistent.conf"], capture_output=True, text=True, timeout=20)
        self.assertEqual(out.returncode, 2)
        self.assertIn("/nonexistent.conf", out.stderr)

    def test_kill_yourself(self):
        with h.Stack() as s:
            s.start_simulator()
            s.commonbehavior("simulator").killYourSelf()
            s.procs["simulator"].p.wait(10)
            self.assertEqual(s.procs["simulator"].p.returncode, 0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
