"""What the reliability tests share: the integration harness, the recording reader written from
the format's documentation, and IceStorm subscribers that count what arrives."""
import os
import sys
import threading

HERE = os.path.dirname(os.path.abspath(__file__))
INTEGRATION = os.path.join(HERE, "..", "integration")
sys.path.insert(0, INTEGRATION)
import rcharness as h  # noqa: E402,F401
from test_record import read_rcrec, line_of, recorder_argv, subscribe, Lines  # noqa: E402,F401

h.load_slice()
import rc  # noqa: E402


class Sweeps(rc.LaserSweepTopic):
    def __init__(self):
        self.sweeps = []
        self.lock = threading.Lock()

    def sweepReady(self, sweep_id, lines, start_us, end_us, current=None):
        import time
        with self.lock:
            self.sweeps.append((sweep_id, lines, start_us, end_us, time.time()))

    def snapshot(self):
        with self.lock:
            return list(self.sweeps)


def proc_rss_kib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0
