// Driver against the emulator, over a pty and over TCP loopback: parameters, exact scan data,
// clock estimation with an injected offset and drift, faults and recovery.
#include <rc/sensors/scip.hpp>
#include <rc/sensors/scip_emulator.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace rc::scip {
namespace {

using Transport = Emulator::Options::Transport;
using namespace std::chrono_literals;

int64_t steadyUs() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}

// The scan the default emulator scene must produce, beam by beam, exactly in mm.
void expectRoom(const Scan& s, bool intensity) {
  ASSERT_EQ(s.ranges_m.size(), static_cast<size_t>(Emulator::kSteps));
  for (int i = 0; i < Emulator::kSteps; ++i) {
    const uint32_t mm = Emulator::roomRangeMm(i);
    if (mm < kMinRangeMm) {
      ASSERT_EQ(s.ranges_m[i], 0.0f) << "error code at step " << i << " must read as no return";
    } else {
      ASSERT_EQ(std::lround(s.ranges_m[i] * 1000.0f), static_cast<long>(mm)) << "step " << i;
    }
  }
  if (intensity) {
    ASSERT_EQ(s.intensities.size(), s.ranges_m.size());
    for (int i = 0; i < Emulator::kSteps; ++i) ASSERT_EQ(s.intensities[i], static_cast<float>(Emulator::roomIntensity(i)));
  } else {
    ASSERT_TRUE(s.intensities.empty());
  }
}

Scan nextScan(Driver& d, int timeout_ms = 2000) {
  auto s = d.readScan(timeout_ms);
  if (!s) throw std::runtime_error("no scan within " + std::to_string(timeout_ms) + " ms");
  return *s;
}

// Reads until readScan throws; returns the error (or fails after max_calls).
Error readUntilError(Driver& d, int per_call_ms, int max_calls = 200) {
  for (int i = 0; i < max_calls; ++i) {
    try {
      d.readScan(per_call_ms);
    } catch (const Error& e) {
      return e;
    }
  }
  throw std::runtime_error("readScan never failed");
}

class ScipDriver : public ::testing::TestWithParam<Transport> {
 protected:
  Emulator::Options emuOptions() const {
    Emulator::Options o;
    o.transport = GetParam();
    return o;
  }
  Driver::Options driverOptions(const Emulator& emu) const {
    Driver::Options o;
    o.device = emu.device();
    o.timeout_ms = 500;
    return o;
  }
};

TEST_P(ScipDriver, OpensAndParsesParameters) {
  Emulator emu(emuOptions());
  emu.start();
  Driver d(driverOptions(emu));
  d.open();
  ASSERT_TRUE(d.isOpen());
  const DeviceParams& p = d.params();
  EXPECT_EQ(p.model, "UTM-30LX");
  EXPECT_EQ(p.dmin_mm, 23);
  EXPECT_EQ(p.dmax_mm, 60000);
  EXPECT_EQ(p.ares, 1440);
  EXPECT_EQ(p.amin, 0);
  EXPECT_EQ(p.amax, 1080);
  EXPECT_EQ(p.afrt, 540);
  EXPECT_EQ(p.scan_rpm, 2400);
  EXPECT_NE(p.version_text.find("PROT:SCIP 2.0"), std::string::npos);
  EXPECT_NE(p.state_text.find("STAT:Sensor works well."), std::string::npos);
  EXPECT_EQ(d.beamCount(), 1081);
  EXPECT_NEAR(d.beamAngleRad(0), -0.75 * M_PI, 1e-12);
  EXPECT_NEAR(d.beamAngleRad(1080), 0.75 * M_PI, 1e-12);
  EXPECT_TRUE(d.clock().synced());

  // GE: a single scan while not streaming.
  Scan s = d.singleScan();
  expectRoom(s, true);
  d.close();
  EXPECT_FALSE(d.isOpen());
}

TEST_P(ScipDriver, StreamsTheRoomAndTracksTheSensorClock) {
  constexpr double kDriftPpm = 1500;  // large, so that uncorrected drift is visible in 3.5 s
  constexpr int64_t kHostOffsetUs = 7'000'000'000;
  Emulator::Options eo = emuOptions();
  eo.offset_ms = kStampWrap - 1500.0;  // the 24-bit counter wraps 1.5 s into the stream
  eo.drift_ppm = GetParam() == Transport::Pty ? kDriftPpm : -kDriftPpm;
  Emulator emu(eo);
  emu.start();
  Driver::Options o = driverOptions(emu);
  o.host_clock_us = [] { return steadyUs() + kHostOffsetUs; };  // an injected host clock
  Driver d(o);
  d.open();
  d.startStreaming();

  std::vector<Scan> scans;
  const int64_t end = steadyUs() + 3'500'000;
  while (steadyUs() < end) {
    Scan s = nextScan(d);
    expectRoom(s, true);
    if (!scans.empty()) {
      ASSERT_GT(s.seq, scans.back().seq);
      ASSERT_GT(s.stamp_us, scans.back().stamp_us);
    }
    scans.push_back(std::move(s));
  }
  ASSERT_GT(scans.size(), 100u);
  EXPECT_EQ(d.stats().checksum_errors, 0);
  EXPECT_EQ(d.stats().scans_ok, static_cast<int64_t>(scans.size()));
  bool wrapped = false;
  for (size_t i = 1; i < scans.size(); ++i) wrapped |= scans[i].sensor_stamp_ms < scans[i - 1].sensor_stamp_ms;
  EXPECT_TRUE(wrapped) << "the sensor counter should have wrapped during the stream";
  // seq counts sensor turns: consecutive scans are one turn apart unless some were lost. The
  // emulator drops the turns a starved reader left unread (its queue full: a loaded machine), and
  // counts them; the driver may lose no others beyond 5.
  const int64_t unread = emu.stats().scans_dropped;
  EXPECT_LE(scans.back().seq - scans.front().seq, static_cast<int64_t>(scans.size()) + 5 + unread)
      << unread << " turns the emulator dropped unread";
  EXPECT_GE(scans.back().seq - scans.front().seq, static_cast<int64_t>(scans.size()) - 1);

  ASSERT_TRUE(d.clock().driftEstimated());
  EXPECT_NEAR(d.clock().driftPpm(), eo.drift_ppm, 200.0);
  // Stamps against the emulator's own clock. Tolerance 1 ms: the offset comes from TM1 round
  // trips (bounded by their width, ~0.1 ms here), the 1 ms counter resolution is averaged out by
  // the interval intersection, and the residual drift error over 3.5 s is ~0.2 ms. Without drift
  // correction the last scans would be ~5 ms off.
  for (size_t i = scans.size() - 10; i < scans.size(); ++i) {
    const int64_t truth = emu.sensorToHostUs(scans[i].sensor_stamp_ms) + kHostOffsetUs;
    EXPECT_NEAR(static_cast<double>(scans[i].stamp_us), static_cast<double>(truth), 1000.0) << "scan " << i;
  }
  // A zero timeout polls: it returns a scan once one is waiting in the OS buffers.
  std::this_thread::sleep_for(60ms);
  EXPECT_TRUE(d.readScan(0).has_value());
  d.stopStreaming();
  EXPECT_FALSE(d.isStreaming());
}

TEST_P(ScipDriver, BadChecksumsDropScansAndTheStreamContinues) {
  Emulator emu(emuOptions());
  emu.start();
  Driver d(driverOptions(emu));
  d.open();
  d.startStreaming();
  for (int i = 0; i < 3; ++i) expectRoom(nextScan(d), true);
  for (int round = 1; round <= 2; ++round) {
    const int64_t seq_before = nextScan(d).seq;
    emu.corruptChecksums(2);  // two lines of the same (next) scan
    std::vector<Scan> after;
    for (int i = 0; i < 5; ++i) after.push_back(nextScan(d));
    for (const Scan& s : after) expectRoom(s, true);
    EXPECT_EQ(d.stats().checksum_errors, round);
    // The dropped scan leaves a gap in seq.
    EXPECT_GE(after.back().seq - seq_before, 6);
  }
  EXPECT_EQ(emu.stats().scans_dropped, 0);
}

TEST_P(ScipDriver, PartialLineThenStallIsAnErrorThenRecovers) {
  Emulator emu(emuOptions());
  emu.start();
  Driver::Options o = driverOptions(emu);
  o.timeout_ms = 250;
  Driver d(o);
  d.open();
  d.startStreaming();
  expectRoom(nextScan(d), true);
  emu.partialThenStall(700);
  Error e = readUntilError(d, 250, 40);
  EXPECT_EQ(e.kind(), Error::Kind::Timeout) << e.what();
  EXPECT_GE(d.stats().timeouts, 1);
  EXPECT_TRUE(d.isOpen());
  for (int i = 0; i < 3; ++i) expectRoom(nextScan(d, 3000), true);
}

TEST_P(ScipDriver, ShortStallIsResynchronisedWithoutError) {
  Emulator emu(emuOptions());
  emu.start();
  Driver::Options o = driverOptions(emu);
  o.timeout_ms = 1000;
  Driver d(o);
  d.open();
  d.startStreaming();
  const int64_t seq_before = nextScan(d).seq;
  emu.partialThenStall(60);  // the next scan then runs into the broken line
  std::vector<Scan> after;
  for (int i = 0; i < 8; ++i) after.push_back(nextScan(d));
  for (const Scan& s : after) expectRoom(s, true);
  // The merged line fails its checksum (or the block its layout): that scan is lost, quietly.
  EXPECT_GE(d.stats().checksum_errors + d.stats().resyncs, 1);
  EXPECT_GE(after.back().seq - seq_before, 10);
  EXPECT_EQ(d.stats().timeouts, 0);
}

TEST_P(ScipDriver, DroppedConnectionThrowsThenReconnects) {
  Emulator emu(emuOptions());
  emu.start();
  Driver d(driverOptions(emu));
  d.open();
  d.startStreaming();
  const int64_t seq_before = nextScan(d).seq;
  emu.dropConnection(400);
  Error e = readUntilError(d, 500, 20);
  EXPECT_EQ(e.kind(), Error::Kind::Link) << e.what();
  EXPECT_FALSE(d.isOpen());
  // What the component does: retry with back-off.
  int attempts = 0;
  for (;; ++attempts) {
    ASSERT_LT(attempts, 50) << "no reconnect";
    try {
      d.reconnect();
      break;
    } catch (const Error& err) {
      EXPECT_EQ(err.kind(), Error::Kind::Link) << err.what();
      std::this_thread::sleep_for(100ms);
    }
  }
  EXPECT_GE(attempts, 1) << "the emulator should have been down for a while";
  EXPECT_EQ(d.stats().reconnects, 1);
  ASSERT_TRUE(d.isStreaming());
  for (int i = 0; i < 3; ++i) {
    Scan s = nextScan(d);
    expectRoom(s, true);
    EXPECT_GT(s.seq, seq_before);
  }
}

TEST_P(ScipDriver, ErrorStatusInTheStreamIsADeviceError) {
  Emulator emu(emuOptions());
  emu.start();
  Driver d(driverOptions(emu));
  d.open();
  d.startStreaming();
  expectRoom(nextScan(d), true);
  emu.injectStatus("50");
  Error e = readUntilError(d, 500, 20);
  EXPECT_EQ(e.kind(), Error::Kind::Device);
  EXPECT_EQ(e.status(), "50");
  EXPECT_NE(std::string(e.what()).find("hardware"), std::string::npos) << e.what();
  expectRoom(nextScan(d), true);
}

TEST_P(ScipDriver, ErrorStatusOnACommandFailsOpenClearly) {
  Emulator emu(emuOptions());
  emu.start();
  Driver d(driverOptions(emu));
  emu.injectStatus("01", "BM");
  try {
    d.open();
    FAIL() << "open() should fail";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::Device);
    EXPECT_EQ(e.status(), "01");
    EXPECT_NE(std::string(e.what()).find("BM"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(d.isOpen());
  d.open();  // the fault was one-shot
  d.startStreaming();
  expectRoom(nextScan(d), true);
}

TEST_P(ScipDriver, StepsAndClusterWithoutIntensity) {
  Emulator emu(emuOptions());
  emu.start();
  Driver::Options o = driverOptions(emu);
  o.intensity = false;  // MD
  o.first_step = 100;
  o.last_step = 199;
  o.cluster = 3;
  Driver d(o);
  d.open();
  EXPECT_EQ(d.beamCount(), 34);
  d.startStreaming();
  Scan s = nextScan(d);
  ASSERT_EQ(s.ranges_m.size(), 34u);
  EXPECT_TRUE(s.intensities.empty());
  for (int b = 0; b < 34; ++b) {
    // A cluster reports its shortest valid range.
    uint32_t best = 0;
    for (int k = 100 + 3 * b; k <= std::min(199, 100 + 3 * b + 2); ++k) {
      const uint32_t r = Emulator::roomRangeMm(k);
      if (r >= kMinRangeMm && (best == 0 || r < best)) best = r;
    }
    EXPECT_EQ(std::lround(s.ranges_m[b] * 1000.0f), static_cast<long>(best)) << "beam " << b;
  }
  EXPECT_NEAR(s.angle_min_rad, (101 - 540) * 2 * M_PI / 1440, 1e-9);
  EXPECT_NEAR(s.angle_increment_rad, 3 * 2 * M_PI / 1440, 1e-12);
}

TEST_P(ScipDriver, OpenFailsClearlyWithoutADevice) {
  Driver::Options o;
  o.timeout_ms = 300;
  if (GetParam() == Transport::Pty) {
    o.device = "/nonexistent/ttyACM9";
  } else {
    // A port that was free a moment ago: nothing listens there.
    int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    ::close(fd);
    o.device = "127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  }
  Driver d(o);
  try {
    d.open();
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::Link);
    const std::string what = e.what();
    EXPECT_NE(what.find(GetParam() == Transport::Pty ? "/nonexistent/ttyACM9" : "127.0.0.1"), std::string::npos)
        << what;
  }
  EXPECT_THROW(d.readScan(10), Error);
}

INSTANTIATE_TEST_SUITE_P(Transports, ScipDriver, ::testing::Values(Transport::Pty, Transport::Tcp),
                         [](const auto& info) { return info.param == Transport::Pty ? "Pty" : "Tcp"; });

TEST(ScipDriverPty, OpenCopesWithAStreamLeftRunning) {
  Emulator emu;
  emu.start();
  {
    // A previous process started a stream and died without QT.
    const int fd = ::open(emu.device().c_str(), O_RDWR | O_NOCTTY);
    ASSERT_GE(fd, 0);
    const char cmd[] = "BM\nME0000108001000\n";
    ASSERT_EQ(::write(fd, cmd, sizeof cmd - 1), static_cast<ssize_t>(sizeof cmd - 1));
    std::this_thread::sleep_for(150ms);
    ::close(fd);
  }
  Driver::Options o;
  o.device = emu.device();
  Driver d(o);
  d.open();
  d.startStreaming();
  for (int i = 0; i < 3; ++i) expectRoom(nextScan(d), true);
}

TEST(ScipDriverOptions, Validate) {
  Driver::Options o;
  EXPECT_THROW(o.validate(), std::invalid_argument);  // no device
  o.device = "/dev/ttyACM0";
  EXPECT_NO_THROW(o.validate());
  o.cluster = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.cluster = 1;
  o.first_step = 500;
  o.last_step = 400;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

// The executable: first stdout line is the port (or pty path); it stops on SIGTERM.
TEST(ScipEmulatorExecutable, ServesAndStopsOnSigterm) {
  for (const char* mode : {"--tcp", "--pty"}) {
    int out[2];
    ASSERT_EQ(::pipe(out), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::dup2(out[1], 1);
      ::close(out[0]);
      ::close(out[1]);
      const int devnull = ::open("/dev/null", O_RDONLY);
      ::dup2(devnull, 0);
      if (std::string(mode) == "--tcp")
        ::execl(RC_SCIP_EMULATOR, RC_SCIP_EMULATOR, "--tcp", "0", "--drift-ppm", "20", static_cast<char*>(nullptr));
      else
        ::execl(RC_SCIP_EMULATOR, RC_SCIP_EMULATOR, "--pty", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(out[1]);
    FILE* f = ::fdopen(out[0], "r");
    char line[512] = {};
    ASSERT_NE(std::fgets(line, sizeof line, f), nullptr);
    std::string first = line;
    first.erase(first.find_last_not_of("\n") + 1);
    Driver::Options o;
    o.device = std::string(mode) == "--tcp" ? "127.0.0.1:" + first : first;
    {
      Driver d(o);
      d.open();
      d.startStreaming();
      expectRoom(nextScan(d), true);
    }
    ASSERT_EQ(::kill(pid, SIGTERM), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << mode << " status " << status;
    std::fclose(f);
  }
}

}  // namespace
}  // namespace rc::scip
