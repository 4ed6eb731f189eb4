#pragma once
// The device side of SCIP 2.0, as a UTM-30LX speaks it, for tests and for running without a
// sensor. Serves one client over a pty (the driver opens a symlink to the slave, which stays the
// same across simulated unplugs) or over TCP on 127.0.0.1. Runs its own 24-bit ms clock with an
// offset and a drift relative to the host so clock estimation can be checked, and injects faults.
//
// Commands: SCIP2.0 VV PP II BM QT RS TM0 TM1 TM2 MD MS ME GD GS GE, and the multi-echo ND NE HD
// HE (others: status 0E). MD/ME/GD/GE report each step's first echo; ND/NE/HD/HE add the later
// echoes of the steps that have them ('&'-separated, scip.hpp). With clusters, a group reports
// the echoes of its step with the shortest valid first echo.
// The sensor clock is continuous across simulated disconnects; device state (laser, stream,
// time-adjust mode) is reset by them and by a new TCP connection.
#include <rc/sensors/scip.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace rc::scip {

class Emulator {
 public:
  // Fills one value per step (AMIN..AMAX, 1081 for the UTM-30LX) for a scan taken at host
  // time t_us. Range values below 20 are error codes, as on the device.
  using RangeSource =
      std::function<void(int64_t t_us, std::vector<uint32_t>& ranges_mm, std::vector<uint32_t>& intensities)>;
  // The echoes after the first, kMaxEchoes - 1 slots per step (step k's echo e + 1 at
  // k * (kMaxEchoes - 1) + e), range 0 = no such echo; the echoes of a step are sent in slot
  // order up to its first empty slot.
  using EchoSource = std::function<void(int64_t t_us, std::vector<uint32_t>& later_ranges_mm,
                                        std::vector<uint32_t>& later_intensities)>;

  struct Options {
    enum class Transport { Pty, Tcp };
    Transport transport = Transport::Pty;
    int tcp_port = 0;              // 0 = ephemeral; see tcpPort()
    std::string pty_link;          // symlink to the pty slave; empty = a fresh /tmp/rc-scip-*/tty
    double offset_ms = 0;          // sensor clock when start() is called, ms
    double drift_ppm = 0;          // sensor clock rate error, + = sensor runs fast
    int scan_period_us = 25000;    // in sensor time; PP reports SCAN = 60 s / period
    RangeSource source;            // empty = syntheticRoom
    EchoSource echo_source;        // empty = syntheticRoomEchoes with the default source, else none
    std::function<int64_t()> host_clock_us;  // empty = steady_clock
  };

  struct Stats {
    int64_t scans_sent = 0;
    int64_t scans_dropped = 0;  // not queued because the client did not read
    int64_t commands = 0;
    int64_t connections = 0;    // TCP accepts, or pty (re)creations
  };

  static constexpr int kAres = 1440, kAmin = 0, kAmax = 1080, kAfrt = 540, kDmin = 23, kDmax = 60000;
  static constexpr int kSteps = kAmax - kAmin + 1;

  Emulator();
  explicit Emulator(Options options);
  ~Emulator();
  Emulator(const Emulator&) = delete;
  Emulator& operator=(const Emulator&) = delete;

  // Creates the pty or binds the port and starts serving. Throws std::runtime_error.
  void start();
  void stop();

  // What Driver::Options::device should be: the pty symlink, or "tcp:127.0.0.1:PORT".
  std::string device() const;
  int tcpPort() const;

  // Fault injection; thread-safe, applied by the serving thread as soon as it applies.
  // The checksum characters of the next `lines` scan data lines are wrong.
  void corruptChecksums(int lines);
  // The next scan stops in the middle of a data line, then nothing is sent for stall_ms; the
  // rest of that scan is never sent.
  void partialThenStall(int stall_ms);
  // Closes the connection (TCP: the listening socket too; pty: removes it) and serves again
  // after down_ms.
  void dropConnection(int down_ms);
  // The next reply to `command` (its first two letters, e.g. "BM") carries `status` and no
  // data; with an empty command, the next scan of a stream does.
  void injectStatus(const std::string& status, const std::string& command = {});

  // The sensor clock: the 24-bit counter at a host time, and the host time of the middle of a
  // counter value (the wrap nearest to now).
  uint32_t sensorMs(int64_t host_us) const;
  int64_t sensorToHostUs(uint32_t raw_ms) const;
  int64_t hostNowUs() const;

  Stats stats() const;

  // The default scene: a room seen as a circle of radius 3 m with a saw-tooth pattern (exact mm
  // per step), error codes 1..19 every 97th step, and a deterministic intensity pattern.
  static uint32_t roomRangeMm(int step);
  static uint32_t roomIntensity(int step);
  static void syntheticRoom(int64_t t_us, std::vector<uint32_t>& ranges_mm, std::vector<uint32_t>& intensities);
  // Its later echoes: every 10th step (not an error code) sees a second echo 0.7 m behind the
  // first, every 30th also a third 1.5 m behind; roomEchoRangeMm(step, e) is 0 where echo e
  // (1 = the second) is absent. Intensities: the first echo's halved per echo.
  static uint32_t roomEchoRangeMm(int step, int echo);
  static uint32_t roomEchoIntensity(int step, int echo);
  static void syntheticRoomEchoes(int64_t t_us, std::vector<uint32_t>& later_ranges_mm,
                                  std::vector<uint32_t>& later_intensities);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rc::scip
