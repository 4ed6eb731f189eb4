"""The novelty component over Ice: references from flat xyz and from a PLY file in its data folder
(paths outside it refused), detection of a box added to a synthetic room (position and
superquadric against the truth), nothing on no change, reports on the "Novelties" topic, typed
errors for bad calls and for a missing mapper."""
import os
import shutil
import sys
import tempfile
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


def room(box, seed):
    """Floor and walls of a 6 x 5 x 2.5 m room every 2.5 cm (, 5 mm noise); optionally a
    0.5 x 0.4 x 0.3 m box at (1.5, 0.8), yaw 20 deg (floor under it removed)."""
    rng = np.random.default_rng(seed)
    s = 0.025
    pts = []
    x, y = np.meshgrid(np.arange(-3, 3, s), np.arange(-2.5, 2.5, s))
    fl = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    c, yaw, half = np.array([1.5, 0.8, 0.15]), np.radians(20), np.array([0.25, 0.2, 0.15])
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    if box:
        q = (fl - c) @ R
        fl = fl[~((np.abs(q[:, 0]) < half[0]) & (np.abs(q[:, 1]) < half[1]))]
    fl[:, 2] += rng.normal(0, 0.005, len(fl))
    pts.append(fl)
    for xv in (-3.0, 3.0):
        yy, zz = np.meshgrid(np.arange(-2.5, 2.5, s), np.arange(0, 2.5, s))
        w = np.stack([np.full(yy.size, xv), yy.ravel(), zz.ravel()], 1)
        w[:, 0] += rng.normal(0, 0.005, len(w))
        pts.append(w)
    for yv in (-2.5, 2.5):
        xx, zz = np.meshgrid(np.arange(-3, 3, s), np.arange(0, 2.5, s))
        w = np.stack([xx.ravel(), np.full(xx.size, yv), zz.ravel()], 1)
        w[:, 1] += rng.normal(0, 0.005, len(w))
        pts.append(w)
    if box:
        t = 0.0125
        faces = []
        u, v = np.meshgrid(np.arange(-half[0], half[0], t), np.arange(-half[1], half[1], t))
        faces.append(np.stack([u.ravel(), v.ravel(), np.full(u.size, half[2])], 1))
        for sgn in (-1, 1):
            u, w = np.meshgrid(np.arange(-half[0], half[0], t), np.arange(-half[2], half[2], t))
            faces.append(np.stack([u.ravel(), np.full(u.size, sgn * half[1]), w.ravel()], 1))
            v, w = np.meshgrid(np.arange(-half[1], half[1], t), np.arange(-half[2], half[2], t))
            faces.append(np.stack([np.full(v.size, sgn * half[0]), v.ravel(), w.ravel()], 1))
        b = np.concatenate(faces) @ R.T + c
        b += rng.normal(0, 0.003, b.shape)
        pts.append(b)
    return np.concatenate(pts).astype(np.float32)


def write_ply(path, p):
    with open(path, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\n"
                 "property float x\nproperty float y\nproperty float z\nend_header\n" % len(p)).encode())
        f.write(np.ascontiguousarray(p, dtype="<f4").tobytes())


class Sink(rc.NoveltyTopic):
    def __init__(self):
        self.reports = []
        self.lock = threading.Lock()

    def noveltiesDetected(self, report, current=None):
        with self.lock:
            self.reports.append(report)


class Novelty(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.data = tempfile.mkdtemp(prefix="rc-novelty-")
        cls.empty = room(False, 1)
        write_ply(os.path.join(cls.data, "empty.ply"), cls.empty)
        cls.stack = h.Stack()
        cls.stack.start_rcnode()
        eps = cls.stack.start_component("novelty", ["Novelty"], extra=[
            "--Novelty.DataDir=" + cls.data, "--MapperProxy=", "--Ice.MessageSizeMax=262144"],
            ready_identity=("Novelty", "novelty"))
        ic = cls.stack.ic
        cls.det = rc.NoveltyDetectorPrx.checkedCast(ic.stringToProxy("novelty:" + eps["Novelty"])).ice_timeout(60000)
        # Subscribe to the topic.
        tm = IceStorm.TopicManagerPrx.checkedCast(ic.stringToProxy(cls.stack.topic_manager))
        cls.adapter = ic.createObjectAdapterWithEndpoints("", "tcp -h 127.0.0.1")
        cls.sink = Sink()
        sub = cls.adapter.addWithUUID(cls.sink)
        cls.adapter.activate()
        try:
            topic = tm.retrieve("Novelties")
        except IceStorm.NoSuchTopic:
            topic = tm.create("Novelties")
        topic.subscribeAndGetPublisher({}, sub)

    @classmethod
    def tearDownClass(cls):
        cls.stack.close()
        shutil.rmtree(cls.data, ignore_errors=True)

    def test_1_errors_before_a_reference(self):
        with self.assertRaises(rc.NotAvailable):
            self.det.getLastReport()
        with self.assertRaises(rc.NotAvailable):
            self.det.detect(self.empty.ravel().tolist())
        with self.assertRaises(rc.NotAvailable):
            self.det.captureReferenceFromMapper()  # no MapperProxy
        with self.assertRaises(rc.InvalidArgument) as e:
            self.det.setReference([0.0] * 301)
        self.assertEqual(e.exception.argument, "xyz")
        with self.assertRaises(rc.InvalidArgument):
            self.det.setReference([0.0, float("nan"), 0.0] * 60)
        for bad in ("../empty.ply", "/etc/passwd.ply", "sub/../../x.ply", "empty.txt", "", "missing.ply"):
            with self.assertRaises(rc.InvalidArgument, msg=bad):
                self.det.setReferenceFromFile(bad)

    def test_2_box_appears(self):
        self.det.setReferenceFromFile("empty.ply")
        cur = room(True, 2)
        rep = self.det.detect(cur.ravel().tolist())
        self.assertEqual(rep.referencePoints, len(self.empty))
        self.assertEqual(rep.currentPoints, len(cur))
        self.assertGreater(rep.referenceComponents, 4)
        self.assertEqual(len(rep.novelties), 1, [(n.appeared, n.points, n.cx, n.cy) for n in rep.novelties])
        n = rep.novelties[0]
        self.assertTrue(n.appeared)
        self.assertEqual(len(n.xyz), 3 * n.points)
        self.assertLess(np.hypot(n.cx - 1.5, n.cy - 0.8), 0.1)
        a = sorted([n.shape.a1, n.shape.a2, n.shape.a3])
        for got, want in zip(a, [0.15, 0.2, 0.25]):
            self.assertAlmostEqual(got, want, delta=0.02)
        self.assertLess(np.hypot(n.shape.worldFromObject.tx - 1.5, n.shape.worldFromObject.ty - 0.8), 0.03)
        last = self.det.getLastReport()
        self.assertEqual(last.stampUs, rep.stampUs)
        self.stack.wait_for(lambda: len(self.sink.reports) >= 1, 10, "a report on Novelties")
        self.assertEqual(len(self.sink.reports[-1].novelties), 1)

    def test_3_swapped_is_disappeared_and_no_change_is_nothing(self):
        cur = room(True, 2)
        self.det.setReference(cur.ravel().tolist())
        rep = self.det.detect(self.empty.ravel().tolist())
        self.assertEqual(len(rep.novelties), 1)
        self.assertFalse(rep.novelties[0].appeared)
        self.det.setReferenceFromFile("empty.ply")
        rep = self.det.detect(room(False, 3).ravel().tolist())
        self.assertEqual(len(rep.novelties), 0)


if __name__ == "__main__":
    unittest.main()
