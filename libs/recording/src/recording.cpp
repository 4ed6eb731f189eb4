#include <rc/recording/recording.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

namespace rc::recording {

// ---------------- basics ----------------

const char* streamName(Stream s) {
  switch (s) {
    case Stream::LaserLine:
      return "LaserLine";
    case Stream::SweepReady:
      return "SweepReady";
    case Stream::RgbFrame:
      return "RgbFrame";
    case Stream::ThermalFrame:
      return "ThermalFrame";
    case Stream::Odometry:
      return "Odometry";
    case Stream::TruthPose:
      return "TruthPose";
    case Stream::LaserInfo:
      return "LaserInfo";
    case Stream::Meta:
      return "Meta";
  }
  return "unknown";
}

bool validStream(uint8_t id) { return id >= 1 && id <= 8; }

namespace {

struct CrcTable {
  uint32_t t[256];
  CrcTable() {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
  }
};

template <class T>
void put(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}
template <class T>
T get(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <class T>
void append(std::vector<uint8_t>& b, T v) {
  const size_t at = b.size();
  b.resize(at + sizeof(T));
  std::memcpy(b.data() + at, &v, sizeof(T));
}

std::string sysError(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

int64_t unixNowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void addStats(StreamStats& s, int64_t stamp, size_t bytes) {
  if (s.records == 0) {
    s.first_us = s.last_us = stamp;
  } else {
    s.first_us = std::min(s.first_us, stamp);
    s.last_us = std::max(s.last_us, stamp);
  }
  ++s.records;
  s.bytes += bytes;
}

struct ChunkHeader {
  uint32_t magic = kChunkMagic;
  uint32_t kind = 0;
  uint32_t payload_bytes = 0;
  uint32_t records = 0;
  int64_t first_us = 0, last_us = 0;
  uint32_t payload_crc = 0;
  uint32_t header_crc = 0;
};

void encodeHeader(const ChunkHeader& h, uint8_t out[kChunkHeaderBytes]) {
  put(out + 0, h.magic);
  put(out + 4, h.kind);
  put(out + 8, h.payload_bytes);
  put(out + 12, h.records);
  put(out + 16, h.first_us);
  put(out + 24, h.last_us);
  put(out + 32, h.payload_crc);
  put(out + 36, crc32(out, 36));
}

// A header whose magic, CRC, kind and length make sense.
bool decodeHeader(const uint8_t in[kChunkHeaderBytes], ChunkHeader& h) {
  h.magic = get<uint32_t>(in);
  if (h.magic != kChunkMagic) return false;
  h.header_crc = get<uint32_t>(in + 36);
  if (crc32(in, 36) != h.header_crc) return false;
  h.kind = get<uint32_t>(in + 4);
  h.payload_bytes = get<uint32_t>(in + 8);
  h.records = get<uint32_t>(in + 12);
  h.first_us = get<int64_t>(in + 16);
  h.last_us = get<int64_t>(in + 24);
  h.payload_crc = get<uint32_t>(in + 32);
  return (h.kind == uint32_t(ChunkKind::Data) || h.kind == uint32_t(ChunkKind::Index)) &&
         h.payload_bytes <= kMaxChunkPayload;
}

// Walks a data payload; calls f(stream, stamp, body, n) per record. False if it does not parse.
template <class F>
bool walkRecords(const uint8_t* p, size_t n, uint32_t expected, F&& f, std::string& why) {
  size_t pos = 0;
  uint32_t count = 0;
  while (pos < n) {
    if (n - pos < kRecordHeaderBytes) {
      why = "record header cut short";
      return false;
    }
    const uint8_t id = p[pos];
    const uint32_t len = get<uint32_t>(p + pos + 4);
    const int64_t stamp = get<int64_t>(p + pos + 8);
    if (!validStream(id)) {
      why = "unknown stream id " + std::to_string(id);
      return false;
    }
    if (len > n - pos - kRecordHeaderBytes) {
      why = "record body runs past the chunk";
      return false;
    }
    f(Stream(id), stamp, p + pos + kRecordHeaderBytes, size_t(len));
    pos += kRecordHeaderBytes + len;
    ++count;
  }
  if (count != expected) {
    why = "chunk says " + std::to_string(expected) + " records, holds " + std::to_string(count);
    return false;
  }
  return true;
}

}  // namespace

uint32_t crc32(const void* data, size_t n, uint32_t crc) {
  static const CrcTable table;
  const auto* p = static_cast<const uint8_t*>(data);
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) crc = table.t[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

// ---------------- Writer ----------------

void WriterOptions::validate() const {
  if (!(chunk_period_s > 0 && chunk_period_s <= 1.0))
    throw std::invalid_argument("chunk_period_s must be in (0, 1] s (a crash loses at most one chunk)");
  if (chunk_bytes < 1024 || chunk_bytes > kMaxChunkPayload)
    throw std::invalid_argument("chunk_bytes must be in [1 KiB, 256 MiB]");
}

Writer::Writer(const std::string& path, WriterOptions options) : path_(path), opt_(options) {
  try {
    opt_.validate();
  } catch (const std::invalid_argument& e) {
    throw RecordingError(std::string("writer options: ") + e.what());
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw RecordingError(sysError("cannot create recording", path));
  uint8_t h[kFileHeaderBytes] = {};
  std::memcpy(h, kFileMagic, 8);
  put<uint32_t>(h + 8, kVersion);
  put<uint32_t>(h + 12, uint32_t(kFileHeaderBytes));
  put<int64_t>(h + 16, unixNowUs());
  put<uint32_t>(h + 24, 0);
  put<uint32_t>(h + 28, crc32(h, 28));
  try {
    writeAll(h, sizeof h);
    if (opt_.sync) ::fdatasync(fd_);
  } catch (...) {
    ::close(fd_);
    throw;
  }
  if (opt_.background_flush) flusher_ = std::thread([this] { flusherLoop(); });
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
  }
}

void Writer::writeAll(const void* p, size_t n) {
  const auto* c = static_cast<const uint8_t*>(p);
  while (n > 0) {
    const ssize_t k = ::write(fd_, c, n);
    if (k < 0) {
      if (errno == EINTR) continue;
      throw RecordingError(sysError("cannot write recording", path_));
    }
    c += k;
    n -= size_t(k);
    offset_ += uint64_t(k);
  }
}

void Writer::write(Stream stream, int64_t stamp_us, const uint8_t* body, size_t n) {
  if (!validStream(uint8_t(stream))) throw RecordingError("write: unknown stream id " + std::to_string(int(stream)));
  if (n > kMaxChunkPayload - kRecordHeaderBytes)
    throw RecordingError("write: a " + std::to_string(n) + "-byte record exceeds the 256 MiB chunk limit");
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) throw RecordingError("write: recording '" + path_ + "' is closed");
  if (chunk_records_ > 0 && chunk_.size() + kRecordHeaderBytes + n > opt_.chunk_bytes) flushLocked();
  if (chunk_records_ == 0) {
    chunk_opened_ = std::chrono::steady_clock::now();
    chunk_first_ = chunk_last_ = stamp_us;
  }
  uint8_t h[kRecordHeaderBytes] = {};
  h[0] = uint8_t(stream);
  put<uint32_t>(h + 4, uint32_t(n));
  put<int64_t>(h + 8, stamp_us);
  chunk_.insert(chunk_.end(), h, h + kRecordHeaderBytes);
  if (n) chunk_.insert(chunk_.end(), body, body + n);
  ++chunk_records_;
  chunk_first_ = std::min(chunk_first_, stamp_us);
  chunk_last_ = std::max(chunk_last_, stamp_us);
  addStats(streams_[size_t(stream)], stamp_us, n);
  if (std::chrono::steady_clock::now() - chunk_opened_ >= std::chrono::duration<double>(opt_.chunk_period_s))
    flushLocked();
}

void Writer::flushLocked() {
  if (chunk_records_ == 0 || fd_ < 0) return;
  ChunkHeader h;
  h.kind = uint32_t(ChunkKind::Data);
  h.payload_bytes = uint32_t(chunk_.size());
  h.records = chunk_records_;
  h.first_us = chunk_first_;
  h.last_us = chunk_last_;
  h.payload_crc = crc32(chunk_.data(), chunk_.size());
  uint8_t hb[kChunkHeaderBytes];
  encodeHeader(h, hb);
  ChunkEntry e{offset_, h.payload_bytes, h.records, h.first_us, h.last_us};
  // Reset first: a failed write must not make the next flush repeat this chunk.
  std::vector<uint8_t> payload;
  payload.swap(chunk_);
  chunk_records_ = 0;
  chunk_.reserve(payload.capacity());
  writeAll(hb, sizeof hb);
  writeAll(payload.data(), payload.size());
  if (opt_.sync) ::fdatasync(fd_);
  chunks_.push_back(e);
}

void Writer::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!closed_) flushLocked();
}

void Writer::flusherLoop() {
  const auto tick = std::chrono::duration<double>(std::min(0.1, opt_.chunk_period_s / 4));
  std::unique_lock<std::mutex> lock(mutex_);
  while (!closed_) {
    cv_.wait_for(lock, tick);
    if (closed_) break;
    if (chunk_records_ > 0 &&
        std::chrono::steady_clock::now() - chunk_opened_ >= std::chrono::duration<double>(opt_.chunk_period_s)) {
      try {
        flushLocked();
      } catch (const RecordingError&) {
        // The next write() or close() reports it.
      }
    }
  }
}

void Writer::close() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (closed_) return;
  closed_ = true;
  cv_.notify_all();
  std::string failure;
  try {
    flushLocked();
    // Index chunk: every data chunk, then every stream's totals.
    std::vector<uint8_t> idx;
    append<uint32_t>(idx, uint32_t(chunks_.size()));
    for (const auto& c : chunks_) {
      append<uint64_t>(idx, c.offset);
      append<uint32_t>(idx, c.payload_bytes);
      append<uint32_t>(idx, c.records);
      append<int64_t>(idx, c.first_us);
      append<int64_t>(idx, c.last_us);
    }
    append<uint32_t>(idx, uint32_t(kStreamCount));
    for (const auto& s : streams_) {
      append<uint64_t>(idx, s.records);
      append<uint64_t>(idx, s.bytes);
      append<int64_t>(idx, s.first_us);
      append<int64_t>(idx, s.last_us);
    }
    ChunkHeader h;
    h.kind = uint32_t(ChunkKind::Index);
    h.payload_bytes = uint32_t(idx.size());
    h.records = uint32_t(chunks_.size());
    h.payload_crc = crc32(idx.data(), idx.size());
    uint8_t hb[kChunkHeaderBytes];
    encodeHeader(h, hb);
    const uint64_t index_offset = offset_;
    writeAll(hb, sizeof hb);
    writeAll(idx.data(), idx.size());
    uint8_t f[kFooterBytes] = {};
    std::memcpy(f, kFooterMagic, 8);
    put<uint64_t>(f + 8, index_offset);
    put<uint32_t>(f + 16, 0);
    put<uint32_t>(f + 20, crc32(f, 20));
    writeAll(f, sizeof f);
    if (::fsync(fd_) != 0) throw RecordingError(sysError("cannot sync recording", path_));
  } catch (const RecordingError& e) {
    failure = e.what();
  }
  if (::close(fd_) != 0 && failure.empty()) failure = sysError("cannot close recording", path_);
  fd_ = -1;
  lock.unlock();
  if (flusher_.joinable()) flusher_.join();
  if (!failure.empty()) throw RecordingError(failure);
}

StreamTable Writer::streams() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return streams_;
}
uint64_t Writer::bytesWritten() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return offset_;
}
uint64_t Writer::chunksWritten() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return chunks_.size();
}

// ---------------- Reader ----------------

std::string Recovery::summary() const {
  std::ostringstream o;
  if (clean()) {
    o << "clean: " << chunks_ok << " chunks, " << file_bytes << " bytes, indexed";
    return o.str();
  }
  o << "recovered " << chunks_ok << " intact chunk(s), " << intact_bytes << " of " << file_bytes << " bytes; lost "
    << lost_bytes << " bytes";
  if (chunks_damaged) o << ", " << chunks_damaged << " damaged chunk(s) skipped";
  if (truncated)
    o << "; no index/footer: the file was not closed (crash or cut)";
  else if (!indexed)
    o << "; the index is missing or damaged";
  return o.str();
}

Reader::Reader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw RecordingError(sysError("cannot open recording", path));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw RecordingError("'" + path + "' is not a regular file");
  }
  size_ = uint64_t(st.st_size);
  try {
    open();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

Reader Reader::fromBytes(std::string bytes) {
  Reader r;
  r.in_memory_ = true;
  r.mem_ = std::move(bytes);
  r.path_ = "(memory)";
  r.size_ = r.mem_.size();
  r.open();
  return r;
}

Reader::~Reader() {
  if (fd_ >= 0) ::close(fd_);
}

Reader::Reader(Reader&& o) noexcept
    : fd_(o.fd_),
      mem_(std::move(o.mem_)),
      in_memory_(o.in_memory_),
      path_(std::move(o.path_)),
      size_(o.size_),
      version_(o.version_),
      created_us_(o.created_us_),
      recovery_(std::move(o.recovery_)),
      chunks_(std::move(o.chunks_)),
      streams_(o.streams_),
      cur_chunk_(o.cur_chunk_),
      payload_(std::move(o.payload_)),
      pos_(o.pos_),
      loaded_(o.loaded_) {
  o.fd_ = -1;
}

bool Reader::readAt(uint64_t off, void* dst, size_t n) const {
  if (off > size_ || n > size_ - off) return false;
  if (in_memory_) {
    std::memcpy(dst, mem_.data() + off, n);
    return true;
  }
  auto* c = static_cast<uint8_t*>(dst);
  while (n > 0) {
    const ssize_t k = ::pread(fd_, c, n, off_t(off));
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    c += k;
    n -= size_t(k);
    off += uint64_t(k);
  }
  return true;
}

void Reader::open() {
  const std::string name = "'" + path_ + "'";
  if (size_ < kFileHeaderBytes)
    throw RecordingError(name + " is " + std::to_string(size_) + " bytes: too short for a recording (header is " +
                         std::to_string(kFileHeaderBytes) + ")");
  uint8_t h[kFileHeaderBytes];
  if (!readAt(0, h, sizeof h)) throw RecordingError(sysError("cannot read", path_));
  if (std::memcmp(h, kFileMagic, 8) != 0) throw RecordingError(name + " is not an rc recording (bad magic)");
  if (crc32(h, 28) != get<uint32_t>(h + 28)) throw RecordingError(name + ": file header damaged (CRC mismatch)");
  version_ = get<uint32_t>(h + 8);
  if (version_ != kVersion)
    throw RecordingError(name + " is format version " + std::to_string(version_) + "; this reader reads version " +
                         std::to_string(kVersion));
  if (get<uint32_t>(h + 12) != kFileHeaderBytes) throw RecordingError(name + ": unexpected header size");
  created_us_ = get<int64_t>(h + 16);

  Recovery& rec = recovery_;
  rec.file_bytes = size_;
  rec.intact_bytes = kFileHeaderBytes;

  // Footer: where the index is, if the file was closed.
  uint64_t limit = size_;
  uint64_t index_offset = UINT64_MAX;
  bool footer = false;
  if (size_ >= kFileHeaderBytes + kChunkHeaderBytes + kFooterBytes) {
    uint8_t f[kFooterBytes];
    if (readAt(size_ - kFooterBytes, f, sizeof f) && std::memcmp(f, kFooterMagic, 8) == 0 &&
        crc32(f, 20) == get<uint32_t>(f + 20)) {
      footer = true;
      index_offset = get<uint64_t>(f + 8);
      limit = size_ - kFooterBytes;
    }
  }
  rec.truncated = !footer;
  if (!footer) rec.problems.push_back("no valid footer: the recording was not closed (crash, power cut or cut file)");

  auto problem = [&](uint64_t off, const std::string& what) {
    rec.problems.push_back("offset " + std::to_string(off) + ": " + what);
  };
  // The next offset >= from holding a valid chunk header, or limit.
  auto resync = [&](uint64_t from) -> uint64_t {
    std::vector<uint8_t> buf;
    const size_t block = 1 << 16;
    for (uint64_t base = from; base + kChunkHeaderBytes <= limit; base += block) {
      const size_t n = size_t(std::min<uint64_t>(block + kChunkHeaderBytes - 1, limit - base));
      buf.resize(n);
      if (!readAt(base, buf.data(), n)) return limit;
      for (size_t i = 0; i + kChunkHeaderBytes <= n; ++i) {
        if (get<uint32_t>(buf.data() + i) != kChunkMagic) continue;
        ChunkHeader ch;
        if (decodeHeader(buf.data() + i, ch)) return base + i;
      }
    }
    return limit;
  };

  bool index_ok = false;
  std::vector<uint8_t> payload;
  uint64_t off = kFileHeaderBytes;
  while (off < limit) {
    if (limit - off < kChunkHeaderBytes) {
      problem(off, std::to_string(limit - off) + " trailing bytes, too few for a chunk");
      rec.lost_bytes += limit - off;
      break;
    }
    uint8_t hb[kChunkHeaderBytes];
    ChunkHeader ch;
    if (!readAt(off, hb, sizeof hb) || !decodeHeader(hb, ch)) {
      const uint64_t next = resync(off + 1);
      problem(off, "damaged chunk header; skipped " + std::to_string(next - off) + " bytes to the next valid one");
      ++rec.chunks_damaged;
      rec.lost_bytes += next - off;
      off = next;
      continue;
    }
    const uint64_t end = off + kChunkHeaderBytes + ch.payload_bytes;
    if (end > limit) {
      problem(off, "chunk of " + std::to_string(ch.payload_bytes) + " bytes cut short by the end of the file");
      rec.lost_bytes += limit - off;
      break;
    }
    payload.resize(ch.payload_bytes);
    if (!readAt(off + kChunkHeaderBytes, payload.data(), payload.size()) ||
        crc32(payload.data(), payload.size()) != ch.payload_crc) {
      problem(off, "chunk payload damaged (CRC mismatch): " + std::to_string(ch.records) + " records lost");
      ++rec.chunks_damaged;
      rec.lost_bytes += end - off;
      off = end;
      continue;
    }
    if (ch.kind == uint32_t(ChunkKind::Index)) {
      if (off == index_offset)
        index_ok = true;
      else
        problem(off, "index chunk where the footer does not point: ignored");
      rec.intact_bytes += end - off;
      off = end;
      continue;
    }
    StreamTable local{};
    std::string why;
    const bool ok = walkRecords(
        payload.data(), payload.size(), ch.records,
        [&](Stream s, int64_t stamp, const uint8_t*, size_t n) { addStats(local[size_t(s)], stamp, n); }, why);
    if (!ok) {
      // The CRCs matched, so the writer itself wrote this: a bug, not damage. Skip it all the same.
      problem(off, "chunk records do not parse: " + why);
      ++rec.chunks_damaged;
      rec.lost_bytes += end - off;
      off = end;
      continue;
    }
    for (int s = 0; s < kStreamCount; ++s) {
      const StreamStats& l = local[s];
      if (!l.records) continue;
      StreamStats& g = streams_[s];
      if (!g.records) {
        g = l;
      } else {
        g.records += l.records;
        g.bytes += l.bytes;
        g.first_us = std::min(g.first_us, l.first_us);
        g.last_us = std::max(g.last_us, l.last_us);
      }
    }
    chunks_.push_back({off, ch.payload_bytes, ch.records, ch.first_us, ch.last_us});
    ++rec.chunks_ok;
    rec.intact_bytes += end - off;
    off = end;
  }
  if (footer) {
    if (index_ok)
      rec.intact_bytes += kFooterBytes;
    else {
      rec.problems.push_back("the footer points at offset " + std::to_string(index_offset) +
                             " but no valid index chunk is there");
      rec.lost_bytes += kFooterBytes;
    }
  }
  rec.indexed = footer && index_ok;
  // Every byte is either intact or lost.
  rec.lost_bytes = size_ - rec.intact_bytes;
  bool any = false;
  for (const auto& s : streams_) {
    if (!s.records) continue;
    rec.first_us = any ? std::min(rec.first_us, s.first_us) : s.first_us;
    rec.last_us = any ? std::max(rec.last_us, s.last_us) : s.last_us;
    any = true;
  }
}

bool Reader::loadChunk(size_t i) {
  const ChunkEntry& c = chunks_[i];
  payload_.resize(c.payload_bytes);
  pos_ = 0;
  return readAt(c.offset + kChunkHeaderBytes, payload_.data(), payload_.size());
}

void Reader::rewind() {
  cur_chunk_ = 0;
  loaded_ = false;
  payload_.clear();
  pos_ = 0;
}

bool Reader::next(Record& out) {
  while (cur_chunk_ < chunks_.size()) {
    if (!loaded_) {
      if (!loadChunk(cur_chunk_)) throw RecordingError(sysError("cannot read", path_));
      loaded_ = true;
    }
    if (pos_ + kRecordHeaderBytes <= payload_.size()) {
      const uint8_t* p = payload_.data() + pos_;
      const uint32_t len = get<uint32_t>(p + 4);
      if (len > payload_.size() - pos_ - kRecordHeaderBytes)
        throw RecordingError("'" + path_ + "' changed while being read");
      out.stream = Stream(p[0]);
      out.stamp_us = get<int64_t>(p + 8);
      out.body.assign(p + kRecordHeaderBytes, p + kRecordHeaderBytes + len);
      pos_ += kRecordHeaderBytes + len;
      return true;
    }
    ++cur_chunk_;
    loaded_ = false;
  }
  return false;
}

}  // namespace rc::recording
