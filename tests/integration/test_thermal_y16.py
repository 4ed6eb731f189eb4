"""thermalcamera with its y16 driver (a radiometric camera's raw 16-bit counts) reading a sequence
of 16-bit PNG frames the test writes: raw -> °C by the configured linear law, frames paced at the
configured rate and looped, a wrong frame size or a missing source reported, never a crash."""
import os
import struct
import sys
import time
import unittest
import zlib

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import numpy as np  # noqa: E402

h.load_slice()
import rc  # noqa: E402


def write_png16(path, a):
    """A 16-bit greyscale PNG (big-endian samples, as the format says)."""
    a = np.asarray(a, dtype=">u2")
    raw = b"".join(b"\x00" + a[r].tobytes() for r in range(a.shape[0]))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", a.shape[1], a.shape[0], 16, 0, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw)))
        f.write(chunk(b"IEND", b""))


def start_thermal(s, device, extra=()):
    th, cb = h.free_ports(2)
    argv = [h.binary("thermalcamera"), os.path.join(h.ROOT, "etc", "thermalcamera.conf"),
            "--ThermalCamera.Endpoints=" + s.ep(th), "--CommonBehavior.Endpoints=" + s.ep(cb),
            "--TopicManager.Proxy=" + s.topic_manager, "--Include=rigs/nodding.conf",
            "--Thermal.Driver=y16", "--Thermal.Device=" + device] + list(extra)
    s.procs["thermalcamera"] = h.Proc("thermalcamera", argv, os.path.join(s.dir, "thermalcamera.log"))
    s.wait_ping("thermalcamera:" + s.ep(th), "thermalcamera")
    return rc.ThermalCameraPrx.uncheckedCast(s.proxy("thermalcamera:" + s.ep(th)))


class ThermalY16(unittest.TestCase):
    def test_raw_counts_become_celsius_at_the_configured_rate(self):
        with h.Stack() as s:
            # 20.0 °C background (raw 1200 with the default law (raw - 1000) / 10), a 37.0 °C block
            # whose column moves with the frame number, so frames can be told apart.
            for k in range(4):
                a = np.full((240, 320), 1200, dtype=np.uint16)
                a[100:140, 40 * k:40 * k + 30] = 1370
                a[0, 0] = 1000 + 10 * k  # 0.0, 1.0, 2.0, 3.0 °C
                write_png16(os.path.join(s.dir, "raw_%03d.png" % k), a)
            s.start_rcnode()
            cam = start_thermal(s, os.path.join(s.dir, "raw_%03d.png"), ["--Thermal.Fps=8"])
            s.wait_for(lambda: cam.getLastFrame().frameId >= 0, 10, "a first frame")
            k = cam.getIntrinsics()
            self.assertEqual((k.width, k.height), (320, 240))
            seen = {}
            stamps = []
            t0 = time.time()
            while len(stamps) < 10 and time.time() - t0 < 15:
                f = cam.getLastFrame()
                if not stamps or f.stampUs != stamps[-1]:
                    stamps.append(f.stampUs)
                    t = np.array(f.temperatureC, dtype=np.float32).reshape(240, 320)
                    self.assertAlmostEqual(float(t[10, 10]), 20.0, places=4)
                    self.assertAlmostEqual(float(t[120, int(round(t[0, 0])) * 40 + 10]), 37.0, places=4)
                    seen[int(round(t[0, 0]))] = True
                time.sleep(0.02)
            self.assertGreaterEqual(len(stamps), 10)
            # All four frames played, then looped.
            self.assertEqual(sorted(seen), [0, 1, 2, 3])
            dt = np.median(np.diff(stamps)) / 1000.0
            self.assertGreater(dt, 100)  # 8 fps = 125 ms
            self.assertLess(dt, 160)
            # The pan table is still driven over the same interface.
            cam.setPan(0.5, 1.0)
            s.wait_for(lambda: abs(cam.getPanStatus().panRad - 0.5) < 0.01, 5, "the pan to reach 0.5 rad")

    def test_wrong_size_and_missing_source_are_reported(self):
        with h.Stack() as s:
            write_png16(os.path.join(s.dir, "small_000.png"), np.full((120, 160), 1200, dtype=np.uint16))
            s.start_rcnode()
            cam = start_thermal(s, os.path.join(s.dir, "small_%03d.png"))
            time.sleep(1.0)
            with self.assertRaises(rc.HardwareFailed) as e:
                cam.getLastFrame()
            self.assertIn("160x120", e.exception.reason)
            s.procs["thermalcamera"].stop()
            cam = start_thermal(s, os.path.join(s.dir, "absent_%03d.png"))
            time.sleep(1.0)
            with self.assertRaises(rc.HardwareFailed) as e:
                cam.getLastFrame()
            self.assertIn("absent_", e.exception.reason)
            self.assertTrue(s.procs["thermalcamera"].alive())


if __name__ == "__main__":
    unittest.main()
