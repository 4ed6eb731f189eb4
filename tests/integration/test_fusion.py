"""The fusion component over Ice, in the whole simulated stack: simulator (rotating rig, Kenaf base
standing), laser3d, camera, thermalcamera, differentialrobot and fusion on free ports. One sweep is
fused; its points are checked against the simulator's truth (positions on the scene's surfaces, the
wall's known temperature field, the wall's colour), the topic delivers it, save() writes PLY and PCD
inside the output folder only, bad calls get typed exceptions, and the child lying on the floor is a
victim that getVictimsPlaced moves by the poses it is given."""
import math
import os
import struct
import sys
import tempfile
import threading
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402
import numpy as np  # noqa: E402

h.load_slice()
import rc  # noqa: E402

# A room whose front wall (x = 2.4 .. 2.6, facing the robot at the origin) is red and has a
# vertical temperature gradient: 20 degC at z = 0 to 60 degC at z = 2 m, emissivity 0.99, so
# its apparent temperature is close to the field itself (indoors, ambient 20 degC reflected).
SCENE = """scene fusion-test
version 1
environment ambient 20
material floor    rgb 0.45 0.45 0.45 temperature 20 emissivity 0.95 reflectivity 0.40
material hotwall  rgb 0.80 0.08 0.08 temperature 20 emissivity 0.99 reflectivity 0.60 temperature_field gradient temperature2 60 gradient_origin 0 0 0 gradient_axis 0 0 1 gradient_length 2
material wall     rgb 0.70 0.70 0.70 temperature 20 emissivity 0.92 reflectivity 0.60
material skin     rgb 0.75 0.55 0.45 temperature 33 emissivity 0.98 reflectivity 0.05
plane name floor point 0 0 0 normal 0 0 1 material floor
box name front centre 2.5 0 1.5 size 0.2 8 3 material hotwall
box name back  centre -3.5 0 1.5 size 0.2 8 3 material wall
box name left  centre -0.5 3.5 1.5 size 8 0.2 3 material wall
box name right centre -0.5 -3.5 1.5 size 8 0.2 3 material wall
box name child centre 1.9 0 0.2 size 0.3 1.1 0.4 material skin
"""
WALL_X = 2.4  # the front wall's face
# A child lying on its side across the thermal camera's view in front of the wall (1.1 x 0.3 x
# 0.4 m, 33 degC; the camera sees its near side, the top at a glancing angle): the victim of
# test_victims_placed_by_sweep_poses.
CHILD_CENTRE = (1.9, 0.0, 0.2)


def apparent(t_c, eps=0.99, ambient=20.0, lam_um=10.0):
    """The simulator's radiometry (thermal.hpp): Planck at one wavelength, reflected ambient."""
    c2 = 14387.77 / lam_um

    def B(t):
        return 1.0 / (math.exp(c2 / (t + 273.15)) - 1.0)

    L = eps * B(t_c) + (1 - eps) * B(ambient)
    return c2 / math.log(1.0 + 1.0 / L) - 273.15


class SweepSink(rc.FusedSweepTopic):
    def __init__(self):
        self.ids = []
        self.lock = threading.Lock()

    def pushSweep(self, s, current=None):
        with self.lock:
            self.ids.append((s.sweepId, s.points))


class FusionStack(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rc-fusion-")
        scene = os.path.join(cls.tmp, "fusion-test.scene")
        with open(scene, "w") as f:
            f.write(SCENE)
        cls.outdir = os.path.join(cls.tmp, "out")
        cls.s = s = h.Stack(workdir=os.path.join(cls.tmp, "logs"), rig="rotating",
                            sim_args=["--Simulator.Robot=kenaf", "--Simulator.Scene=" + scene,
                                      "--Simulator.OdometryNoise=false"])
        try:
            s.start_rcnode()
            s.start_simulator()
            s.start_laser3d()
            s.start_component("camera", ["CameraSimple", "CameraExt"], ready_identity=("CameraExt", "cameraext"))
            s.start_component("thermalcamera", ["ThermalCamera"], ready_identity=("ThermalCamera", "thermalcamera"))
            s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                              ready_identity=("DifferentialRobot", "differentialrobot"))
            eps = s.start_component("fusion", ["Fusion", "Subscriptions"], ready_identity=("Fusion", "fusion"),
                                    extra=["--Laser3DExtProxy=laser3dext:" + s.ep(s.l3dx_port),
                                           "--Fusion.OutputDir=" + cls.outdir,
                                           "--Fusion.SaveDir=" + os.path.join(cls.outdir, "sweeps"),
                                           # one sweep is fused: its victims reported at once (shipped: 3 sweeps)
                                           "--Fusion.Victims.MinSightings=1"])
            cls.fusion = rc.FusionPrx.uncheckedCast(s.proxy("fusion:" + eps["Fusion"]))
            # A listener on FusedSweeps.
            cls.sink = SweepSink()
            cls.adapter = s.ic.createObjectAdapterWithEndpoints("sink", "tcp -h 127.0.0.1")
            prx = cls.adapter.addWithUUID(cls.sink)
            cls.adapter.activate()
            import IceStorm
            tm = IceStorm.TopicManagerPrx.checkedCast(s.proxy(s.topic_manager))
            try:
                topic = tm.retrieve("FusedSweeps")
            except IceStorm.NoSuchTopic:
                topic = tm.create("FusedSweeps")
            topic.subscribeAndGetPublisher({}, prx)
            # Frames and odometry flowing, then one sweep at 60 rpm (1 s).
            s.wait_for(lambda: cls.fusion.getStatus().thermalFramesReceived > 3, 30, "thermal frames at fusion")
            s.wait_for(lambda: cls.fusion.getStatus().rgbFramesReceived > 3, 30, "RGB frames at fusion")
            s.wait_for(lambda: cls.fusion.getStatus().odometryReceived > 10, 30, "odometry at fusion")
            ext = s.laser3dext()
            ext.sweep(0.0, 2 * math.pi, 2 * math.pi, True, 1)
            s.wait_for(lambda: cls.fusion.getStatus().sweepsFused >= 1, 60, "a fused sweep")
            cls.sweep = cls.fusion.getLastSweep()
        except Exception:
            s.close()
            raise

    @classmethod
    def tearDownClass(cls):
        cls.s.close()

    def arrays(self):
        sw = self.sweep
        xyz = np.asarray(sw.xyzWorld, dtype=np.float64).reshape(-1, 3)
        rgb = np.frombuffer(bytes(sw.rgb), dtype=np.uint8).reshape(-1, 3)
        t = np.asarray(sw.temperatureC, dtype=np.float64)
        flags = np.frombuffer(bytes(sw.flags), dtype=np.uint8)
        return xyz, rgb, t, flags

    def test_points_lie_on_the_scene(self):
        sw = self.sweep
        self.assertGreater(sw.points, 10000)
        xyz, _, _, flags = self.arrays()
        ok = (flags & rc.FlagMixedEdge) == 0
        d = np.asarray(self.s.simcontrol().distanceToSurfaces(xyz[ok][::20].astype(np.float32).reshape(-1).tolist()))
        print("\nfused sweep %d: %d points, median distance to the scene %.4f m" % (sw.sweepId, sw.points, float(np.median(d))))
        self.assertLess(float(np.median(d)), 0.01)
        self.assertGreater(float(np.mean(d < 0.03)), 0.97)

    def test_temperatures_match_the_walls_field(self):
        xyz, _, t, flags = self.arrays()
        on_wall = (np.abs(xyz[:, 0] - WALL_X) < 0.03) & (xyz[:, 2] > 0.2) & (xyz[:, 2] < 1.9)
        valid = on_wall & ((flags & rc.FlagTemperature) != 0)
        self.assertGreater(int(valid.sum()), 300, "points on the front wall with a temperature")
        truth = np.array([apparent(20.0 + 20.0 * z) for z in xyz[valid, 2]])
        err = t[valid] - truth
        # The camera's own offset (N(0, 0.5) degC per camera) and NETD 0.1 degC, 0.1 degC raw steps.
        print("front wall: %d points, temperature error median %.2f, 95%% |err| %.2f degC"
              % (valid.sum(), float(np.median(err)), float(np.percentile(np.abs(err), 95))))
        self.assertLess(abs(float(np.median(err))), 1.5)
        self.assertLess(float(np.percentile(np.abs(err - np.median(err)), 95)), 1.0)
        # The gradient itself: 20 degC per metre of height (apparent slightly less).
        slope = np.polyfit(xyz[valid, 2], t[valid], 1)[0]
        self.assertAlmostEqual(slope, 19.6, delta=1.5)
        # Everything without the flag is NaN.
        self.assertTrue(np.all(np.isnan(t[(flags & rc.FlagTemperature) == 0])))

    def test_colours_are_the_walls(self):
        xyz, rgb, _, flags = self.arrays()
        col = (flags & rc.FlagRgb) != 0
        self.assertGreater(int(col.sum()), 1000)
        wall = col & (np.abs(xyz[:, 0] - WALL_X) < 0.03) & (xyz[:, 2] > 0.1)
        floor = col & (np.abs(xyz[:, 2]) < 0.02) & (xyz[:, 0] < 2.0)
        self.assertGreater(int(wall.sum()), 300)
        r, g, b = [rgb[wall, k].astype(float) for k in range(3)]
        self.assertGreater(float(np.median(r)), 2.5 * float(np.median(g)))
        self.assertGreater(float(np.median(r)), 2.5 * float(np.median(b)))
        if floor.sum() > 50:  # grey floor: balanced channels
            f = rgb[floor].astype(float)
            self.assertLess(float(np.abs(np.median(f[:, 0]) - np.median(f[:, 2]))), 25)

    def test_status_topic_and_per_sweep_file(self):
        st = self.fusion.getStatus()
        self.assertGreater(st.linesReceived, 30)
        self.assertEqual(st.lastSweepId, self.sweep.sweepId)
        self.s.wait_for(lambda: len(self.sink.ids) >= 1, 10, "FusedSweeps on the topic")
        self.assertEqual(self.sink.ids[0][0], self.sweep.sweepId)
        self.assertEqual(self.sink.ids[0][1], self.sweep.points)
        ply = os.path.join(self.outdir, "sweeps", "sweep_%06d.ply" % self.sweep.sweepId)
        self.s.wait_for(lambda: os.path.exists(ply), 10, "the per-sweep PLY")
        with open(ply, "rb") as f:
            head = f.read(2000).decode("latin-1")
        self.assertIn("rc-fused-sweep 1", head)
        self.assertIn("property float temperature", head)
        self.assertIn("element vertex %d" % self.sweep.points, head)

    def test_save_ply_and_pcd_inside_the_output_folder(self):
        sid = self.sweep.sweepId
        self.fusion.save(sid, "a/one.ply")
        self.fusion.save(-1, "map.pcd")
        self.assertTrue(os.path.getsize(os.path.join(self.outdir, "a", "one.ply")) > self.sweep.points * 40)
        with open(os.path.join(self.outdir, "map.pcd"), "rb") as f:
            data = f.read()
        head, _, body = data.partition(b"DATA binary\n")
        self.assertIn(b"FIELDS x y z rgb temperature intensity flags", head)
        self.assertEqual(len(body), 28 * self.sweep.points)
        x0 = struct.unpack("<f", body[:4])[0]
        self.assertAlmostEqual(x0, self.sweep.xyzWorld[0], places=5)

    def test_bad_calls_get_typed_exceptions(self):
        for name in ["../escape.ply", "/tmp/abs.ply", "a/../../x.ply", "noext", "x.txt", ""]:
            with self.assertRaises(rc.InvalidArgument, msg=name) as cm:
                self.fusion.save(self.sweep.sweepId, name)
            self.assertEqual(cm.exception.argument, "fileName")
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "escape.ply")))
        with self.assertRaises(rc.NotAvailable):
            self.fusion.getSweep(987654)
        with self.assertRaises(rc.NotAvailable):
            self.fusion.save(987654, "x.ply")
        for bad in [float("inf"), -1000.0, 1e6]:
            with self.assertRaises(rc.InvalidArgument):
                self.fusion.setHotThreshold(bad)
        # A valid threshold is taken and reported; NaN goes back to automatic.
        self.fusion.setHotThreshold(35.0)
        self.assertAlmostEqual(self.fusion.getStatus().hotThresholdC, 35.0)
        last = self.fusion.getLastSweep()
        flags = np.frombuffer(bytes(last.flags), dtype=np.uint8)
        t = np.asarray(last.temperatureC)
        hot = (flags & rc.FlagHot) != 0
        self.assertTrue(np.all(t[hot] >= 35.0))
        self.assertTrue(np.all(~(t[~hot] >= 35.0)))
        self.assertGreater(int(hot.sum()), 10)  # the wall above z = 0.75 m
        self.fusion.setHotThreshold(float("nan"))
        self.assertTrue(math.isnan(self.fusion.getStatus().hotThresholdC))
        self.assertIsInstance(self.fusion.getVictims(), list)

    def test_victims_placed_by_sweep_poses(self):
        """getVictimsPlaced: the tracker again over the kept evidence, each sweep moved by its pose's
        correction. Poses without a correction give getVictims' victims; a known rigid correction
        moves them by it; a pose for another stamp is the nearest; bad poses get typed exceptions.
        At a fixed threshold of 30 degC (the automatic one follows the hot wall up to its clamp,
        34 degC, about the child's own temperature)."""
        self.fusion.setHotThreshold(30.0)
        try:
            self.check_victims_placed()
        finally:
            self.fusion.setHotThreshold(float("nan"))

    def check_victims_placed(self):
        live = self.fusion.getVictims()
        self.assertEqual(len(live), 1, "the child on the floor is one victim")
        v = live[0]
        self.assertLess(math.hypot(v.x - CHILD_CENTRE[0], v.y - CHILD_CENTRE[1]), 0.15)
        st = self.fusion.getStatus()
        self.assertEqual(st.sweepsFused, 1)
        sw = self.sweep
        odo = pose_matrix(sw.worldFromRobotStart)

        def placed(correction, stamp=None):
            return self.fusion.getVictimsPlaced([rc.SweepPose(sw.sweepId, sw.startUs if stamp is None else stamp, True,
                                                              to_pose(odo), to_pose(correction @ odo))])
        same = placed(np.eye(4))
        self.assertEqual(len(same), 1)
        self.assertEqual(same[0].id, v.id)
        self.assertEqual(list(same[0].seenStampsUs), list(v.seenStampsUs))
        for a, b in ((same[0].x, v.x), (same[0].y, v.y), (same[0].z, v.z), (same[0].lengthM, v.lengthM)):
            self.assertAlmostEqual(a, b, places=9)
        # A pose of another stamp (the mapper had none for this sweep): the nearest, the same.
        self.assertAlmostEqual(placed(np.eye(4), stamp=sw.startUs + 10_000_000)[0].x, v.x, places=9)
        # A correction of 0.1 rad of yaw and (0.7, -0.4, 0.05) m: the victim moves with it (the
        # detector's voxels do not: within 3 cm).
        c, s_ = math.cos(0.1), math.sin(0.1)
        C = np.array([[c, -s_, 0, 0.7], [s_, c, 0, -0.4], [0, 0, 1, 0.05], [0, 0, 0, 1.0]])
        moved = placed(C)
        self.assertEqual(len(moved), 1)
        want = C @ np.array([v.x, v.y, v.z, 1.0])
        got = np.array([moved[0].x, moved[0].y, moved[0].z])
        print("\nvictim %d at (%.3f, %.3f, %.3f); placed by a known correction %.4f m from the moved one"
              % (v.id, v.x, v.y, v.z, float(np.linalg.norm(got - want[:3]))))
        self.assertLess(float(np.linalg.norm(got - want[:3])), 0.03)
        self.assertAlmostEqual(moved[0].lengthM, v.lengthM, delta=0.05)
        with self.assertRaises(rc.NotAvailable):
            self.fusion.getVictimsPlaced([])
        bad = odo.copy()
        bad[:3, :3] *= 1.1
        with self.assertRaises(rc.InvalidArgument) as cm:
            self.fusion.getVictimsPlaced([rc.SweepPose(sw.sweepId, sw.startUs, True, to_pose(odo), to_pose(bad))])
        self.assertEqual(cm.exception.argument, "poses")


def pose_matrix(p):
    return np.array([[p.m00, p.m01, p.m02, p.tx], [p.m10, p.m11, p.m12, p.ty], [p.m20, p.m21, p.m22, p.tz], [0, 0, 0, 1.0]])


def to_pose(T):
    return rc.Pose(*[float(x) for x in T[:3].ravel()])


if __name__ == "__main__":
    unittest.main()
