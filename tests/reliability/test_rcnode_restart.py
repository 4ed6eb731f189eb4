"""rcnode killed and started again (a new, empty IceStorm on the same ports): the publishers
(laser3d, differentialrobot) and the subscriber (the recorder, runtime TopicSubscriber) attach
again by themselves, with no restart of their own, and data flows again end to end."""
import os
import signal
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402


class RcnodeRestart(unittest.TestCase):
    def test_publishers_and_subscribers_reattach(self):
        s = h.Stack(sim_args=["--Simulator.Scene=scenes/test-box.scene", "--Simulator.Robot=robex",
                              "--Simulator.Camera.Enabled=false", "--Simulator.Thermal.Enabled=false"])
        self.addCleanup(s.close)
        s.start_rcnode()
        s.start_simulator()
        s.start_laser3d()
        s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                          ready_identity=("DifferentialRobot", "differentialrobot"))
        path = os.path.join(s.dir, "restart.rcrec")
        rec = h.Proc("recorder", r.recorder_argv(s, path), os.path.join(s.dir, "recorder.log"))
        self.addCleanup(rec.stop)
        s.laser3dext().sweep(-0.8, 0.8, 1.0, False, 0)

        def recorded_after(stamp_us):
            records, _ = r.read_rcrec(path)
            lines = [st for sid, st, _ in records if sid == 1 and st > stamp_us]
            odo = [st for sid, st, _ in records if sid == 5 and st > stamp_us]
            return len(lines), len(odo)

        s.wait_for(lambda: os.path.exists(path) and min(recorded_after(0)) > 40, 20, "lines and odometry recorded")

        # kill -9 rcnode: topics and subscriptions are gone (IceStorm.Transient=1).
        s.procs["rcnode"].kill9()
        s.procs.pop("rcnode")
        time.sleep(2.0)
        down_us = s.simcontrol().getStatus().nowUs
        self.assertTrue(s.procs["laser3d"].alive() and s.procs["differentialrobot"].alive() and rec.alive())
        s.start_rcnode()
        t_up = time.time()
        up_us = s.simcontrol().getStatus().nowUs
        # Lines and odometry published after the restart reach the recorder through the new IceStorm.
        s.wait_for(lambda: min(recorded_after(up_us)) > 40, 30, "lines and odometry again after the rcnode restart")
        took = time.time() - t_up
        print("\ndata flowed again %.1f s after rcnode came back" % took)
        n_lines, n_odo = recorded_after(up_us)
        # A fresh client subscribing to the new rcnode sees laser3d's lines too.
        lines = r.Lines()
        topic, prx, adapter = r.subscribe(s, "LaserLines", lines)
        self.addCleanup(adapter.destroy)
        s.wait_for(lambda: len(lines.lines) > 10, 10, "lines at a new subscriber")
        with lines.lock:
            seqs = [q for q, _, _ in lines.lines]
        self.assertEqual(seqs, list(range(seqs[0], seqs[0] + len(seqs))), "consecutive lines")
        for name in ("laser3d", "differentialrobot", "simulator"):
            self.assertTrue(s.procs[name].alive(), name)
        self.assertIn("subscribed again", rec.text())
        self.assertEqual(rec.stop(), 0)
        records, footer = r.read_rcrec(path)
        self.assertTrue(footer)
        gap = [st for sid, st, _ in records if sid == 1 and down_us < st < up_us]
        print("recorded %d lines and %d odometry messages after the restart; %d lines fell in the outage"
              % (n_lines, n_odo, len(gap)))


if __name__ == "__main__":
    unittest.main(verbosity=2)
