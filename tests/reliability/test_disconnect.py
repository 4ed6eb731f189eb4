"""The Hokuyo drops its connection for 3 s (the SCIP emulator's drop fault, over TCP): laser3d
reports the failure in getStatus (hardwareOk false, lastError says what), refuses sweep commands
with HardwareFailed, reconnects by itself and resumes: lines flow and a complete sweep follows."""
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402

sys.path.insert(0, r.INTEGRATION)
from test_laser3d_scip import Emulator  # noqa: E402

import numpy as np  # noqa: E402
import rc  # noqa: E402


class Disconnect(unittest.TestCase):
    def test_drop_for_3_s(self):
        s = h.Stack()
        self.addCleanup(s.close)
        emu = Emulator("tcp", s.dir)
        self.addCleanup(emu.close)
        s.start_rcnode()
        s.start_laser3d(["--Laser3D.Driver=scip", "--Laser3D.Device=" + emu.device, "--Laser3D.Actuator=stepper"])
        ext = s.laser3dext()
        ext.sweep(-0.5, 0.5, 1.0, False, 0)
        s.wait_for(lambda: ext.getStatus().sweepsDone >= 1, 20, "a first sweep")
        st = ext.getStatus()
        self.assertTrue(st.hardwareOk)
        self.assertEqual(st.lastError, "")

        emu.fault("drop:3")
        t_drop = time.time()
        s.wait_for(lambda: not ext.getStatus().hardwareOk, 5, "laser3d to notice the drop")
        noticed = time.time() - t_drop
        st = ext.getStatus()
        self.assertTrue(st.lastError, "lastError names the failure")
        print("\nnoticed after %.2f s: lastError = %r" % (noticed, st.lastError))
        with self.assertRaises(rc.HardwareFailed) as cm:
            ext.sweep(-0.5, 0.5, 1.0, True, 1)
        self.assertTrue(cm.exception.reason)

        s.wait_for(lambda: ext.getStatus().hardwareOk, 20, "laser3d to reconnect")
        back = time.time() - t_drop
        print("reconnected %.2f s after the drop began (the emulator is away for 3 s)" % back)
        self.assertGreater(back, 2.5, "not before the device is back")
        # After a reconnect the actuator command is the client's again: sweep and get a whole one.
        done = ext.getStatus().sweepsDone
        l0 = ext.getStatus().linesReceived
        ext.sweep(-0.5, 0.5, 1.0, False, 0)
        s.wait_for(lambda: ext.getStatus().sweepsDone >= done + 2, 20, "two sweeps after the reconnect")
        self.assertGreater(ext.getStatus().linesReceived - l0, 60)
        sw = ext.getLastSweep()
        q = np.asarray(sw.jointRad)
        # 1 rad at 1 rad/s with a scan every 25 ms: 40 lines nominally; a loaded machine may
        # lose one at either end of the sweep (the emulator is a process like any other), so the
        # test asks for 90 % of them and for the whole range below.
        self.assertGreaterEqual(sw.lines, 36)
        self.assertLess(q.min(), -0.49)
        self.assertGreater(q.max(), 0.49)
        self.assertTrue(s.procs["laser3d"].alive())
        self.assertIn("the laser failed: ", s.procs["laser3d"].text())


if __name__ == "__main__":
    unittest.main(verbosity=2)
