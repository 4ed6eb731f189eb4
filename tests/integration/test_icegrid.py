"""IceGrid deploys a robot.xml-like deployment across two hosts, made here as two network namespaces.

Namespace rc-board-PID (10.231.X.Y+1) runs an icegridnode "board"; rc-desk-PID (10.231.X.Y+2) runs
icegridregistry and an icegridnode "desktop". They are joined by a veth pair; neither has any other
network. tools/icegrid/deploy_icegrid.py turns the deployment file into an IceGrid application
(simulator and laser3d on board, rcnode on desktop), icegridadmin adds it and starts the servers.
Then, from the desktop namespace, rc-grab-sweep takes a sweep from the board's laser3d, and a client
subscribed to LaserLines on the desktop's rcnode receives the board's lines. Every process and both
namespaces are removed at the end, also on failure. Needs root and `ip`; skipped otherwise."""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

ROOT = h.ROOT
GEN = os.path.join(ROOT, "tools", "icegrid", "deploy_icegrid.py")
PY = sys.executable
USER = ["--IceGridAdmin.Username=rc", "--IceGridAdmin.Password=rc"]

DEPLOYMENT = """<?xml version="1.0" encoding="UTF-8"?>
<!-- etc/deploy/robot.xml with the simulated hardware on the board, endpoints on the namespaces' addresses -->
<rcmanager>
 <node alias="rcnode" endpoint="IceStorm/TopicManager:tcp -h {D} -p 9999">
  <workingDir path="$RC_ROOT" />
  <upCommand command="tools/rcnode '--IceStorm.TopicManager.Endpoints=tcp -h {D} -p 9999' '--IceStorm.Publish.Endpoints=tcp -h {D} -p 9998'" />
  <downCommand command="" />
  <configFile path="etc/rcnode.conf" />
  <host value="desktop" />
 </node>
 <node alias="simulator" endpoint="commonbehavior:tcp -h {B} -p 11100">
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/simulator etc/simulator.conf '--Simulator.Endpoints=tcp -h {B} -p 11000' '--CommonBehavior.Endpoints=tcp -h {B} -p 11100' --Simulator.Camera.Enabled=false --Simulator.Thermal.Enabled=false --Simulator.Robot=robex --Simulator.TimeScale={TS}" />
  <downCommand command="" />
  <configFile path="etc/simulator.conf" />
  <host value="board" />
 </node>
 <node alias="differentialrobot" endpoint="commonbehavior:tcp -h {B} -p 11008">
  <dependence alias="rcnode" />
  <dependence alias="simulator" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/differentialrobot etc/differentialrobot.conf '--DifferentialRobot.Endpoints=tcp -h {B} -p 10008' '--GenericBase.Endpoints=tcp -h {B} -p 10009' '--CommonBehavior.Endpoints=tcp -h {B} -p 11008' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h {D} -p 9999' '--SimBaseProxy=simbase:tcp -h {B} -p 11000'" />
  <downCommand command="" />
  <configFile path="etc/differentialrobot.conf" />
  <host value="board" />
 </node>
 <node alias="fusion" endpoint="commonbehavior:tcp -h {D} -p 11010">
  <dependence alias="rcnode" />
  <dependence alias="laser3d" />
  <dependence alias="differentialrobot" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/fusion etc/fusion.conf '--Fusion.Endpoints=tcp -h {D} -p 10010' '--Subscriptions.Endpoints=tcp -h {D}' '--CommonBehavior.Endpoints=tcp -h {D} -p 11010' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h {D} -p 9999' '--Laser3DExtProxy=laser3dext:tcp -h {B} -p 10004' --Fusion.WaitTimeout=1" />
  <downCommand command="" />
  <configFile path="etc/fusion.conf" />
  <host value="desktop" />
 </node>
 <node alias="laser3d" endpoint="commonbehavior:tcp -h {B} -p 11003">
  <dependence alias="rcnode" />
  <dependence alias="simulator" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/laser3d etc/laser3d.conf '--Laser3D.Endpoints=tcp -h {B} -p 10003' '--Laser3DExt.Endpoints=tcp -h {B} -p 10004' '--CommonBehavior.Endpoints=tcp -h {B} -p 11003' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h {D} -p 9999' '--SimLaserProxy=simlaser:tcp -h {B} -p 11000' '--SimActuatorProxy=simactuator:tcp -h {B} -p 11000'" />
  <downCommand command="" />
  <configFile path="etc/laser3d.conf" />
  <host value="board" />
 </node>
</rcmanager>
"""

# Runs inside the desktop namespace (the test process itself stays in the root namespace).
CLIENT = textwrap.dedent("""
    import json, sys, threading, time
    sys.path.insert(0, %r)
    import rcharness as h
    h.load_slice()
    import Ice, IceStorm, rc
    ic = h.communicator()
    mode = sys.argv[1]
    try:
        if mode == "ping":
            prx = ic.stringToProxy(sys.argv[2]).ice_timeout(500)
            t0 = time.time()
            while True:
                try:
                    prx.ice_ping()
                    break
                except Ice.Exception as e:
                    if time.time() - t0 > float(sys.argv[3]):
                        print(json.dumps({"ok": False, "error": str(e)}))
                        sys.exit(1)
                    time.sleep(0.1)
            print(json.dumps({"ok": True, "after_s": time.time() - t0}))
        elif mode == "ready":
            ext = rc.Laser3DExtPrx.uncheckedCast(ic.stringToProxy(sys.argv[2]).ice_timeout(1000))
            t0 = time.time()
            while True:
                try:
                    if ext.getStatus().hardwareOk:
                        break
                except Ice.Exception:
                    pass
                if time.time() - t0 > float(sys.argv[3]):
                    print(json.dumps({"ok": False}))
                    sys.exit(1)
                time.sleep(0.1)
            print(json.dumps({"ok": True}))
        elif mode == "lines":
            tm_text, ext_text, host = sys.argv[2], sys.argv[3], sys.argv[4]
            lines, lock = [], threading.Lock()
            class Counter(rc.LaserLineTopic):
                def pushLine(self, line, current=None):
                    with lock:
                        lines.append((line.seq, len(line.rangesM)))
            adapter = ic.createObjectAdapterWithEndpoints("", "tcp -h " + host)
            sub = adapter.addWithUUID(Counter())
            adapter.activate()
            tm = IceStorm.TopicManagerPrx.checkedCast(ic.stringToProxy(tm_text))
            try:
                topic = tm.retrieve("LaserLines")
            except IceStorm.NoSuchTopic:
                topic = tm.create("LaserLines")
            topic.subscribeAndGetPublisher({"reliability": "ordered"}, sub)
            ext = rc.Laser3DExtPrx.uncheckedCast(ic.stringToProxy(ext_text))
            ext.sweep(-0.6, 0.6, 1.0, False, 0)
            t0 = time.time()
            while time.time() - t0 < 10:
                with lock:
                    if len(lines) >= 40:
                        break
                time.sleep(0.05)
            ext.stop()
            topic.unsubscribe(sub)
            with lock:
                got = list(lines)
            print(json.dumps({"ok": len(got) >= 40, "lines": len(got),
                              "beams": sorted(set(b for _, b in got)),
                              "seq_ordered": all(b[0] > a[0] for a, b in zip(got, got[1:]))}))
        elif mode == "fused":
            # One sweep on the board's laser, fused by the desktop's fusion (no cameras here: geometry
            # and odometry only), fetched from fusion.
            fusion = rc.FusionPrx.uncheckedCast(ic.stringToProxy(sys.argv[2]).ice_timeout(20000))
            ext = rc.Laser3DExtPrx.uncheckedCast(ic.stringToProxy(sys.argv[3]))
            n0 = fusion.getStatus().sweepsFused
            ext.sweep(-0.5, 0.5, 1.0, True, 1)
            t0 = time.time()
            st = fusion.getStatus()
            while st.sweepsFused <= n0 and time.time() - t0 < 30 * h.TIME_SCALE:
                time.sleep(0.2)
                st = fusion.getStatus()
            sw = fusion.getLastSweep() if st.sweepsFused > n0 else None
            print(json.dumps({"ok": sw is not None and sw.points > 1000, "points": sw.points if sw else 0,
                              "lines": st.linesReceived, "odometry": st.odometryReceived,
                              "error": st.lastError}))
    finally:
        ic.destroy()
""") % os.path.dirname(os.path.abspath(__file__))


def _skip_reason():
    if os.geteuid() != 0:
        return "network namespaces need root"
    if not shutil.which("ip"):
        return "no `ip` (iproute2)"
    for t in ("icegridregistry", "icegridnode", "icegridadmin", "icebox"):
        if not shutil.which(t):
            return "%s is not installed (Debian package zeroc-icegrid / zeroc-icebox)" % t
    for b in ("laser3d", "simulator", "rc-grab-sweep", "fusion", "differentialrobot"):
        if not os.path.exists(os.path.join(h.build_dir(), "bin", b)):
            return "%s is not built" % b
    probe = "rc-probe-%d" % os.getpid()
    r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if r.returncode != 0:
        return "cannot make a network namespace: " + r.stderr.strip()
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


def run(argv, check=True, timeout=30, **kw):
    r = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, **kw)
    if check and r.returncode != 0:
        raise RuntimeError("%s: exit %d\n%s%s" % (" ".join(argv), r.returncode, r.stdout, r.stderr))
    return r


class Namespaces:
    """Two namespaces joined by a veth pair; processes started in them; all removed by close()."""

    def __init__(self):
        pid = os.getpid()
        self.board, self.desk = "rc-board-%d" % pid, "rc-desk-%d" % pid
        x, y = pid % 250 + 1, 4 * ((pid // 250) % 63)
        self.B, self.D = "10.231.%d.%d" % (x, y + 1), "10.231.%d.%d" % (x, y + 2)
        self.vb, self.vd = "rcb%d" % (pid % 10**7), "rcd%d" % (pid % 10**7)
        self.procs = []
        self.made = []
        self.dir = tempfile.mkdtemp(prefix="rc-icegrid-")

    def up(self):
        for ns in (self.board, self.desk):
            run(["ip", "netns", "add", ns])
            self.made.append(ns)
        run(["ip", "link", "add", self.vb, "type", "veth", "peer", "name", self.vd])
        try:
            run(["ip", "link", "set", self.vb, "netns", self.board])
            run(["ip", "link", "set", self.vd, "netns", self.desk])
        except RuntimeError:
            subprocess.run(["ip", "link", "del", self.vb], capture_output=True)
            raise
        for ns, dev, addr in ((self.board, self.vb, self.B), (self.desk, self.vd, self.D)):
            run(self.ns(ns, "ip", "link", "set", "lo", "up"))
            run(self.ns(ns, "ip", "addr", "add", addr + "/30", "dev", dev))
            run(self.ns(ns, "ip", "link", "set", dev, "up"))

    def ns(self, name, *argv):
        return ["ip", "netns", "exec", name] + list(argv)

    def start(self, name, ns, argv):
        log = open(os.path.join(self.dir, name + ".log"), "ab")
        p = subprocess.Popen(self.ns(ns, *argv), stdout=log, stderr=subprocess.STDOUT, cwd=ROOT,
                             start_new_session=True)
        log.close()
        self.procs.append((name, p))
        return p

    def log(self, name):
        try:
            with open(os.path.join(self.dir, name), "rb") as f:
                return f.read().decode("utf-8", "replace")
        except OSError:
            return ""

    def logs(self):
        out = []
        for root, _, files in os.walk(self.dir):
            for f in sorted(files):
                if f.endswith((".log", ".out", ".err")):
                    text = self.log(os.path.relpath(os.path.join(root, f), self.dir))
                    out.append("--- %s:\n%s" % (f, text[-2000:]))
        return "\n".join(out)

    def close(self):
        # The nodes stop their servers on SIGTERM; then whatever is left in the namespaces is killed.
        for name, p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for name, p in reversed(self.procs):
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for ns in self.made:
            for _ in range(50):
                r = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True)
                pids = [int(x) for x in r.stdout.split()]
                if not pids:
                    break
                for pid in pids:
                    try:
                        os.kill(pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                time.sleep(0.1)
        for ns in self.made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        self.made = []
        shutil.rmtree(self.dir, ignore_errors=True)


SKIP = _skip_reason()


@unittest.skipIf(SKIP is not None, SKIP or "")
class IceGridTwoHosts(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.n = n = Namespaces()
        cls.addClassCleanup(n.close)
        try:
            cls._deploy(n)
        except Exception as e:
            raise RuntimeError("%s\n%s" % (e, n.logs())) from e

    @classmethod
    def admin(cls, *cmd, check=True, timeout=30):
        n = cls.n
        return run(n.ns(n.desk, "icegridadmin", "--Ice.Default.Locator=IceGrid/Locator:tcp -h %s -p 4061" % n.D,
                        *USER, "-e", " ".join(cmd)), check=check, timeout=timeout)

    @classmethod
    def client(cls, *args, timeout=40):
        timeout *= h.TIME_SCALE
        n = cls.n
        path = os.path.join(n.dir, "client.py")
        if not os.path.exists(path):
            with open(path, "w") as f:
                f.write(CLIENT)
        r = run(n.ns(n.desk, PY, path, *args), check=False, timeout=timeout,
                env=dict(os.environ, RC_BUILD_DIR=h.build_dir()))
        try:
            return json.loads(r.stdout.strip().splitlines()[-1])
        except (ValueError, IndexError):
            raise RuntimeError("client %s: exit %d\n%s%s" % (args, r.returncode, r.stdout, r.stderr))

    @classmethod
    def _deploy(cls, n):
        n.up()
        d = n.dir
        for sub in ("registry", "node-desktop", "node-board", "out-desktop", "out-board"):
            os.makedirs(os.path.join(d, sub))
        n.start("registry", n.desk, [
            "icegridregistry", "--Ice.Config=" + os.path.join(ROOT, "etc", "icegrid", "registry.conf"),
            "--IceGrid.Registry.Client.Endpoints=tcp -h %s -p 4061" % n.D,
            "--IceGrid.Registry.Server.Endpoints=tcp -h %s" % n.D,
            "--IceGrid.Registry.Internal.Endpoints=tcp -h %s" % n.D,
            "--IceGrid.Registry.LMDB.Path=" + os.path.join(d, "registry")])
        cls.client("ping", "IceGrid/Locator:tcp -h %s -p 4061" % n.D, "15")
        for node, ns, addr in (("desktop", n.desk, n.D), ("board", n.board, n.B)):
            n.start("node-" + node, ns, [
                "icegridnode", "--Ice.Config=" + os.path.join(ROOT, "etc", "icegrid", "node.conf"),
                "--IceGrid.Node.Name=" + node, "--IceGrid.Node.Endpoints=tcp -h " + addr,
                "--IceGrid.Node.Data=" + os.path.join(d, "node-" + node),
                "--IceGrid.Node.Output=" + os.path.join(d, "out-" + node),
                "--Ice.Default.Locator=IceGrid/Locator:tcp -h %s -p 4061" % n.D])
        t0 = time.time()
        while True:
            ok = all(cls.admin("node", "ping", node, check=False).stdout.strip().endswith("up")
                     for node in ("desktop", "board"))
            if ok:
                break
            if time.time() - t0 > 20:
                raise RuntimeError("the IceGrid nodes did not register:\n" + cls.admin("node", "list", check=False).stdout)
            time.sleep(0.2)
        src = os.path.join(d, "robot-ns.xml")
        with open(src, "w") as f:
            f.write(DEPLOYMENT.format(B=n.B, D=n.D, TS="%g" % (1.0 / h.TIME_SCALE)))
        cls.app = os.path.join(d, "robot-ns.icegrid.xml")
        run([PY, GEN, src, "--out", cls.app, "--name", "robot", "--build-dir", h.build_dir()])
        cls.admin("application", "add", "'%s'" % cls.app)
        # IceGrid starts what it is told; the generated description gives the dependency order.
        cls.admin("server", "start", "rcnode")
        r = cls.client("ping", "IceStorm/TopicManager:tcp -h %s -p 9999" % n.D, "15")
        if not r["ok"]:
            raise RuntimeError("rcnode did not answer: %s" % r)
        cls.admin("server", "start", "simulator")
        r = cls.client("ping", "simcontrol:tcp -h %s -p 11000" % n.B, "15")
        if not r["ok"]:
            raise RuntimeError("simulator did not answer: %s" % r)
        cls.admin("server", "start", "laser3d")
        r = cls.client("ready", "laser3dext:tcp -h %s -p 10004" % n.B, "20")
        if not r["ok"]:
            raise RuntimeError("laser3d hardware not ready: %s" % r)
        cls.admin("server", "start", "differentialrobot")
        cls.admin("server", "start", "fusion")
        r = cls.client("ping", "fusion:tcp -h %s -p 10010" % n.D, "20")
        if not r["ok"]:
            raise RuntimeError("fusion did not answer: %s" % r)

    def test_0_shipped_robot_xml_gives_two_nodes(self):
        out = run([PY, GEN, os.path.join(ROOT, "etc", "deploy", "robot.xml")]).stdout
        app = ET.fromstring(out).find("application")
        nodes = {nd.get("name"): [s.get("id") for s in nd.findall("server")] for nd in app.findall("node")}
        self.assertEqual(nodes, {"desktop": ["rcnode", "fusion", "mapper", "novelty"],
                                 "board": ["laser3d", "camera", "thermalcamera", "differentialrobot"]})
        opts = [o.text for o in app.find("node[@name='board']/server").findall("option")]
        self.assertEqual(opts[0], "-c")
        self.assertTrue(opts[1].startswith("exec $RC_BUILD_DIR/bin/laser3d etc/laser3d.conf"), opts)
        # An invalid file: exit 2, the node named.
        bad = os.path.join(self.n.dir, "bad.xml")
        with open(bad, "w") as f:
            f.write('<rcmanager><node alias="a" endpoint="x:tcp"><dependence alias="zz"/></node></rcmanager>')
        r = run([PY, GEN, bad], check=False)
        self.assertEqual(r.returncode, 2)
        self.assertIn("node 'a' depends on 'zz'", r.stderr)

    def test_1_servers_run_on_their_hosts(self):
        n = self.n
        for server, ns in (("rcnode", n.desk), ("simulator", n.board), ("laser3d", n.board)):
            self.assertEqual(self.admin("server", "state", server).stdout.split()[0], "active", server)
            pid = int(self.admin("server", "pid", server).stdout.strip())
            where = run(["ip", "netns", "identify", str(pid)]).stdout.strip()
            self.assertEqual(where, ns, "%s (pid %d) runs in namespace %r" % (server, pid, where))
            with open("/proc/%d/cmdline" % pid, "rb") as f:
                exe = os.path.basename(f.read().split(b"\0")[0].decode())
            self.assertIn(exe, {"rcnode": ("icebox",), "simulator": ("simulator",), "laser3d": ("laser3d",)}[server])
        print("\n  IceGrid nodes: %s" % " ".join(self.admin("node", "list").stdout.split()), file=sys.stderr)

    def test_2_sweep_from_board_received_on_desktop(self):
        n = self.n
        ply = os.path.join(n.dir, "sweep.ply")
        r = run(n.ns(n.desk, os.path.join(h.build_dir(), "bin", "rc-grab-sweep"),
                     "--proxy", "laser3dext:tcp -h %s -p 10004" % n.B, "--out", ply,
                     "--min", "-0.5", "--max", "0.5", "--speed", "1.0", "--timeout", "%g" % (20 * h.TIME_SCALE)),
                check=False, timeout=40 * h.TIME_SCALE)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr + n.logs())
        with open(ply, "rb") as f:
            head = f.read(2000).split(b"end_header")[0].decode("ascii", "replace")
        vertices = [int(l.split()[2]) for l in head.splitlines() if l.startswith("element vertex")]
        self.assertTrue(vertices and vertices[0] > 1000, head)
        print("\n  sweep: laser3d on %s (%s) -> rc-grab-sweep on %s (%s): %d points" %
              (n.board, n.B, n.desk, n.D, vertices[0]), file=sys.stderr)

    def test_3_laserlines_from_board_on_desktop_rcnode(self):
        n = self.n
        r = self.client("lines", "IceStorm/TopicManager:tcp -h %s -p 9999" % n.D,
                        "laser3dext:tcp -h %s -p 10004" % n.B, n.D)
        self.assertTrue(r["ok"], r)
        self.assertTrue(r["seq_ordered"], r)
        self.assertEqual(r["beams"], [1081], r)
        print("\n  LaserLines on the desktop's rcnode: %d lines from the board" % r["lines"], file=sys.stderr)

    def test_5_sweep_taken_on_board_fused_on_desktop(self):
        n = self.n
        r = self.client("fused", "fusion:tcp -h %s -p 10010" % n.D, "laser3dext:tcp -h %s -p 10004" % n.B)
        self.assertTrue(r["ok"], str(r) + n.logs())
        self.assertGreater(r["odometry"], 0, r)
        print("\n  fused on %s (%s): %d points of a sweep taken on %s" % (n.desk, n.D, r["points"], n.board),
              file=sys.stderr)

    def test_4_icegrid_stops_and_restarts_laser3d(self):
        self.admin("server", "stop", "laser3d")
        self.assertEqual(self.admin("server", "state", "laser3d").stdout.split()[0], "inactive")
        r = self.client("ping", "laser3dext:tcp -h %s -p 10004" % self.n.B, "0.5")
        self.assertFalse(r["ok"], "laser3d still answers after server stop")
        self.admin("server", "start", "laser3d")
        r = self.client("ready", "laser3dext:tcp -h %s -p 10004" % self.n.B, "20")
        self.assertTrue(r["ok"])


if __name__ == "__main__":
    unittest.main()
