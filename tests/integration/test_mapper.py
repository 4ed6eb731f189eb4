"""mapper over Ice on loopback: rcnode and the mapper as separate processes; fused sweeps made by
the simulator's models (rc-experiment-lab-room generate: the Robex stopping at the first poses of
lab-room-24 with noisy wheel odometry) are read from their PLY files and published on
"FusedSweeps" as the fusion component would; the mapper's poses are checked against the
simulator's truth, bad calls against their typed exceptions."""
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402
import numpy as np  # noqa: E402

h.load_slice()
import rc  # noqa: E402
import IceStorm  # noqa: E402

PLY_TYPES = {"float": "<f4", "float32": "<f4", "double": "<f8", "uchar": "u1", "uint8": "u1", "int": "<i4",
             "int32": "<i4", "uint": "<u4", "short": "<i2", "ushort": "<u2", "char": "i1"}


def read_fused_ply(path):
    """A binary little-endian fused-sweep PLY -> (header dict, structured vertex array)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert header[1].startswith("format binary_little_endian"), header[1]
    meta, fields, n = {}, [], 0
    for line in header:
        w = line.split()
        if w[0] == "comment" and len(w) >= 2:
            meta[w[1]] = w[2:]
        elif w[0] == "element" and w[1] == "vertex":
            n = int(w[2])
        elif w[0] == "property":
            fields.append((w[2], PLY_TYPES[w[1]]))
    v = np.frombuffer(data, dtype=np.dtype(fields), count=n, offset=end)
    return meta, v


def pose12(vals):
    m = [float(x) for x in vals]
    return rc.Pose(*m)


def pose_matrix(p):
    return np.array([[p.m00, p.m01, p.m02, p.tx], [p.m10, p.m11, p.m12, p.ty], [p.m20, p.m21, p.m22, p.tz], [0, 0, 0, 1]])


def to_fused_sweep(meta, v):
    s = rc.FusedSweep()
    s.sweepId = int(meta["sweep_id"][0])
    s.startUs = int(meta["start_us"][0])
    s.endUs = int(meta["end_us"][0])
    s.worldFromRobotStart = pose12(meta["T_world_robot_start"])
    s.worldFromRobotEnd = pose12(meta["T_world_robot_end"])
    s.points = len(v)
    s.xyzWorld = np.stack([v["x"], v["y"], v["z"]], axis=1).astype(np.float32).ravel().tolist()
    s.xyzSensor = np.stack([v["xs"], v["ys"], v["zs"]], axis=1).astype(np.float32).ravel().tolist()
    s.rgb = np.stack([v["red"], v["green"], v["blue"]], axis=1).astype(np.uint8).ravel().tobytes()
    s.temperatureC = v["temperature"].astype(np.float32).tolist()
    s.intensity = v["intensity"].astype(np.float32).tolist()
    s.glancingRad = v["glancing"].astype(np.float32).tolist()
    s.stampsUs = (s.startUs + (v["dt"].astype(np.float64) * 1e6).astype(np.int64)).tolist()
    s.flags = v["flags"].astype(np.uint8).tobytes()
    s.thermalFrameIds = v["thermal_frame"].astype(np.int32).tolist()
    s.hotThresholdC = float("nan")
    return s


class UpdateCounter(rc.MapUpdateTopic):
    def __init__(self):
        self.updates = []
        self.lock = threading.Lock()

    def mapUpdated(self, revision, keyframes, mapPoints, current=None):
        with self.lock:
            self.updates.append((revision, keyframes, mapPoints))


class MapperStack(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rc-mapper-it-")
        cls.sweep_dir = os.path.join(cls.tmp, "sweeps")
        cls.out_dir = os.path.join(cls.tmp, "out")
        # Three stops of lab-room-24 (0.19 m apart, turning <= 0.2 rad), coarse sweeps.
        subprocess.run([h.binary("rc-experiment-lab-room"), "generate", "--repo", h.ROOT, "--run", "24",
                        "--dir", cls.sweep_dir, "--quick", "--max-scans", "3"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
        cls.truth = {}
        with open(os.path.join(cls.sweep_dir, "truth.txt")) as f:
            for line in f:
                w = line.split()
                m = np.array([float(x) for x in w[1:13]]).reshape(3, 4)
                cls.truth[int(w[0])] = np.vstack([m, [0, 0, 0, 1]])
        cls.s = h.Stack()
        cls.s.start_rcnode()
        cls.eps = cls.s.start_component("mapper", ["Mapper", "Subscriptions"],
                                        extra=["--Mapper.OutputDir=" + cls.out_dir, "--Mapper.Mode=icp_odometry_loop"],
                                        ready_identity=("Mapper", "mapper"))
        cls.mapper = rc.MapperPrx.uncheckedCast(cls.s.proxy("mapper:" + cls.eps["Mapper"]))
        cls.tm = IceStorm.TopicManagerPrx.checkedCast(cls.s.proxy(cls.s.topic_manager))
        cls.adapter = cls.s.ic.createObjectAdapterWithEndpoints("", "tcp -h 127.0.0.1")
        cls.counter = UpdateCounter()
        sub = cls.adapter.addWithUUID(cls.counter)
        cls.adapter.activate()
        cls._topic("MapUpdates").subscribeAndGetPublisher({"reliability": "ordered"}, sub)
        topic = cls._topic("FusedSweeps")
        cls.s.wait_for(lambda: len(topic.getSubscribers()) > 0, 20, "the mapper subscribing to FusedSweeps")
        cls.pub = rc.FusedSweepTopicPrx.uncheckedCast(topic.getPublisher().ice_oneway())

    @classmethod
    def _topic(cls, name):
        try:
            return cls.tm.retrieve(name)
        except IceStorm.NoSuchTopic:
            try:
                return cls.tm.create(name)
            except IceStorm.TopicExists:
                return cls.tm.retrieve(name)

    @classmethod
    def tearDownClass(cls):
        cls.s.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def publish_all(self):
        files = sorted(f for f in os.listdir(self.sweep_dir) if f.endswith(".ply"))
        self.assertEqual(len(files), 3)
        sent = {}
        for f in files:
            meta, v = read_fused_ply(os.path.join(self.sweep_dir, f))
            s = to_fused_sweep(meta, v)
            sent[s.sweepId] = pose_matrix(s.worldFromRobotStart)
            self.pub.pushSweep(s)
        return sent

    def test_1_poses_match_the_truth(self):
        m = self.mapper
        self.assertEqual(m.getStatus().mode, "icp_odometry_loop")
        with self.assertRaises(rc.NotAvailable):
            m.getMap()
        with self.assertRaises(rc.NotAvailable):
            m.getLastReport()
        sent = self.publish_all()
        self.s.wait_for(lambda: m.getStatus().keyframes >= 3, 60, "three keyframes mapped", period=0.2)
        st = m.getStatus()
        self.assertEqual(st.sweepsReceived, 3)
        self.assertEqual(st.lastError, "")
        poses = m.getPoses()
        self.assertEqual([p.sweepId for p in poses], sorted(self.truth))
        odo_err, est_err = [], []
        for p in poses:
            T = pose_matrix(p.worldFromRobot)
            G = self.truth[p.sweepId]
            np.testing.assert_allclose(pose_matrix(p.worldFromRobotOdometry), sent[p.sweepId], atol=1e-9)
            est_err.append(np.linalg.norm(T[:3, 3] - G[:3, 3]))
            odo_err.append(np.linalg.norm(sent[p.sweepId][:3, 3] - G[:3, 3]))
            cos = np.clip((np.trace(T[:3, :3].T @ G[:3, :3]) - 1) / 2, -1, 1)
            self.assertLess(np.degrees(np.arccos(cos)), 0.5, "sweep %d rotation" % p.sweepId)
        # Registered poses within 2 cm of the truth (the first is the odometry's start = truth).
        self.assertLess(max(est_err), 0.02, est_err)
        # Every mapped sweep's pose (here all three are keyframes): the keyframes' poses, with the
        # sweep's start stamp and the keyframe flag.
        sweeps = m.getSweepPoses()
        self.assertEqual([p.sweepId for p in sweeps], [p.sweepId for p in poses])
        for q, p in zip(sweeps, poses):
            self.assertTrue(q.keyframe)
            self.assertEqual(q.stampUs, p.stampUs)
            np.testing.assert_allclose(pose_matrix(q.worldFromRobot), pose_matrix(p.worldFromRobot), atol=0)
            np.testing.assert_allclose(pose_matrix(q.worldFromRobotOdometry), sent[q.sweepId], atol=1e-9)
        rep = m.getLastReport()
        self.assertTrue(rep.converged)
        self.assertGreater(rep.fitness, 0.5)
        self.assertLess(rep.inlierRmseM, 0.05)
        self.assertEqual(len(rep.hessian), 36)
        self.assertEqual(rep.method, "p2plane")
        cloud = m.getMap()
        self.assertGreater(cloud.points, 1000)
        self.assertEqual(len(cloud.xyz), 3 * cloud.points)
        self.assertEqual(len(cloud.rgb), 3 * cloud.points)
        self.assertEqual(len(cloud.temperatureC), cloud.points)
        t = np.array(cloud.temperatureC)
        self.assertGreater(np.isfinite(t).sum(), 100)
        self.assertEqual(cloud.revision, m.getStatus().revision)
        self.s.wait_for(lambda: len(self.counter.updates) >= 3, 10, "three MapUpdates")
        with self.counter.lock:
            self.assertEqual(self.counter.updates[-1][1], 3)

    def test_2_save_inside_the_output_folder_only(self):
        m = self.mapper
        m.save("map.ply")
        m.save("sub/map.pcd")
        self.assertGreater(os.path.getsize(os.path.join(self.out_dir, "map.ply")), 1000)
        self.assertTrue(os.path.exists(os.path.join(self.out_dir, "sub", "map.pcd")))
        for bad in ["../escape.ply", "/tmp/abs.ply", "a/../../x.ply", "map.txt", ""]:
            with self.assertRaises(rc.InvalidArgument, msg=bad):
                m.save(bad)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "escape.ply")))

    def test_3_bad_sweep_is_reported_not_fatal(self):
        m = self.mapper
        s = rc.FusedSweep()
        s.sweepId = 99
        s.points = 10
        s.xyzWorld = [0.0] * 5  # not 3 * points
        s.worldFromRobotStart = rc.Pose(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0)
        s.worldFromRobotEnd = s.worldFromRobotStart
        self.pub.pushSweep(s)
        self.s.wait_for(lambda: "99" in m.getStatus().lastError, 10, "the bad sweep reported")
        self.assertIn("xyzWorld", m.getStatus().lastError)
        self.assertTrue(self.s.procs["mapper"].alive())
        self.assertEqual(len(m.getPoses()), 3)

    def test_4_reset_clears(self):
        m = self.mapper
        rev = m.getStatus().revision
        m.reset()
        st = m.getStatus()
        self.assertEqual(st.keyframes, 0)
        self.assertEqual(st.mapPoints, 0)
        self.assertGreater(st.revision, rev)
        self.assertEqual(len(m.getPoses()), 0)
        self.assertEqual(len(m.getSweepPoses()), 0)
        with self.assertRaises(rc.NotAvailable):
            m.getMap()
        with self.assertRaises(rc.NotAvailable):
            m.save("after_reset.ply")


if __name__ == "__main__":
    unittest.main()
