"""laser3d with its real-hardware drivers: the `scip` laser (Hokuyo SCIP 2.0) against the project's
UTM-30LX emulator over TCP and over a pty, and the open-loop `stepper` actuator. Faults injected
into the emulator: a dropped connection (laser3d reports the failure, reconnects, resumes) and
bad checksums (scans dropped, the stream goes on)."""
import os
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402
import numpy as np  # noqa: E402

h.load_slice()
import rc  # noqa: E402


def room_range_m(step):
    # The emulator's synthetic room (libs/sensors/src/scip_emulator.cpp): exact millimetres.
    if step % 97 == 0:
        return 0.0  # an error code: no return
    return (3000 + 10 * (step % 50)) / 1000.0


def room_echoes_m(step):
    # Its echoes (Emulator::roomEchoRangeMm): a second 0.7 m behind every 10th step, a third
    # 1.5 m behind every 30th, none where the first is an error code.
    first = room_range_m(step)
    if first == 0.0:
        return []
    out = [first]
    if step % 10 == 0:
        out.append(first + 0.7)
        if step % 30 == 0:
            out.append(first + 1.5)
    return out


def room_intensity(step):
    return 500 + (step * 37) % 2000


class Emulator:
    def __init__(self, mode, workdir):
        args = [h.binary("rc-scip-emulator")] + (["--tcp", "0"] if mode == "tcp" else
                                                 ["--pty", os.path.join(workdir, "ttyHokuyo")])
        self.p = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                  text=True, start_new_session=True)
        first = self.p.stdout.readline().strip()
        if not first:
            raise RuntimeError("rc-scip-emulator printed nothing")
        self.device = "127.0.0.1:%s" % first if mode == "tcp" else first

    def fault(self, spec):
        self.p.stdin.write(spec + "\n")
        self.p.stdin.flush()

    def close(self):
        self.p.stdin.close()
        self.p.stdout.close()
        self.p.terminate()
        try:
            self.p.wait(5)
        except subprocess.TimeoutExpired:
            self.p.kill()


class ScipLaser3D(unittest.TestCase):
    def run_mode(self, mode):
        with h.Stack() as s:
            emu = Emulator(mode, s.dir)
            try:
                s.start_rcnode()
                s.start_laser3d(["--Laser3D.Driver=scip", "--Laser3D.Device=" + emu.device,
                                 "--Laser3D.Actuator=stepper"])
                ext = s.laser3dext()
                info = ext.getInfo()
                self.assertEqual(info.driver, "scip")
                self.assertEqual(info.model, "UTM-30LX")
                self.assertEqual(info.beams, 1081)
                conf = s.laser3d().getLaserConfData()
                self.assertEqual(conf.driver, "scip")
                self.assertEqual(conf.device, emu.device)

                n, period = ext.sweep(-0.5, 0.5, 1.0, True, 1)
                self.assertEqual(n, 1)
                s.wait_for(lambda: ext.getStatus().sweepsDone >= 1 and not ext.getStatus().sweeping, 20, "a sweep")
                sw = ext.getLastSweep()
                r = np.asarray(sw.rangesM).reshape(sw.lines, sw.beams)
                want = np.array([room_range_m(i) for i in range(1081)])
                self.assertTrue(np.allclose(r, want[None, :], atol=1e-6), "ranges are the emulator's, to the mm")
                self.assertGreaterEqual(sw.lines, 40)  # 1 rad at 1 rad/s + 0.1 s: ~44 lines at 40 Hz
                q = np.asarray(sw.jointRad).reshape(sw.lines, sw.beams)
                self.assertLess(q.min(), -0.49)
                self.assertGreater(q.max(), 0.49)
                dt = np.diff(np.asarray(sw.lineStampsUs))
                bad = np.flatnonzero(np.abs(dt - 25000) >= 2000)
                self.assertEqual(bad.size, 0, "host stamps 25 ms apart; off at lines %s: %s (seq %s)"
                                 % (bad[:10], dt[bad[:10]], np.diff(np.asarray(sw.lineSeq))[bad[:10]] if hasattr(sw, "lineSeq") else "?"))

                # A dropped connection for 3 s: the failure is reported, then laser3d reconnects.
                ext.sweep(-0.5, 0.5, 1.0, False, 0)
                emu.fault("drop:3")
                s.wait_for(lambda: not ext.getStatus().hardwareOk, 5, "laser3d to notice the drop")
                with self.assertRaises(rc.HardwareFailed):
                    ext.sweep(-0.5, 0.5, 1.0, True, 1)
                with self.assertRaises(Ice.UnknownUserException) as cm:
                    s.laser3d().moveToAndSweepAtSpeed(-0.5, 0.5, 1.0, True, 1)
                self.assertIn("HardwareFailedException", cm.exception.unknown)
                s.wait_for(lambda: ext.getStatus().hardwareOk, 15, "laser3d to reconnect")
                # The continuous sweep commanded before the drop goes on over the new connection.
                s.wait_for(lambda: ext.getStatus().sweeping, 5, "the continuous sweep to resume")
                l0 = ext.getStatus().linesReceived
                time.sleep(1.0)
                self.assertGreater(ext.getStatus().linesReceived - l0, 30, "lines flow again after the reconnect")

                # Bad checksums: those scans are dropped, the stream and the component go on.
                emu.fault("checksum:5")
                time.sleep(1.0)
                l1 = ext.getStatus().linesReceived
                time.sleep(1.0)
                self.assertGreater(ext.getStatus().linesReceived - l1, 30)
                self.assertTrue(s.procs["laser3d"].alive())
                log = s.procs["laser3d"].text()
                self.assertIn("the laser failed: ", log)
                ext.stop()
            finally:
                emu.close()

    def test_tcp(self):
        self.run_mode("tcp")

    def test_multi_echo(self):
        # Laser3D.MultiEcho: the driver streams NE; every echo reaches rc.Laser3DExt's sweep and
        # line topic, and RoboCompLaser3D keeps the first echo.
        with h.Stack() as s:
            emu = Emulator("tcp", s.dir)
            try:
                s.start_rcnode()
                s.start_laser3d(["--Laser3D.Driver=scip", "--Laser3D.Device=" + emu.device,
                                 "--Laser3D.Actuator=stepper", "--Laser3D.MultiEcho=1"])
                ext = s.laser3dext()
                ext.sweep(-0.2, 0.2, 1.0, True, 1)
                s.wait_for(lambda: ext.getStatus().sweepsDone >= 1 and not ext.getStatus().sweeping, 20, "a sweep")
                sw = ext.getLastSweep()
                L, B = sw.lines, sw.beams
                self.assertEqual(B, 1081)
                counts = np.frombuffer(bytes(sw.echoCounts), dtype=np.uint8).reshape(L, B)
                er = np.asarray(sw.echoRangesM).reshape(L, B, 3)
                ei = np.asarray(sw.echoIntensities).reshape(L, B, 3)
                want_r = np.zeros((B, 3))
                want_i = np.zeros((B, 3))
                want_n = np.zeros(B, dtype=np.uint8)
                for i in range(B):
                    e = room_echoes_m(i)
                    want_n[i] = len(e)
                    want_r[i, :len(e)] = e
                    want_i[i, :len(e)] = [room_intensity(i) >> k for k in range(len(e))]
                self.assertTrue(np.array_equal(counts, np.broadcast_to(want_n, (L, B))), "echo counts per beam")
                self.assertEqual(int((want_n >= 2).sum()), 107)
                self.assertTrue(np.allclose(er, want_r[None], atol=1e-6), "echo ranges, to the mm")
                self.assertTrue(np.array_equal(ei, np.broadcast_to(want_i, (L, B, 3))), "echo intensities")
                r = np.asarray(sw.rangesM).reshape(L, B)
                want = np.array([room_range_m(i) for i in range(B)])
                self.assertTrue(np.allclose(r, want[None, :], atol=1e-6), "rangesM keeps the first echo")
                rc_data = s.laser3d().getLaserData()
                mm = np.array([m.range for m in rc_data.vector[:B]])
                self.assertTrue(np.array_equal(mm, np.round(want * 1000).astype(int)),
                                "RoboCompLaser3D reports the first echo in mm")
                ext.stop()
            finally:
                emu.close()

    def test_pty(self):
        self.run_mode("pty")


if __name__ == "__main__":
    unittest.main(verbosity=2)
