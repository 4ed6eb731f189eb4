"""Starts the project's processes on loopback for integration tests, benchmarks and the demo.

Every process gets free ports (passed as --Key=Value overrides of its etc/ config), its own log
file, and is stopped (SIGTERM, then SIGKILL) when the stack closes.
"""
import os
import random
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SLICE_DIR = os.path.join(ROOT, "interfaces")

import Ice  # noqa: E402  (python3-zeroc-ice belongs to /usr/bin/python3)

_loaded = False


def load_slice():
    """Loads every Slice file of interfaces/ once; returns the generated modules."""
    global _loaded
    if not _loaded:
        files = sorted(f for f in os.listdir(SLICE_DIR) if f.endswith(".ice"))
        for f in files:
            Ice.loadSlice("-I/usr/share/ice/slice -I%s --all %s" % (SLICE_DIR, os.path.join(SLICE_DIR, f)))
        _loaded = True
    import rc  # noqa: F401
    import RoboCompLaser3D  # noqa: F401
    import RoboCompCommonBehavior  # noqa: F401
    return sys.modules


# A slow build (sanitizers: tools/rc sanitize sets RC_TIME_SCALE) runs the simulator this many times
# slower than real time, so that it still keeps its own schedule; waits grow by the same factor.
TIME_SCALE = max(1.0, float(os.environ.get("RC_TIME_SCALE", "1") or 1))


def build_dir():
    return os.environ.get("RC_BUILD_DIR", os.path.join(ROOT, "build"))


def binary(name):
    p = os.path.join(build_dir(), "bin", name)
    if not os.path.exists(p):
        raise RuntimeError("%s is not built: run tools/rc setup" % p)
    return p


# Test ports come from below Linux's ephemeral range (32768-60999 by default): a port taken from
# there by bind(0) and closed again can be handed to any process's next outgoing connection before
# the component under test binds it. Each port is also reserved by a file, so that tests running
# side by side (ctest -j) never pick the same one; a reservation older than an hour is taken over.
PORT_LO, PORT_HI = 20000, 32000
PORT_DIR = os.path.join(tempfile.gettempdir(), "rc-test-ports")
PORT_RESERVATION_S = 3600


def _reserve(port):
    mark = os.path.join(PORT_DIR, str(port))
    try:
        os.close(os.open(mark, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        return True
    except FileExistsError:
        pass
    try:
        if time.time() - os.path.getmtime(mark) < PORT_RESERVATION_S:
            return False
        # Stale: only one taker wins the rename, then creates it anew.
        os.rename(mark, "%s.stale.%d" % (mark, os.getpid()))
        os.unlink("%s.stale.%d" % (mark, os.getpid()))
        os.close(os.open(mark, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        return True
    except OSError:
        return False


def free_ports(n):
    """n distinct ports that nobody listens on now and no other test has been given."""
    os.makedirs(PORT_DIR, exist_ok=True)
    rng = random.SystemRandom()
    ports = []
    for _ in range(200 * n):
        if len(ports) == n:
            return ports
        port = rng.randrange(PORT_LO, PORT_HI)
        if port in ports or not _reserve(port):
            continue
        s = socket.socket()
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            continue
        finally:
            s.close()
        ports.append(port)
    if len(ports) == n:
        return ports
    raise RuntimeError("no %d free test ports in %d-%d (reservations in %s)" % (n, PORT_LO, PORT_HI, PORT_DIR))


def communicator():
    init = Ice.InitializationData()
    init.properties = Ice.createProperties()
    init.properties.setProperty("Ice.MessageSizeMax", "65536")
    init.properties.setProperty("Ice.Default.Timeout", "10000")
    return Ice.initialize(init)


class Proc:
    def __init__(self, name, argv, log_path, env=None):
        self.name = name
        self.argv = argv
        self.log_path = log_path
        self.log = open(log_path, "ab")
        self.p = subprocess.Popen(argv, stdout=self.log, stderr=subprocess.STDOUT, cwd=ROOT,
                                  env=env, start_new_session=True)

    def alive(self):
        return self.p.poll() is None

    def stop(self, timeout=5.0):
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                self.p.wait(timeout)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self.log.close()
        return self.p.returncode

    def kill9(self):
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()

    def text(self):
        with open(self.log_path, "rb") as f:
            return f.read().decode("utf-8", "replace")


class Stack:
    """rcnode, simulator and laser3d (any subset), each on free ports."""

    def __init__(self, workdir=None, sim_args=("--Simulator.Camera.Enabled=false", "--Simulator.Thermal.Enabled=false"),
                 laser_args=(), rig="nodding"):
        self.dir = workdir or tempfile.mkdtemp(prefix="rc-it-")
        os.makedirs(self.dir, exist_ok=True)
        (self.tm_port, self.pub_port, self.sim_port, self.sim_cb, self.l3d_port, self.l3dx_port,
         self.l3d_cb) = free_ports(7)
        self.procs = {}
        self.sim_args = list(sim_args)
        self.laser_args = list(laser_args)
        self.rig = rig
        load_slice()
        self.ic = communicator()

    # --- endpoints and proxies ---
    def ep(self, port):
        return "tcp -h 127.0.0.1 -p %d" % port

    @property
    def topic_manager(self):
        return "IceStorm/TopicManager:" + self.ep(self.tm_port)

    def proxy(self, text):
        return self.ic.stringToProxy(text)

    def laser3d(self):
        import RoboCompLaser3D
        return RoboCompLaser3D.Laser3DPrx.uncheckedCast(self.proxy("laser3d:" + self.ep(self.l3d_port)))

    def laser3dext(self):
        import rc
        return rc.Laser3DExtPrx.uncheckedCast(self.proxy("laser3dext:" + self.ep(self.l3dx_port)))

    def simcontrol(self):
        import rc
        return rc.simhw.SimControlPrx.uncheckedCast(self.proxy("simcontrol:" + self.ep(self.sim_port)))

    def commonbehavior(self, which):
        import RoboCompCommonBehavior
        port = {"simulator": self.sim_cb, "laser3d": self.l3d_cb}[which]
        return RoboCompCommonBehavior.CommonBehaviorPrx.uncheckedCast(self.proxy("commonbehavior:" + self.ep(port)))

    # --- processes ---
    def start_rcnode(self):
        conf = os.path.join(self.dir, "rcnode.conf")
        with open(os.path.join(ROOT, "etc", "rcnode.conf")) as f:
            text = f.read()
        text = re.sub(r"-p 9999", "-p %d" % self.tm_port, text)
        text = re.sub(r"-p 9998", "-p %d" % self.pub_port, text)
        with open(conf, "w") as f:
            f.write(text)
        self.procs["rcnode"] = Proc("rcnode", [os.path.join(ROOT, "tools", "rcnode"), "--Ice.Config=" + conf],
                                    os.path.join(self.dir, "rcnode.log"))
        self.wait_ping(self.topic_manager, "rcnode")

    def start_simulator(self, extra=()):
        argv = [binary("simulator"), os.path.join(ROOT, "etc", "simulator.conf"),
                "--Simulator.Endpoints=" + self.ep(self.sim_port),
                "--CommonBehavior.Endpoints=" + self.ep(self.sim_cb),
                "--Include=rigs/%s.conf" % self.rig]
        if TIME_SCALE > 1:
            argv.append("--Simulator.TimeScale=%g" % (1.0 / TIME_SCALE))
        argv += self.sim_args + list(extra)
        # etc/simulator.conf drives a robot (the by-hand session); a test without one asks for it.
        if not any(a.startswith("--Simulator.Robot=") for a in argv):
            argv.append("--Simulator.Robot=none")
        self.procs["simulator"] = Proc("simulator", argv, os.path.join(self.dir, "simulator.log"))
        self.wait_ping("simcontrol:" + self.ep(self.sim_port), "simulator")

    def laser3d_argv(self, extra=()):
        return [binary("laser3d"), os.path.join(ROOT, "etc", "laser3d.conf"),
                "--Laser3D.Endpoints=" + self.ep(self.l3d_port),
                "--Laser3DExt.Endpoints=" + self.ep(self.l3dx_port),
                "--CommonBehavior.Endpoints=" + self.ep(self.l3d_cb),
                "--TopicManager.Proxy=" + self.topic_manager,
                "--SimLaserProxy=simlaser:" + self.ep(self.sim_port),
                "--SimActuatorProxy=simactuator:" + self.ep(self.sim_port),
                "--Include=rigs/%s.conf" % self.rig] + self.laser_args + list(extra)

    def start_laser3d(self, extra=(), wait_ready=True):
        self.procs["laser3d"] = Proc("laser3d", self.laser3d_argv(extra), os.path.join(self.dir, "laser3d.log"))
        self.wait_ping("laser3dext:" + self.ep(self.l3dx_port), "laser3d")
        if wait_ready:
            self.wait_for(lambda: self.laser3dext().getStatus().hardwareOk, 10, "laser3d hardware ready")

    def start_component(self, name, adapters, extra=(), ready_identity=None):
        """Starts build/bin/NAME with etc/NAME.conf, each adapter in `adapters` and CommonBehavior
        on a free port, proxies to this stack's rcnode and simulator. Returns {adapter: endpoint}."""
        ports = free_ports(len(adapters) + 1)
        eps = {a: self.ep(p) for a, p in zip(adapters, ports)}
        eps["CommonBehavior"] = self.ep(ports[-1])
        sim = self.ep(self.sim_port)
        argv = [binary(name), os.path.join(ROOT, "etc", name + ".conf"),
                "--TopicManager.Proxy=" + self.topic_manager, "--Include=rigs/%s.conf" % self.rig,
                "--SimCameraProxy=simcamera:" + sim, "--SimThermalProxy=simthermal:" + sim,
                "--SimBaseProxy=simbase:" + sim]
        argv += ["--%s.Endpoints=%s" % (a, e) for a, e in eps.items()] + list(extra)
        self.procs[name] = Proc(name, argv, os.path.join(self.dir, name + ".log"))
        if ready_identity:
            adapter, identity = ready_identity
            self.wait_ping("%s:%s" % (identity, eps[adapter]), name)
        return eps

    def start_all(self):
        self.start_rcnode()
        self.start_simulator()
        self.start_laser3d()
        return self

    def wait_ping(self, proxy_text, name, timeout=15.0):
        prx = self.proxy(proxy_text).ice_timeout(500)
        t0 = time.time()
        while time.time() - t0 < timeout:
            p = self.procs.get(name)
            if p is not None and not p.alive():
                raise RuntimeError("%s exited with %s:\n%s" % (name, p.p.returncode, p.text()[-3000:]))
            try:
                prx.ice_ping()
                return
            except Ice.Exception:
                time.sleep(0.05)
        raise RuntimeError("%s did not answer on %s within %.0f s" % (name, proxy_text, timeout))

    def wait_for(self, cond, timeout, what, period=0.05):
        timeout *= TIME_SCALE
        t0 = time.time()
        while time.time() - t0 < timeout:
            try:
                if cond():
                    return
            except Ice.Exception:
                pass
            time.sleep(period)
        raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))

    def stop(self, name):
        p = self.procs.pop(name, None)
        return p.stop() if p else None

    def close(self):
        for name in ["laser3d", "simulator", "rcnode"] + list(self.procs):
            if name in self.procs:
                self.stop(name)
        self.ic.destroy()

    def __enter__(self):
        return self

    def __exit__(self, *a):
        self.close()


def sweep_points_head(sweep, info):
    """Points of an rc.Sweep in the sensor-head frame (numpy), as the desktop side computes them."""
    import numpy as np
    k = info.kinematics

    def mat(p):
        return np.array([[p.m00, p.m01, p.m02, p.tx], [p.m10, p.m11, p.m12, p.ty],
                         [p.m20, p.m21, p.m22, p.tz], [0, 0, 0, 1]])

    r = np.asarray(sweep.rangesM, dtype=np.float64).reshape(sweep.lines, sweep.beams)
    q = np.asarray(sweep.jointRad, dtype=np.float64).reshape(sweep.lines, sweep.beams)
    b = sweep.angleMinRad + sweep.angleStepRad * np.arange(sweep.beams)
    pl = np.stack([r * np.cos(b), r * np.sin(b), np.zeros_like(r)], axis=-1)
    pl = (mat(k.jointFromLaser)[:3, :3] @ pl.reshape(-1, 3).T).T + mat(k.jointFromLaser)[:3, 3]
    axis = np.array([k.axisX, k.axisY, k.axisZ])
    qq = q.reshape(-1)
    # Rodrigues rotation about the joint axis, per beam.
    c, s = np.cos(qq)[:, None], np.sin(qq)[:, None]
    pj = pl * c + np.cross(axis, pl) * s + axis * (pl @ axis)[:, None] * (1 - c)
    ph = (mat(k.headFromJoint)[:3, :3] @ pj.T).T + mat(k.headFromJoint)[:3, 3]
    valid = r.reshape(-1) > 0
    return ph[valid]


def xyzrpy(x, y, z, roll, pitch, yaw):
    import numpy as np
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = [x, y, z]
    return T


def rig_value(rig, key):
    with open(os.path.join(ROOT, "etc", "rigs", rig + ".conf")) as f:
        for line in f:
            line = line.strip()
            if line.startswith(key + "="):
                return line.split("=", 1)[1]
    raise KeyError(key)
