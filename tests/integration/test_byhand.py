"""The README's by-hand session, command for command: tools/rcnode, tools/rc run simulator,
tools/rc run laser3d, differentialrobot, camera and thermalcamera with the shipped configs (their
fixed ports), then the RoboComp-style client tests/integration/byhand_client.py, which drives the
base, takes a sweep, reads a camera image and a thermal frame. The fixed ports would clash with
anything else on this machine, so the session runs in a network namespace of its own (root and
`ip`); nothing else about the commands changes. Checked against the simulator's ground truth."""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rcharness as h  # noqa: E402

ROOT = h.ROOT
CLIENT = "/usr/bin/python3 tests/integration/byhand_client.py"


def readme_commands():
    """The by-hand commands as the README writes them: `a`, `b`, ... in its by-hand paragraph."""
    with open(os.path.join(ROOT, "README.md")) as f:
        text = f.read()
    para = text[text.index("Run by hand"):]
    para = para[:para.index("\n\n")]
    cmds = re.findall(r"`([^`]+)`", para)
    servers = [c for c in cmds if c.startswith("tools/")]
    clients = [c for c in cmds if c.startswith("/usr/bin/python3 ")]
    return servers, clients


def _skip_reason():
    if os.geteuid() != 0:
        return "a network namespace needs root (CI runs as root)"
    if not shutil.which("ip"):
        return "no `ip` (iproute2)"
    return None


SKIP = _skip_reason()


@unittest.skipIf(SKIP is not None, SKIP or "")
class ByHand(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.ns = "rc-byhand-%d" % os.getpid()
        cls.dir = tempfile.mkdtemp(prefix="rc-byhand-")
        cls.procs = []
        subprocess.run(["ip", "netns", "add", cls.ns], check=True, capture_output=True)
        subprocess.run(["ip", "netns", "exec", cls.ns, "ip", "link", "set", "lo", "up"], check=True)

    @classmethod
    def tearDownClass(cls):
        for _, p, _ in reversed(cls.procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for _, p, _ in reversed(cls.procs):
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        subprocess.run(["ip", "netns", "del", cls.ns], capture_output=True)
        shutil.rmtree(cls.dir, ignore_errors=True)

    def in_ns(self, cmd):
        return ["ip", "netns", "exec", self.ns, "sh", "-c", cmd]

    def start(self, cmd):
        log = os.path.join(self.dir, "%d.log" % len(self.procs))
        with open(log, "wb") as f:
            p = subprocess.Popen(self.in_ns(cmd), cwd=ROOT, stdout=f, stderr=subprocess.STDOUT,
                                 start_new_session=True)
        self.procs.append((cmd, p, log))

    def logs(self):
        out = []
        for cmd, p, log in self.procs:
            with open(log, "rb") as f:
                out.append("--- %s (%s):\n%s" % (cmd, "running" if p.poll() is None else "exit %s" % p.returncode,
                                                 f.read().decode("utf-8", "replace")[-1500:]))
        return "\n".join(out)

    def test_session(self):
        servers, clients = readme_commands()
        self.assertEqual(servers, ["tools/rcnode", "tools/rc run simulator", "tools/rc run laser3d",
                                   "tools/rc run differentialrobot", "tools/rc run camera",
                                   "tools/rc run thermalcamera"], "the README's by-hand commands")
        self.assertEqual(clients, [CLIENT])
        for cmd in servers:
            self.start(cmd)
            time.sleep(0.2)  # the order of the terminals; each component also waits for its peers
        r = subprocess.run(self.in_ns(clients[0]), cwd=ROOT, capture_output=True, text=True,
                           timeout=180 * h.TIME_SCALE)
        for cmd, p, _ in self.procs:
            self.assertIsNone(p.poll(), "%s exited:\n%s" % (cmd, self.logs()))
        self.assertEqual(r.returncode, 0, "client: %s\n%s\n%s" % (r.stdout, r.stderr, self.logs()))
        out = json.loads(r.stdout.strip().splitlines()[-1])
        print("\n" + json.dumps(out, indent=1))
        truth = self.truth()

        # The base: 200 mm/s straight ahead for 2 s (Robex accelerates at 0.6 m/s^2: 0.4 m, more
        # by the calls' latency),
        # RoboComp's z forward; the odometry agrees with the simulator's true pose to 3 % + 1 cm
        # (encoder and gyro noise over well under a metre).
        b = out["base"]
        self.assertFalse(b["isMoving"])
        self.assertGreater(b["z"], 300.0)
        self.assertLess(b["z"], 550.0)
        self.assertLess(abs(b["x"]), 15.0)
        self.assertAlmostEqual(b["z"], 1000.0 * truth["x"], delta=0.03 * b["z"] + 10.0)
        # The sweep: one nod over -0.5..0.5 rad, 1081 beams a line, the room around the robot.
        lz = out["laser"]
        self.assertEqual(lz["nScans"], 1)
        self.assertEqual(lz["maxMeasures"], 1081)
        self.assertEqual(lz["measures"] % 1081, 0)
        self.assertGreaterEqual(lz["measures"] // 1081, 30)
        self.assertLess(lz["tilt_min"], -0.49)
        self.assertGreater(lz["tilt_max"], 0.49)
        self.assertGreater(lz["returns"], 0.9 * lz["measures"], "a closed room returns nearly every beam")
        self.assertTrue(500 < lz["median_range_mm"] < 6000, lz)
        # The RGB camera: RoboComp's 640 x 480 RGB, a rendered scene (not one colour).
        cz = out["camera"]
        self.assertEqual((cz["width"], cz["height"], cz["depth"], cz["bytes"]), (640, 480, 3, 640 * 480 * 3))
        self.assertGreater(cz["distinct_bytes"], 20)
        # The thermal camera: 320 x 240 in degC; lab-room air is ~20 degC.
        tz = out["thermal"]
        self.assertEqual(tz["pixels"], tz["width"] * tz["height"])
        self.assertEqual(tz["pixels"], 320 * 240)
        self.assertTrue(12.0 < tz["median_c"] < 28.0, tz)
        self.assertTrue(tz["min_c"] > -20 and tz["max_c"] < 100, tz)

    def truth(self):
        """The robot's true pose from the simulator's SimControl (ground truth, not a RoboComp call)."""
        code = ("import sys; sys.path.insert(0, 'tests/integration'); import json, rcharness as h; h.load_slice(); "
                "import rc, Ice; ic = Ice.initialize(); "
                "sc = rc.simhw.SimControlPrx.uncheckedCast(ic.stringToProxy('simcontrol:tcp -h 127.0.0.1 -p 11000')); "
                "T = sc.getRobotPose(sc.getStatus().nowUs); print(json.dumps({'x': T.tx, 'y': T.ty})); ic.destroy()")
        r = subprocess.run(self.in_ns("/usr/bin/python3 -c \"%s\"" % code), cwd=ROOT, capture_output=True,
                           text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    unittest.main(verbosity=2)
