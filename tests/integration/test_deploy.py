"""rc-deploy (tools/rc up|down|status|supervise) over real processes: rcnode, the simulator and
laser3d started from a deployment file on free ports, checked over Ice as a client would."""
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
from xml.sax.saxutils import quoteattr

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402

h.load_slice()
import RoboCompCommonBehavior  # noqa: E402

# RoboComp's rcmanager format with what rc-deploy does not use: generalInformation settings,
# unknown attributes and elements, comments, a commented-out dependence, <group>, <ip>.
ROBOCOMP_XML = """<?xml version="1.0" encoding="UTF-8"?>

<rcmanager>

 <generalInformation>
  <editor path="kate" dock="false" />
  <timeouts fixed="1000.0" blink="300.0" />
  <clicks switch="2.0" interval="400.0" />
  <graph alpha="80.0" active="true" scale="200.0" />
  <graphTiming idletime="1000.0" focustime="500.0" fasttime="10.0" fastperiod="2000.0" />
  <simulation hookes="0.07" springlength="0.5" friction="0.4" step="0.5" fieldforce="20000.0" />
  <futureSetting mode="x" />
 </generalInformation>

 <node alias="IS" endpoint="IceStorm/TopicManager:default -h localhost -p 9999" owner="lab">
  <workingDir path="/home/robocomp/robocomp/components/robocomp-shelly/etc/" />
  <upCommand command="rcremote localhost IS /home/robocomp/robocomp/components/robocomp-shelly/etc/ rcnode" />
  <downCommand command="killall -9 icebox" />
  <configFile path="/home/robocomp/robocomp/components/robocomp-shelly/etc/ursus.conf" />
  <xpos value="-33.3822960423" />
  <ypos value="110.810105369" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <!-- the laser, on the robot -->
 <node alias="laser" endpoint="laser:tcp -h 10.0.30.33 -p 10003">
  <dependence alias="IS" />
  <!--dependence alias="slam" /-->
  <group name="sensors"/>
  <workingDir path="/home/robocomp/" />
  <upCommand command="rcremote 10.0.30.33 lsr /home/robocomp/ ./bin/hokuyo --Ice.Config=laser.conf &gt; /dev/null 2&gt;&amp;1" />
  <downCommand command="rcremote 10.0.30.33 X / killall -9 hokuyo" />
  <configFile path="kate /home/robocomp/etc/laser.conf" />
  <xpos value="-58.9459112171"/><ypos value="158.018709079"/>
  <radius value="13.0" />
  <ip value="10.0.30.33"/>
  <calibration file="laser.yml"><offset x="0.1" y="0" z="0.3"/>text kept</calibration>
 </node>

 <node alias="js" endpoint="joystick:tcp -h localhost -p 10002">
  <dependence alias="laser" />
  <dependence alias="IS" />
  <workingDir path="/home/robocomp/" />
  <upCommand command="./bin/joystickOmniComp --Ice.Config=joystick.conf" />
  <downCommand command="killall -9 joystickOmniComp" />
  <configFile path="" />
  <xpos value="-185.691178623" />
  <ypos value="162.195272272" />
  <radius value="10.0" />
  <color value="#3333FF" />
 </node>

</rcmanager>
"""


def tree(e):
    """An element as nested tuples: tag, attributes, stripped text and tail, children."""
    return (e.tag, dict(e.attrib), (e.text or "").strip(), (e.tail or "").strip(), [tree(c) for c in e])


def cmdline(pid):
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            return f.read().replace(b"\0", b" ").decode("utf-8", "replace")
    except OSError:
        return ""


def proc_stat(pid):
    """(state, pgrp, comm) of a process, or None."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            s = f.read()
    except OSError:
        return None
    comm = s[s.index("(") + 1:s.rindex(")")]
    fields = s[s.rindex(")") + 2:].split()
    return fields[0], int(fields[2]), comm


def live_pids():
    for d in os.listdir("/proc"):
        if d.isdigit():
            st = proc_stat(int(d))
            if st and st[0] not in ("Z", "X"):
                yield int(d), st


class Deploy:
    """A deployment file for rcnode, simulator and laser3d on free ports, with its own out dir."""

    def __init__(self, laser_command=None, extra_nodes=""):
        self.dir = tempfile.mkdtemp(prefix="rc-deploy-")
        self.out = os.path.join(self.dir, "out")
        (self.tm, self.pub, self.sim, self.sim_cb, self.l3d, self.l3dx, self.l3d_cb) = h.free_ports(7)
        self.ic = h.communicator()
        self.supervisor = None
        self.sup_log = os.path.join(self.dir, "supervise.out")
        self.seen_groups = set()
        rcnode_conf = os.path.join(self.dir, "rcnode.conf")
        with open(os.path.join(h.ROOT, "etc", "rcnode.conf")) as f:
            text = f.read().replace("-p 9999", "-p %d" % self.tm).replace("-p 9998", "-p %d" % self.pub)
        with open(rcnode_conf, "w") as f:
            f.write(text)
        ep = self.ep
        # The small scene: these tests are about processes, not about what the laser sees.
        sim_cmd = ("$RC_BUILD_DIR/bin/simulator etc/simulator.conf '--Simulator.Endpoints=%s' "
                   "'--CommonBehavior.Endpoints=%s' --Simulator.Scene=scenes/test-box.scene"
                   % (ep(self.sim), ep(self.sim_cb)))
        laser_cmd = laser_command or (
            "$RC_BUILD_DIR/bin/laser3d etc/laser3d.conf '--Laser3D.Endpoints=%s' '--Laser3DExt.Endpoints=%s' "
            "'--CommonBehavior.Endpoints=%s' '--TopicManager.Proxy=%s' '--SimLaserProxy=simlaser:%s' "
            "'--SimActuatorProxy=simactuator:%s'"
            % (ep(self.l3d), ep(self.l3dx), ep(self.l3d_cb), self.endpoint("rcnode"), ep(self.sim), ep(self.sim)))
        nodes = [("rcnode", self.endpoint("rcnode"), [], "tools/rcnode '--Ice.Config=%s'" % rcnode_conf),
                 ("simulator", self.endpoint("simulator"), [], sim_cmd),
                 ("laser3d", self.endpoint("laser3d"), ["rcnode", "simulator"], laser_cmd)]
        # laser3d first in the file: the order comes from the dependencies, not from the file.
        nodes = [nodes[2], nodes[0], nodes[1]]
        body = ""
        for alias, endpoint, deps, cmd in nodes:
            body += ' <node alias="%s" endpoint=%s>\n' % (alias, quoteattr(endpoint))
            body += "".join('  <dependence alias="%s" />\n' % d for d in deps)
            body += ('  <workingDir path="$RC_ROOT" />\n  <upCommand command=%s />\n  <downCommand command="" />\n'
                     '  <configFile path="" />\n </node>\n' % quoteattr(cmd))
        self.file = os.path.join(self.dir, "deploy.xml")
        with open(self.file, "w") as f:
            f.write('<?xml version="1.0" encoding="UTF-8"?>\n<rcmanager>\n%s%s</rcmanager>\n' % (body, extra_nodes))

    def ep(self, port):
        return "tcp -h 127.0.0.1 -p %d" % port

    def endpoint(self, alias):
        if alias == "rcnode":
            return "IceStorm/TopicManager:" + self.ep(self.tm)
        return "commonbehavior:" + self.ep({"simulator": self.sim_cb, "laser3d": self.l3d_cb}[alias])

    def answers(self, alias):
        try:
            self.ic.stringToProxy(self.endpoint(alias)).ice_timeout(500).ice_ping()
            return True
        except Ice.Exception:
            return False

    def time_awake(self, alias):
        cb = RoboCompCommonBehavior.CommonBehaviorPrx.uncheckedCast(
            self.ic.stringToProxy(self.endpoint(alias)).ice_timeout(1000))
        return cb.timeAwake()

    def env(self):
        return dict(os.environ, RC_ROOT=h.ROOT, RC_BUILD_DIR=h.build_dir())

    def run(self, cmd, *args, timeout=90):
        argv = [h.binary("rc-deploy"), cmd, self.file, "--out", self.out] + list(args)
        r = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=self.env())
        self.note_groups()
        return r

    def start_supervisor(self, *args):
        argv = [h.binary("rc-deploy"), "supervise", self.file, "--out", self.out] + list(args)
        self.sup_out = open(self.sup_log, "wb")
        self.supervisor = subprocess.Popen(argv, stdout=self.sup_out, stderr=subprocess.STDOUT, env=self.env(),
                                           start_new_session=True)

    def supervisor_text(self):
        with open(self.sup_log, "rb") as f:
            return f.read().decode("utf-8", "replace")

    def records(self):
        """alias -> pid of the process group rc-deploy recorded."""
        run = os.path.join(self.out, "run")
        out = {}
        if os.path.isdir(run):
            for name in os.listdir(run):
                if name.endswith(".pid"):
                    with open(os.path.join(run, name)) as f:
                        m = re.search(r"^pid=(\d+)$", f.read(), re.M)
                    if m:
                        out[name[:-4]] = int(m.group(1))
        self.seen_groups.update(out.values())
        return out

    def note_groups(self):
        self.records()

    def component_pid(self, alias, comm):
        """The pid of the binary named comm inside alias's recorded process group."""
        pg = self.records()[alias]
        pids = [pid for pid, st in live_pids() if st[1] == pg and st[2] == comm]
        if not pids:
            raise AssertionError("no %s process in group %d" % (comm, pg))
        return pids[0]

    def ours(self):
        """Live processes this test started: their command lines name its dir or its ports."""
        ports = "|".join(str(p) for p in (self.tm, self.sim, self.sim_cb, self.l3d, self.l3dx, self.l3d_cb))
        mark = re.compile(r"%s|-p (%s)(?!\d)" % (re.escape(self.dir), ports))
        me = os.getpid()
        return [(pid, cmdline(pid)) for pid, _ in live_pids() if pid != me and mark.search(cmdline(pid))]

    def wait_for(self, cond, timeout, what):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if cond():
                return time.time() - t0
            time.sleep(0.05)
        raise AssertionError("timed out after %.1f s waiting for %s" % (timeout, what))

    def close(self):
        try:
            if self.supervisor is not None and self.supervisor.poll() is None:
                self.supervisor.send_signal(signal.SIGTERM)
                try:
                    self.supervisor.wait(10)
                except subprocess.TimeoutExpired:
                    self.supervisor.kill()
                    self.supervisor.wait()
            try:
                self.run("down", "--grace", "3", timeout=60)
            except Exception:  # noqa: BLE001 -- whatever happened, the kill below still runs
                pass
            for pg in self.seen_groups:
                if any(st[1] == pg for _, st in live_pids()):
                    try:
                        os.killpg(pg, signal.SIGKILL)
                    except OSError:
                        pass
            for pid, _ in self.ours():
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
        finally:
            if self.supervisor is not None:
                self.sup_out.close()
            self.ic.destroy()
            shutil.rmtree(self.dir, ignore_errors=True)


def status_rows(text):
    """alias -> dict of the status table's columns (separated by two or more spaces); the summary
    lines below the table have one column and are skipped."""
    lines = text.strip().splitlines()
    head = re.split(r"\s{2,}", lines[0].strip())
    rows = {}
    for line in lines[1:]:
        cols = re.split(r"\s{2,}", line.strip())
        if len(cols) == len(head):
            rows[cols[0]] = dict(zip(head, cols))
    return rows


class DeploymentFile(unittest.TestCase):
    def test_robocomp_file_round_trip(self):
        d = tempfile.mkdtemp(prefix="rc-deploy-")
        self.addCleanup(shutil.rmtree, d, True)
        src, dst = os.path.join(d, "robocomp.xml"), os.path.join(d, "written.xml")
        with open(src, "w") as f:
            f.write(ROBOCOMP_XML)
        r = subprocess.run([h.binary("rc-deploy"), "check", src, "--write", dst], capture_output=True, text=True,
                           timeout=30)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("start order: IS laser js", r.stdout)
        # What matters: every element, attribute, text and comment; ElementTree keeps comments here.
        parser = lambda: ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))  # noqa: E731
        self.assertEqual(tree(ET.parse(dst, parser()).getroot()), tree(ET.parse(src, parser()).getroot()))
        # And, since nothing changed, the very same bytes.
        with open(dst) as f:
            self.assertEqual(f.read(), ROBOCOMP_XML)

    def test_shipped_files_are_valid(self):
        board = "laser3d camera thermalcamera differentialrobot"
        desktop = "fusion mapper novelty"
        for name, order in (("simulated.xml", "rcnode simulator %s %s" % (board, desktop)),
                            ("robot.xml", "rcnode %s %s" % (board, desktop))):
            path = os.path.join(h.ROOT, "etc", "deploy", name)
            r = subprocess.run([h.binary("rc-deploy"), "check", path], capture_output=True, text=True, timeout=30)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("start order: " + order, r.stdout)

    def test_invalid_files_name_the_node(self):
        d = tempfile.mkdtemp(prefix="rc-deploy-")
        self.addCleanup(shutil.rmtree, d, True)
        cases = {
            "unknown": ('<node alias="a" endpoint="a:tcp -p 1"><dependence alias="ghost"/></node>',
                        "node 'a' depends on 'ghost'"),
            "cycle": ('<node alias="a" endpoint="a:tcp -p 1"><dependence alias="b"/></node>'
                      '<node alias="b" endpoint="b:tcp -p 2"><dependence alias="a"/></node>',
                      "dependency cycle: a -> b -> a"),
            "duplicate": ('<node alias="a" endpoint="a:tcp -p 1"/><node alias="a" endpoint="b:tcp -p 2"/>',
                          "node 'a' appears twice"),
            "endpoint": ('<node alias="a" endpoint="a:bogus -x"/>', "node 'a': endpoint 'a:bogus -x' is not an Ice proxy"),
            "xml": ('<node alias="a" endpoint="a:tcp -p 1">', "xml.xml:4:12: "),
        }
        for name, (body, message) in cases.items():
            path = os.path.join(d, name + ".xml")
            with open(path, "w") as f:
                f.write("<?xml version='1.0'?>\n<rcmanager>\n%s\n</rcmanager>\n\n\n" % body)
            for cmd in ("check", "up"):
                r = subprocess.run([h.binary("rc-deploy"), cmd, path, "--out", os.path.join(d, "out")],
                                   capture_output=True, text=True, timeout=30)
                self.assertEqual(r.returncode, 2, "%s %s: %s" % (cmd, name, r.stderr))
                self.assertIn(message, r.stderr, name)
        self.assertFalse(os.path.exists(os.path.join(d, "out", "logs")), "nothing was started")


class UpStatusDown(unittest.TestCase):
    def test_up_status_kill_down(self):
        s = Deploy()
        self.addCleanup(s.close)
        r = s.run("up")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        out = r.stdout
        # Dependency order: laser3d starts once rcnode and the simulator answer.
        for dep in ("rcnode", "simulator"):
            self.assertLess(out.index(dep + ": up"), out.index("laser3d: started"), out)
        self.assertIn("laser3d: up", out)
        for alias in ("rcnode", "simulator", "laser3d"):
            self.assertTrue(s.answers(alias), alias)
        self.assertGreaterEqual(s.time_awake("laser3d"), 0)
        pids = s.records()
        self.assertEqual(sorted(pids), ["laser3d", "rcnode", "simulator"])
        for alias in pids:
            self.assertTrue(os.path.exists(os.path.join(s.out, "logs", alias + ".log")))

        time.sleep(1.1)  # so that uptimes read at least 1 s
        r = s.run("status")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        rows = status_rows(r.stdout)
        self.assertEqual(sorted(rows), ["laser3d", "rcnode", "simulator"], r.stdout)
        for alias, row in rows.items():
            self.assertEqual(row["STATE"], "alive", r.stdout)
            self.assertEqual(row["HOST"], "localhost")
            self.assertEqual(row["ENDPOINT"], s.endpoint(alias))
            self.assertEqual(int(row["PID"]), pids[alias])
            self.assertRegex(row["UPTIME"], r"^\d+s\*?$")
            self.assertGreaterEqual(int(row["UPTIME"].rstrip("s*")), 1)
        self.assertFalse(rows["laser3d"]["UPTIME"].endswith("*"), "CommonBehavior.timeAwake")
        self.assertTrue(rows["rcnode"]["UPTIME"].endswith("*"), "rcnode has no CommonBehavior: process age")
        self.assertIn("3 alive, 0 dead", r.stdout)

        # Running ones are left alone.
        r = s.run("up")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(r.stdout.count("already running"), 3, r.stdout)
        self.assertEqual(s.records(), pids)

        # kill -9 the laser3d process: status says dead and fails.
        os.kill(s.component_pid("laser3d", "laser3d"), signal.SIGKILL)
        s.wait_for(lambda: not s.answers("laser3d"), 5, "laser3d to stop answering")
        r = s.run("status")
        self.assertEqual(r.returncode, 1, r.stdout)
        rows = status_rows(r.stdout)
        self.assertEqual(rows["laser3d"]["STATE"], "dead", r.stdout)
        self.assertEqual(rows["laser3d"]["UPTIME"], "-")
        self.assertEqual(rows["rcnode"]["STATE"], "alive")
        self.assertEqual(rows["simulator"]["STATE"], "alive")
        self.assertIn("2 alive, 1 dead", r.stdout)

        # down: reverse order, nothing of it left.
        r = s.run("down")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("laser3d: not running", r.stdout)
        self.assertLess(r.stdout.index("simulator: stopped"), r.stdout.index("rcnode: stopped"), r.stdout)
        self.assertEqual(s.ours(), [])
        self.assertEqual(s.records(), {})
        r = s.run("status")
        self.assertEqual(r.returncode, 1)
        self.assertIn("0 alive, 3 dead", r.stdout)

    def test_failing_component_fails_up_with_its_log(self):
        # A bad config: laser3d exits at once. "client" depends on it and must not be started.
        client = (' <node alias="client" endpoint="client:tcp -h 127.0.0.1 -p %d">\n'
                  '  <dependence alias="laser3d" />\n  <upCommand command="sleep 30; echo %s" />\n </node>\n'
                  % (h.free_ports(1)[0], "client-marker"))
        s = Deploy(laser_command="$RC_BUILD_DIR/bin/laser3d /nonexistent/laser3d.conf", extra_nodes=client)
        self.addCleanup(s.close)
        r = s.run("up", "--timeout", "15")
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertRegex(r.stderr, r"laser3d: exited with exit status 2 before it answered")
        self.assertIn("cannot read config file '/nonexistent/laser3d.conf'", r.stderr)  # the log's last lines
        self.assertIn("client: not started: it depends on laser3d", r.stderr)
        self.assertIn("did not come up: laser3d, client", r.stderr)
        self.assertTrue(s.answers("rcnode"))
        self.assertTrue(s.answers("simulator"))
        self.assertNotIn("client", s.records())
        self.assertFalse(any("client-marker" in c for _, c in s.ours()))
        r = s.run("down")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(s.ours(), [])


class Supervise(unittest.TestCase):
    def test_restarts_a_killed_component_then_gives_up(self):
        s = Deploy()
        self.addCleanup(s.close)
        s.start_supervisor("--max-restarts", "1")
        s.wait_for(lambda: all(s.answers(a) for a in ("rcnode", "simulator", "laser3d")), 30, "the three to come up")
        s.wait_for(lambda: "up: 3 of 3 up" in s.supervisor_text(), 10, "the supervisor's up to finish")
        first = s.records()["laser3d"]

        # kill -9: restarted, answering again within 2 s.
        os.kill(s.component_pid("laser3d", "laser3d"), signal.SIGKILL)
        t_kill = time.time()
        s.wait_for(lambda: not s.answers("laser3d"), 5, "laser3d to die")
        s.wait_for(lambda: s.answers("laser3d"), 5, "laser3d to answer again")
        back = time.time() - t_kill
        text = s.supervisor_text()
        self.assertLess(back, 2.0, text)
        self.assertIn("laser3d: died", text)
        self.assertIn("restarting now (restart 1 of 1)", text)
        self.assertIn("laser3d: restarted, pid", text)
        second = s.records()["laser3d"]
        self.assertNotEqual(second, first)
        s.wait_for(lambda: "laser3d: back up" in s.supervisor_text(), 5, "the supervisor to see it back")
        print("\nlaser3d answered again %.2f s after kill -9" % back)

        # Again: the limit (1) is reached, it stays down; the others are untouched.
        os.kill(s.component_pid("laser3d", "laser3d"), signal.SIGKILL)
        s.wait_for(lambda: "giving up on it" in s.supervisor_text(), 5, "the supervisor to give up")
        time.sleep(1.5)
        self.assertFalse(s.answers("laser3d"))
        self.assertEqual(s.supervisor_text().count("laser3d: restarted"), 1)
        self.assertTrue(s.answers("rcnode") and s.answers("simulator"))
        self.assertIsNone(s.supervisor.poll(), "the supervisor keeps watching the others")
        r = s.run("status")
        self.assertEqual(r.returncode, 1)
        self.assertIn("supervised by pid %d" % s.supervisor.pid, r.stdout)

        # A second supervisor on the same directory is refused.
        r = s.run("supervise", timeout=30)
        self.assertEqual(r.returncode, 1)
        self.assertIn("another supervisor (pid %d)" % s.supervisor.pid, r.stdout + r.stderr)

        # down stops the supervisor first, then everything.
        r = s.run("down")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("stopping the supervisor (pid %d)" % s.supervisor.pid, r.stdout)
        self.assertEqual(s.supervisor.wait(10), 0)
        self.assertEqual(s.ours(), [])


if __name__ == "__main__":
    unittest.main(verbosity=2)
