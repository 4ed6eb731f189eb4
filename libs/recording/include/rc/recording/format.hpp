#pragma once
// The rc recording file (.rcrec), version 1: append-only chunks of stamped records, a CRC32 per
// chunk header and per chunk payload, an index and a footer written on close. A file cut short
// (crash, power cut) or damaged in the middle is read back as far as it is intact; the reader says
// what it skipped. Layout (all integers little-endian; docs/recording.md has the full table):
//
//   FileHeader   32 bytes   "RCREC\r\n\x1a", u32 version, u32 header bytes, i64 created (unix us),
//                           u32 flags, u32 crc32(previous 28 bytes)
//   Chunk ...    40 bytes   u32 'CHNK', u32 kind (1 data, 2 index), u32 payload bytes, u32 records,
//                           i64 first stamp, i64 last stamp, u32 crc32(payload),
//                           u32 crc32(previous 36 header bytes); then the payload
//   Footer       24 bytes   "RCRECEND", u64 offset of the index chunk, u32 reserved,
//                           u32 crc32(previous 20 bytes)
//
// A data payload is a run of records: u8 stream, u8[3] zero, u32 body bytes, i64 stamp (us), body.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace rc::recording {

inline constexpr uint32_t kVersion = 1;
inline constexpr char kFileMagic[8] = {'R', 'C', 'R', 'E', 'C', '\r', '\n', '\x1a'};
inline constexpr char kFooterMagic[8] = {'R', 'C', 'R', 'E', 'C', 'E', 'N', 'D'};
inline constexpr uint32_t kChunkMagic = 0x4B4E4843u;  // "CHNK" in file order
inline constexpr size_t kFileHeaderBytes = 32;
inline constexpr size_t kChunkHeaderBytes = 40;
inline constexpr size_t kRecordHeaderBytes = 16;
inline constexpr size_t kFooterBytes = 24;
// A chunk header claiming more than this is treated as damaged, not allocated.
inline constexpr uint32_t kMaxChunkPayload = 256u << 20;

enum class ChunkKind : uint32_t { Data = 1, Index = 2 };

// What a record holds; the body encodings are in messages.hpp.
enum class Stream : uint8_t {
  LaserLine = 1,     // laser3d's LaserLines topic
  SweepReady = 2,    // laser3d's LaserSweeps topic
  RgbFrame = 3,      // camera's RgbFrames topic
  ThermalFrame = 4,  // thermalcamera's ThermalFrames topic
  Odometry = 5,      // differentialrobot's Odometry topic
  TruthPose = 6,     // the simulator's true robot pose (SimControl.getRobotPose)
  LaserInfo = 7,     // laser3d's getInfo(): beams, timing, kinematics
  Meta = 8,          // key/value text: who recorded, when, with what
};
inline constexpr int kStreamCount = 9;  // ids 1..8 used, 0 unused
const char* streamName(Stream s);
bool validStream(uint8_t id);

// Not a recording, an unsupported version, an I/O failure, or a record that does not decode.
struct RecordingError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// CRC-32 (IEEE 802.3, the one zlib and PNG use); `crc` continues a running value.
uint32_t crc32(const void* data, size_t n, uint32_t crc = 0);

}  // namespace rc::recording
