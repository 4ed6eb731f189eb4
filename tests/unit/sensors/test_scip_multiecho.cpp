// SCIP 2.0 multi-echo (HD/HE/ND/NE): the '&'-separated payload, byte for byte and in round
// trips, its malformed forms, and the driver against the emulator's echoes.
#include <rc/sensors/line_assembly.hpp>
#include <rc/sensors/scip.hpp>
#include <rc/sensors/scip_emulator.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace rc::scip {
namespace {

// Reference encoders written from the specification, independent of the library.
std::string ref3(uint32_t v) {
  return {static_cast<char>(0x30 + ((v >> 12) & 63)), static_cast<char>(0x30 + ((v >> 6) & 63)),
          static_cast<char>(0x30 + (v & 63))};
}
char refSum(const std::string& s) {
  unsigned sum = 0;
  for (unsigned char c : s) sum += c;
  return static_cast<char>((sum & 63) + 0x30);
}

constexpr size_t E = kMaxEchoes;

// Steps {1000, 1700}, {2000}, {3000, 3500, 4000} mm: a second and a third echo behind '&'.
const std::vector<uint8_t> kCounts = {2, 1, 3};
const std::vector<uint32_t> kRanges = {1000, 1700, 0, 2000, 0, 0, 3000, 3500, 4000};
// Worked by hand: 1000 = 0b000000'001111'101000 -> '0' '?' 'X'; 1700 -> "0JT"; ...
const std::string kHdPayload = "0?X&0JT0O@0^h&0f\\&0nP";

TEST(ScipMultiEcho, KnownPayloadBytes) {
  std::string ref;
  for (size_t k = 0; k < kCounts.size(); ++k)
    for (size_t e = 0; e < kCounts[k]; ++e) ref += (e ? "&" : "") + ref3(kRanges[k * E + e]);
  ASSERT_EQ(ref, kHdPayload);
  EXPECT_EQ(encodeMultiEchoPayload(kCounts, kRanges, nullptr), kHdPayload);
  // The '&' characters are part of the line's checksum.
  EXPECT_EQ(refSum(kHdPayload), 'L');
  EXPECT_EQ(encodeBlock(kHdPayload), kHdPayload + "L\n");

  // HE: range then intensity per echo: {1000 i500 & 1700 i250}, {1 (error code) i0}.
  const std::vector<uint32_t> r = {1000, 1700, 0, 1, 0, 0}, in = {500, 250, 0, 0, 0, 0};
  EXPECT_EQ(encodeMultiEchoPayload({2, 1}, r, &in), "0?X07d&0JT03j001000");
}

TEST(ScipMultiEcho, ParsesAKnownReply) {
  const std::string stamp = "0" + ref3(123456);
  const std::string block = "HD0000000201\n00P\n" + stamp + refSum(stamp) + "\n" + kHdPayload + "L\n\n";
  const ScanData d = parseScanData(parseResponse(block), 3, false, 3, true);
  EXPECT_EQ(d.stamp_ms, 123456u);
  EXPECT_EQ(d.ranges_mm, (std::vector<uint32_t>{1000, 2000, 3000}));  // first echoes
  EXPECT_EQ(d.echo_counts, kCounts);
  EXPECT_EQ(d.echo_ranges_mm, kRanges);
  EXPECT_TRUE(d.intensities.empty());
  EXPECT_TRUE(d.echo_intensities.empty());

  const std::string he = "NE0000000101001\n99b\n" + checkedLine(encode(7, 4)) + encodeBlock("0?X07d&0JT03j001000") + "\n";
  const ScanData h = parseScanData(parseResponse(he), 3, true, 2, true);
  EXPECT_EQ(h.ranges_mm, (std::vector<uint32_t>{1000, 1}));
  EXPECT_EQ(h.intensities, (std::vector<uint32_t>{500, 0}));
  EXPECT_EQ(h.echo_counts, (std::vector<uint8_t>{2, 1}));
  EXPECT_EQ(h.echo_ranges_mm, (std::vector<uint32_t>{1000, 1700, 0, 1, 0, 0}));
  EXPECT_EQ(h.echo_intensities, (std::vector<uint32_t>{500, 250, 0, 0, 0, 0}));
}

TEST(ScipMultiEcho, RoundTripsAFullScanWithSeparatorsAtLineBreaks) {
  std::mt19937 rng(16);
  for (bool intensity : {false, true}) {
    for (int trial = 0; trial < 20; ++trial) {
      const size_t n = 1081;
      std::vector<uint8_t> counts(n);
      std::vector<uint32_t> r(n * E, 0), in(n * E, 0);
      for (size_t k = 0; k < n; ++k) {
        counts[k] = static_cast<uint8_t>(1 + rng() % 3);
        for (size_t e = 0; e < counts[k]; ++e) {
          r[k * E + e] = rng() % 262144;
          in[k * E + e] = rng() % 262144;
        }
      }
      const std::string p = encodeMultiEchoPayload(counts, r, intensity ? &in : nullptr);
      const std::string block = "ND0000108001000\n99b\n" + checkedLine(encode(99, 4)) + encodeBlock(p) + "\n";
      const ScanData d = parseScanData(parseResponse(block), 3, intensity, n, true);
      ASSERT_EQ(d.echo_counts, counts);
      ASSERT_EQ(d.echo_ranges_mm, r);
      if (intensity) {
        ASSERT_EQ(d.echo_intensities, in);
      }
      for (size_t k = 0; k < n; ++k) ASSERT_EQ(d.ranges_mm[k], r[k * E]);
    }
  }
  // A '&' as the last character of a data line, its echo on the next line: 21 single-echo steps
  // (63 characters), then the '&' at character 64.
  std::vector<uint8_t> counts(22, 1);
  counts[20] = 2;
  std::vector<uint32_t> r(22 * E, 0);
  for (size_t k = 0; k < 22; ++k) r[k * E] = 100 + static_cast<uint32_t>(k);
  r[20 * E + 1] = 4321;
  const std::string p = encodeMultiEchoPayload(counts, r, nullptr);
  ASSERT_EQ(p[63], '&');
  const std::string block = "HD0000002101\n00P\n" + checkedLine(encode(1, 4)) + encodeBlock(p) + "\n";
  const ScanData d = parseScanData(parseResponse(block), 3, false, 22, true);
  EXPECT_EQ(d.echo_counts, counts);
  EXPECT_EQ(d.echo_ranges_mm[20 * E + 1], 4321u);
}

TEST(ScipMultiEcho, MalformedPayloadsAreProtocolErrors) {
  auto parse = [](const std::string& payload, size_t expected) {
    const std::string block = "HD0000108001\n00P\n" + checkedLine(encode(1, 4)) + encodeBlock(payload) + "\n";
    return parseScanData(parseResponse(block), 3, false, expected, true);
  };
  const std::string a = ref3(1000), b = ref3(2000);
  for (const std::string& bad : {"&" + a,                       // before the first step
                                 a + "&" + b + "&" + b + "&" + b,  // four echoes
                                 a + "&&" + b,                  // empty echo
                                 a + "&" + b.substr(0, 2),      // cut inside a value
                                 a + "&"}) {                    // separator at the end
    try {
      parse(bad, 0);
      FAIL() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::Protocol) << bad;
    }
  }
  EXPECT_NO_THROW(parse(a + "&" + b + b, 2));
  EXPECT_THROW(parse(a + "&" + b + b, 3), Error);  // two steps, not three
  EXPECT_THROW(parse(a + b + b, 2), Error);        // three steps, not two
  EXPECT_THROW(encodeMultiEchoPayload({4}, {1, 2, 3}, nullptr), std::invalid_argument);
  EXPECT_THROW(encodeMultiEchoPayload({0}, {1, 2, 3}, nullptr), std::invalid_argument);
  EXPECT_THROW(encodeMultiEchoPayload({1}, {1, 2}, nullptr), std::invalid_argument);
  EXPECT_THROW(parseScanData(parseResponse("HD0000000001\n00P\n" + checkedLine(encode(1, 4)) + "\n"), 2, false, 0, true),
               std::invalid_argument);
}

// The driver against the emulator's room: the echoes of every step, in metres, nearest first.
void expectRoomEchoes(const Scan& s, bool intensity) {
  ASSERT_EQ(s.echo_counts.size(), static_cast<size_t>(Emulator::kSteps));
  ASSERT_EQ(s.echo_ranges_m.size(), s.echo_counts.size() * E);
  ASSERT_EQ(s.echo_intensities.size(), intensity ? s.echo_ranges_m.size() : 0u);
  int doubles = 0, triples = 0;
  for (int i = 0; i < Emulator::kSteps; ++i) {
    const uint32_t first = Emulator::roomRangeMm(i);
    std::vector<uint32_t> want;
    if (first >= kMinRangeMm) want.push_back(first);
    for (int e = 1; e < kMaxEchoes && !want.empty(); ++e)
      if (uint32_t r = Emulator::roomEchoRangeMm(i, e)) want.push_back(r);
    ASSERT_EQ(s.echo_counts[i], want.size()) << "step " << i;
    doubles += want.size() >= 2;
    triples += want.size() == 3;
    for (size_t e = 0; e < E; ++e) {
      const float got = s.echo_ranges_m[i * E + e];
      if (e < want.size()) {
        ASSERT_EQ(std::lround(got * 1000.0f), static_cast<long>(want[e])) << "step " << i << " echo " << e;
        if (intensity) {
          ASSERT_EQ(s.echo_intensities[i * E + e],
                    static_cast<float>(e == 0 ? Emulator::roomIntensity(i) : Emulator::roomEchoIntensity(i, int(e))));
        }
      } else {
        ASSERT_EQ(got, 0.0f);
      }
    }
    // The first echo is what MD reports.
    if (first >= kMinRangeMm) {
      ASSERT_EQ(std::lround(s.ranges_m[i] * 1000.0f), static_cast<long>(first));
    }
  }
  // Every 10th step (109 of 0..1080) but the error-code ones (multiples of 97: 0 and 970), and
  // every 30th (37) but step 0 for a third.
  if (s.echo_counts.size() == 1081u) {
    EXPECT_EQ(doubles, 107);
    EXPECT_EQ(triples, 36);
  }
}

class ScipMultiEchoDriver : public ::testing::TestWithParam<Emulator::Options::Transport> {};

TEST_P(ScipMultiEchoDriver, StreamsAndSingleScansEchoes) {
  Emulator::Options eo;
  eo.transport = GetParam();
  Emulator emu(eo);
  emu.start();
  for (bool intensity : {true, false}) {
    Driver::Options o;
    o.device = emu.device();
    o.timeout_ms = 500;
    o.sync_samples = 3;
    o.intensity = intensity;
    o.multi_echo = true;
    Driver d(o);
    d.open();
    const Scan single = d.singleScan();  // HE / HD
    expectRoomEchoes(single, intensity);
    d.startStreaming();  // NE / ND
    for (int k = 0; k < 3; ++k) {
      auto s = d.readScan(2000);
      ASSERT_TRUE(s);
      expectRoomEchoes(*s, intensity);
    }
    d.stopStreaming();
    EXPECT_EQ(d.stats().checksum_errors, 0);
    d.close();
  }
  // Without multi_echo the same room has no echo columns (MD/ME as before).
  Driver::Options o;
  o.device = emu.device();
  o.timeout_ms = 500;
  o.sync_samples = 3;
  Driver d(o);
  d.open();
  d.startStreaming();
  auto s = d.readScan(2000);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->echo_counts.empty());
  EXPECT_TRUE(s->echo_ranges_m.empty());
}

TEST_P(ScipMultiEchoDriver, ClusterReportsTheEchoesOfItsShortestStep) {
  Emulator::Options eo;
  eo.transport = GetParam();
  Emulator emu(eo);
  emu.start();
  Driver::Options o;
  o.device = emu.device();
  o.timeout_ms = 500;
  o.sync_samples = 3;
  o.multi_echo = true;
  o.first_step = 100;
  o.last_step = 199;
  o.cluster = 3;
  Driver d(o);
  d.open();
  const Scan s = d.singleScan();
  ASSERT_EQ(s.echo_counts.size(), 34u);
  for (int b = 0; b < 34; ++b) {
    int pick = -1;
    for (int k = 100 + 3 * b; k <= std::min(199, 100 + 3 * b + 2); ++k) {
      const uint32_t r = Emulator::roomRangeMm(k);
      if (r >= kMinRangeMm && (pick < 0 || r < Emulator::roomRangeMm(pick))) pick = k;
    }
    ASSERT_GE(pick, 0);
    const size_t want = 1 + (Emulator::roomEchoRangeMm(pick, 1) ? 1 : 0) + (Emulator::roomEchoRangeMm(pick, 2) ? 1 : 0);
    EXPECT_EQ(s.echo_counts[b], want) << "beam " << b << " (step " << pick << ")";
    if (want >= 2) {
      EXPECT_EQ(std::lround(s.echo_ranges_m[b * E + 1] * 1000.0f), static_cast<long>(Emulator::roomEchoRangeMm(pick, 1)));
    }
  }
}

// The echo columns ride from a scan to its line and into the sweep; a line without them drops
// the sweep's columns (whole or empty).
TEST(LaserEchoes, CarriedFromScanToLineToSweep) {
  const rc::sensors::LaserSpec spec;
  rc::sensors::LineAssembler la(spec);
  for (int64_t t = 990'000; t <= 1'100'000; t += 5'000) la.addReading({t, 0.001 * double(t - 990'000)});
  const int n = spec.beams;
  auto scan = [&](int64_t seq, int64_t stamp, bool echoes) {
    rc::sensors::RawScan s;
    s.seq = seq;
    s.stamp_us = stamp;
    s.ranges_m.assign(n, 2.0f);
    if (echoes) {
      s.echo_counts.assign(n, 1);
      s.echo_counts[7] = 2;
      s.echo_ranges_m.assign(size_t(n) * E, 0.0f);
      s.echo_intensities.assign(size_t(n) * E, 0.0f);
      for (int i = 0; i < n; ++i) s.echo_ranges_m[size_t(i) * E] = 2.0f;
      s.echo_ranges_m[7 * E + 1] = 3.5f + float(seq);
      s.echo_intensities[7 * E + 1] = 42.0f;
    }
    return s;
  };
  la.addScan(scan(1, 1'000'000, true));
  la.addScan(scan(2, 1'025'000, true));
  la.addScan(scan(3, 1'050'000, false));
  rc::sensors::Sweep sw;
  auto l1 = la.next();
  ASSERT_TRUE(l1);
  ASSERT_EQ(l1->echo_counts.size(), size_t(n));
  EXPECT_EQ(l1->echo_counts[7], 2);
  EXPECT_EQ(l1->echo_ranges_m[7 * E + 1], 4.5f);
  sw.append(*l1);
  sw.append(*la.next());
  ASSERT_EQ(sw.echo_counts.size(), size_t(2 * n));
  ASSERT_EQ(sw.echo_ranges_m.size(), size_t(2 * n) * E);
  EXPECT_EQ(sw.echo_ranges_m[(size_t(n) + 7) * E + 1], 5.5f);
  EXPECT_EQ(sw.echo_intensities[(size_t(n) + 7) * E + 1], 42.0f);
  sw.append(*la.next());
  EXPECT_TRUE(sw.echo_counts.empty());
  EXPECT_TRUE(sw.echo_ranges_m.empty());
  EXPECT_TRUE(sw.echo_intensities.empty());
  sw.clear();
  sw.append(*l1);
  EXPECT_EQ(sw.echo_counts.size(), size_t(n));
}

INSTANTIATE_TEST_SUITE_P(Transports, ScipMultiEchoDriver,
                         ::testing::Values(Emulator::Options::Transport::Pty, Emulator::Options::Transport::Tcp),
                         [](const auto& info) {
                           return info.param == Emulator::Options::Transport::Pty ? std::string("Pty") : std::string("Tcp");
                         });

}  // namespace
}  // namespace rc::scip
