"""Recording and replay over real processes: the recorder subscribes to every stream of the
simulated robot (laser lines and sweeps, RGB and thermal frames, odometry, the simulator's truth)
and writes one .rcrec file; an independent Python reader of the documented format
(docs/recording.md) checks it against what the components published; rc-replay publishes it back
onto the topics; a recorder killed with -9 loses at most its open chunk (<= 1 s)."""
import os
import signal
import struct
import subprocess
import sys
import threading
import time
import unittest
import zlib

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402
import IceStorm  # noqa: E402
import numpy as np  # noqa: E402

h.load_slice()
import rc  # noqa: E402

STREAMS = {1: "LaserLine", 2: "SweepReady", 3: "RgbFrame", 4: "ThermalFrame", 5: "Odometry", 6: "TruthPose",
           7: "LaserInfo", 8: "Meta"}


def read_rcrec(path):
    """Records (stream, stamp, body) of every intact data chunk, and whether the footer is there.
    Written from docs/recording.md alone, not from the C++ reader."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"RCREC\r\n\x1a", "magic"
    assert zlib.crc32(data[:28]) == struct.unpack_from("<I", data, 28)[0], "header CRC"
    assert struct.unpack_from("<I", data, 8)[0] == 1, "version"
    footer = len(data) >= 24 and data[-24:-16] == b"RCRECEND" and zlib.crc32(data[-24:-4]) == \
        struct.unpack_from("<I", data, len(data) - 4)[0]
    end = len(data) - 24 if footer else len(data)
    off, records = 32, []
    while off + 40 <= end:
        magic, kind, nbytes, nrec, first, last, pcrc, hcrc = struct.unpack_from("<IIIIqqII", data, off)
        if magic != 0x4B4E4843 or zlib.crc32(data[off:off + 36]) != hcrc or off + 40 + nbytes > end:
            break
        payload = data[off + 40:off + 40 + nbytes]
        if zlib.crc32(payload) == pcrc and kind == 1:
            p = 0
            while p < len(payload):
                sid, blen, stamp = payload[p], struct.unpack_from("<I", payload, p + 4)[0], \
                    struct.unpack_from("<q", payload, p + 8)[0]
                records.append((sid, stamp, payload[p + 16:p + 16 + blen]))
                p += 16 + blen
        off += 40 + nbytes
    return records, footer


def line_of(body):
    stamp, seq, sweep, bt, amin, astep = struct.unpack_from("<qqifff", body, 0)
    n = struct.unpack_from("<I", body, 32)[0]
    ranges = np.frombuffer(body, dtype="<f4", count=n, offset=36)
    return seq, stamp, ranges


def echoes_of(body):
    """The multi-echo columns of a LaserLine body (counts u8, ranges f32, intensities f32), after
    rangesM, intensities and jointRad; empty where the body ends after jointRad."""
    p = 32
    for _ in range(3):  # rangesM, intensities, jointRad
        p += 4 + 4 * struct.unpack_from("<I", body, p)[0]
    if p == len(body):
        return np.zeros(0, np.uint8), np.zeros(0, np.float32), np.zeros(0, np.float32)
    out = []
    for dtype, size in (("<u1", 1), ("<f4", 4), ("<f4", 4)):
        k = struct.unpack_from("<I", body, p)[0]
        out.append(np.frombuffer(body, dtype=dtype, count=k, offset=p + 4))
        p += 4 + size * k
    assert p == len(body), "LaserLine body: %d bytes after the echo columns" % (len(body) - p)
    return tuple(out)


def truth_of(body):
    stamp = struct.unpack_from("<q", body, 0)[0]
    n = struct.unpack_from("<I", body, 8)[0]
    m = struct.unpack_from("<12d", body, 12 + n)
    return stamp, body[12:12 + n].decode(), np.array(m).reshape(3, 4)


class Lines(rc.LaserLineTopic):
    def __init__(self):
        self.lines = []
        self.echoes = {}  # seq -> (echoCounts, echoRangesM, echoIntensities)
        self.lock = threading.Lock()

    def pushLine(self, line, current=None):
        with self.lock:
            self.lines.append((line.seq, line.stampUs, np.asarray(line.rangesM, dtype=np.float32).copy()))
            self.echoes[line.seq] = (np.frombuffer(bytes(line.echoCounts), dtype=np.uint8),
                                     np.asarray(line.echoRangesM, dtype=np.float32).copy(),
                                     np.asarray(line.echoIntensities, dtype=np.float32).copy())


def recorder_argv(s, path, extra=()):
    return [h.binary("recorder"), os.path.join(h.ROOT, "etc", "recorder.conf"),
            "--TopicManager.Proxy=" + s.topic_manager, "--Recorder.File=" + path,
            "--Recorder.SimControlProxy=simcontrol:" + s.ep(s.sim_port),
            "--Recorder.Laser3DExtProxy=laser3dext:" + s.ep(s.l3dx_port)] + list(extra)


def subscribe(s, topic_name, servant):
    adapter = s.ic.createObjectAdapterWithEndpoints("", "tcp -h 127.0.0.1")
    prx = adapter.addWithUUID(servant)
    adapter.activate()
    tm = IceStorm.TopicManagerPrx.checkedCast(s.proxy(s.topic_manager))
    try:
        topic = tm.retrieve(topic_name)
    except IceStorm.NoSuchTopic:
        topic = tm.create(topic_name)
    topic.subscribeAndGetPublisher({"reliability": "ordered"}, prx)
    return topic, prx, adapter


def info(path):
    return subprocess.run([h.binary("rc-record"), "info", path], capture_output=True, text=True, timeout=60)


class RecordReplay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # The simulated laser reports up to three echoes per beam (the lab room's depth edges give second
        # echoes): the echo columns are recorded and replayed.
        cls.s = s = h.Stack(sim_args=["--Simulator.Scene=scenes/lab-room.scene", "--Simulator.Robot=robex",
                                      "--Simulator.Laser.MultiEcho=1"])
        try:
            s.start_rcnode()
            s.start_simulator()
            s.start_laser3d()
            s.start_component("camera", ["CameraSimple", "CameraExt"], ready_identity=("CameraExt", "cameraext"))
            s.start_component("thermalcamera", ["ThermalCamera"], ready_identity=("ThermalCamera", "thermalcamera"))
            s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                              ready_identity=("DifferentialRobot", "differentialrobot"))
            s.laser3dext().sweep(-0.8, 0.8, 1.0, False, 0)
        except Exception:
            s.close()
            raise

    @classmethod
    def tearDownClass(cls):
        cls.s.close()

    def test_1_records_every_stream_and_matches_what_was_published(self):
        s = self.s
        path = os.path.join(s.dir, "run.rcrec")
        mine = Lines()
        topic, prx, adapter = subscribe(s, "LaserLines", mine)
        try:
            p = h.Proc("recorder", recorder_argv(s, path, ["--Recorder.DurationS=%g" % (5 * h.TIME_SCALE)]),
                       os.path.join(s.dir, "recorder.log"))
            p.p.wait(40 * h.TIME_SCALE)
            log = p.text()
            self.assertEqual(p.p.returncode, 0, log[-3000:])
        finally:
            topic.unsubscribe(prx)
            adapter.destroy()
        r = info(path)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("recovery  clean", r.stdout)
        records, footer = read_rcrec(path)
        self.assertTrue(footer)
        by = {}
        for sid, stamp, body in records:
            by.setdefault(STREAMS[sid], []).append((stamp, body))
        print("\nrecorded: " + ", ".join("%s %d" % (k, len(v)) for k, v in sorted(by.items())))
        for name in ("LaserLine", "SweepReady", "RgbFrame", "ThermalFrame", "Odometry", "TruthPose", "LaserInfo",
                     "Meta"):
            self.assertIn(name, sorted(by), "stream %s recorded" % name)
            self.assertIn(name, r.stdout)
        # Lines: consecutive seqs, 40 Hz in stamps, the very ranges laser3d published.
        lines = [line_of(b) for _, b in by["LaserLine"]]
        seqs = np.array([l[0] for l in lines])
        self.assertTrue(np.all(np.diff(seqs) == 1), "no line lost or reordered")
        self.assertGreater(len(lines), 100)
        stamps = np.array([l[1] for l in lines])
        self.assertTrue(np.all(np.diff(stamps) == 25000))
        theirs = {q: rr for q, _, rr in mine.lines}
        common = [l for l in lines if l[0] in theirs]
        self.assertGreater(len(common), 0.8 * len(lines))
        for q, _, rr in common:
            self.assertTrue(np.array_equal(rr, theirs[q]), "line %d: recorded ranges differ" % q)
        # The multi-echo columns, bit for bit as published (docs/recording.md's layout).
        echoes = {line_of(b)[0]: echoes_of(b) for _, b in by["LaserLine"]}
        two = 0
        for q, _, rr in common:
            n, er, ei = echoes[q]
            self.assertEqual(len(n), len(rr), "line %d: an echo count per beam" % q)
            self.assertEqual((len(er), len(ei)), (3 * len(rr), 3 * len(rr)))
            for mine_col, rec_col in zip(mine.echoes[q], (n, er, ei)):
                self.assertTrue(np.array_equal(mine_col, rec_col), "line %d: recorded echo columns differ" % q)
            two += int(np.sum(n >= 2))
        print("recorded echo columns of %d lines, %d beams with two or more echoes" % (len(common), two))
        self.assertGreater(two, 0, "the lab room's depth edges give second echoes")
        self.__class__.echoes = echoes
        # RGB and thermal frames: whole images.
        rgb_stamp, rgb = by["RgbFrame"][-1]
        w, hgt = struct.unpack_from("<ii", rgb, 16)
        self.assertEqual((w, hgt), (640, 480))
        self.assertEqual(struct.unpack_from("<I", rgb, 24 + 72)[0], 640 * 480 * 3)
        th = by["ThermalFrame"][-1][1]
        self.assertEqual(struct.unpack_from("<ii", th, 16), (320, 240))
        self.assertEqual(struct.unpack_from("<I", th, 24 + 72 + 4)[0], 320 * 240)
        # Truth: the simulator's pose at the recorded stamp (the robot stands still: identity).
        stamp, frame, T = truth_of(by["TruthPose"][-1][1])
        self.assertEqual(frame, "robot")
        T_now = s.simcontrol().getRobotPose(s.simcontrol().getStatus().nowUs)
        self.assertAlmostEqual(T[0, 3], T_now.tx, places=6)
        self.assertAlmostEqual(T[2, 2], T_now.m22, places=6)
        self.__class__.path = path
        self.__class__.lines = lines

    def test_3_replay_publishes_the_recording(self):
        s = self.s
        path = getattr(self.__class__, "path", None)
        if path is None:
            self.skipTest("needs test_1's recording")
        s.stop("laser3d")  # its own lines would mix with the replayed ones
        got = Lines()
        topic, prx, adapter = subscribe(s, "LaserLines", got)
        try:
            # At 1x the replay takes at least the recorded span (it sleeps to the stamps).
            span = (self.lines[-1][1] - self.lines[0][1]) * 1e-6
            t0 = time.time()
            r = subprocess.run([h.binary("rc-replay"), path, "--speed", "1",
                                "--TopicManager.Proxy=" + s.topic_manager], capture_output=True, text=True, timeout=60,
                               env=dict(os.environ, RC_ROOT=h.ROOT))
            took = time.time() - t0
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertGreaterEqual(took, 0.95 * span)
            self.assertIn("LaserLine", r.stdout)
            s.wait_for(lambda: len(got.lines) >= len(self.lines), 10, "the replayed lines")
            with got.lock:
                rep = [l for l in got.lines if l[0] >= self.lines[0][0]]
            self.assertEqual([l[0] for l in rep], [l[0] for l in self.lines])
            for (q, st, rr), (q2, st2, rr2) in zip(rep, self.lines):
                self.assertEqual(st, st2, "original stamps")
                self.assertTrue(np.array_equal(rr, rr2))
                for got_col, rec_col in zip(got.echoes[q], self.echoes[q]):
                    self.assertTrue(np.array_equal(got_col, rec_col), "line %d: replayed echo columns differ" % q)
            # --fast: everything again, no sleeping.
            with got.lock:
                got.lines.clear()
            r = subprocess.run([h.binary("rc-replay"), path, "--fast", "--TopicManager.Proxy=" + s.topic_manager],
                               capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            s.wait_for(lambda: len(got.lines) >= len(self.lines), 10, "the fast-replayed lines")
            self.assertEqual([l[0] for l in got.lines], [l[0] for l in self.lines])
        finally:
            topic.unsubscribe(prx)
            adapter.destroy()
        # Bad arguments and bad files: one line, exit 2.
        for args, phrase in ((["--speed", "0"], "--speed"), (["--speed", "nan"], "--speed"),
                             (["--fast", "--speed", "2"], "exclude")):
            r = subprocess.run([h.binary("rc-replay"), path] + args, capture_output=True, text=True, timeout=30)
            self.assertEqual(r.returncode, 2, args)
            self.assertIn(phrase, r.stderr)
        r = subprocess.run([h.binary("rc-replay"), os.path.join(h.ROOT, "etc", "recorder.conf")],
                           capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2)
        self.assertIn("not an rc recording", r.stderr)

    def test_2_kill_9_loses_at_most_the_open_chunk(self):
        s = self.s
        path = os.path.join(s.dir, "killed.rcrec")
        mine = Lines()
        topic, prx, adapter = subscribe(s, "LaserLines", mine)
        try:
            p = h.Proc("recorder2", recorder_argv(s, path), os.path.join(s.dir, "recorder2.log"))
            s.wait_for(lambda: os.path.exists(path) and os.path.getsize(path) > 200000, 20, "data in the recording")
            time.sleep(2.3 * h.TIME_SCALE)
            with mine.lock:
                last_seen = mine.lines[-1][0]
            p.p.send_signal(signal.SIGKILL)
            p.p.wait(5)
            time.sleep(0.2)
        finally:
            topic.unsubscribe(prx)
            adapter.destroy()
        r = info(path)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("not closed", r.stdout)
        records, footer = read_rcrec(path)
        self.assertFalse(footer)
        seqs = [line_of(b)[0] for sid, _, b in records if sid == 1]
        # Every line published between the first and the last recorded one is in the recording.
        with mine.lock:
            published = [l[0] for l in mine.lines if seqs[0] <= l[0] <= seqs[-1]]
        self.assertEqual(seqs, published)
        # Chunks close every 0.5 s (Recorder.ChunkPeriodS): at 40 lines/s at most ~20 lines plus the
        # in-flight ones are missing at the end; 1 s (40 lines) is the promise.
        missing = last_seen - seqs[-1]
        print("\nkill -9: last line published %d, last recorded %d (%d missing)" % (last_seen, seqs[-1], missing))
        self.assertLessEqual(missing, 40)
        # The C++ reader recovers exactly what the Python one does.
        m = [l for l in r.stdout.splitlines() if l.strip().startswith("LaserLine")]
        self.assertEqual(int(m[0].split()[1]), len(seqs), r.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
