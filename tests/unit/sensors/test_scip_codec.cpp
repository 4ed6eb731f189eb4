// SCIP 2.0 codec: encodings, checksums, reply blocks, scan payloads, stamps, robustness.
#include <rc/sensors/link.hpp>
#include <rc/sensors/scip.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace rc::scip {
namespace {

// Reference implementations written from the specification, independent of the library.
std::string ref3(uint32_t v) {
  return {static_cast<char>(0x30 + ((v >> 12) & 63)), static_cast<char>(0x30 + ((v >> 6) & 63)),
          static_cast<char>(0x30 + (v & 63))};
}
char refSum(const std::string& s) {
  unsigned sum = 0;
  for (unsigned char c : s) sum += c;
  return static_cast<char>((sum & 63) + 0x30);
}

TEST(ScipEncoding, SpecificationExamples) {
  // The SCIP 2.0 specification's worked examples.
  EXPECT_EQ(encode(1234, 2), "CB");
  EXPECT_EQ(encode(5432, 3), "1Dh");
  EXPECT_EQ(encode(16000000, 4), "m2@0");
  EXPECT_EQ(decode("CB"), 1234u);
  EXPECT_EQ(decode("1Dh"), 5432u);
  EXPECT_EQ(decode("m2@0"), 16000000u);
}

TEST(ScipEncoding, RoundTripsIncludingEdges) {
  std::mt19937 rng(42);
  for (int chars = 2; chars <= 4; ++chars) {
    const uint32_t max = (1u << (6 * chars)) - 1;
    std::vector<uint32_t> values = {0, 1, 62, 63, 64, 65, 4095, max - 1, max};
    if (chars >= 3) values.insert(values.end(), {4096, 4097, 262143});
    for (int i = 0; i < 1000; ++i) values.push_back(rng() % (max + 1));
    for (uint32_t v : values) {
      if (v > max) continue;
      const std::string e = encode(v, chars);
      ASSERT_EQ(e.size(), static_cast<size_t>(chars));
      for (char c : e) ASSERT_TRUE(c >= 0x30 && c <= 0x6F) << v;
      ASSERT_EQ(decode(e), v) << "chars " << chars;
      if (chars == 3) {
        ASSERT_EQ(e, ref3(v));
      }
    }
    EXPECT_THROW(encode(max + 1, chars), std::invalid_argument);
  }
  EXPECT_THROW(encode(0, 0), std::invalid_argument);
  EXPECT_THROW(encode(0, 5), std::invalid_argument);
}

TEST(ScipEncoding, RejectsInvalidCharacters) {
  for (const char* bad : {"/0", "0p", "", "00000", "0\n", "\xff" "0"}) {
    try {
      decode(bad);
      FAIL() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::Protocol);
    }
  }
}

TEST(ScipChecksum, KnownLines) {
  EXPECT_EQ(checksum("00"), 'P');  // "00P": the status line of every successful reply
  EXPECT_EQ(checksum("99"), 'b');  // "99b": a scan in an MD/ME stream
  EXPECT_EQ(checkLine("00P"), "00");
  EXPECT_EQ(checkedLine("99"), "99b\n");
  // VV / PP lines from the specification: checksummed without the ';'.
  EXPECT_EQ(checkLine("VEND:Hokuyo Automatic Co.,Ltd.;[", true), "VEND:Hokuyo Automatic Co.,Ltd.");
  EXPECT_EQ(checkLine("PROT:SCIP 2.0;N", true), "PROT:SCIP 2.0");
  EXPECT_EQ(checkLine("DMIN:23;7", true), "DMIN:23");
  EXPECT_EQ(checkLine("DMAX:60000;J", true), "DMAX:60000");
  try {
    checkLine("00Q");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::Checksum);
  }
  EXPECT_THROW(checkLine("DMIN:24;7", true), Error);
  EXPECT_THROW(checkLine("DMIN:237", true), Error);  // no ';'
  EXPECT_THROW(checkLine("P"), Error);
}

TEST(ScipResponse, InfoBlock) {
  const std::string block =
      "PP\n00P\nDMIN:23;7\nDMAX:60000;J\nARES:1440;^\n\n";
  Response r = parseResponse(block);
  EXPECT_EQ(r.echo, "PP");
  EXPECT_EQ(r.status, "00");
  ASSERT_EQ(r.lines.size(), 3u);
  auto info = parseInfo(r);
  EXPECT_EQ(info.at("DMIN"), "23");
  EXPECT_EQ(info.at("DMAX"), "60000");
  EXPECT_EQ(info.at("ARES"), "1440");
}

TEST(ScipResponse, MalformedBlocksThrow) {
  for (const char* bad : {"", "PP\n", "PP\n00\n\n", "PP\n00Q\n\n", "PP\n00P", "PP\n00P\n\nX\n", "\x01P\n00P\n\n"}) {
    EXPECT_THROW(parseResponse(bad), Error) << bad;
  }
}

TEST(ScipScanData, ValueStraddlingALineBreak) {
  // 30 three-character values = 90 characters: 64 on the first line, 26 on the second; value 21
  // occupies characters 63..65 and so straddles the break.
  std::string payload;
  std::vector<uint32_t> values;
  for (uint32_t k = 0; k < 30; ++k) {
    values.push_back(1000 + 4099 * k);
    payload += ref3(values.back());
  }
  const std::string l1 = payload.substr(0, 64), l2 = payload.substr(64);
  const std::string stamp = ref3(0).substr(0, 1) + ref3(123456);  // 4 characters
  const std::string block = "MD0000002901000\n99b\n" + stamp + refSum(stamp) + "\n" + l1 + refSum(l1) + "\n" + l2 +
                            refSum(l2) + "\n\n";
  EXPECT_EQ(encodeBlock(payload), l1 + refSum(l1) + "\n" + l2 + refSum(l2) + "\n");
  Response r = parseResponse(block);
  ScanData d = parseScanData(r, 3, false, 30);
  EXPECT_EQ(d.stamp_ms, 123456u);
  ASSERT_EQ(d.ranges_mm.size(), 30u);
  EXPECT_EQ(d.ranges_mm, values);
  EXPECT_EQ(d.ranges_mm[21], 1000u + 4099u * 21u);
  EXPECT_TRUE(d.intensities.empty());

  // One flipped payload byte breaks that line's checksum.
  std::string broken = block;
  broken[broken.find(l2) + 3] ^= 1;
  try {
    parseScanData(parseResponse(broken), 3, false, 30);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::Checksum);
  }
  EXPECT_THROW(parseScanData(r, 3, false, 31), Error);  // wrong count
}

TEST(ScipScanData, RangeAndIntensityAndErrorCodes) {
  std::string payload;
  const std::vector<uint32_t> ranges = {1, 2, 3, 4, 5, 19, 20, 30000, 65533};
  for (uint32_t v : ranges) payload += encode(v, 3) + encode(v * 2 + 1, 3);
  const std::string block = "ME0000000801000\n99b\n" + checkedLine(encode(42, 4)) + encodeBlock(payload) + "\n";
  ScanData d = parseScanData(parseResponse(block), 3, true, ranges.size());
  EXPECT_EQ(d.ranges_mm, ranges);
  for (size_t i = 0; i < ranges.size(); ++i) EXPECT_EQ(d.intensities[i], ranges[i] * 2 + 1);
  // Values below 20 mm are error codes: no return.
  for (uint32_t v = 0; v < kMinRangeMm; ++v) EXPECT_EQ(rangeToM(v), 0.0f) << v;
  EXPECT_FLOAT_EQ(rangeToM(20), 0.020f);
  EXPECT_FLOAT_EQ(rangeToM(30000), 30.0f);
}

TEST(ScipScanData, ErrorStatusIsADeviceError) {
  try {
    parseScanData(parseResponse("MD0000108001000\n0Ee\n\n"), 3, false);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::Device);
    EXPECT_EQ(e.status(), "0E");
    EXPECT_NE(std::string(e.what()).find("0E"), std::string::npos);
  }
  EXPECT_NE(describeStatus("MD", "05").find("smaller"), std::string::npos);
  EXPECT_NE(describeStatus("BM", "02").find("already"), std::string::npos);
  EXPECT_NE(describeStatus("XX", "\x01\x02").find("\\x01"), std::string::npos);
}

TEST(ScipStamp, Unwraps24BitWrap) {
  const int64_t W = kStampWrap;
  EXPECT_EQ(unwrapStamp(100, 100), 100);
  EXPECT_EQ(unwrapStamp(5, W - 10), W + 5);        // just after the wrap
  EXPECT_EQ(unwrapStamp(W - 5, W + 3), W - 5);     // a little before it
  EXPECT_EQ(unwrapStamp(W - 1, 3 * W + 10), 3 * W - 1);
  EXPECT_EQ(unwrapStamp(10, -5), 10);
  EXPECT_EQ(unwrapStamp(W - 3, 2), -3);
  // A whole run of scan stamps across the wrap stays continuous.
  int64_t prev = W - 1000;
  for (int64_t t = W - 1000; t < W + 1000; t += 25) {
    const int64_t u = unwrapStamp(static_cast<uint32_t>(t % W), prev);
    EXPECT_EQ(u, t);
    prev = u;
  }
}

TEST(ScipGeometry, Utm30lxBeams) {
  DeviceParams p;
  p.ares = 1440;
  p.amin = 0;
  p.amax = 1080;
  p.afrt = 540;
  p.scan_rpm = 2400;
  EXPECT_NEAR(beamAngleRad(p, 0, 1, 0), -135.0 * M_PI / 180, 1e-12);
  EXPECT_NEAR(beamAngleRad(p, 0, 1, 540), 0.0, 1e-12);
  EXPECT_NEAR(beamAngleRad(p, 0, 1, 1080), 135.0 * M_PI / 180, 1e-12);
  EXPECT_NEAR(beamAngleRad(p, 0, 3, 1), (4 - 540) * 2 * M_PI / 1440, 1e-12);  // centre of steps 3..5
  EXPECT_NEAR(beamTimeS(p, 1, 1), 60.0 / (2400.0 * 1440.0), 1e-15);
  EXPECT_NEAR(beamTimeS(p, 1, 1080), 0.01875, 1e-12);  // 270 deg of a 25 ms turn
  EXPECT_NEAR(scanPeriodS(p), 0.025, 1e-15);
}

TEST(ScipLinkAddress, PicksTcpOrSerial) {
  auto a = parseLinkAddress("/dev/ttyACM0");
  EXPECT_EQ(a.kind, LinkAddress::Kind::Serial);
  EXPECT_EQ(a.path, "/dev/ttyACM0");
  a = parseLinkAddress("192.168.0.10:10940");
  EXPECT_EQ(a.kind, LinkAddress::Kind::Tcp);
  EXPECT_EQ(a.host, "192.168.0.10");
  EXPECT_EQ(a.port, 10940);
  a = parseLinkAddress("tcp:laser.local");
  EXPECT_EQ(a.kind, LinkAddress::Kind::Tcp);
  EXPECT_EQ(a.host, "laser.local");
  EXPECT_EQ(a.port, kDefaultTcpPort);
  a = parseLinkAddress("tcp:127.0.0.1:5000");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 5000);
  a = parseLinkAddress("[::1]:7");
  EXPECT_EQ(a.host, "::1");
  EXPECT_EQ(a.port, 7);
  a = parseLinkAddress("/tmp/odd:name");
  EXPECT_EQ(a.kind, LinkAddress::Kind::Serial);
  EXPECT_THROW(parseLinkAddress(""), std::invalid_argument);
  EXPECT_THROW(parseLinkAddress("tcp:host:99999"), std::invalid_argument);
  EXPECT_THROW(parseLinkAddress("tcp:host:x"), std::invalid_argument);
}

// Arbitrary bytes must parse or throw scip::Error, never anything else (and never UB: this test
// is also meant to run under ASan/UBSan).
void parseAnything(const std::string& bytes) {
  try {
    Response r = parseResponse(bytes);
    try {
      parseInfo(r);
    } catch (const Error&) {
    }
    for (int chars : {2, 3}) {
      for (bool intensity : {false, true}) {
        try {
          parseScanData(r, chars, intensity);
        } catch (const Error&) {
        }
      }
    }
  } catch (const Error&) {
  }
}

TEST(ScipRobustness, GarbageAndMutationsOnlyThrowScipErrors) {
  std::string payload;
  for (int i = 0; i < 100; ++i) payload += encode(static_cast<uint32_t>(3000 + i), 3) + encode(700, 3);
  const std::string valid = "ME0000009901000\n99b\n" + checkedLine(encode(77, 4)) + encodeBlock(payload) + "\n";
  ASSERT_NO_THROW(parseScanData(parseResponse(valid), 3, true, 100));
  for (size_t n = 0; n <= valid.size(); ++n) EXPECT_NO_FATAL_FAILURE(parseAnything(valid.substr(0, n)));
  std::mt19937 rng(7);
  for (int i = 0; i < 3000; ++i) {
    std::string m = valid;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < edits; ++k) m[rng() % m.size()] = static_cast<char>(rng() % 256);
    ASSERT_NO_THROW({
      try {
        parseAnything(m);
      } catch (const Error&) {
      }
    });
  }
  const std::string alphabet = "\n\n\n0123456789:;PbMDE?@oz\x01\xff";
  for (int i = 0; i < 3000; ++i) {
    std::string g(rng() % 300, '\0');
    for (char& c : g) c = (rng() % 4 == 0) ? static_cast<char>(rng() % 256) : alphabet[rng() % alphabet.size()];
    ASSERT_NO_THROW(parseAnything(g));
  }
}

}  // namespace
}  // namespace rc::scip
