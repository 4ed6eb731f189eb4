#pragma once
// Writing and reading .rcrec files (format.hpp has the layout).
//
//   Writer w("run.rcrec");                 // header written at once
//   w.write(line_msg);                     // any message of messages.hpp, from any thread
//   w.close();                             // last chunk, index, footer, fsync
//
//   Reader r("run.rcrec");                 // walks the chunks, skips damaged ones
//   for (Record rec; r.next(rec);) ...     // records in file order
//   r.recovery()                           // what was intact, what was lost and why
#include <rc/recording/format.hpp>
#include <rc/recording/messages.hpp>

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace rc::recording {

struct WriterOptions {
  // A chunk is closed, written and synced when it is this old (s) or this big (bytes): a crash
  // loses at most the open chunk, i.e. about chunk_period_s of data.
  double chunk_period_s = 0.5;
  size_t chunk_bytes = 8u << 20;
  bool sync = true;              // fdatasync after every chunk (a power cut loses at most one chunk)
  bool background_flush = true;  // a thread closes chunks on time even when no record arrives
  void validate() const;         // throws std::invalid_argument
};

// Per-stream totals, as the index stores them.
struct StreamStats {
  uint64_t records = 0;
  uint64_t bytes = 0;  // body bytes
  int64_t first_us = 0, last_us = 0;
};
using StreamTable = std::array<StreamStats, kStreamCount>;

struct ChunkEntry {
  uint64_t offset = 0;  // of the chunk header
  uint32_t payload_bytes = 0;
  uint32_t records = 0;
  int64_t first_us = 0, last_us = 0;
};

class Writer {
 public:
  // Creates (truncates) path and writes the file header. Throws RecordingError.
  explicit Writer(const std::string& path, WriterOptions options = {});
  ~Writer();  // closes if still open (errors are swallowed: call close() to see them)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Appends one record. Thread-safe. Throws RecordingError on I/O failure or after close().
  void write(Stream stream, int64_t stamp_us, const uint8_t* body, size_t n);
  template <class Msg>
  void write(const Msg& m) {
    const auto b = encode(m);
    write(Msg::kStream, stampOf(m), b.data(), b.size());
  }
  // Writes the open chunk now (and syncs if options.sync).
  void flush();
  // Writes the last chunk, the index and the footer, syncs and closes. Idempotent.
  void close();

  const std::string& path() const { return path_; }
  StreamTable streams() const;
  uint64_t bytesWritten() const;
  uint64_t chunksWritten() const;

 private:
  void flushLocked();
  void writeAll(const void* p, size_t n);
  void flusherLoop();

  std::string path_;
  WriterOptions opt_;
  int fd_ = -1;
  mutable std::mutex mutex_;
  std::vector<uint8_t> chunk_;  // open chunk's payload
  uint32_t chunk_records_ = 0;
  int64_t chunk_first_ = 0, chunk_last_ = 0;
  std::chrono::steady_clock::time_point chunk_opened_{};
  uint64_t offset_ = 0;
  std::vector<ChunkEntry> chunks_;
  StreamTable streams_{};
  bool closed_ = false;
  std::condition_variable cv_;
  std::thread flusher_;
};

// One record as read back.
struct Record {
  Stream stream = Stream::Meta;
  int64_t stamp_us = 0;
  std::vector<uint8_t> body;
  template <class Msg>
  Msg as() const {
    if (stream != Msg::kStream)
      throw RecordingError(std::string("record is ") + streamName(stream) + ", not " + streamName(Msg::kStream));
    return decode<Msg>(body);
  }
};

// What the reader found. A clean file has its index and footer and no damaged chunk.
struct Recovery {
  uint64_t file_bytes = 0;
  uint64_t intact_bytes = 0;  // header + chunks whose header and payload check + index + footer
  uint64_t lost_bytes = 0;    // file_bytes - intact_bytes
  uint64_t chunks_ok = 0;
  uint64_t chunks_damaged = 0;        // header or payload failed its CRC, or a record inside did not parse
  bool indexed = false;               // index chunk and footer present and valid
  bool truncated = false;             // the file ends inside a chunk (no footer): a crash or a cut
  int64_t first_us = 0, last_us = 0;  // intact data's stamp range
  std::vector<std::string> problems;  // one line each: offset and what was wrong
  bool clean() const { return indexed && chunks_damaged == 0 && lost_bytes == 0; }
  std::string summary() const;
};

class Reader {
 public:
  // Opens and checks the file header (RecordingError if it is not a version-1 recording), then
  // walks every chunk verifying both CRCs; damaged spans are skipped (the next valid chunk header
  // is searched for) and reported in recovery().
  explicit Reader(const std::string& path);
  // The same over bytes in memory (for tests and fuzzing).
  static Reader fromBytes(std::string bytes);
  ~Reader();
  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) = delete;

  const Recovery& recovery() const { return recovery_; }
  const std::vector<ChunkEntry>& chunks() const { return chunks_; }
  // Per-stream totals over the intact chunks (counted while opening).
  const StreamTable& streams() const { return streams_; }
  int64_t createdUnixUs() const { return created_us_; }
  uint32_t version() const { return version_; }

  // Next record in file order; false at the end.
  bool next(Record& out);
  void rewind();

 private:
  Reader() = default;
  void open();
  bool readAt(uint64_t off, void* dst, size_t n) const;
  bool loadChunk(size_t i);

  int fd_ = -1;
  std::string mem_;
  bool in_memory_ = false;
  std::string path_;
  uint64_t size_ = 0;
  uint32_t version_ = 0;
  int64_t created_us_ = 0;
  Recovery recovery_;
  std::vector<ChunkEntry> chunks_;
  StreamTable streams_{};
  // iteration
  size_t cur_chunk_ = 0;
  std::vector<uint8_t> payload_;
  size_t pos_ = 0;
  bool loaded_ = false;
};

}  // namespace rc::recording
