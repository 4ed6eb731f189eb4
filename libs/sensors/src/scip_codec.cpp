// SCIP 2.0 codec: pure functions on bytes, no I/O. Every input is bounds-checked so arbitrary
// bytes either parse or throw Error.
#include <rc/sensors/scip.hpp>

#include <algorithm>
#include <cmath>

namespace rc::scip {

Error::Error(Kind kind, const std::string& what, std::string status)
    : std::runtime_error(what), kind_(kind), status_(std::move(status)) {}

const char* toString(Error::Kind kind) {
  switch (kind) {
    case Error::Kind::Link: return "link";
    case Error::Kind::Timeout: return "timeout";
    case Error::Kind::Protocol: return "protocol";
    case Error::Kind::Checksum: return "checksum";
    case Error::Kind::Device: return "device";
  }
  return "?";
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr char kOffset = 0x30;
constexpr char kMaxChar = 0x30 + 63;

std::string printable(std::string_view s, size_t max = 40) {
  std::string out;
  for (size_t i = 0; i < s.size() && i < max; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  if (s.size() > max) out += "...";
  return out;
}

}  // namespace

char checksum(std::string_view data) {
  unsigned sum = 0;
  for (char c : data) sum += static_cast<unsigned char>(c);
  return static_cast<char>((sum & 0x3F) + kOffset);
}

std::string encode(uint32_t value, int chars) {
  if (chars < 1 || chars > 4) throw std::invalid_argument("scip::encode: chars must be 1..4");
  if (value >> (6 * chars))
    throw std::invalid_argument("scip::encode: " + std::to_string(value) + " does not fit in " +
                                std::to_string(chars) + " characters");
  std::string out(static_cast<size_t>(chars), kOffset);
  for (int i = chars - 1; i >= 0; --i) {
    out[static_cast<size_t>(i)] = static_cast<char>(kOffset + (value & 0x3F));
    value >>= 6;
  }
  return out;
}

uint32_t decode(std::string_view chars) {
  if (chars.empty() || chars.size() > 4)
    throw Error(Error::Kind::Protocol, "scip::decode: " + std::to_string(chars.size()) + " characters");
  uint32_t v = 0;
  for (char c : chars) {
    if (c < kOffset || c > kMaxChar)
      throw Error(Error::Kind::Protocol, "scip::decode: invalid character in '" + printable(chars) + "'");
    v = (v << 6) | static_cast<uint32_t>(c - kOffset);
  }
  return v;
}

std::string_view checkLine(std::string_view line, bool info_line) {
  if (line.size() < 2)
    throw Error(Error::Kind::Protocol, "line too short for a checksum: '" + printable(line) + "'");
  const char got = line.back();
  std::string_view data = line.substr(0, line.size() - 1);
  if (info_line) {
    if (data.back() != ';')
      throw Error(Error::Kind::Protocol, "info line without ';': '" + printable(line) + "'");
    data.remove_suffix(1);
    // The specification sums the bytes before ';'; some firmware includes it (urg_c accepts both).
    if (got == checksum(data) || got == checksum(line.substr(0, line.size() - 1))) return data;
  } else if (got == checksum(data)) {
    return data;
  }
  throw Error(Error::Kind::Checksum, "checksum mismatch on line '" + printable(line) + "' (expected '" +
                                         std::string(1, checksum(data)) + "')");
}

std::string checkedLine(std::string_view data) {
  std::string out(data);
  out += checksum(data);
  out += '\n';
  return out;
}

std::string encodeBlock(std::string_view payload) {
  std::string out;
  out.reserve(payload.size() + 2 * (payload.size() / kLineDataChars + 1));
  for (size_t i = 0; i < payload.size(); i += kLineDataChars)
    out += checkedLine(payload.substr(i, kLineDataChars));
  return out;
}

Response parseResponse(std::string_view block) {
  Response r;
  size_t pos = 0;
  int index = 0;
  bool ended = false;
  while (pos < block.size()) {
    size_t lf = block.find('\n', pos);
    if (lf == std::string_view::npos)
      throw Error(Error::Kind::Protocol, "reply ends inside a line: '" + printable(block.substr(pos)) + "'");
    std::string_view line = block.substr(pos, lf - pos);
    pos = lf + 1;
    if (line.empty()) {
      ended = true;
      break;
    }
    if (index == 0) {
      for (char c : line)
        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F)
          throw Error(Error::Kind::Protocol, "non-printable echo '" + printable(line) + "'");
      r.echo = std::string(line);
    } else if (index == 1) {
      if (line.size() != 3)
        throw Error(Error::Kind::Protocol, "bad status line '" + printable(line) + "' after '" + printable(r.echo) + "'");
      r.status = std::string(checkLine(line));
    } else {
      r.lines.emplace_back(line);
    }
    ++index;
  }
  if (index < 2) throw Error(Error::Kind::Protocol, "reply without status line");
  if (ended && pos != block.size())
    throw Error(Error::Kind::Protocol, "bytes after the end of the reply to '" + printable(r.echo) + "'");
  return r;
}

std::map<std::string, std::string> parseInfo(const Response& response) {
  std::map<std::string, std::string> out;
  for (const std::string& line : response.lines) {
    std::string_view data = checkLine(line, true);
    size_t colon = data.find(':');
    if (colon == std::string_view::npos || colon == 0)
      throw Error(Error::Kind::Protocol, "info line without 'KEY:': '" + printable(line) + "'");
    out.emplace(std::string(data.substr(0, colon)), std::string(data.substr(colon + 1)));
  }
  return out;
}

ScanData parseScanData(const Response& response, int value_chars, bool intensity, size_t expected_values,
                       bool multi_echo) {
  if (value_chars < 2 || value_chars > 4) throw std::invalid_argument("parseScanData: value_chars must be 2..4");
  if (multi_echo && value_chars != 3) throw std::invalid_argument("parseScanData: multi-echo values have 3 characters");
  if (response.status != "00" && response.status != "99")
    throw Error(Error::Kind::Device, describeStatus(std::string_view(response.echo).substr(0, 2), response.status),
                response.status);
  if (response.lines.empty()) throw Error(Error::Kind::Protocol, "scan reply without timestamp");
  ScanData out;
  std::string_view stamp = checkLine(response.lines[0]);
  if (stamp.size() != 4) throw Error(Error::Kind::Protocol, "timestamp of " + std::to_string(stamp.size()) + " characters");
  out.stamp_ms = decode(stamp);

  std::string payload;
  payload.reserve(response.lines.size() * kLineDataChars);
  for (size_t i = 1; i < response.lines.size(); ++i) {
    std::string_view data = checkLine(response.lines[i]);
    if (data.size() > static_cast<size_t>(kLineDataChars) ||
        (i + 1 < response.lines.size() && data.size() != static_cast<size_t>(kLineDataChars)))
      throw Error(Error::Kind::Protocol, "data line " + std::to_string(i) + " of " + std::to_string(data.size()) +
                                             " characters");
    payload.append(data);
  }
  const size_t w = static_cast<size_t>(value_chars);
  const size_t per_step = w * (intensity ? 2 : 1);
  const std::string_view p = payload;
  if (multi_echo) {
    const size_t E = static_cast<size_t>(kMaxEchoes);
    const size_t max_steps = expected_values ? expected_values : p.size() / per_step + 1;
    out.ranges_mm.reserve(std::min(max_steps, p.size() / per_step + 1));
    for (size_t pos = 0; pos < p.size();) {
      const bool later = p[pos] == kEchoSeparator;
      if (later) {
        if (out.echo_counts.empty())
          throw Error(Error::Kind::Protocol, "multi-echo payload begins with '&'");
        if (out.echo_counts.back() >= kMaxEchoes)
          throw Error(Error::Kind::Protocol, "step " + std::to_string(out.echo_counts.size() - 1) + " has more than " +
                                                 std::to_string(kMaxEchoes) + " echoes");
        ++pos;
      }
      if (p.size() - pos < per_step)
        throw Error(Error::Kind::Protocol, "multi-echo payload ends inside a value at character " + std::to_string(pos));
      const uint32_t r = decode(p.substr(pos, w));
      const uint32_t in = intensity ? decode(p.substr(pos + w, w)) : 0;
      pos += per_step;
      if (!later) {
        if (expected_values && out.echo_counts.size() >= expected_values)
          throw Error(Error::Kind::Protocol, "scan of more than " + std::to_string(expected_values) + " steps");
        out.echo_counts.push_back(0);
        out.ranges_mm.push_back(r);
        if (intensity) out.intensities.push_back(in);
        out.echo_ranges_mm.resize(out.echo_ranges_mm.size() + E, 0);
        if (intensity) out.echo_intensities.resize(out.echo_intensities.size() + E, 0);
      }
      const size_t slot = (out.echo_counts.size() - 1) * E + out.echo_counts.back();
      out.echo_ranges_mm[slot] = r;
      if (intensity) out.echo_intensities[slot] = in;
      ++out.echo_counts.back();
    }
    if (expected_values && out.echo_counts.size() != expected_values)
      throw Error(Error::Kind::Protocol, "scan of " + std::to_string(out.echo_counts.size()) + " steps, expected " +
                                             std::to_string(expected_values));
    return out;
  }
  if (payload.size() % per_step != 0)
    throw Error(Error::Kind::Protocol, "payload of " + std::to_string(payload.size()) +
                                           " characters is not a whole number of steps");
  const size_t n = payload.size() / per_step;
  if (expected_values && n != expected_values)
    throw Error(Error::Kind::Protocol, "scan of " + std::to_string(n) + " steps, expected " +
                                           std::to_string(expected_values));
  out.ranges_mm.resize(n);
  if (intensity) out.intensities.resize(n);
  for (size_t k = 0; k < n; ++k) {
    out.ranges_mm[k] = decode(p.substr(k * per_step, w));
    if (intensity) out.intensities[k] = decode(p.substr(k * per_step + w, w));
  }
  return out;
}

std::string encodeMultiEchoPayload(const std::vector<uint8_t>& counts, const std::vector<uint32_t>& ranges_mm,
                                   const std::vector<uint32_t>* intensities) {
  const size_t E = static_cast<size_t>(kMaxEchoes);
  if (ranges_mm.size() != counts.size() * E)
    throw std::invalid_argument("encodeMultiEchoPayload: ranges_mm must hold kMaxEchoes values per step");
  if (intensities && intensities->size() != ranges_mm.size())
    throw std::invalid_argument("encodeMultiEchoPayload: intensities must be laid out as ranges_mm");
  constexpr uint32_t kMax3 = (1u << 18) - 1;
  std::string p;
  p.reserve(counts.size() * (intensities ? 7 : 4));
  for (size_t k = 0; k < counts.size(); ++k) {
    if (counts[k] < 1 || counts[k] > kMaxEchoes)
      throw std::invalid_argument("encodeMultiEchoPayload: step " + std::to_string(k) + " has " +
                                  std::to_string(counts[k]) + " echoes (1.." + std::to_string(kMaxEchoes) + ")");
    for (size_t e = 0; e < counts[k]; ++e) {
      if (e > 0) p += kEchoSeparator;
      p += encode(std::min(ranges_mm[k * E + e], kMax3), 3);
      if (intensities) p += encode(std::min((*intensities)[k * E + e], kMax3), 3);
    }
  }
  return p;
}

std::string describeStatus(std::string_view command, std::string_view status) {
  const std::string cmd(command.substr(0, 2));
  const std::string st(status);
  std::string text;
  auto num = [&]() -> int {
    if (st.size() == 2 && st[0] >= '0' && st[0] <= '9' && st[1] >= '0' && st[1] <= '9')
      return (st[0] - '0') * 10 + (st[1] - '0');
    return -1;
  };
  const int n = num();
  if (st == "00") text = "ok";
  else if (st == "99") text = "scan data";
  else if (st == "0A") text = "unable to create transmission data or reply";
  else if (st == "0B") text = "buffer shortage, or command repeated while being processed";
  else if (st == "0C" || st == "0F") text = "command with insufficient parameters";
  else if (st == "0D" || st == "0E") text = "undefined command, or not accepted in this state (time-adjust mode?)";
  else if (st == "0G") text = "string tag longer than 16 characters";
  else if (st == "0H") text = "string tag with invalid characters";
  else if (st == "0I") text = "sensor is in firmware update mode";
  else if (cmd == "BM" && st == "01") text = "unable to control the laser (laser malfunction)";
  else if (cmd == "BM" && st == "02") text = "laser already on";
  else if (cmd == "TM" && st == "01") text = "time-adjust mode in the wrong state for this TM command";
  else if ((cmd == "MD" || cmd == "MS" || cmd == "ME" || cmd == "GD" || cmd == "GS" || cmd == "GE" || cmd == "ND" ||
            cmd == "NE" || cmd == "HD" || cmd == "HE") &&
           n >= 1) {
    if (n == 1) text = "starting step has a non-numeric value";
    else if (n == 2) text = "end step has a non-numeric value";
    else if (n == 3) text = "cluster count has a non-numeric value";
    else if (n == 4) text = "end step is out of range";
    else if (n == 5) text = "end step is smaller than the starting step";
    else if (n == 6) text = "scan interval has a non-numeric value";
    else if (n == 7) text = "number of scans has a non-numeric value";
    else if (n == 10) text = "laser is off";
    else if (n >= 21 && n <= 49) text = "processing stopped to verify an error";
    else if (n >= 50 && n <= 97) text = "hardware trouble (e.g. laser, motor)";
    else if (n == 98) text = "resumed after confirming normal laser operation";
  }
  if (text.empty()) text = "unknown status";
  return (cmd.empty() ? std::string() : cmd + ": ") + "status " + printable(st) + " (" + text + ")";
}

float rangeToM(uint32_t range_mm) { return range_mm < kMinRangeMm ? 0.0f : static_cast<float>(range_mm) * 0.001f; }

int64_t unwrapStamp(uint32_t raw_ms, int64_t reference_ms) {
  const int64_t W = kStampWrap;
  const int64_t raw = static_cast<int64_t>(raw_ms % kStampWrap);
  int64_t ref_mod = reference_ms % W;
  if (ref_mod < 0) ref_mod += W;
  int64_t diff = raw - ref_mod;
  if (diff >= W / 2) diff -= W;
  if (diff < -W / 2) diff += W;
  return reference_ms + diff;
}

double beamAngleRad(const DeviceParams& p, int first_step, int cluster, int i) {
  if (p.ares <= 0) throw std::invalid_argument("beamAngleRad: ARES must be positive");
  const double step = first_step + static_cast<double>(i) * cluster + (cluster - 1) * 0.5;
  return (step - p.afrt) * 2.0 * kPi / p.ares;
}

double beamTimeS(const DeviceParams& p, int cluster, int i) {
  if (p.ares <= 0 || p.scan_rpm <= 0) throw std::invalid_argument("beamTimeS: ARES and SCAN must be positive");
  return static_cast<double>(i) * cluster * 60.0 / (static_cast<double>(p.scan_rpm) * p.ares);
}

double scanPeriodS(const DeviceParams& p) {
  if (p.scan_rpm <= 0) throw std::invalid_argument("scanPeriodS: SCAN must be positive");
  return 60.0 / p.scan_rpm;
}

}  // namespace rc::scip
