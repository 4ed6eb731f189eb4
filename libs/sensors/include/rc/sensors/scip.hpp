#pragma once
// Hokuyo SCIP 2.0 laser range finders: UTM-30LX over USB (serial device) and UTM-30LX-EW over TCP.
//
// Three layers, usable separately:
//  - the codec: pure functions on bytes (N-character encoding, line checksums, response blocks,
//    scan payloads). parseResponse() and parseScanData() accept arbitrary bytes and either return
//    or throw scip::Error, so they can be fuzzed.
//  - ClockModel: maps the sensor's 24-bit millisecond counter to host microseconds (offset from
//    TM1 round trips, drift from the lower envelope of scan arrival times, wrap unwrapping).
//  - Driver: one sensor over a Link (see link.hpp); open(), startStreaming(), readScan().
//
// Wire format reminder (SCIP 2.0): a command is a line ("MD0000108001000\n"); the reply echoes
// it, then a status line ("00P": two characters + checksum), then data lines each ending with a
// checksum character, then an empty line. Values are 2, 3 or 4 characters of 6 bits
// (char - 0x30). Scan payloads are cut into lines of 64 characters, a value may straddle lines.
// Multi-echo replies (HD/HE single, ND/NE streamed; 3-character values only) send each step's
// first echo as usual and every further echo of the same step after a '&' (0x26), which counts
// as a payload character (in the 64 per line and in the line checksum):
//   "0Ab" "&0C4" "0Ac" = step 0 with echoes 0Ab and 0C4, step 1 with one echo 0Ac (HD).
#include <rc/sensors/laser_types.hpp>

#include <cstdint>
#include <deque>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rc::scip {

// Every failure of this module. kind() lets a caller decide: Link/Timeout -> reconnect with
// back-off, Device -> the sensor reported a status (status() holds the code), Protocol/Checksum
// -> bytes that do not follow SCIP 2.0.
class Error : public std::runtime_error {
 public:
  enum class Kind { Link, Timeout, Protocol, Checksum, Device };
  Error(Kind kind, const std::string& what, std::string status = {});
  Kind kind() const noexcept { return kind_; }
  const std::string& status() const noexcept { return status_; }

 private:
  Kind kind_;
  std::string status_;
};
const char* toString(Error::Kind kind);

// ---------------------------------------------------------------------------------------------
// Codec (pure)

inline constexpr int kLineDataChars = 64;        // payload characters per data line
inline constexpr uint32_t kStampWrap = 1u << 24;  // the sensor's ms counter has 24 bits (~4.66 h)
inline constexpr uint32_t kMinRangeMm = 20;       // smaller range values are error codes
inline constexpr int kDefaultTcpPort = 10940;     // UTM-30LX-EW
inline constexpr int kMaxEchoes = rc::sensors::kMaxEchoes;  // echoes per step in HD/HE/ND/NE (3)
inline constexpr char kEchoSeparator = '&';       // before each echo after a step's first

// Checksum character of a line's data: (sum of bytes & 0x3F) + 0x30.
char checksum(std::string_view data);
// value in chars (1..4) characters; throws std::invalid_argument if it does not fit in 6*chars bits.
std::string encode(uint32_t value, int chars);
// 1..4 characters in [0x30, 0x6F]; throws Error(Protocol) otherwise.
uint32_t decode(std::string_view chars);
// Checks a line's trailing checksum character and returns the data before it. Info lines
// ("KEY:value;C") are checksummed without the ';'. Throws Error(Checksum / Protocol).
std::string_view checkLine(std::string_view line, bool info_line = false);
// A status or timestamp line for the wire: data + checksum + LF.
std::string checkedLine(std::string_view data);
// A payload cut into 64-character lines, each with checksum and LF (no closing empty line).
std::string encodeBlock(std::string_view payload);

// One reply block: "echo\nSS C\n line\n ... \n\n" (the closing empty line may be missing).
struct Response {
  std::string echo;                // the command as echoed
  std::string status;              // two characters, checksum verified
  std::vector<std::string> lines;  // data lines as received, checksum character still attached
};
// Throws Error(Protocol) on a malformed block and Error(Checksum) on a bad status checksum.
Response parseResponse(std::string_view block);
// "KEY:value;C" lines of VV, PP, II into a map; checksums verified.
std::map<std::string, std::string> parseInfo(const Response& response);

struct ScanData {
  uint32_t stamp_ms = 0;                // raw 24-bit sensor time
  std::vector<uint32_t> ranges_mm;      // raw values: < kMinRangeMm are error codes; multi-echo:
                                        // each step's first echo
  std::vector<uint32_t> intensities;    // empty unless requested
  // Multi-echo replies only (empty otherwise): values sent per step (1..kMaxEchoes), and
  // kMaxEchoes slots per step (step k, echo e at k * kMaxEchoes + e) in the order sent, 0 past
  // the step's count; intensities empty unless requested.
  std::vector<uint8_t> echo_counts;
  std::vector<uint32_t> echo_ranges_mm;
  std::vector<uint32_t> echo_intensities;
};
// The timestamp line and payload of a GD/GS/GE/MD/MS/ME reply. value_chars is 2 (GS/MS) or 3;
// with intensity each step is range + intensity. expected_values = 0 accepts any count (of
// steps). multi_echo: an HD/HE/ND/NE reply (value_chars must be 3), '&'-separated echoes; a '&'
// before the first step or a step with more than kMaxEchoes echoes is Error(Protocol).
// Throws Error(Checksum) on a bad line checksum, Error(Protocol) otherwise.
ScanData parseScanData(const Response& response, int value_chars, bool intensity,
                       size_t expected_values = 0, bool multi_echo = false);
// The payload (before encodeBlock) of a multi-echo reply: step k has counts[k] (1..kMaxEchoes)
// echoes, ranges_mm[k * kMaxEchoes + e] (and intensities, when not null, the same layout), each
// 3 characters; values above 3 characters' range are clamped. Throws std::invalid_argument on
// sizes or counts that do not fit.
std::string encodeMultiEchoPayload(const std::vector<uint8_t>& counts, const std::vector<uint32_t>& ranges_mm,
                                   const std::vector<uint32_t>* intensities);

// A human-readable meaning of a status code for a command, always including the code.
std::string describeStatus(std::string_view command, std::string_view status);

// 0 for error codes (no return), metres otherwise.
float rangeToM(uint32_t range_mm);

// The unwrapped value of a 24-bit stamp nearest to reference_ms (an unwrapped ms value).
int64_t unwrapStamp(uint32_t raw_ms, int64_t reference_ms);

// ---------------------------------------------------------------------------------------------
// Device description (from PP, VV, II)

struct DeviceParams {
  std::string model;         // PP MODL, e.g. "UTM-30LX"
  int dmin_mm = 0;           // shortest valid range
  int dmax_mm = 0;           // longest range the sensor reports
  int ares = 0;              // steps per full turn (1440: 0.25 deg)
  int amin = 0;              // first measurable step
  int amax = 0;              // last measurable step
  int afrt = 0;              // step straight ahead (the laser frame's x axis)
  int scan_rpm = 0;          // mirror speed; one scan per turn
  std::string version_text;  // VV lines, "KEY:value" joined by "; "
  std::string state_text;    // II lines, "KEY:value" joined by "; "
};

// Angle of beam i in the laser frame (rad, counter-clockwise from x), for a scan of steps
// first_step.. grouped by cluster: the centre of the group, (step - AFRT) * 2pi / ARES.
double beamAngleRad(const DeviceParams& p, int first_step, int cluster, int i);
// Time of beam i after beam 0 (s): the mirror turns ARES steps per 60/scan_rpm s.
double beamTimeS(const DeviceParams& p, int cluster, int i);
// One mirror turn (s).
double scanPeriodS(const DeviceParams& p);

// ---------------------------------------------------------------------------------------------
// Clock

// Sensor ms counter -> host µs. sync() anchors the offset on TM1 round trips: each sample
// bounds the offset (the reply's counter value was read between send and receive), the bounds
// of all samples are intersected, falling back to the smallest-round-trip sample if they
// disagree. addArrival() then estimates the rate from the lower envelope of scan arrival times
// (per-bucket minimum delay, least-squares line): constant transport delay cancels out, and the
// line pivots on the TM1 anchor so the offset stays the TM1 one. A refit changes the stamps by
// (time since the anchor) x (rate change), ms on a loaded host; that change is not taken at once
// (a step inside a sweep) but slewed in at kSlewPpm from the newest arrival on, as NTP slews.
class ClockModel {
 public:
  struct SyncSample {
    int64_t host_send_us;  // host time just before the TM1 command was written
    int64_t host_recv_us;  // host time just after its reply was read
    uint32_t sensor_ms;    // raw 24-bit counter in the reply
  };
  // Re-anchors and clears the arrival history; a rate estimated before is kept (same crystal).
  // Throws std::invalid_argument on no samples.
  void sync(const std::vector<SyncSample>& samples);
  bool synced() const { return synced_; }
  // Unwraps a raw stamp to the value nearest the model's prediction at host time host_us.
  int64_t unwrap(uint32_t raw_ms, int64_t host_us) const;
  // A scan stamped sensor_ms (unwrapped) began to arrive at host_us with no backlog.
  void addArrival(int64_t sensor_ms, int64_t host_us);
  // Host time of the middle of sensor millisecond sensor_ms (unwrapped): the anchored line plus
  // what is left of the last refits' slew.
  int64_t toHostUs(int64_t sensor_ms) const;
  // Sensor clock rate relative to the host, ppm (+ = sensor runs fast); 0 until estimated.
  double driftPpm() const { return (1.0 / host_per_sensor_ - 1.0) * 1e6; }
  bool driftEstimated() const { return drift_estimated_; }
  // Half width of the offset interval at sync (µs): the anchor's uncertainty.
  double syncUncertaintyUs() const { return sync_halfwidth_us_; }

  static constexpr int64_t kBucketMs = 500;       // arrival minimum taken per bucket
  static constexpr size_t kMaxBuckets = 240;      // two minutes of history
  static constexpr int kMinBuckets = 4;           // and at least kMinSpanMs of them
  static constexpr int64_t kMinSpanMs = 1500;
  static constexpr double kMaxDriftPpm = 10000;   // fits beyond this are rejected as junk
  static constexpr double kSlewPpm = 5000;        // a refit's change of the stamps is spread at this rate (0.125 ms a 25 ms scan)

 private:
  struct Bucket {
    int64_t index;
    int64_t sensor_ms;
    double residual_us;
  };
  void fit();
  double anchoredUs(int64_t sensor_ms) const;  // the anchored line alone
  double slewUs(int64_t sensor_ms) const;      // the slew left at sensor_ms

  bool synced_ = false;
  int64_t anchor_sensor_ms_ = 0;
  double anchor_host_us_ = 0;  // host time of the middle of anchor_sensor_ms_
  double sync_halfwidth_us_ = 0;
  double host_per_sensor_ = 1.0;
  bool drift_estimated_ = false;
  std::deque<Bucket> buckets_;
  int64_t newest_sensor_ms_ = 0;  // the newest arrival's since sync (every bucket's is at most this)
  int64_t slew_from_ms_ = 0;      // the last refit's sensor ms, where the slew was slew0_us_
  double slew0_us_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Driver

struct Scan {
  int64_t stamp_us = 0;          // host time at which the sensor stamped the scan
  uint32_t sensor_stamp_ms = 0;  // raw 24-bit sensor time
  int64_t seq = 0;               // scan number counted from sensor time: dropped scans leave gaps
  std::vector<float> ranges_m;   // per beam; 0 = no return (error code)
  std::vector<float> intensities;  // per beam, sensor units; empty without intensity
  // Options::multi_echo only (empty otherwise): per beam its echoes with a valid range
  // (0..kMaxEchoes), and kMaxEchoes slots per beam of their ranges (m) and intensities, nearest
  // first, 0 past the count. ranges_m holds each beam's first echo as sent.
  std::vector<uint8_t> echo_counts;
  std::vector<float> echo_ranges_m;
  std::vector<float> echo_intensities;
  double angle_min_rad = 0;        // angle of beam 0, laser frame
  double angle_increment_rad = 0;  // between beams
  double time_increment_s = 0;     // between beams
};

struct Stats {
  int64_t scans_ok = 0;
  int64_t checksum_errors = 0;  // scans dropped for a bad line checksum
  int64_t resyncs = 0;          // times bytes had to be skipped to find the next reply
  int64_t reconnects = 0;
  int64_t timeouts = 0;         // stalls inside a reply
};

class Link;

// Not thread-safe: one thread owns a Driver.
class Driver {
 public:
  struct Options {
    std::string device;       // "/dev/ttyACM0" | "tcp:HOST[:PORT]" | "HOST:PORT" (numeric port)
    bool intensity = true;    // ME / GE (range + intensity) instead of MD / GD
    bool multi_echo = false;  // ND / NE (HD / HE): up to kMaxEchoes echoes per beam
    int first_step = -1;      // -1 = AMIN
    int last_step = -1;       // -1 = AMAX
    int cluster = 1;          // adjacent steps merged per beam, 1..99
    int skip_scans = 0;       // scans the sensor skips between two it sends, 0..9
    int timeout_ms = 1000;    // for a command reply, and the longest stall inside a scan
    int sync_samples = 20;    // TM1 round trips at open(), 1..100
    int64_t stamp_offset_us = 0;  // added to every stamp (e.g. a calibrated latency)
    std::function<int64_t()> host_clock_us;  // host time for stamps; empty = steady_clock
    // Throws std::invalid_argument.
    void validate() const;
  };

  explicit Driver(Options options);
  ~Driver();
  Driver(const Driver&) = delete;
  Driver& operator=(const Driver&) = delete;

  // Connects and prepares the sensor: stops any stream or time-adjust mode a previous session
  // left, SCIP2.0, VV, PP, II, QT, TM0 + TM1 x sync_samples + TM2 (clock sync), BM. Can be
  // called again after a failure. Throws Error, or std::invalid_argument when the configured
  // steps do not fit the sensor.
  void open();
  // Sends QT (best effort) and closes the link. Never throws.
  void close() noexcept;
  bool isOpen() const;
  // close(), open(), and startStreaming() again if a stream was requested (startStreaming()
  // without a later stopStreaming()). stats().reconnects counts the successful ones.
  void reconnect();

  const DeviceParams& params() const { return params_; }
  const Stats& stats() const { return stats_; }
  const ClockModel& clock() const { return clock_; }
  const Options& options() const { return options_; }

  // MD or ME (ND or NE with multi_echo) with 0 = endless scans.
  void startStreaming();
  // QT: ends the stream, laser off.
  void stopStreaming();
  bool isStreaming() const { return streaming_; }
  // Waits up to timeout_ms for a scan to begin; nullopt if none did. A scan that has begun
  // must complete with no stall longer than Options::timeout_ms, else Error(Timeout) (the
  // next call resynchronises). A scan with a bad checksum is dropped and counted, and the
  // wait goes on. Throws Error(Device) when the stream carries an error status, Error(Link)
  // when the connection is lost (isOpen() becomes false).
  std::optional<Scan> readScan(int timeout_ms);
  // One scan with GD / GE (HD / HE with multi_echo) while not streaming.
  Scan singleScan();

  // Beams per scan and the geometry of beam i with the configured steps and cluster.
  int beamCount() const;
  double beamAngleRad(int i) const;
  double beamTimeS(int i) const;

 private:
  struct Read {
    int64_t offset;   // absolute offset of the read's first byte in the received stream
    int64_t host_us;  // host time just after the read
    bool waited;      // the link was idle when the read began
  };
  int64_t hostNow() const;
  void ensureOpen(const char* what) const;
  void dropLink();
  void write(const std::string& data);
  size_t fill(int timeout_ms);
  std::optional<std::string> takeLine();
  std::optional<std::string> readLine(int64_t deadline_real_us, bool in_block, bool extend);
  void discardPending();
  std::string tolerantCommand(const std::string& cmd);
  Response command(const std::string& cmd, std::initializer_list<const char*> ok_status = {"00"});
  std::string scanCommand(const char* two_letters, bool with_count) const;
  bool isStreamEcho(std::string_view line) const;
  Scan makeScan(const ScanData& data, int64_t arrival_host_us, bool fresh, bool streamed);
  void syncClock();

  Options options_;
  DeviceParams params_;
  Stats stats_;
  ClockModel clock_;
  std::unique_ptr<Link> link_;
  bool streaming_ = false;
  bool want_streaming_ = false;  // what reconnect() restores
  bool resync_ = false;          // skipping bytes until the next reply
  int first_step_ = 0;
  int last_step_ = 0;
  std::string stream_prefix_;  // the stream command's echo without its count digits

  std::string rx_;  // received bytes; those from rx_pos_ on are unread
  size_t rx_pos_ = 0;
  int64_t rx_consumed_ = 0;       // absolute offset of rx_[rx_pos_]
  int64_t last_line_offset_ = 0;  // absolute offset of the line takeLine() returned last
  std::deque<Read> reads_;        // recent reads, for arrival times
  int64_t last_rx_real_us_ = 0;   // steady time of the last byte received

  int64_t seq_base_ = 0;
  int64_t last_seq_ = -1;
  std::optional<int64_t> stream_first_stamp_ms_;
};

}  // namespace rc::scip
