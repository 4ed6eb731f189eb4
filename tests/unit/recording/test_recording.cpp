// The .rcrec format: message round trips, CRC-32 against its published check value, write/read
// round trips, and recovery from files cut at every kind of offset or damaged in the middle: the
// reader returns exactly the intact chunks and accounts for every lost byte.
#include <rc/recording/recording.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <thread>

namespace {

namespace fs = std::filesystem;
using namespace rc::recording;

class Rec : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("rc-rec-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& n) const { return (dir_ / n).string(); }
  static std::string slurp(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), {}};
  }
  static void spit(const std::string& p, const std::string& s) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(s.data(), std::streamsize(s.size()));
  }
  fs::path dir_;
};

LaserLineMsg line(int64_t seq) {
  LaserLineMsg m;
  m.stamp_us = 1000000 + seq * 25000;
  m.seq = seq;
  m.sweep_id = int32_t(seq / 10);
  m.beam_time_s = 0.025f / 1440;
  m.angle_min_rad = -2.356f;
  m.angle_step_rad = 0.00436f;
  for (int i = 0; i < 1081; ++i) {
    m.ranges_m.push_back(float(seq) + i * 0.001f);
    m.intensities.push_back(float(i));
    m.joint_rad.push_back(0.001f * float(seq));
  }
  return m;
}

// A file with `lines` laser lines, `chunk` lines per chunk (flushed by hand), closed or not.
std::vector<ChunkEntry> writeLines(const std::string& p, int lines, int chunk, bool close) {
  WriterOptions o;
  o.background_flush = false;
  o.sync = false;
  o.chunk_period_s = 1.0;
  auto* w = new Writer(p, o);
  for (int i = 0; i < lines; ++i) {
    w->write(line(i));
    if ((i + 1) % chunk == 0) w->flush();
  }
  if (close) {
    w->close();
    delete w;
  } else {
    w->flush();
    // Never closed or destroyed, on purpose: what a kill -9 leaves behind is the flushed chunks and
    // no footer. Kept reachable (plain static storage, never destroyed) so that LeakSanitizer
    // does not count it as a leak.
    static Writer* abandoned[64];
    static size_t n_abandoned = 0;
    abandoned[n_abandoned++ % 64] = w;
  }
  Reader r(p);
  return r.chunks();
}

std::vector<int64_t> seqs(Reader& r) {
  std::vector<int64_t> out;
  for (Record rec; r.next(rec);) out.push_back(rec.as<LaserLineMsg>().seq);
  return out;
}

TEST(Crc32, CheckValue) {
  // The standard check value of CRC-32/ISO-HDLC over "123456789".
  EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(crc32("", 0), 0u);
  // Incremental equals one pass.
  EXPECT_EQ(crc32("6789", 4, crc32("12345", 5)), 0xCBF43926u);
}

TEST(Messages, RoundTrips) {
  const auto l = line(7);
  const auto l2 = decode<LaserLineMsg>(encode(l));
  EXPECT_EQ(l2.seq, 7);
  EXPECT_EQ(l2.stamp_us, l.stamp_us);
  EXPECT_EQ(l2.ranges_m, l.ranges_m);
  EXPECT_EQ(l2.joint_rad, l.joint_rad);
  EXPECT_FLOAT_EQ(l2.angle_step_rad, l.angle_step_rad);

  ThermalFrameMsg t;
  t.stamp_us = 5;
  t.frame_id = 9;
  t.intrinsics = {320, 240, 340.1, 341.2, 160, 120, -0.1, 0.01, 0.001, -0.002, 0.0003};
  t.pan_rad = 0.5f;
  t.temperature_c = {20.f, std::numeric_limits<float>::quiet_NaN(), 36.5f};
  const auto t2 = decode<ThermalFrameMsg>(encode(t));
  EXPECT_EQ(t2.intrinsics.width, 320);
  EXPECT_DOUBLE_EQ(t2.intrinsics.k3, 0.0003);
  EXPECT_FLOAT_EQ(t2.pan_rad, 0.5f);
  ASSERT_EQ(t2.temperature_c.size(), 3u);
  EXPECT_TRUE(std::isnan(t2.temperature_c[1]));

  OdometryMsg o;
  o.source = "gyro3d";
  o.x = 1.5, o.qz = 0.7071, o.wz = -0.2;
  o.covariance.assign(36, 0.01);
  const auto o2 = decode<OdometryMsg>(encode(o));
  EXPECT_EQ(o2.source, "gyro3d");
  EXPECT_DOUBLE_EQ(o2.x, 1.5);
  EXPECT_DOUBLE_EQ(o2.wz, -0.2);
  EXPECT_EQ(o2.covariance.size(), 36u);

  RgbFrameMsg rgb;
  rgb.intrinsics.width = 2, rgb.intrinsics.height = 1;
  rgb.bgr = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(decode<RgbFrameMsg>(encode(rgb)).bgr, rgb.bgr);

  LaserInfoMsg li;
  li.model = "UTM-30LX";
  li.kind = "rotating";
  li.beams = 1081;
  li.T_head_joint[3] = 0.25;
  li.axis_z = 1;
  const auto li2 = decode<LaserInfoMsg>(encode(li));
  EXPECT_EQ(li2.model, "UTM-30LX");
  EXPECT_EQ(li2.kind, "rotating");
  EXPECT_DOUBLE_EQ(li2.T_head_joint[3], 0.25);

  TruthPoseMsg tp;
  tp.T_world_frame[3] = 4.0;
  EXPECT_DOUBLE_EQ(decode<TruthPoseMsg>(encode(tp)).T_world_frame[3], 4.0);
  SweepReadyMsg s{3, 160, 10, 20};
  EXPECT_EQ(decode<SweepReadyMsg>(encode(s)).lines, 160);
  MetaMsg me{1, "recorder", "v1"};
  EXPECT_EQ(decode<MetaMsg>(encode(me)).value, "v1");
}

// The laser's multi-echo columns (rc.LaserLine echoCounts / echoRangesM / echoIntensities).
LaserLineMsg echoLine(int64_t seq) {
  LaserLineMsg m = line(seq);
  const size_t beams = m.ranges_m.size();
  m.echo_counts.resize(beams);
  m.echo_ranges_m.assign(3 * beams, 0.f);
  m.echo_intensities.assign(3 * beams, 0.f);
  for (size_t i = 0; i < beams; ++i) {
    const uint8_t n = uint8_t(i % 4);  // 0, 1, 2, 3 echoes in turn
    m.echo_counts[i] = n;
    for (uint8_t e = 0; e < n; ++e) {
      m.echo_ranges_m[3 * i + e] = m.ranges_m[i] + 0.5f * e;
      m.echo_intensities[3 * i + e] = 1000.f - 100.f * e + float(i);
    }
  }
  return m;
}

TEST(Messages, LaserLineEchoColumnsRoundTrip) {
  const auto l = echoLine(11);
  const auto b = encode(l);
  // The three sequences follow jointRad: u32 count + 1 byte per beam, then 2 x (u32 + 3 floats per beam).
  EXPECT_EQ(b.size(), encode(line(11)).size() + 1081 + 2 * 3 * 1081 * 4);
  const auto l2 = decode<LaserLineMsg>(b);
  EXPECT_EQ(l2.ranges_m, l.ranges_m);
  EXPECT_EQ(l2.echo_counts, l.echo_counts);
  EXPECT_EQ(l2.echo_ranges_m, l.echo_ranges_m);  // bit for bit
  EXPECT_EQ(l2.echo_intensities, l.echo_intensities);
  // Without multi-echo the columns are empty and stay empty (three zero counts on the file).
  const auto plain = decode<LaserLineMsg>(encode(line(2)));
  EXPECT_TRUE(plain.echo_counts.empty() && plain.echo_ranges_m.empty() && plain.echo_intensities.empty());
  // A line written before the echo columns were in the format (the body ends after jointRad) reads
  // as a line without echoes.
  auto old = encode(line(2));
  old.resize(old.size() - 12);
  const auto o = decode<LaserLineMsg>(old);
  EXPECT_EQ(o.joint_rad, line(2).joint_rad);
  EXPECT_TRUE(o.echo_counts.empty());
}

TEST(Messages, InconsistentEchoColumnsAreTypedErrors) {
  auto expectRefused = [](const LaserLineMsg& m, const char* phrase) {
    try {
      decode<LaserLineMsg>(encode(m));
      FAIL() << "decoded a line with " << phrase;
    } catch (const RecordingError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  };
  auto m = echoLine(1);
  m.echo_counts.pop_back();
  expectRefused(m, "echoCounts has 1080 beams");
  m = echoLine(1);
  m.echo_ranges_m.pop_back();
  expectRefused(m, "3 per beam");
  m = echoLine(1);
  m.echo_intensities.clear();
  expectRefused(m, "3 per beam");
  m = echoLine(1);
  m.echo_counts[5] = 4;
  expectRefused(m, "echoCounts[5] is 4");
  // Echo columns cut in the middle: the body is short, as any other truncated record.
  const auto b = encode(echoLine(1));
  EXPECT_THROW(decode<LaserLineMsg>(b.data(), b.size() - 5), RecordingError);
}

TEST_F(Rec, EchoColumnsThroughAFile) {
  const std::string p = path("echo.rcrec");
  {
    Writer w(p);
    for (int i = 0; i < 20; ++i) w.write(i % 2 ? echoLine(i) : line(i));
    w.close();
  }
  Reader r(p);
  EXPECT_TRUE(r.recovery().clean()) << r.recovery().summary();
  int n = 0;
  for (Record rec; r.next(rec); ++n) {
    const auto m = rec.as<LaserLineMsg>();
    const auto want = n % 2 ? echoLine(n) : line(n);
    EXPECT_EQ(m.echo_counts, want.echo_counts) << n;
    EXPECT_EQ(m.echo_ranges_m, want.echo_ranges_m) << n;
    EXPECT_EQ(m.echo_intensities, want.echo_intensities) << n;
  }
  EXPECT_EQ(n, 20);
}

TEST(Messages, TruncatedOrPaddedBodiesAreTypedErrors) {
  const auto b = encode(line(3));
  for (size_t n : {size_t(0), size_t(7), size_t(40), b.size() - 1}) {
    try {
      decode<LaserLineMsg>(b.data(), n);
      FAIL() << "decoded " << n << " of " << b.size() << " bytes";
    } catch (const RecordingError& e) {
      EXPECT_NE(std::string(e.what()).find("LaserLine record"), std::string::npos) << e.what();
    }
  }
  auto longer = b;
  longer.push_back(0);
  EXPECT_THROW(decode<LaserLineMsg>(longer), RecordingError);
  // A count claiming 4 G elements: refused before any allocation.
  auto huge = b;
  const uint32_t big = 0xFFFFFFFFu;
  std::memcpy(huge.data() + 32, &big, 4);
  EXPECT_THROW(decode<LaserLineMsg>(huge), RecordingError);
}

TEST_F(Rec, CleanRoundTripWithIndexAndStreams) {
  const std::string p = path("a.rcrec");
  {
    Writer w(p);
    for (int i = 0; i < 100; ++i) w.write(line(i));
    OdometryMsg o;
    o.stamp_us = 42;
    o.source = "wheel";
    w.write(o);
    w.write(MetaMsg{7, "k", "v"});
    w.close();
    EXPECT_GE(w.chunksWritten(), 1u);
    EXPECT_EQ(w.streams()[size_t(Stream::LaserLine)].records, 100u);
  }
  Reader r(p);
  EXPECT_TRUE(r.recovery().clean()) << r.recovery().summary();
  EXPECT_EQ(r.recovery().lost_bytes, 0u);
  EXPECT_EQ(r.recovery().intact_bytes, fs::file_size(p));
  EXPECT_EQ(r.version(), 1u);
  EXPECT_EQ(r.streams()[size_t(Stream::LaserLine)].records, 100u);
  EXPECT_EQ(r.streams()[size_t(Stream::LaserLine)].first_us, 1000000);
  EXPECT_EQ(r.streams()[size_t(Stream::LaserLine)].last_us, 1000000 + 99 * 25000);
  EXPECT_EQ(r.streams()[size_t(Stream::Odometry)].records, 1u);
  EXPECT_EQ(r.streams()[size_t(Stream::Meta)].records, 1u);
  int n = 0, odo = 0;
  for (Record rec; r.next(rec);) {
    if (rec.stream == Stream::LaserLine) {
      EXPECT_EQ(rec.as<LaserLineMsg>().seq, n);
      ++n;
    } else if (rec.stream == Stream::Odometry) {
      EXPECT_EQ(rec.as<OdometryMsg>().source, "wheel");
      EXPECT_THROW(rec.as<LaserLineMsg>(), RecordingError);
      ++odo;
    }
  }
  EXPECT_EQ(n, 100);
  EXPECT_EQ(odo, 1);
  r.rewind();
  Record first;
  ASSERT_TRUE(r.next(first));
  EXPECT_EQ(first.as<LaserLineMsg>().seq, 0);
}

TEST_F(Rec, ChunksCloseOnTimeWithoutWrites) {
  // The background flusher writes a chunk within the period even if no further record arrives.
  const std::string p = path("t.rcrec");
  WriterOptions o;
  o.chunk_period_s = 0.2;
  o.sync = true;
  Writer w(p, o);
  w.write(line(0));
  const auto t0 = std::chrono::steady_clock::now();
  while (w.chunksWritten() == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(w.chunksWritten(), 1u);
  // Readable now, while the writer is still open: the state a crash leaves.
  Reader r(p);
  EXPECT_EQ(r.recovery().chunks_ok, 1u);
  EXPECT_TRUE(r.recovery().truncated);
  EXPECT_EQ(r.recovery().lost_bytes, 0u);
  EXPECT_EQ(seqs(r), std::vector<int64_t>{0});
}

TEST_F(Rec, UnclosedFileLosesNothingFlushed) {
  const std::string p = path("u.rcrec");
  writeLines(p, 50, 10, false);
  Reader r(p);
  EXPECT_FALSE(r.recovery().indexed);
  EXPECT_TRUE(r.recovery().truncated);
  EXPECT_FALSE(r.recovery().clean());
  EXPECT_EQ(r.recovery().chunks_ok, 5u);
  EXPECT_EQ(r.recovery().lost_bytes, 0u);
  EXPECT_EQ(seqs(r).size(), 50u);
  EXPECT_NE(r.recovery().summary().find("not closed"), std::string::npos) << r.recovery().summary();
}

TEST_F(Rec, CutAtEveryKindOfOffset) {
  const std::string p = path("c.rcrec");
  const auto chunks = writeLines(p, 40, 10, true);
  ASSERT_EQ(chunks.size(), 4u);
  const std::string full = slurp(p);
  const uint64_t chunk_bytes = kChunkHeaderBytes + chunks[0].payload_bytes;
  // Cut points: inside the header of chunk k, inside its payload, exactly at its end.
  for (size_t k = 0; k < chunks.size(); ++k) {
    const uint64_t start = chunks[k].offset;
    for (uint64_t cut : {start + 5, start + kChunkHeaderBytes + 100, start + chunk_bytes - 1}) {
      const std::string q = path("cut.rcrec");
      spit(q, full.substr(0, cut));
      Reader r(q);
      const auto& rc = r.recovery();
      EXPECT_EQ(rc.chunks_ok, k) << "cut " << cut;
      EXPECT_EQ(rc.lost_bytes, cut - start) << "cut " << cut;
      EXPECT_EQ(rc.intact_bytes + rc.lost_bytes, cut);
      EXPECT_TRUE(rc.truncated);
      const auto s = seqs(r);
      ASSERT_EQ(s.size(), 10 * k);
      for (size_t i = 0; i < s.size(); ++i) EXPECT_EQ(s[i], int64_t(i));
    }
  }
  // Cut inside the index or the footer: all data chunks are kept.
  for (uint64_t cut : {uint64_t(full.size() - 1), uint64_t(full.size() - kFooterBytes - 3)}) {
    const std::string q = path("cut2.rcrec");
    spit(q, full.substr(0, cut));
    Reader r(q);
    EXPECT_EQ(r.recovery().chunks_ok, 4u);
    EXPECT_FALSE(r.recovery().indexed);
    EXPECT_EQ(seqs(r).size(), 40u);
  }
}

TEST_F(Rec, DamageInTheMiddleSkipsOnlyThatChunk) {
  const std::string p = path("d.rcrec");
  const auto chunks = writeLines(p, 40, 10, true);
  const std::string full = slurp(p);
  const uint64_t chunk_bytes = kChunkHeaderBytes + chunks[1].payload_bytes;
  {  // a flipped byte in chunk 1's payload
    std::string bad = full;
    bad[chunks[1].offset + kChunkHeaderBytes + 777] ^= 0x40;
    const std::string q = path("flip.rcrec");
    spit(q, bad);
    Reader r(q);
    EXPECT_EQ(r.recovery().chunks_ok, 3u);
    EXPECT_EQ(r.recovery().chunks_damaged, 1u);
    EXPECT_EQ(r.recovery().lost_bytes, chunk_bytes);
    EXPECT_TRUE(r.recovery().indexed);
    const auto s = seqs(r);
    ASSERT_EQ(s.size(), 30u);
    EXPECT_EQ(s[9], 9);
    EXPECT_EQ(s[10], 20);  // 10..19 were in the damaged chunk
  }
  {  // a flipped byte in chunk 2's header: found again by searching for the next header
    std::string bad = full;
    bad[chunks[2].offset + 9] ^= 0x01;
    const std::string q = path("hdr.rcrec");
    spit(q, bad);
    Reader r(q);
    EXPECT_EQ(r.recovery().chunks_ok, 3u);
    EXPECT_EQ(r.recovery().lost_bytes, chunk_bytes);
    const auto s = seqs(r);
    ASSERT_EQ(s.size(), 30u);
    EXPECT_EQ(s[20], 30);
  }
  {  // zeros over a span (a lost disk block) across chunks 1 and 2
    std::string bad = full;
    const uint64_t a = chunks[1].offset + 100, b = chunks[2].offset + 100;
    std::fill(bad.begin() + long(a), bad.begin() + long(b), '\0');
    const std::string q = path("zero.rcrec");
    spit(q, bad);
    Reader r(q);
    EXPECT_EQ(r.recovery().chunks_ok, 2u);
    EXPECT_EQ(r.recovery().lost_bytes, 2 * chunk_bytes);
    EXPECT_EQ(seqs(r).size(), 20u);
  }
}

TEST_F(Rec, NotARecordingIsOneClearError) {
  auto expectError = [&](const std::string& content, const std::string& phrase) {
    const std::string q = path("bad.rcrec");
    spit(q, content);
    try {
      Reader r(q);
      FAIL() << "opened: " << phrase;
    } catch (const RecordingError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  };
  expectError("", "too short");
  expectError("ply\nformat ascii 1.0\nelement vertex 0\nend_header\n", "not an rc recording");
  const std::string p = path("v.rcrec");
  writeLines(p, 1, 1, true);
  std::string v = slurp(p);
  v[9] ^= 0x02;  // version field without fixing the CRC
  expectError(v, "file header damaged");
  EXPECT_THROW(Reader(path("missing.rcrec")), RecordingError);
  EXPECT_THROW(Reader(dir_.string()), RecordingError);
  EXPECT_THROW(Writer(path("no/such/dir/x.rcrec")), RecordingError);
}

TEST_F(Rec, RandomDamageNeverCrashes) {
  const std::string p = path("r.rcrec");
  writeLines(p, 30, 5, true);
  const std::string full = slurp(p);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    std::string bad = full.substr(0, kFileHeaderBytes + rng() % (full.size() - kFileHeaderBytes + 1));
    const int flips = 1 + int(rng() % 8);
    for (int f = 0; f < flips && bad.size() > kFileHeaderBytes; ++f)
      bad[kFileHeaderBytes + rng() % (bad.size() - kFileHeaderBytes)] = char(rng());
    Reader r = Reader::fromBytes(bad);
    EXPECT_EQ(r.recovery().intact_bytes + r.recovery().lost_bytes, bad.size());
    size_t n = 0;
    for (Record rec; r.next(rec); ++n) EXPECT_EQ(rec.as<LaserLineMsg>().ranges_m.size(), 1081u);
    EXPECT_LE(n, 30u);
  }
}

TEST_F(Rec, ConcurrentWritersKeepEveryRecord) {
  const std::string p = path("mt.rcrec");
  {
    WriterOptions o;
    o.chunk_period_s = 0.05;
    o.sync = false;
    Writer w(p, o);
    std::vector<std::thread> ts;
    for (int t = 0; t < 4; ++t)
      ts.emplace_back([&w, t] {
        for (int i = 0; i < 200; ++i) w.write(MetaMsg{int64_t(t * 1000 + i), "t" + std::to_string(t), "x"});
      });
    for (auto& t : ts) t.join();
    w.close();
    EXPECT_THROW(w.write(MetaMsg{}), RecordingError);
  }
  Reader r(p);
  EXPECT_TRUE(r.recovery().clean());
  EXPECT_EQ(r.streams()[size_t(Stream::Meta)].records, 800u);
  std::vector<int> per(4, -1);
  for (Record rec; r.next(rec);) {
    const auto m = rec.as<MetaMsg>();
    const int t = m.key[1] - '0';
    EXPECT_EQ(m.stamp_us, t * 1000 + per[t] + 1) << "in order per thread";
    per[t] = int(m.stamp_us - t * 1000);
  }
}

}  // namespace
