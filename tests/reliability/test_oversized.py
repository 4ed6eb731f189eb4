"""Oversized and lying messages are refused by the configured limits (Ice.MessageSizeMax = 64 MiB
in every etc/*.conf and in the runtime's defaults), not by running out of memory: a 70 MiB request
to each component and to rcnode, and a 100-byte request whose sequence claims 2^31 elements. Each
process stays up, stays small and still answers."""
import os
import struct
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import relharness as r  # noqa: E402
from relharness import h  # noqa: E402

import Ice  # noqa: E402

import rc  # noqa: E402

BIG = 70 << 20


def big_client():
    init = Ice.InitializationData()
    init.properties = Ice.createProperties()
    init.properties.setProperty("Ice.MessageSizeMax", str(256 << 10))  # KiB: this client may send 256 MiB
    init.properties.setProperty("Ice.Default.Timeout", "20000")
    return Ice.initialize(init)


def size(n):
    """An Ice size: one byte below 255, else 255 and an int."""
    return bytes([n]) if n < 255 else b"\xff" + struct.pack("<i", n)


def encaps(payload):
    """An Ice 1.1 encapsulation: int size (with this 6-byte header), encoding 1.1, the payload."""
    return struct.pack("<iBB", 6 + len(payload), 1, 1) + payload


class Lying:
    def lying(self, n, targets):
        s = h.Stack(sim_args=["--Simulator.Scene=scenes/test-box.scene",
                              "--Simulator.Camera.Enabled=false", "--Simulator.Thermal.Enabled=false"])
        self.addCleanup(s.close)
        s.start_rcnode()
        s.start_simulator()
        s.start_laser3d()
        eps = {"laser3d": "commonbehavior:" + s.ep(s.l3d_cb), "rcnode": s.topic_manager,
               "simulator": "simcontrol:" + s.ep(s.sim_port)}
        for name, op in targets:
            prx = s.ic.stringToProxy(eps[name])
            rss0 = r.proc_rss_kib(s.procs[name].p.pid)
            with self.assertRaises(Ice.LocalException) as cm:
                prx.ice_invoke(op, Ice.OperationMode.Normal, encaps(size(n)))
            print("\n%s.%s, a sequence of %d announced in a 12-byte request -> %s %s"
                  % (name, op, n, type(cm.exception).__name__, getattr(cm.exception, "unknown", "")[:90]), end="")
            s.wait_for(lambda: True, 0.5, "a moment")
            self.assertTrue(s.procs[name].alive(), "%s crashed on a lying sequence size" % name)
            self.assertLess(r.proc_rss_kib(s.procs[name].p.pid) - rss0, 32 << 10)


class Oversized(Lying, unittest.TestCase):
    def test_limits(self):
        s = h.Stack(sim_args=["--Simulator.Scene=scenes/test-box.scene", "--Simulator.Robot=robex",
                              "--Simulator.Camera.Enabled=false", "--Simulator.Thermal.Enabled=false"])
        self.addCleanup(s.close)
        s.start_rcnode()
        s.start_simulator()
        s.start_laser3d()
        base = s.start_component("differentialrobot", ["DifferentialRobot", "GenericBase"],
                                 ready_identity=("DifferentialRobot", "differentialrobot"))
        ic = big_client()
        self.addCleanup(ic.destroy)
        targets = [
            ("simulator", "simcontrol:" + s.ep(s.sim_port), "distanceToSurfaces"),
            ("laser3d", "laser3dext:" + s.ep(s.l3dx_port), "getSweep"),
            ("differentialrobot", "differentialrobot:" + base["DifferentialRobot"], "setSpeedBase"),
            ("rcnode", s.topic_manager, "retrieve"),
        ]
        blob = encaps(size(BIG) + b"\0" * BIG)
        for name, proxy, op in targets:
            prx = ic.stringToProxy(proxy)
            pid = s.procs[name].p.pid
            rss0 = r.proc_rss_kib(pid)
            with self.assertRaises(Ice.LocalException, msg=name) as cm:
                prx.ice_invoke(op, Ice.OperationMode.Normal, blob)
            rss1 = r.proc_rss_kib(pid)
            print("\n%-18s 70 MiB request -> %s; RSS %d -> %d KiB" % (name, type(cm.exception).__name__, rss0, rss1),
                  end="")
            self.assertIsInstance(cm.exception, (Ice.ConnectionLostException, Ice.MemoryLimitException,
                                                 Ice.UnknownLocalException, Ice.SocketException))
            self.assertLess(rss1 - rss0, 32 << 10, "%s buffered the oversized message" % name)
            self.assertTrue(s.procs[name].alive(), name)
        # Still serving, with the default-sized client.
        self.assertEqual(len(s.simcontrol().distanceToSurfaces([0.0, 0.0, 1.0])), 1)
        self.assertTrue(s.laser3dext().getStatus().hardwareOk)
        s.wait_ping(s.topic_manager, "rcnode")
        s.wait_ping("differentialrobot:" + base["DifferentialRobot"], "differentialrobot")

    def test_lying_sequence_size(self):
        # Sizes whose byte count fits an int: Ice's own bounds check refuses them (UnmarshalOutOfBounds).
        self.lying(2 ** 30 + 5, [("laser3d", "setParameterList"), ("rcnode", "create"),
                                 ("simulator", "distanceToSurfaces")])


# Touches 8 GiB and takes ~2 min: its own ctest test, label `heavy` (ctest -L heavy), not in tools/rc test.
class OversizedHeavy(Lying, unittest.TestCase):
    @unittest.expectedFailure
    def test_lying_sequence_size_overflow(self):
        # KNOWN BUG in Ice 3.7.8 (Debian 12): InputStream::readAndCheckSeqSize multiplies the announced
        # size by the element size in 32-bit int; 2^31-1 floats overflow it, the check passes and the
        # server reads 8 GiB past the buffer: the simulator segfaults on this 12-byte request. Any
        # float/double/int/long sequence parameter (or struct member: every topic message) is exposed.
        # Remove expectedFailure once Ice is patched.
        self.lying(2 ** 31 - 1, [("simulator", "distanceToSurfaces")])


if __name__ == "__main__":
    unittest.main(verbosity=2)
