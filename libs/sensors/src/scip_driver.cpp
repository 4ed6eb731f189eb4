// SCIP 2.0 driver: command/response handling, streaming, resynchronisation, clock sync.
#include <rc/sensors/link.hpp>
#include <rc/sensors/scip.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace rc::scip {
namespace {

constexpr size_t kMaxLine = 8192;         // longer runs without LF are garbage
constexpr size_t kMaxBlockLines = 4096;   // a full 1081-step ME scan has ~103 lines, NE ~350
constexpr size_t kReadChunk = 16384;

int64_t steadyUs() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}

int parseInt(const std::map<std::string, std::string>& info, const char* key, const std::string& device) {
  auto it = info.find(key);
  if (it == info.end()) throw Error(Error::Kind::Protocol, device + ": PP reply lacks " + key);
  const std::string& v = it->second;
  if (v.empty() || v.size() > 9 || !std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; }))
    throw Error(Error::Kind::Protocol, device + ": PP " + key + " is not a number: '" + v + "'");
  return std::stoi(v);
}

std::string joinInfo(const std::map<std::string, std::string>& info) {
  std::string out;
  for (const auto& [k, v] : info) {
    if (!out.empty()) out += "; ";
    out += k + ":" + v;
  }
  return out;
}

}  // namespace

void Driver::Options::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("scip::Driver::Options: " + what); };
  if (device.empty()) bad("device is empty");
  if (first_step < -1 || first_step > 9999) bad("first_step must be -1 or 0..9999");
  if (last_step < -1 || last_step > 9999) bad("last_step must be -1 or 0..9999");
  if (first_step >= 0 && last_step >= 0 && last_step < first_step) bad("last_step < first_step");
  if (cluster < 1 || cluster > 99) bad("cluster must be 1..99");
  if (skip_scans < 0 || skip_scans > 9) bad("skip_scans must be 0..9");
  if (timeout_ms < 1 || timeout_ms > 600000) bad("timeout_ms must be 1..600000");
  if (sync_samples < 1 || sync_samples > 100) bad("sync_samples must be 1..100");
}

Driver::Driver(Options options) : options_(std::move(options)) { options_.validate(); }

Driver::~Driver() { close(); }

int64_t Driver::hostNow() const { return options_.host_clock_us ? options_.host_clock_us() : steadyUs(); }

bool Driver::isOpen() const { return link_ != nullptr; }

void Driver::ensureOpen(const char* what) const {
  if (!link_) throw Error(Error::Kind::Link, std::string(what) + ": " + options_.device + " is not open");
}

void Driver::dropLink() {
  link_.reset();
  streaming_ = false;
  rx_.clear();
  rx_pos_ = 0;
  reads_.clear();
}

void Driver::close() noexcept {
  if (link_) {
    try {
      link_->write("QT\n", 100);
    } catch (...) {
      // The link may already be gone; closing must not fail.
    }
  }
  dropLink();
}

void Driver::write(const std::string& data) {
  ensureOpen("write");
  try {
    link_->write(data, options_.timeout_ms);
  } catch (const Error& e) {
    if (e.kind() == Error::Kind::Link) dropLink();
    throw;
  }
}

size_t Driver::fill(int timeout_ms) {
  ensureOpen("read");
  char buf[kReadChunk];
  bool waited = false;
  size_t n = 0;
  try {
    n = link_->read(buf, sizeof buf, timeout_ms, &waited);
  } catch (const Error& e) {
    if (e.kind() == Error::Kind::Link) dropLink();
    throw;
  }
  if (n == 0) return 0;
  if (rx_pos_ > kReadChunk * 4) {
    rx_.erase(0, rx_pos_);
    rx_pos_ = 0;
  }
  reads_.push_back({rx_consumed_ + static_cast<int64_t>(rx_.size() - rx_pos_), hostNow(), waited});
  while (reads_.size() > 32) reads_.pop_front();
  rx_.append(buf, n);
  last_rx_real_us_ = steadyUs();
  return n;
}

std::optional<std::string> Driver::takeLine() {
  const size_t lf = rx_.find('\n', rx_pos_);
  size_t end = lf;
  if (lf == std::string::npos) {
    if (rx_.size() - rx_pos_ <= kMaxLine) return std::nullopt;
    end = rx_pos_ + kMaxLine;  // emit the garbage as a line of its own
  }
  std::string line = rx_.substr(rx_pos_, end - rx_pos_);
  const size_t next = lf == std::string::npos ? end : end + 1;
  last_line_offset_ = rx_consumed_;
  rx_consumed_ += static_cast<int64_t>(next - rx_pos_);
  rx_pos_ = next;
  return line;
}

std::optional<std::string> Driver::readLine(int64_t deadline_real_us, bool in_block, bool extend) {
  bool polled = false;
  for (;;) {
    if (auto line = takeLine()) return line;
    const int64_t now = steadyUs();
    int64_t limit = deadline_real_us;
    // A reply that has begun may finish after the caller's deadline while bytes keep coming.
    if (extend && (in_block || rx_.size() > rx_pos_))
      limit = std::max(limit, last_rx_real_us_ + int64_t{options_.timeout_ms} * 1000);
    if (now >= limit) {
      // Past the deadline, still take what the OS already holds (readScan(0) polls).
      if (polled || fill(0) == 0) return std::nullopt;
      polled = true;
      continue;
    }
    fill(static_cast<int>(std::min<int64_t>((limit - now + 999) / 1000, 60000)));
  }
}

void Driver::discardPending() {
  rx_consumed_ += static_cast<int64_t>(rx_.size() - rx_pos_);
  rx_.clear();
  rx_pos_ = 0;
}

Response Driver::command(const std::string& cmd, std::initializer_list<const char*> ok_status) {
  ensureOpen(cmd.c_str());
  write(cmd + "\n");
  const int64_t deadline = steadyUs() + int64_t{options_.timeout_ms} * 1000;
  for (;;) {  // lines before the echo are leftovers (e.g. the tail of a stream)
    auto line = readLine(deadline, false, false);
    if (!line) {
      ++stats_.timeouts;
      throw Error(Error::Kind::Timeout, options_.device + ": no reply to " + cmd);
    }
    if (*line == cmd) break;
  }
  std::string block = cmd + "\n";
  for (;;) {
    auto line = readLine(deadline, true, false);
    if (!line) {
      ++stats_.timeouts;
      throw Error(Error::Kind::Timeout, options_.device + ": incomplete reply to " + cmd);
    }
    block += *line;
    block += '\n';
    if (line->empty()) break;
    if (block.size() > kMaxBlockLines * 70)
      throw Error(Error::Kind::Protocol, options_.device + ": endless reply to " + cmd);
  }
  Response r;
  try {
    r = parseResponse(block);
  } catch (const Error& e) {
    throw Error(e.kind(), options_.device + ": reply to " + cmd + ": " + e.what());
  }
  for (const char* ok : ok_status)
    if (r.status == ok) return r;
  throw Error(Error::Kind::Device, options_.device + ": " + describeStatus(cmd, r.status), r.status);
}

std::string Driver::tolerantCommand(const std::string& cmd) {
  write(cmd + "\n");
  const int64_t deadline = steadyUs() + int64_t{options_.timeout_ms} * 1000;
  for (;;) {
    auto line = readLine(deadline, false, false);
    if (!line) return {};
    if (*line == cmd) break;
  }
  std::string status;
  for (bool first = true;; first = false) {
    auto line = readLine(deadline, true, false);
    if (!line) return status;
    if (line->empty()) return status;
    if (first) status = line->size() == 3 ? line->substr(0, 2) : *line;
  }
}

void Driver::open() {
  close();
  options_.validate();
  link_ = openLink(options_.device, options_.timeout_ms);
  discardPending();
  reads_.clear();
  resync_ = false;
  try {
    // Whatever a previous session left running: a stream, time-adjust mode, or SCIP 1.1.
    if (tolerantCommand("QT") == "0E") {
      tolerantCommand("TM2");
      tolerantCommand("QT");
    }
    tolerantCommand("SCIP2.0");
    link_->discardInput();
    discardPending();

    DeviceParams p;
    p.version_text = joinInfo(parseInfo(command("VV")));
    const auto pp = parseInfo(command("PP"));
    auto model = pp.find("MODL");
    p.model = model == pp.end() ? std::string() : model->second;
    p.dmin_mm = parseInt(pp, "DMIN", options_.device);
    p.dmax_mm = parseInt(pp, "DMAX", options_.device);
    p.ares = parseInt(pp, "ARES", options_.device);
    p.amin = parseInt(pp, "AMIN", options_.device);
    p.amax = parseInt(pp, "AMAX", options_.device);
    p.afrt = parseInt(pp, "AFRT", options_.device);
    p.scan_rpm = parseInt(pp, "SCAN", options_.device);
    if (p.ares <= 0 || p.scan_rpm <= 0 || p.amin > p.amax)
      throw Error(Error::Kind::Protocol, options_.device + ": implausible PP values (ARES " +
                                             std::to_string(p.ares) + ", SCAN " + std::to_string(p.scan_rpm) + ")");
    p.state_text = joinInfo(parseInfo(command("II")));

    const int first = options_.first_step < 0 ? p.amin : options_.first_step;
    const int last = options_.last_step < 0 ? p.amax : options_.last_step;
    if (first < p.amin || last > p.amax || last < first)
      throw std::invalid_argument("scip::Driver: steps " + std::to_string(first) + ".." + std::to_string(last) +
                                  " outside the sensor's " + std::to_string(p.amin) + ".." + std::to_string(p.amax));
    params_ = p;
    first_step_ = first;
    last_step_ = last;

    command("QT");
    syncClock();
    command("BM", {"00", "02"});
  } catch (...) {
    dropLink();
    throw;
  }
}

void Driver::syncClock() {
  command("TM0", {"00", "01"});
  std::vector<ClockModel::SyncSample> samples;
  samples.reserve(static_cast<size_t>(options_.sync_samples));
  for (int i = 0; i < options_.sync_samples; ++i) {
    const int64_t send = hostNow();
    Response r = command("TM1");
    const int64_t recv = hostNow();
    if (r.lines.empty()) throw Error(Error::Kind::Protocol, options_.device + ": TM1 reply without time");
    std::string_view t = checkLine(r.lines[0]);
    if (t.size() != 4) throw Error(Error::Kind::Protocol, options_.device + ": TM1 time is not 4 characters");
    samples.push_back({send, recv, decode(t)});
  }
  command("TM2", {"00", "01"});
  clock_.sync(samples);
}

void Driver::reconnect() {
  const bool stream = want_streaming_;
  close();
  open();
  if (stream) startStreaming();
  ++stats_.reconnects;
}

std::string Driver::scanCommand(const char* two_letters, bool with_count) const {
  char buf[32];
  if (with_count)
    std::snprintf(buf, sizeof buf, "%s%04d%04d%02d%01d00", two_letters, first_step_, last_step_, options_.cluster,
                  options_.skip_scans);
  else
    std::snprintf(buf, sizeof buf, "%s%04d%04d%02d", two_letters, first_step_, last_step_, options_.cluster);
  return buf;
}

int Driver::beamCount() const {
  if (params_.ares <= 0) return 0;
  return (last_step_ - first_step_) / options_.cluster + 1;
}

double Driver::beamAngleRad(int i) const { return scip::beamAngleRad(params_, first_step_, options_.cluster, i); }

double Driver::beamTimeS(int i) const { return scip::beamTimeS(params_, options_.cluster, i); }

void Driver::startStreaming() {
  ensureOpen("startStreaming");
  want_streaming_ = true;
  if (streaming_) return;
  const char* letters = options_.multi_echo ? (options_.intensity ? "NE" : "ND") : (options_.intensity ? "ME" : "MD");
  const std::string cmd = scanCommand(letters, true);
  command(cmd);
  stream_prefix_ = cmd.substr(0, cmd.size() - 2);
  streaming_ = true;
  resync_ = false;
  stream_first_stamp_ms_.reset();
  seq_base_ = last_seq_ + 1;
}

void Driver::stopStreaming() {
  want_streaming_ = false;
  if (!link_) return;
  streaming_ = false;
  command("QT");
}

bool Driver::isStreamEcho(std::string_view line) const {
  if (line.size() != stream_prefix_.size() + 2 || line.compare(0, stream_prefix_.size(), stream_prefix_) != 0)
    return false;
  const char a = line[line.size() - 2], b = line[line.size() - 1];
  return a >= '0' && a <= '9' && b >= '0' && b <= '9';
}

std::optional<Scan> Driver::readScan(int timeout_ms) {
  ensureOpen("readScan");
  if (!streaming_) throw Error(Error::Kind::Protocol, "readScan: " + options_.device + " is not streaming");
  const int64_t deadline = steadyUs() + int64_t{std::max(0, timeout_ms)} * 1000;
  const size_t expected = static_cast<size_t>(beamCount());
  try {
    for (bool first_pass = true;; first_pass = false) {
      if (!first_pass && steadyUs() >= deadline && rx_pos_ == rx_.size()) return std::nullopt;
      auto line = readLine(deadline, false, true);
      if (!line) {
        if (rx_pos_ != rx_.size())
          throw Error(Error::Kind::Timeout, options_.device + ": stalled inside a line");
        return std::nullopt;
      }
      if (line->empty()) continue;
      const int64_t line_offset = last_line_offset_;
      std::string echo = std::move(*line);
      bool clean = true;
      if (!isStreamEcho(echo)) {
        // Resynchronise: skip to the next echo, which may follow the remains of a broken line.
        if (!resync_) {
          ++stats_.resyncs;
          resync_ = true;
        }
        const size_t at = echo.find(stream_prefix_);
        if (at == std::string::npos || !isStreamEcho(std::string_view(echo).substr(at))) continue;
        echo.erase(0, at);
        clean = false;
      }
      // The host time the echo's first byte arrived, if it came fresh (nothing was backlogged).
      int64_t arrival_us = hostNow();
      bool fresh = false;
      for (auto it = reads_.rbegin(); it != reads_.rend(); ++it) {
        if (it->offset <= line_offset) {
          arrival_us = it->host_us;
          fresh = clean && it->offset == line_offset && it->waited;
          break;
        }
      }

      Response r;
      r.echo = echo;
      bool overlong = false;
      for (;;) {
        auto l = readLine(deadline, true, true);
        if (!l) throw Error(Error::Kind::Timeout, options_.device + ": stalled inside a scan");
        if (l->empty()) break;
        if (r.lines.size() >= kMaxBlockLines) {
          overlong = true;
          break;
        }
        r.lines.push_back(std::move(*l));
      }
      if (overlong || r.lines.empty() || r.lines[0].size() != 3) {
        if (!resync_) ++stats_.resyncs;
        resync_ = true;
        continue;
      }
      try {
        r.status = std::string(checkLine(r.lines[0]));
      } catch (const Error&) {
        ++stats_.checksum_errors;
        continue;
      }
      r.lines.erase(r.lines.begin());
      if (r.status == "00") continue;  // the acknowledgement of the stream command
      if (r.status != "99")
        throw Error(Error::Kind::Device, options_.device + ": " + describeStatus(echo, r.status), r.status);
      ScanData data;
      try {
        data = parseScanData(r, 3, options_.intensity, expected, options_.multi_echo);
      } catch (const Error& e) {
        if (e.kind() == Error::Kind::Checksum) {
          ++stats_.checksum_errors;
        } else {
          ++stats_.resyncs;
          resync_ = true;
        }
        continue;
      }
      resync_ = false;
      ++stats_.scans_ok;
      return makeScan(data, arrival_us, fresh, true);
    }
  } catch (const Error& e) {
    if (e.kind() == Error::Kind::Timeout) {
      ++stats_.timeouts;
      resync_ = true;
      if (link_) discardPending();
    }
    throw;
  }
}

Scan Driver::singleScan() {
  ensureOpen("singleScan");
  if (streaming_) throw Error(Error::Kind::Protocol, "singleScan: " + options_.device + " is streaming");
  const char* letters = options_.multi_echo ? (options_.intensity ? "HE" : "HD") : (options_.intensity ? "GE" : "GD");
  Response r = command(scanCommand(letters, false));
  ScanData data = parseScanData(r, 3, options_.intensity, static_cast<size_t>(beamCount()), options_.multi_echo);
  ++stats_.scans_ok;
  return makeScan(data, hostNow(), false, false);
}

Scan Driver::makeScan(const ScanData& data, int64_t arrival_host_us, bool fresh, bool streamed) {
  const int64_t sensor_ms = clock_.unwrap(data.stamp_ms, arrival_host_us);
  if (fresh) clock_.addArrival(sensor_ms, arrival_host_us);
  Scan s;
  s.sensor_stamp_ms = data.stamp_ms;
  s.stamp_us = clock_.toHostUs(sensor_ms) + options_.stamp_offset_us;
  int64_t seq = last_seq_ + 1;
  if (streamed) {
    if (!stream_first_stamp_ms_) {
      stream_first_stamp_ms_ = sensor_ms;
      seq = seq_base_;
    } else {
      const double period_ms = 60000.0 / params_.scan_rpm * (options_.skip_scans + 1);
      seq = seq_base_ + std::llround(static_cast<double>(sensor_ms - *stream_first_stamp_ms_) / period_ms);
    }
  }
  last_seq_ = s.seq = std::max(seq, last_seq_ + 1);
  s.ranges_m.resize(data.ranges_mm.size());
  std::transform(data.ranges_mm.begin(), data.ranges_mm.end(), s.ranges_m.begin(), rangeToM);
  s.intensities.assign(data.intensities.begin(), data.intensities.end());
  if (!data.echo_counts.empty()) {
    // Valid echoes only (error codes dropped), nearest first.
    const size_t n = data.echo_counts.size(), E = static_cast<size_t>(kMaxEchoes);
    const bool with_i = !data.echo_intensities.empty();
    s.echo_counts.assign(n, 0);
    s.echo_ranges_m.assign(n * E, 0.0f);
    if (with_i) s.echo_intensities.assign(n * E, 0.0f);
    for (size_t k = 0; k < n; ++k) {
      std::pair<float, float> e[kMaxEchoes];
      size_t c = 0;
      for (size_t j = 0; j < data.echo_counts[k]; ++j) {
        const float r = rangeToM(data.echo_ranges_mm[k * E + j]);
        if (r > 0) e[c++] = {r, with_i ? static_cast<float>(data.echo_intensities[k * E + j]) : 0.0f};
      }
      for (size_t j = 1; j < c; ++j)  // insertion sort of at most kMaxEchoes
        for (size_t q = j; q > 0 && e[q].first < e[q - 1].first; --q) std::swap(e[q], e[q - 1]);
      s.echo_counts[k] = static_cast<uint8_t>(c);
      for (size_t j = 0; j < c; ++j) {
        s.echo_ranges_m[k * E + j] = e[j].first;
        if (with_i) s.echo_intensities[k * E + j] = e[j].second;
      }
    }
  }
  s.angle_min_rad = beamAngleRad(0);
  s.angle_increment_rad = 2.0 * 3.14159265358979323846 * options_.cluster / params_.ares;
  s.time_increment_s = beamTimeS(1);
  return s;
}

}  // namespace rc::scip
