"""kill -9 laser3d in the middle of a sweep while rc-deploy supervises it: restarted and answering
within 2 s, the next complete sweep arrives on LaserSweeps and fusion fuses it, rcnode, the simulator,
fusion and the recorder are untouched, and the recording holds every line published before the kill."""
import os
import signal
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402

import IceStorm  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, r.INTEGRATION)
from test_deploy import Deploy  # noqa: E402

import rc  # noqa: E402


def subscribe(d, topic_name, servant):
    adapter = d.ic.createObjectAdapterWithEndpoints("", "tcp -h 127.0.0.1")
    prx = adapter.addWithUUID(servant)
    adapter.activate()
    tm = IceStorm.TopicManagerPrx.checkedCast(d.ic.stringToProxy(d.endpoint("rcnode")))
    try:
        topic = tm.retrieve(topic_name)
    except IceStorm.NoSuchTopic:
        topic = tm.create(topic_name)
    topic.subscribeAndGetPublisher({"reliability": "ordered"}, prx)
    return adapter


class CrashUnderSupervision(unittest.TestCase):
    def test_kill_laser3d_mid_sweep(self):
        d = Deploy()
        self.addCleanup(d.close)
        d.start_supervisor()
        d.wait_for(lambda: all(d.answers(a) for a in ("rcnode", "simulator", "laser3d")), 30, "the three to come up")
        d.wait_for(lambda: "up: 3 of 3 up" in d.supervisor_text(), 10, "the supervisor's up to finish")
        ext = rc.Laser3DExtPrx.uncheckedCast(d.ic.stringToProxy("laser3dext:" + d.ep(d.l3dx)).ice_timeout(2000))

        path = os.path.join(d.dir, "crash.rcrec")
        rec = h.Proc("recorder", [h.binary("recorder"), os.path.join(h.ROOT, "etc", "recorder.conf"),
                                  "--TopicManager.Proxy=" + d.endpoint("rcnode"), "--Recorder.File=" + path,
                                  "--Recorder.SimControlProxy=simcontrol:" + d.ep(d.sim),
                                  "--Recorder.Laser3DExtProxy=laser3dext:" + d.ep(d.l3dx)],
                     os.path.join(d.dir, "recorder.log"))
        self.addCleanup(rec.stop)
        # fusion on the "desktop", fed by laser3d's lines (no cameras, no base here: geometry only).
        fport, fcb = h.free_ports(2)
        fusion_proc = h.Proc("fusion", [h.binary("fusion"), os.path.join(h.ROOT, "etc", "fusion.conf"),
                                        "--TopicManager.Proxy=" + d.endpoint("rcnode"),
                                        "--Fusion.Endpoints=" + d.ep(fport), "--CommonBehavior.Endpoints=" + d.ep(fcb),
                                        "--Laser3DExtProxy=laser3dext:" + d.ep(d.l3dx), "--Fusion.WaitTimeout=1",
                                        "--Fusion.OdometrySource=none"],
                             os.path.join(d.dir, "fusion.log"))
        self.addCleanup(fusion_proc.stop)
        fusion = rc.FusionPrx.uncheckedCast(d.ic.stringToProxy("fusion:" + d.ep(fport)).ice_timeout(5000))
        def fusion_answers():
            self.assertTrue(fusion_proc.alive(), fusion_proc.text()[-2000:])
            try:
                fusion.ice_ping()
                return True
            except Exception:
                return False
        d.wait_for(fusion_answers, 15, "fusion to answer")
        sweeps, lines = r.Sweeps(), r.Lines()
        adapters = [subscribe(d, "LaserSweeps", sweeps), subscribe(d, "LaserLines", lines)]
        for a in adapters:
            self.addCleanup(a.destroy)
        time.sleep(1.0)  # the recorder's subscriptions (checked every 0.25 s)

        # Nodding at 1 rad/s over 1.6 rad: a sweep every ~1.7 s, ~68 lines.
        ext.sweep(-0.8, 0.8, 1.0, False, 0)
        d.wait_for(lambda: len(sweeps.snapshot()) >= 2, 20, "two sweeps before the kill")
        try:
            d.wait_for(lambda: fusion.getStatus().sweepsFused >= 1, 20, "fusion to fuse a sweep before the kill")
        except AssertionError:
            raise AssertionError("fusion fused nothing: %s\n%s" % (fusion.getStatus(), fusion_proc.text()[-3000:]))
        # Mid-sweep: 0.8 s after a sweep ended.
        last_end = sweeps.snapshot()[-1][4]
        time.sleep(max(0.0, last_end + 0.8 - time.time()))
        self.assertTrue(ext.getStatus().sweeping)
        with lines.lock:
            before_kill = [(q, st) for q, st, _ in lines.lines]
        os.kill(d.component_pid("laser3d", "laser3d"), signal.SIGKILL)
        t_kill = time.time()
        n_before = len(sweeps.snapshot())
        d.wait_for(lambda: not d.answers("laser3d"), 5, "laser3d to die")
        d.wait_for(lambda: d.answers("laser3d"), 5, "laser3d to answer again")
        back = time.time() - t_kill
        print("\nlaser3d answered again %.2f s after kill -9" % back)
        self.assertLess(back, 2.0, d.supervisor_text())
        # A new process starts idle: the client (here the test, later the demo driver) sweeps again.
        d.wait_for(lambda: ext.getStatus().hardwareOk, 10, "laser3d's hardware after the restart")
        ext.sweep(-0.8, 0.8, 1.0, False, 0)
        t_cmd = time.time()
        d.wait_for(lambda: len(sweeps.snapshot()) > n_before, 15, "a sweep after the restart")
        sid, nlines, start_us, end_us, t_got = sweeps.snapshot()[n_before]
        print("first sweep after the restart: id %d, %d lines, %.2f s after the new command" % (sid, nlines,
                                                                                             t_got - t_cmd))
        sw = ext.getSweep(sid)
        q = np.asarray(sw.jointRad)
        self.assertGreaterEqual(sw.lines, 60, "a complete sweep, not a fragment")
        self.assertLess(q.min(), -0.78)
        self.assertGreater(q.max(), 0.78)
        self.assertTrue(d.answers("rcnode") and d.answers("simulator"))
        # fusion goes on with the first complete sweep of the new laser3d (its sweep ids start again).
        fused0 = fusion.getStatus().sweepsFused
        d.wait_for(lambda: fusion.getStatus().sweepsFused > fused0 and fusion.getLastSweep().sweepId >= sid, 20,
                   "fusion to fuse a sweep of the restarted laser3d")
        fs = fusion.getLastSweep()
        print("fusion after the restart: sweep %d, %d points" % (fs.sweepId, fs.points))
        self.assertGreater(fs.points, 1000)
        self.assertGreaterEqual(fs.startUs, start_us)
        self.assertTrue(fusion_proc.alive(), "fusion survived the crash of its source")
        self.assertTrue(rec.alive(), "the recorder survived the crash of its source")

        # The recording: every line the test saw before the kill, then lines of the new process.
        time.sleep(0.5)
        self.assertEqual(rec.stop(), 0, rec.text()[-2000:])
        records, footer = r.read_rcrec(path)
        self.assertTrue(footer)
        recorded = [r.line_of(b)[:2] for sid_, _, b in records if sid_ == 1]
        rec_stamps = set(st for _, st in recorded)
        # From the recording's first line (the recorder subscribes a moment after it starts) to the kill.
        pre = [st for _, st in before_kill if st >= min(rec_stamps)]
        missing = [st for st in pre if st not in rec_stamps]
        print("lines before the kill: %d seen by the test, %d of them missing from the recording"
              % (len(pre), len(missing)))
        self.assertGreater(len(pre), 100)
        self.assertEqual(missing, [])
        self.assertTrue(any(st > max(pre) for st in rec_stamps), "lines after the restart are recorded too")
        sweep_ids = [rr for rr in records if rr[0] == 2]
        self.assertGreaterEqual(len(sweep_ids), n_before + 1)
        self.assertIn("laser3d: restarted", d.supervisor_text())


if __name__ == "__main__":
    unittest.main(verbosity=2)
