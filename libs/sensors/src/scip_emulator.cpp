// UTM-30LX emulator: one serving thread owns the transport and the device state; the public
// fault setters only queue requests under a mutex and wake it through a pipe.
#include <rc/sensors/scip_emulator.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <mutex>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pty.h>
#include <stdexcept>
#include <sys/socket.h>
#include <termios.h>
#include <thread>
#include <unistd.h>

namespace rc::scip {
namespace {

constexpr size_t kMaxQueue = 256 * 1024;  // ~38 ME scans; beyond that new scans are dropped

int64_t steadyUs() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}

std::string sysError(const std::string& what) { return what + ": " + std::strerror(errno); }

std::string infoLine(const std::string& key, const std::string& value) {
  const std::string data = key + ":" + value;
  return data + ";" + checksum(data) + "\n";
}

bool digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

int toInt(std::string_view s) {
  int v = 0;
  for (char c : s) v = v * 10 + (c - '0');
  return v;
}

}  // namespace

struct Emulator::Impl {
  struct Stream {
    bool on = false;
    std::string letters;
    int first = 0, last = 0, cluster = 1, skip = 0, count = 0, remaining = 0, chars = 3;
    bool intensity = false;
    bool multi = false;  // ND/NE/HD/HE
    int64_t counter = 0;
  };

  Options opt;
  double rate = 1.0;  // sensor seconds per host second
  int64_t start_host_us = 0;
  bool started = false;

  std::thread thread;
  std::atomic<bool> running{false};
  int wake_r = -1, wake_w = -1;

  int listen_fd = -1, conn_fd = -1, master_fd = -1, slave_fd = -1;
  std::atomic<int> port{0};
  std::string link_path, tmp_dir;
  bool down = false;
  int64_t down_until = 0;

  bool laser = false, tm = false;
  Stream stream;
  double next_scan_sensor_us = 0;
  std::string in, out;
  int64_t barrier = -1;  // bytes of `out` to send before a stall begins; -1 = none
  int stall_ms = 0;
  int64_t stall_until = 0;

  mutable std::mutex m;
  int f_corrupt = 0;
  int f_partial = -1;
  int f_drop = -1;
  std::vector<std::pair<std::string, std::string>> f_status;  // (command letters, status)

  std::atomic<int64_t> scans_sent{0}, scans_dropped{0}, commands{0}, connections{0};

  int64_t now() const { return opt.host_clock_us ? opt.host_clock_us() : steadyUs(); }
  double sensorUs(int64_t host_us) const {
    return static_cast<double>(host_us - start_host_us) * rate + opt.offset_ms * 1000.0;
  }
  int64_t hostOfSensorUs(double sensor_us) const {
    return start_host_us + std::llround((sensor_us - opt.offset_ms * 1000.0) / rate);
  }
  int64_t sensorMsUnwrapped(int64_t host_us) const {
    return static_cast<int64_t>(std::floor(sensorUs(host_us) / 1000.0));
  }
  uint32_t sensorMs(int64_t host_us) const { return rawMs(sensorUs(host_us)); }
  static uint32_t rawMs(double sensor_us) {
    int64_t v = static_cast<int64_t>(std::floor(sensor_us / 1000.0)) % int64_t{kStampWrap};
    if (v < 0) v += kStampWrap;
    return static_cast<uint32_t>(v);
  }
  bool tcp() const { return opt.transport == Options::Transport::Tcp; }
  int ioFd() const { return tcp() ? conn_fd : master_fd; }
  int scanRpm() const { return static_cast<int>(std::lround(60e6 / opt.scan_period_us)); }

  void wake() {
    const char c = 1;
    [[maybe_unused]] ssize_t n = ::write(wake_w, &c, 1);
  }

  void openTransport() {
    if (tcp()) {
      int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
      if (fd < 0) throw std::runtime_error(sysError("emulator socket"));
      int one = 1;
      ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      a.sin_port = htons(static_cast<uint16_t>(port.load()));
      if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 4) != 0) {
        const std::string msg = sysError("emulator bind 127.0.0.1:" + std::to_string(port.load()));
        ::close(fd);
        throw std::runtime_error(msg);
      }
      socklen_t len = sizeof a;
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
      port = ntohs(a.sin_port);
      listen_fd = fd;
      return;
    }
    termios t{};
    ::cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    char name[256] = {};
    if (::openpty(&master_fd, &slave_fd, name, &t, nullptr) != 0) throw std::runtime_error(sysError("openpty"));
    ::fcntl(master_fd, F_SETFL, ::fcntl(master_fd, F_GETFL) | O_NONBLOCK);
    ::fcntl(master_fd, F_SETFD, FD_CLOEXEC);
    ::fcntl(slave_fd, F_SETFD, FD_CLOEXEC);
    // Holding the slave open ourselves keeps the master from seeing hang-ups between clients,
    // like a device that stays plugged in while no program has it open.
    const std::string tmp = link_path + ".new";
    ::unlink(tmp.c_str());
    if (::symlink(name, tmp.c_str()) != 0 || ::rename(tmp.c_str(), link_path.c_str()) != 0) {
      const std::string msg = sysError("emulator symlink " + link_path);
      closeTransport();
      throw std::runtime_error(msg);
    }
    ++connections;
  }

  void closeTransport() {
    for (int* fd : {&conn_fd, &listen_fd, &master_fd, &slave_fd}) {
      if (*fd >= 0) ::close(*fd);
      *fd = -1;
    }
    if (!tcp() && !link_path.empty()) ::unlink(link_path.c_str());
  }

  void resetState() {
    laser = tm = false;
    stream.on = false;
    in.clear();
    out.clear();
    barrier = -1;
    stall_until = 0;
  }

  void reply(const std::string& echo, const std::string& status, const std::string& body = {}) {
    out += echo;
    out += '\n';
    out += checkedLine(status);
    out += body;
    out += '\n';
  }

  struct Measured {
    std::vector<uint32_t> r, inten;          // first echo per step
    std::vector<uint32_t> later, later_int;  // (kMaxEchoes - 1) per step
  };

  std::string payload(const Measured& meas, const Stream& s) const {
    const int chars = s.chars;
    const uint32_t max = (1u << (6 * chars)) - 1;
    const std::vector<uint32_t>& r = meas.r;
    constexpr int L = kMaxEchoes - 1;
    std::string p;
    std::vector<uint8_t> counts;
    std::vector<uint32_t> er, ei;
    p.reserve(static_cast<size_t>((s.last - s.first) / s.cluster + 1) * static_cast<size_t>(chars) * 2);
    for (int g0 = s.first; g0 <= s.last; g0 += s.cluster) {
      const int g1 = std::min(s.last, g0 + s.cluster - 1);
      // A cluster reports its shortest valid range, as the device does.
      int pick = g0;
      for (int k = g0; k <= g1; ++k)
        if (r[k] >= kMinRangeMm && (r[pick] < kMinRangeMm || r[k] < r[pick])) pick = k;
      if (!s.multi) {
        p += encode(std::min(r[pick], max), chars);
        if (s.intensity) p += encode(std::min(meas.inten[pick], max), chars);
        continue;
      }
      uint8_t c = 1;
      er.push_back(r[pick]);
      ei.push_back(meas.inten[pick]);
      for (int e = 0; e < L; ++e) {
        const size_t at = static_cast<size_t>(pick) * L + static_cast<size_t>(e);
        const bool has = r[pick] >= kMinRangeMm && c == e + 1 && meas.later[at] >= kMinRangeMm;
        er.push_back(has ? meas.later[at] : 0);
        ei.push_back(has ? meas.later_int[at] : 0);
        c = static_cast<uint8_t>(c + (has ? 1 : 0));
      }
      counts.push_back(c);
    }
    if (s.multi) p = encodeMultiEchoPayload(counts, er, s.intensity ? &ei : nullptr);
    return p;
  }

  void measure(int64_t t, Measured& out) const {
    out.r.assign(kSteps, 0);
    out.inten.assign(kSteps, 0);
    if (opt.source) opt.source(t, out.r, out.inten);
    else Emulator::syntheticRoom(t, out.r, out.inten);
    out.r.resize(kSteps, 1);
    out.inten.resize(kSteps, 0);
    const size_t nl = static_cast<size_t>(kSteps) * (kMaxEchoes - 1);
    out.later.assign(nl, 0);
    out.later_int.assign(nl, 0);
    if (opt.echo_source) opt.echo_source(t, out.later, out.later_int);
    else if (!opt.source) Emulator::syntheticRoomEchoes(t, out.later, out.later_int);
    out.later.resize(nl, 0);
    out.later_int.resize(nl, 0);
  }

  // Parses the step fields of a G*/M* command; returns the status to send.
  std::string parseScanCommand(const std::string& base, bool continuous, Stream& s) const {
    const size_t want = continuous ? 15 : 12;
    if (base.size() != want) return "0C";
    const std::string_view b = base;
    if (!digits(b.substr(2, 4))) return "01";
    if (!digits(b.substr(6, 4))) return "02";
    if (!digits(b.substr(10, 2))) return "03";
    if (continuous && !digits(b.substr(12, 1))) return "06";
    if (continuous && !digits(b.substr(13, 2))) return "07";
    s.letters = base.substr(0, 2);
    s.first = toInt(b.substr(2, 4));
    s.last = toInt(b.substr(6, 4));
    s.cluster = std::max(1, toInt(b.substr(10, 2)));
    s.skip = continuous ? toInt(b.substr(12, 1)) : 0;
    s.count = continuous ? toInt(b.substr(13, 2)) : 0;
    s.remaining = s.count;
    s.chars = s.letters[1] == 'S' ? 2 : 3;
    s.intensity = s.letters[1] == 'E';
    s.multi = s.letters[0] == 'N' || s.letters[0] == 'H';
    if (s.first > kAmax || s.last > kAmax || s.first < kAmin) return "04";
    if (s.last < s.first) return "05";
    return "00";
  }

  void handleCommand(const std::string& line, int64_t t) {
    ++commands;
    const std::string base = line.substr(0, line.find(';'));  // a ";tag" is echoed, not parsed
    const std::string letters = base.substr(0, 2);
    {
      std::lock_guard<std::mutex> lock(m);
      for (auto it = f_status.begin(); it != f_status.end(); ++it) {
        if (!it->first.empty() && it->first == letters) {
          const std::string status = it->second;
          f_status.erase(it);
          reply(line, status);
          return;
        }
      }
    }
    if (tm && letters != "TM") return reply(line, "0E");
    if (base == "SCIP2.0") return reply(line, "00");
    if (base == "VV")
      return reply(line, "00",
                   infoLine("VEND", "Hokuyo Automatic Co.,Ltd.") + infoLine("PROD", "SOKUIKI Sensor TOP-URG UTM-30LX") +
                       infoLine("FIRM", "1.1.6 (rc-scip-emulator)") + infoLine("PROT", "SCIP 2.0") +
                       infoLine("SERI", "00000000"));
    if (base == "PP")
      return reply(line, "00",
                   infoLine("MODL", "UTM-30LX") + infoLine("DMIN", std::to_string(kDmin)) +
                       infoLine("DMAX", std::to_string(kDmax)) + infoLine("ARES", std::to_string(kAres)) +
                       infoLine("AMIN", std::to_string(kAmin)) + infoLine("AMAX", std::to_string(kAmax)) +
                       infoLine("AFRT", std::to_string(kAfrt)) + infoLine("SCAN", std::to_string(scanRpm())));
    if (base == "II") {
      char time_hex[16];
      std::snprintf(time_hex, sizeof time_hex, "%06X", sensorMs(t));
      return reply(line, "00",
                   infoLine("MODL", "UTM-30LX") + infoLine("LASR", laser ? "ON" : "OFF") +
                       infoLine("SCSP", "Initial(" + std::to_string(scanRpm()) + "[rpm])") +
                       infoLine("MESM", stream.on ? "Measuring by Normal Mode" : "Idle") +
                       infoLine("SBPS", tcp() ? "Ethernet 100[Mbps]" : "USB only") + infoLine("TIME", time_hex) +
                       infoLine("STAT", "Sensor works well."));
    }
    if (base == "BM") {
      if (laser) return reply(line, "02");
      laser = true;
      return reply(line, "00");
    }
    if (base == "QT") {
      stream.on = false;
      laser = false;
      return reply(line, "00");
    }
    if (base == "RS") {
      stream.on = false;
      laser = tm = false;
      return reply(line, "00");
    }
    if (base == "TM0") {
      if (tm) return reply(line, "01");
      tm = true;
      return reply(line, "00");
    }
    if (base == "TM1") {
      if (!tm) return reply(line, "01");
      return reply(line, "00", checkedLine(encode(sensorMs(t), 4)));
    }
    if (base == "TM2") {
      if (!tm) return reply(line, "01");
      tm = false;
      return reply(line, "00");
    }
    if (letters == "MD" || letters == "MS" || letters == "ME" || letters == "ND" || letters == "NE") {
      Stream s;
      const std::string status = parseScanCommand(base, true, s);
      reply(line, status);
      if (status != "00") return;
      s.on = true;
      stream = s;
      laser = true;
      const double period = opt.scan_period_us;
      next_scan_sensor_us = (std::floor(sensorUs(t) / period) + 1.0) * period;  // the mirror's next turn
      echo_ = line;
      return;
    }
    if (letters == "GD" || letters == "GS" || letters == "GE" || letters == "HD" || letters == "HE") {
      Stream s;
      const std::string status = parseScanCommand(base, false, s);
      if (status != "00") return reply(line, status);
      if (!laser) return reply(line, "10");
      Measured meas;
      measure(t, meas);
      return reply(line, "00", checkedLine(encode(sensorMs(t), 4)) + encodeBlock(payload(meas, s)));
    }
    reply(line, "0E");
  }
  std::string echo_;  // the stream command as received (with a possible tag)

  void emitScan(int64_t t, uint32_t stamp_ms) {  // t: host time of the scan
    char head[32];
    const int remaining = stream.count > 0 ? std::max(0, stream.remaining - 1) : 0;
    std::snprintf(head, sizeof head, "%s%04d%04d%02d%01d%02d", stream.letters.c_str(), stream.first, stream.last,
                  stream.cluster, stream.skip, remaining);
    std::string echo = head;
    const size_t tag = echo_.find(';');
    if (tag != std::string::npos) echo += echo_.substr(tag);

    std::string status = "99";
    int corrupt = 0, partial = -1;
    {
      std::lock_guard<std::mutex> lock(m);
      for (auto it = f_status.begin(); it != f_status.end(); ++it) {
        if (it->first.empty()) {
          status = it->second;
          f_status.erase(it);
          break;
        }
      }
      corrupt = f_corrupt;
      partial = f_partial;
      f_partial = -1;
    }
    if (status != "99") {
      reply(echo, status);
      return;
    }
    Measured meas;
    measure(t, meas);
    const std::string p = payload(meas, stream);
    std::string block = echo + "\n" + checkedLine("99") + checkedLine(encode(stamp_ms, 4));
    const size_t data_start = block.size();
    int corrupted = 0;
    for (size_t i = 0; i < p.size(); i += kLineDataChars) {
      const std::string_view chunk = std::string_view(p).substr(i, kLineDataChars);
      char c = checksum(chunk);
      if (corrupted < corrupt) {
        c = static_cast<char>(0x30 + ((c - 0x30 + 1) & 0x3F));
        ++corrupted;
      }
      block.append(chunk);
      block += c;
      block += '\n';
    }
    block += '\n';
    if (corrupted) {
      std::lock_guard<std::mutex> lock(m);
      f_corrupt = std::max(0, f_corrupt - corrupted);
    }
    if (partial >= 0) {
      const size_t cut = std::min(block.size() - 2, data_start + 2 * (kLineDataChars + 2) + 30);
      out.append(block, 0, cut);
      barrier = static_cast<int64_t>(out.size());
      stall_ms = partial;
      return;
    }
    if (out.size() > kMaxQueue) {
      ++scans_dropped;
      return;
    }
    out += block;
    ++scans_sent;
  }

  void maybeScan(int64_t t) {
    if (!stream.on || stall_until || barrier >= 0) return;
    const double s = sensorUs(t);
    if (s < next_scan_sensor_us) return;
    const double period = opt.scan_period_us;
    if (s > next_scan_sensor_us + period) next_scan_sensor_us = (std::floor(s / period)) * period;  // missed turns
    // Stamped at the turn's scheduled sensor time, as the device does, however late this thread
    // woke up: the delay shows as transport latency only.
    const double scan_sensor_us = next_scan_sensor_us;
    next_scan_sensor_us += period;
    if (stream.counter++ % (stream.skip + 1) != 0) return;
    emitScan(hostOfSensorUs(scan_sensor_us), rawMs(scan_sensor_us));
    if (stream.count > 0 && --stream.remaining <= 0) stream.on = false;
  }

  void dropClient() {
    if (conn_fd >= 0) ::close(conn_fd);
    conn_fd = -1;
    resetState();
  }

  void flush(int64_t t) {
    const int fd = ioFd();
    while (fd >= 0 && !out.empty() && !stall_until) {
      const size_t limit = barrier >= 0 ? static_cast<size_t>(barrier) : out.size();
      if (limit == 0) break;
      const ssize_t n = tcp() ? ::send(fd, out.data(), limit, MSG_NOSIGNAL) : ::write(fd, out.data(), limit);
      if (n <= 0) {
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && tcp()) dropClient();
        break;
      }
      out.erase(0, static_cast<size_t>(n));
      if (barrier >= 0) {
        barrier -= n;
        if (barrier == 0) {
          barrier = -1;
          stall_until = t + int64_t{stall_ms} * 1000;
        }
      }
    }
  }

  void readInput(int64_t t) {
    char buf[4096];
    const ssize_t n = ::read(ioFd(), buf, sizeof buf);
    if (n > 0) {
      in.append(buf, static_cast<size_t>(n));
      for (;;) {
        const size_t end = in.find_first_of("\r\n");
        if (end == std::string::npos) break;
        const std::string line = in.substr(0, end);
        in.erase(0, end + 1);
        if (!line.empty() && line.size() <= 64) handleCommand(line, t);
      }
      if (in.size() > 4096) in.clear();
      return;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
    if (tcp()) dropClient();
  }

  void acceptClient() {
    const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    if (conn_fd >= 0) ::close(conn_fd);  // the newest client wins, as after a host reboot
    conn_fd = fd;
    int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    resetState();
    ++connections;
  }

  void applyFaults(int64_t t) {
    int drop;
    {
      std::lock_guard<std::mutex> lock(m);
      drop = f_drop;
      f_drop = -1;
    }
    if (drop >= 0 && !down) {
      closeTransport();
      resetState();
      down = true;
      down_until = t + int64_t{drop} * 1000;
    }
  }

  void loop() {
    while (running) {
      const int64_t t = now();
      applyFaults(t);
      if (down && t >= down_until) {
        try {
          openTransport();
          down = false;
          resetState();
        } catch (const std::exception&) {
          down_until = t + 100000;  // the port may still be taken; try again shortly
        }
      }
      if (stall_until && t >= stall_until) stall_until = 0;
      if (!down) {
        maybeScan(t);
        flush(t);
      }
      pollfd fds[3];
      nfds_t n = 0;
      fds[n++] = {wake_r, POLLIN, 0};
      int li = -1, io = -1;
      if (!down && listen_fd >= 0) {
        li = static_cast<int>(n);
        fds[n++] = {listen_fd, POLLIN, 0};
      }
      if (!down && ioFd() >= 0) {
        io = static_cast<int>(n);
        short ev = POLLIN;
        if (!out.empty() && !stall_until && barrier != 0) ev |= POLLOUT;
        fds[n++] = {ioFd(), ev, 0};
      }
      int64_t wait_us = 50000;
      if (stream.on && !down && !stall_until) wait_us = std::min(wait_us, hostOfSensorUs(next_scan_sensor_us) - t);
      if (stall_until) wait_us = std::min(wait_us, stall_until - t);
      if (down) wait_us = std::min(wait_us, down_until - t);
      wait_us = std::max<int64_t>(0, wait_us);
      timespec ts{static_cast<time_t>(wait_us / 1000000), static_cast<long>(wait_us % 1000000) * 1000};
      if (::ppoll(fds, n, &ts, nullptr) < 0) continue;
      if (fds[0].revents) {
        char buf[64];
        while (::read(wake_r, buf, sizeof buf) > 0) {
        }
      }
      const int64_t t2 = now();
      if (li >= 0 && (fds[li].revents & POLLIN)) acceptClient();
      if (io >= 0 && ioFd() >= 0 && (fds[io].revents & (POLLIN | POLLHUP | POLLERR))) readInput(t2);
    }
  }
};

Emulator::Emulator(Options options) : impl_(std::make_unique<Impl>()) {
  if (options.scan_period_us < 1000) throw std::invalid_argument("Emulator: scan_period_us must be >= 1000");
  impl_->opt = std::move(options);
  impl_->rate = 1.0 + impl_->opt.drift_ppm * 1e-6;
  impl_->port = impl_->opt.tcp_port;
  impl_->start_host_us = impl_->now();
}

Emulator::Emulator() : Emulator(Options{}) {}

Emulator::~Emulator() { stop(); }

void Emulator::start() {
  Impl& d = *impl_;
  if (d.started) return;
  if (!d.tcp()) {
    d.link_path = d.opt.pty_link;
    if (d.link_path.empty()) {
      char tmpl[] = "/tmp/rc-scip-XXXXXX";
      if (!::mkdtemp(tmpl)) throw std::runtime_error(sysError("mkdtemp"));
      d.tmp_dir = tmpl;
      d.link_path = d.tmp_dir + "/tty";
    }
  }
  int p[2];
  if (::pipe2(p, O_NONBLOCK | O_CLOEXEC) != 0) throw std::runtime_error(sysError("pipe2"));
  d.wake_r = p[0];
  d.wake_w = p[1];
  try {
    d.openTransport();
  } catch (...) {
    ::close(d.wake_r);
    ::close(d.wake_w);
    if (!d.tmp_dir.empty()) ::rmdir(d.tmp_dir.c_str());
    throw;
  }
  d.start_host_us = d.now();
  d.started = true;
  d.running = true;
  d.thread = std::thread([&d] { d.loop(); });
}

void Emulator::stop() {
  Impl& d = *impl_;
  if (!d.started) return;
  d.running = false;
  d.wake();
  if (d.thread.joinable()) d.thread.join();
  d.closeTransport();
  ::close(d.wake_r);
  ::close(d.wake_w);
  if (!d.tmp_dir.empty()) ::rmdir(d.tmp_dir.c_str());
  d.started = false;
}

std::string Emulator::device() const {
  if (impl_->tcp()) return "tcp:127.0.0.1:" + std::to_string(impl_->port.load());
  return impl_->link_path;
}

int Emulator::tcpPort() const { return impl_->port.load(); }

void Emulator::corruptChecksums(int lines) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->f_corrupt += std::max(0, lines);
}

void Emulator::partialThenStall(int stall_ms) {
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    impl_->f_partial = std::max(0, stall_ms);
  }
  if (impl_->started) impl_->wake();
}

void Emulator::dropConnection(int down_ms) {
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    impl_->f_drop = std::max(0, down_ms);
  }
  if (impl_->started) impl_->wake();
}

void Emulator::injectStatus(const std::string& status, const std::string& command) {
  if (status.size() != 2) throw std::invalid_argument("Emulator::injectStatus: status must have 2 characters");
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->f_status.emplace_back(command.substr(0, 2), status);
}

uint32_t Emulator::sensorMs(int64_t host_us) const { return impl_->sensorMs(host_us); }

int64_t Emulator::sensorToHostUs(uint32_t raw_ms) const {
  const int64_t u = unwrapStamp(raw_ms, impl_->sensorMsUnwrapped(impl_->now()));
  return impl_->hostOfSensorUs((static_cast<double>(u) + 0.5) * 1000.0);
}

int64_t Emulator::hostNowUs() const { return impl_->now(); }

Emulator::Stats Emulator::stats() const {
  return {impl_->scans_sent.load(), impl_->scans_dropped.load(), impl_->commands.load(), impl_->connections.load()};
}

uint32_t Emulator::roomRangeMm(int step) {
  if (step % 97 == 0) return 1 + static_cast<uint32_t>(step / 97) % 19;  // error codes: no return
  return 3000 + 10 * static_cast<uint32_t>(step % 50);
}

uint32_t Emulator::roomIntensity(int step) { return 500 + static_cast<uint32_t>(step * 37) % 2000; }

void Emulator::syntheticRoom(int64_t, std::vector<uint32_t>& ranges_mm, std::vector<uint32_t>& intensities) {
  ranges_mm.resize(kSteps);
  intensities.resize(kSteps);
  for (int i = 0; i < kSteps; ++i) {
    ranges_mm[static_cast<size_t>(i)] = roomRangeMm(i + kAmin);
    intensities[static_cast<size_t>(i)] = roomIntensity(i + kAmin);
  }
}

uint32_t Emulator::roomEchoRangeMm(int step, int echo) {
  if (step % 97 == 0 || echo < 1 || echo >= kMaxEchoes) return 0;
  if (echo == 1 && step % 10 == 0) return roomRangeMm(step) + 700;
  if (echo == 2 && step % 30 == 0) return roomRangeMm(step) + 1500;
  return 0;
}

uint32_t Emulator::roomEchoIntensity(int step, int echo) {
  return roomEchoRangeMm(step, echo) ? roomIntensity(step) >> echo : 0;
}

void Emulator::syntheticRoomEchoes(int64_t, std::vector<uint32_t>& later_ranges_mm,
                                   std::vector<uint32_t>& later_intensities) {
  constexpr int L = kMaxEchoes - 1;
  later_ranges_mm.assign(static_cast<size_t>(kSteps) * L, 0);
  later_intensities.assign(static_cast<size_t>(kSteps) * L, 0);
  for (int i = 0; i < kSteps; ++i)
    for (int e = 0; e < L; ++e) {
      later_ranges_mm[static_cast<size_t>(i) * L + e] = roomEchoRangeMm(i + kAmin, e + 1);
      later_intensities[static_cast<size_t>(i) * L + e] = roomEchoIntensity(i + kAmin, e + 1);
    }
}

}  // namespace rc::scip
