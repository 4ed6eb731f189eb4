"""The rest of the robot over Ice: camera, thermalcamera (pan table, panorama) and
differentialrobot (RoboComp's units and semantics, the 6-DoF odometry stream), all on the
simulator's moving base, called from Python as clients would."""
import math
import os
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402
import IceStorm  # noqa: E402
import numpy as np  # noqa: E402

h.load_slice()
import rc  # noqa: E402
import RoboCompCameraSimple  # noqa: E402
import RoboCompDifferentialRobot  # noqa: E402
import RoboCompGenericBase  # noqa: E402


class OdomSink(rc.OdometryTopic):
    def __init__(self):
        self.msgs = []
        self.lock = threading.Lock()

    def pushOdometry(self, o, current=None):
        with self.lock:
            self.msgs.append((o.source, o.stampUs, o.x, o.y, o.z, len(o.covariance)))


def mat(p):
    return np.array([[p.m00, p.m01, p.m02, p.tx], [p.m10, p.m11, p.m12, p.ty], [p.m20, p.m21, p.m22, p.tz]])


class Sensors(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.s = s = h.Stack(sim_args=["--Simulator.Robot=robex", "--Simulator.Scene=scenes/lab-room.scene"])
        try:
            s.start_rcnode()
            s.start_simulator()
            cam = s.start_component("camera", ["CameraSimple", "CameraExt"], ready_identity=("CameraExt", "cameraext"))
            th = s.start_component("thermalcamera", ["ThermalCamera"], ready_identity=("ThermalCamera", "thermalcamera"))
            base = s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                                     ready_identity=("DifferentialRobot", "differentialrobot"))
            cls.simple = RoboCompCameraSimple.CameraSimplePrx.uncheckedCast(s.proxy("camerasimple:" + cam["CameraSimple"]))
            cls.camext = rc.CameraExtPrx.uncheckedCast(s.proxy("cameraext:" + cam["CameraExt"]))
            cls.thermal = rc.ThermalCameraPrx.uncheckedCast(s.proxy("thermalcamera:" + th["ThermalCamera"]))
            cls.base = RoboCompDifferentialRobot.DifferentialRobotPrx.uncheckedCast(
                s.proxy("differentialrobot:" + base["DifferentialRobot"]))
            cls.generic = RoboCompGenericBase.GenericBasePrx.uncheckedCast(s.proxy("genericbase:" + base["GenericBase"]))
            s.wait_for(lambda: cls.camext.getLastFrame() is not None, 20, "a camera frame")
            s.wait_for(lambda: cls.thermal.getLastFrame() is not None, 20, "a thermal frame")
            s.wait_for(lambda: cls.base.getBaseState() is not None, 20, "the base")
        except Exception:
            s.close()
            raise

    @classmethod
    def tearDownClass(cls):
        cls.s.close()

    def test_camera_images(self):
        img = self.simple.getImage()
        self.assertEqual((img.width, img.height, img.depth, img.compressed), (640, 480, 3, False))
        self.assertEqual(len(img.image), 640 * 480 * 3)
        rgb = np.frombuffer(img.image, dtype=np.uint8).reshape(480, 640, 3)
        self.assertGreater(rgb.std(), 5, "a rendered room, not a flat image")
        k = self.camext.getIntrinsics()
        self.assertEqual((k.width, k.height), (640, 480))
        # 60 deg horizontal field of view (etc/rigs/nodding.conf): fx = 320 / tan(30 deg).
        self.assertAlmostEqual(k.fx, 320 / math.tan(math.radians(30)), delta=1.0)
        a = self.camext.getLastFrame()
        self.s.wait_for(lambda: self.camext.getLastFrame().frameId > a.frameId, 1.0, "the next camera frame")
        b = self.camext.getLastFrame()
        self.assertGreater(b.frameId, a.frameId)
        # 10 fps in simulated time: stamps are whole 100 ms apart.
        self.assertEqual((b.stampUs - a.stampUs) % 100000, 0)

    def test_camera_pose_truth(self):
        sc = self.s.simcontrol()
        t = sc.getStatus().nowUs - 50000
        Tc = mat(sc.getCameraPose("rgb", t))
        Tr = mat(sc.getRobotPose(t))
        # etc/rigs/nodding.conf: the webcam's body at (0.10, 0, 0.75) on the robot, looking forward:
        # the optical z axis is the robot's x axis, the optical x axis its -y (right).
        self.assertTrue(np.allclose(Tc[:, 3], Tr[:, :3] @ [0.10, 0, 0.75] + Tr[:, 3], atol=1e-6))
        self.assertTrue(np.allclose(Tc[:, 2], Tr[:, 0], atol=1e-6))
        self.assertTrue(np.allclose(Tc[:, 0], -Tr[:, 1], atol=1e-6))
        with self.assertRaises(rc.InvalidArgument):
            sc.getCameraPose("infrared", t)

    def test_thermal_frames_pan_and_panorama(self):
        f = self.thermal.getLastFrame()
        self.assertEqual((f.intrinsics.width, f.intrinsics.height), (320, 240))
        t = np.asarray(f.temperatureC)
        self.assertEqual(len(t), 320 * 240)
        self.assertTrue(np.all(np.isfinite(t)))
        self.assertGreater(np.median(t), 10)
        self.assertLess(np.median(t), 30)
        self.thermal.setPan(0.5, 1.0)
        self.s.wait_for(lambda: not self.thermal.getPanStatus().moving, 5, "the pan table to arrive")
        # The next frames are taken at the new angle.
        self.s.wait_for(lambda: abs(self.thermal.getLastFrame().panRad - 0.5) <= 0.01, 2, "a frame at pan 0.5 rad")
        for args, arg in [((float("nan"), 1.0), "angleRad"), ((3.0, 1.0), "angleRad"), ((0.2, 0.0), "speedRadS"),
                          ((0.2, 100.0), "speedRadS")]:
            with self.assertRaises(rc.InvalidArgument) as cm:
                self.thermal.setPan(*args)
            self.assertEqual(cm.exception.argument, arg)
        p = self.thermal.takePanorama(-math.pi / 2, math.pi / 2, 9)
        self.assertEqual(len(p.frames), 9)
        pans = [fr.panRad for fr in p.frames]
        self.assertTrue(np.allclose(pans, np.linspace(-math.pi / 2, math.pi / 2, 9), atol=0.01), pans)
        width_deg = math.degrees(p.width * p.radPerColumn)
        height_deg = math.degrees(p.height * p.radPerRow)
        # Portrait mount: 180 deg of pan plus the frame's horizontal field (~38 deg); 50 deg high.
        self.assertAlmostEqual(width_deg, 218.2, delta=1.0)
        self.assertAlmostEqual(height_deg, 50.0, delta=1.0)
        self.assertGreater(np.mean(np.isfinite(np.asarray(p.temperatureC))), 0.95)
        with self.assertRaises(rc.InvalidArgument):
            self.thermal.takePanorama(-3.0, 0.0, 5)

    def test_base_robocomp_units_and_odometry_stream(self):
        adapter = self.s.ic.createObjectAdapterWithEndpoints("", "tcp -h 127.0.0.1")
        sink = OdomSink()
        sub = adapter.addWithUUID(sink)
        adapter.activate()
        tm = IceStorm.TopicManagerPrx.checkedCast(self.s.proxy(self.s.topic_manager))
        topic = tm.retrieve("Odometry")
        topic.subscribeAndGetPublisher({"reliability": "ordered"}, sub)
        try:
            self.base.resetOdometer()
            sc = rc.simhw.SimControlPrx.uncheckedCast(self.s.simcontrol())
            st0 = sc.getStatus()
            T0 = mat(sc.getRobotPose(st0.nowUs - 20000))
            self.base.setSpeedBase(300.0, 0.0)  # mm/s, rad/s
            # 2 s of simulated time driving, then 1 s to stop (however fast the simulator runs).
            self.s.wait_for(lambda: sc.getStatus().nowUs >= st0.nowUs + 2000000, 10, "2 s of simulated driving")
            self.base.stopBase()
            st_stop = sc.getStatus()
            self.s.wait_for(lambda: sc.getStatus().nowUs >= st_stop.nowUs + 1000000, 10, "1 s of simulated stopping")
            st = self.base.getBaseState()
            x, z, alpha = self.generic.getBasePose()
            self.assertEqual((x, z), (round(st.x), round(st.z)))
            T1 = mat(sc.getRobotPose(sc.getStatus().nowUs - 20000))
            travelled = np.linalg.norm(T1[:, 3] - T0[:, 3])
            self.assertGreater(travelled, 0.4)
            # Forward is RoboComp's +z, in mm; odometry drifts by a few percent at most here.
            self.assertAlmostEqual(st.z / 1000.0, travelled, delta=0.05 * travelled + 0.01)
            self.assertLess(abs(st.x), 30)
            with self.assertRaises(RoboCompGenericBase.HardwareFailedException) as cm:
                self.base.setSpeedBase(float("nan"), 0.0)
            self.assertIn("adv", cm.exception.what)
            with self.assertRaises(RoboCompGenericBase.HardwareFailedException) as cm:
                self.base.setSpeedBase(0.0, 50.0)
            self.assertIn("maximum", cm.exception.what)
            # correctOdometer: the corrected pose is set, the raw odometry is kept.
            self.base.correctOdometer(1000, 2000, 0.5)
            c = self.base.getBaseState()
            self.assertAlmostEqual(c.correctedX, 1000, delta=1)
            self.assertAlmostEqual(c.correctedZ, 2000, delta=1)
            self.assertAlmostEqual(c.correctedAlpha, 0.5, delta=1e-3)
            self.assertAlmostEqual(c.z, st.z, delta=2)
            self.base.setOdometerPose(-500, 700, -0.25)
            c = self.base.getBaseState()
            self.assertAlmostEqual(c.x, -500, delta=1)
            self.assertAlmostEqual(c.z, 700, delta=1)
            self.assertAlmostEqual(c.alpha, -0.25, delta=1e-3)
            with sink.lock:
                msgs = list(sink.msgs)
            for source in ("wheel", "gyro3d"):
                stamps = np.array([m[1] for m in msgs if m[0] == source])
                self.assertGreater(len(stamps), 50, source)
                # 50 Hz in simulated time.
                self.assertTrue(np.all(np.diff(stamps) == 20000), "%s: %s" % (source, np.unique(np.diff(stamps))))
            self.assertTrue(all(m[5] == 36 for m in msgs))
        finally:
            topic.unsubscribe(sub)
            adapter.destroy()


if __name__ == "__main__":
    unittest.main(verbosity=2)


class RoboCompBaseBridge(unittest.TestCase):
    """differentialrobot's `robocomp` driver: a base driven by an existing RoboComp
    DifferentialRobot component (here our own, on the simulator), re-served with the 6-DoF stream."""

    def test_bridge_forwards_commands_and_state(self):
        with h.Stack(sim_args=["--Simulator.Robot=robex", "--Simulator.Camera.Enabled=false",
                               "--Simulator.Thermal.Enabled=false"]) as s:
            s.start_rcnode()
            s.start_simulator()
            first = s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                                      ready_identity=("DifferentialRobot", "differentialrobot"))
            ports = h.free_ports(3)
            eps = [s.ep(p) for p in ports]
            argv = [h.binary("differentialrobot"), os.path.join(h.ROOT, "etc", "differentialrobot.conf"),
                    "--DifferentialRobot.Endpoints=" + eps[0], "--GenericBase.Endpoints=" + eps[1],
                    "--CommonBehavior.Endpoints=" + eps[2], "--TopicManager.Proxy=" + s.topic_manager,
                    "--Base.Driver=robocomp", "--Base.Topic=OdometryBridge",
                    "--RoboCompBaseProxy=differentialrobot:" + first["DifferentialRobot"]]
            s.procs["bridge"] = h.Proc("bridge", argv, os.path.join(s.dir, "bridge.log"))
            s.wait_ping("differentialrobot:" + eps[0], "bridge")
            remote = RoboCompDifferentialRobot.DifferentialRobotPrx.uncheckedCast(
                s.proxy("differentialrobot:" + first["DifferentialRobot"]))
            bridge = RoboCompDifferentialRobot.DifferentialRobotPrx.uncheckedCast(s.proxy("differentialrobot:" + eps[0]))
            s.wait_for(lambda: bridge.getBaseState() is not None, 15, "the bridge to reach the base")
            bridge.resetOdometer()
            sc = s.simcontrol()
            t0 = sc.getStatus().nowUs
            bridge.setSpeedBase(250.0, 0.2)
            # 1.5 s of simulated driving and 0.8 s to stop (however fast the simulator runs).
            s.wait_for(lambda: sc.getStatus().nowUs >= t0 + 1500000, 10, "1.5 s of simulated driving")
            bridge.stopBase()
            t1 = sc.getStatus().nowUs
            s.wait_for(lambda: sc.getStatus().nowUs >= t1 + 800000, 10, "0.8 s of simulated stopping")
            a, b = remote.getBaseState(), bridge.getBaseState()
            self.assertGreater(a.z, 200, "the command reached the base")
            self.assertAlmostEqual(a.z, b.z, delta=1)
            self.assertAlmostEqual(a.x, b.x, delta=1)
            self.assertAlmostEqual(a.alpha, b.alpha, delta=1e-3)
            self.assertGreater(a.alpha, 0.1, "rot > 0 turns right: alpha grows")
            with self.assertRaises(RoboCompGenericBase.HardwareFailedException):
                bridge.setSpeedBase(float("nan"), 0)
            bridge.correctOdometer(100, 200, 0.1)
            self.assertAlmostEqual(remote.getBaseState().correctedZ, 200, delta=1)


class CalibratedSimCamera(unittest.TestCase):
    def test_intrinsics_file_gives_the_distorted_model(self):
        with h.Stack(sim_args=["--Simulator.Thermal.Enabled=false"]) as s:
            y = os.path.join(s.dir, "webcam.yml")
            with open(y, "w") as f:
                f.write("%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                        "   data: [ 535.916, 0., 342.283, 0., 535.916, 235.571, 0., 0., 1. ]\n"
                        "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                        "   data: [ -0.26637, -0.03859, 0.00178, -0.00028, 0.23839 ]\n")
            s.start_simulator(["--Simulator.Camera.Intrinsics=" + y])
            cam = rc.simhw.SimCameraPrx.uncheckedCast(s.proxy("simcamera:" + s.ep(s.sim_port)))
            k = cam.getIntrinsics()
            self.assertAlmostEqual(k.fx, 535.916)
            self.assertAlmostEqual(k.cx, 342.283)
            self.assertAlmostEqual(k.k1, -0.26637)
            self.assertAlmostEqual(k.k3, 0.23839)
            f = cam.getFrame(-1, 3000)
            self.assertEqual(len(f.bgr), 640 * 480 * 3)
            self.assertAlmostEqual(f.intrinsics.p1, 0.00178)
