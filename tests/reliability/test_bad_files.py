"""Truncated, corrupt and hostile files (recordings, PLY, scenes, component configs) given to the
tools and components that read them: one clear error and a non-zero exit, never a crash (signal),
a hang (timeout) or an allocation the size a header claims (address space capped at 1 GiB)."""
import os
import random
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402

LIMIT_AS = 1 << 30


def capped():
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_AS, LIMIT_AS))


def run(argv, timeout=30, cap=True):
    p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, preexec_fn=capped if cap else None,
                       cwd=h.ROOT, errors="replace")
    return p


def rcrec(records, close=True, chunk_every=3):
    """A recording written from docs/recording.md: records are (stream, stamp, body)."""
    out = bytearray(b"RCREC\r\n\x1a" + struct.pack("<IIqI", 1, 32, 0, 0))
    out += struct.pack("<I", zlib.crc32(bytes(out)))
    chunks = []
    for i in range(0, len(records), chunk_every):
        part = records[i:i + chunk_every]
        payload = b"".join(struct.pack("<BxxxIq", s, len(b), st) + b for s, st, b in part)
        head = struct.pack("<IIIIqqI", 0x4B4E4843, 1, len(payload), len(part), min(p[1] for p in part),
                           max(p[1] for p in part), zlib.crc32(payload))
        chunks.append((len(out), len(payload), len(part)))
        out += head + struct.pack("<I", zlib.crc32(head)) + payload
    if close:
        idx = struct.pack("<I", len(chunks)) + b"".join(struct.pack("<QIIqq", o, n, k, 0, 0) for o, n, k in chunks)
        idx += struct.pack("<I", 9) + b"\0" * 32 * 9
        at = len(out)
        head = struct.pack("<IIIIqqI", 0x4B4E4843, 2, len(idx), len(chunks), 0, 0, zlib.crc32(idx))
        out += head + struct.pack("<I", zlib.crc32(head)) + idx
        foot = b"RCRECEND" + struct.pack("<QI", at, 0)
        out += foot + struct.pack("<I", zlib.crc32(foot))
    return bytes(out)


def meta(i):
    k, v = b"key%d" % i, b"value %d" % i
    return (8, 1000 * i, struct.pack("<qI", 1000 * i, len(k)) + k + struct.pack("<I", len(v)) + v)


class BadFiles(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="rc-bad-")
        self.addCleanup(shutil.rmtree, self.dir, True)

    def file(self, name, data):
        p = os.path.join(self.dir, name)
        with open(p, "wb") as f:
            f.write(data if isinstance(data, bytes) else data.encode())
        return p

    def assertClean(self, p, argv, codes=(1, 2)):
        """Exited with one of codes, not by a signal; stderr has one line saying what is wrong."""
        self.assertGreaterEqual(p.returncode, 0, "%s died by signal %d:\n%s" % (argv, -p.returncode, p.stderr))
        self.assertIn(p.returncode, codes, "%s exit %d:\n%s%s" % (argv, p.returncode, p.stdout, p.stderr))

    def test_recordings(self):
        good = rcrec([meta(i) for i in range(9)])
        p = self.file("good.rcrec", good)
        out = run([h.binary("rc-record"), "info", p])
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)  # the Python writer agrees with the reader
        self.assertIn("Meta", out.stdout)
        rng = random.Random(3)
        unreadable = {
            "empty": b"",
            "short": good[:20],
            "random": bytes(rng.randrange(256) for _ in range(5000)),
            "ply": b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
            "header-crc": good[:9] + b"\x07" + good[10:],
            "version-2": (lambda hd: hd + struct.pack("<I", zlib.crc32(hd)) + good[32:])(
                good[:8] + struct.pack("<I", 2) + good[12:28]),
        }
        for name, data in unreadable.items():
            f = self.file(name + ".rcrec", data)
            for argv in ([h.binary("rc-record"), "info", f], [h.binary("rc-replay"), f, "--fast"]):
                out = run(argv)
                self.assertClean(out, argv, codes=(2,))
                self.assertEqual(len(out.stderr.strip().splitlines()), 1, "%s: one line\n%s" % (name, out.stderr))
            out = run([h.binary("rc_load_file"), "recording", f])
            self.assertClean(out, name, codes=(1,))
        damaged = {
            "cut-in-chunk": good[:len(good) // 2],
            "cut-in-footer": good[:-5],
            "flipped-payload": good[:100] + bytes([good[100] ^ 0x20]) + good[101:],
            "garbage-tail": good + bytes(rng.randrange(256) for _ in range(3000)),
            "huge-length": good[:32] + struct.pack("<IIII", 0x4B4E4843, 1, 0xFFFFFFF0, 1) + good[48:],
            "zeros": good[:32] + b"\0" * (len(good) - 32),
        }
        for name, data in damaged.items():
            f = self.file(name + ".rcrec", data)
            argv = [h.binary("rc-record"), "info", f]
            out = run(argv)
            self.assertClean(out, argv, codes=(1,))
            self.assertIn("recovery  recovered", out.stdout, name)
            self.assertIn("lost", out.stdout, name)
            out = run([h.binary("rc_load_file"), "recording", f])
            self.assertClean(out, name, codes=(1,))

    def test_ply(self):
        head = "ply\nformat %s 1.0\nelement vertex %s\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
        cases = {
            "empty": b"",
            "not-ply": b"PNG\x89 this is not a cloud",
            "no-end-header": (head % ("ascii", "3")).replace("end_header\n", ""),
            "huge-count-binary": (head % ("binary_little_endian", "4000000000")).encode() + b"\0" * 24,
            "huge-count-ascii": (head % ("ascii", "999999999999")) + "1 2 3\n",
            "negative-count": (head % ("ascii", "-5")) + "1 2 3\n",
            "short-binary": (head % ("binary_little_endian", "10")).encode() + b"\0" * 50,
            "short-ascii": (head % ("ascii", "3")) + "1 2 3\n4 5\n",
            "not-numbers": (head % ("ascii", "1")) + "a b c\n",
            "bad-type": "ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n1\n",
            "bad-format": "ply\nformat ebcdic 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
            "list-in-vertex": "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar int x\nend_header\n1 5\n",
            "huge-list": "ply\nformat binary_little_endian 1.0\nelement vertex 0\nelement face 1\n"
                         "property list uint int vertex_indices\nend_header\n" + "\xff\xff\xff\x7f",
            "no-xyz": "ply\nformat ascii 1.0\nelement vertex 1\nproperty float q\nend_header\n1\n",
        }
        for name, data in cases.items():
            f = self.file(name + ".ply", data if isinstance(data, bytes) else data.encode("latin-1"))
            out = run([h.binary("rc_load_file"), "ply", f])
            self.assertClean(out, name, codes=(1,))
            self.assertIn("error: ", out.stderr, name)
            print("\n  %-18s %s" % (name, out.stderr.strip()[:150]), end="")

    def test_scenes(self):
        mat = "material wall rgb 0.8 0.8 0.8 temperature 20 emissivity 0.9 reflectivity 0.8\n"
        cases = {
            "empty": "",
            "binary": "\x00\x01\x02\xff" * 100,
            "no-scene-line": "version 1\nbox name a centre 0 0 0 size 1 1 1\n",
            "bad-number": "scene s\nversion 1\nbox name a centre 0 0 zero size 1 1 1\n",
            "nan": "scene s\nversion 1\nbox name a centre 0 0 nan size 1 1 1\n",
            "negative-size": "scene s\nversion 1\nbox name a centre 0 0 0 size -1 1 1\n",
            "huge": "scene s\nversion 1\n" + mat + "box name a centre 0 0 0 size 1e300 1e300 1e300 material wall\n",
            "unknown-word": "scene s\nversion 1\nteleporter name a\n",
            "missing-mesh": "scene s\nversion 1\n" + mat + "mesh name m file /nonexistent/m.ply material wall\n",
            "mesh-cut": "scene s\nversion 1\n" + mat + "mesh name m material wall\nvertex 0 0 0\n",
            "future-version": "scene s\nversion 99\n",
            "long-line": "scene s\nversion 1\nbox " + "x" * 2000000 + "\n",
        }
        accepted = []
        for name, text in cases.items():
            f = self.file(name + ".scene", text.encode("latin-1"))
            out = run([h.binary("rc_load_file"), "scene", f])
            self.assertClean(out, name, codes=(0, 1))
            if out.returncode == 0:
                accepted.append("%s (%s)" % (name, out.stdout.strip()))
            else:
                print("\n  %-14s %s" % (name, out.stderr.strip()[:150]), end="")
        print("\nscene files accepted: %s" % (accepted or "none"))
        # The simulator given a bad scene: one error line, exit 2 (a config error), promptly.
        f = os.path.join(self.dir, "nan.scene")
        argv = [h.binary("simulator"), os.path.join(h.ROOT, "etc", "simulator.conf"), "--Simulator.Scene=" + f,
                "--Simulator.Endpoints=tcp -h 127.0.0.1", "--CommonBehavior.Endpoints=tcp -h 127.0.0.1"]
        out = run(argv, cap=False)
        self.assertClean(out, argv)
        errors = [line for line in out.stderr.splitlines() if " error: " in line]
        self.assertEqual(len(errors), 1, out.stderr)
        self.assertIn("nan.scene", errors[0])
        # An empty file is a scene with no surfaces (the name comes from the file): accepted by design
        # of the scene format, reported. Anything else accepted is a bug.
        self.assertEqual([a for a in accepted if not a.startswith("empty ")], [], "bad scene files accepted")

    def test_configs(self):
        good = open(os.path.join(h.ROOT, "etc", "laser3d.conf")).read().replace(
            "Include=rigs/nodding.conf", "Include=%s/etc/rigs/nodding.conf" % h.ROOT)
        eps = "Laser3D.Endpoints=tcp -h 127.0.0.1\nLaser3DExt.Endpoints=tcp -h 127.0.0.1\n" \
              "CommonBehavior.Endpoints=tcp -h 127.0.0.1\n"
        cases = {
            "binary": "\x00\xff\xfe garbage \x01\n" * 50,
            "bad-integer": good + eps + "Laser3D.Period=fast\n",
            "bad-history": good + eps + "Laser3D.SweepHistory=1e99\n",
            "bad-driver": good + eps + "Laser3D.Driver=teleport\n",
            "bad-endpoint": good + "Laser3D.Endpoints=carrier-pigeon -p 1\n",
            "missing-include": good + eps + "Include=/nonexistent/rig.conf\n",
            "bad-rig": good + eps + "Rig.RobotFromHead=1 2 nan\n",
        }
        for name, text in cases.items():
            f = self.file(name + ".conf", text.encode("latin-1"))
            argv = [h.binary("laser3d"), f]
            out = run(argv, cap=False)
            self.assertClean(out, name)
            errors = [line for line in out.stderr.splitlines() if " error: " in line]
            self.assertEqual(len(errors), 1, "%s: %s" % (name, out.stderr[-2000:]))
            print("\n  %-16s %s" % (name, errors[0][:160]), end="")

    def test_busy_port(self):
        # An endpoint already in use (another process was quicker): the error, exit 2, not
        # std::terminate from an acquisition thread that was already running.
        import socket
        busy = socket.socket()
        busy.bind(("127.0.0.1", h.free_ports(1)[0]))
        busy.listen()
        self.addCleanup(busy.close)
        ep = "tcp -h 127.0.0.1 -p %d" % busy.getsockname()[1]
        for name in ("camera", "thermalcamera", "differentialrobot", "laser3d", "simulator"):
            argv = [h.binary(name), os.path.join(h.ROOT, "etc", name + ".conf"), "--CommonBehavior.Endpoints=" + ep]
            out = run(argv, cap=False)
            self.assertClean(out, name)
            errors = [line for line in out.stderr.splitlines() if " error: " in line]
            self.assertEqual(len(errors), 1, "%s: %s" % (name, out.stderr[-2000:]))
            self.assertIn("Address already in use", errors[0])
            self.assertIn("CommonBehavior", errors[0])


if __name__ == "__main__":
    unittest.main(verbosity=2)
