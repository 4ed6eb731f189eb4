// PLY write/read: round trips (binary and ASCII, extra float properties, colour, non-finite
// values), hand-written files in both byte orders with faces and other elements, and malformed
// files, which must give a CloudError and never crash or hang.
#include <rc/io/cloud.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <sys/resource.h>
#include <unistd.h>
#include <vector>

namespace {

namespace fs = std::filesystem;
using rc::io::Cloud;
using rc::io::CloudError;

class Ply : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("rc_test_io_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string writeBytes(const std::string& name, const std::string& bytes) const {
    const std::string p = path(name);
    std::ofstream out(p, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    return p;
  }
  static std::string readBytes(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // The error readPly gives, or "" if it read the file.
  static std::string readError(const std::string& p) {
    try {
      rc::io::readPly(p);
    } catch (const CloudError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

Cloud randomCloud(size_t n, uint32_t seed, bool colour) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-50.f, 50.f), t(-20.f, 80.f);
  std::uniform_int_distribution<int> byte(0, 255);
  Cloud c;
  for (size_t i = 0; i < n; ++i) {
    c.x.push_back(pos(rng));
    c.y.push_back(pos(rng) * 1e-3f);  // small magnitudes too
    c.z.push_back(pos(rng) * 1e4f);   // and large ones
  }
  c.property("intensity");
  c.property("temperature_c");
  // References after both are added: adding a column may move the others.
  auto& in = c.property("intensity");
  auto& temp = c.property("temperature_c");
  for (size_t i = 0; i < n; ++i) {
    in[i] = float(i);
    temp[i] = t(rng);
  }
  if (colour)
    for (size_t i = 0; i < n; ++i) {
      c.red.push_back(uint8_t(byte(rng)));
      c.green.push_back(uint8_t(byte(rng)));
      c.blue.push_back(uint8_t(byte(rng)));
    }
  c.comment = "made by test_ply";
  return c;
}

// Exact comparison: floats must come back bit for bit (NaN as NaN).
void expectSameFloats(const std::vector<float>& a, const std::vector<float>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i])) {
      ASSERT_TRUE(std::isnan(b[i])) << what << '[' << i << "] = " << b[i];
    } else {
      ASSERT_EQ(a[i], b[i]) << what << '[' << i << ']';
      ASSERT_EQ(std::signbit(a[i]), std::signbit(b[i])) << what << '[' << i << ']';
    }
  }
}

void expectSameCloud(const Cloud& a, const Cloud& b) {
  expectSameFloats(a.x, b.x, "x");
  expectSameFloats(a.y, b.y, "y");
  expectSameFloats(a.z, b.z, "z");
  ASSERT_EQ(a.float_names, b.float_names);
  for (size_t k = 0; k < a.float_names.size(); ++k) expectSameFloats(a.float_values[k], b.float_values[k], a.float_names[k]);
  EXPECT_EQ(a.red, b.red);
  EXPECT_EQ(a.green, b.green);
  EXPECT_EQ(a.blue, b.blue);
}

TEST_F(Ply, BinaryRoundTripIsExact) {
  const Cloud c = randomCloud(70'000, 1, true);  // more than one 65536-point write chunk
  rc::io::writePly(path("a.ply"), c, true);
  // 12 bytes of xyz + 3 of colour + 2 x 4 of extras per point after the header.
  const std::string bytes = readBytes(path("a.ply"));
  const size_t header = bytes.find("end_header\n");
  ASSERT_NE(header, std::string::npos);
  EXPECT_EQ(bytes.size() - (header + 11), c.size() * 23);
  EXPECT_EQ(bytes.find("format binary_little_endian 1.0\n"), 4u);
  expectSameCloud(c, rc::io::readPly(path("a.ply")));
}

TEST_F(Ply, AsciiRoundTripIsExact) {
  // Nine significant digits give every float back exactly.
  const Cloud c = randomCloud(3'000, 2, true);
  rc::io::writePly(path("a.ply"), c, false);
  EXPECT_NE(readBytes(path("a.ply")).find("format ascii 1.0\n"), std::string::npos);
  expectSameCloud(c, rc::io::readPly(path("a.ply")));
}

TEST_F(Ply, RoundTripWithoutColour) {
  for (bool binary : {true, false}) {
    const Cloud c = randomCloud(500, 3, false);
    rc::io::writePly(path("a.ply"), c, binary);
    const Cloud r = rc::io::readPly(path("a.ply"));
    expectSameCloud(c, r);
    EXPECT_TRUE(r.red.empty());
  }
}

TEST_F(Ply, RoundTripOfExtremeAndNonFiniteValues) {
  // A temperature of NaN (no thermal data for the point) and infinities must survive both formats.
  Cloud c;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<float> vals = {0.0f, -0.0f, 1e-38f, -3.4e38f, std::numeric_limits<float>::denorm_min(),
                                   nan, inf, -inf, 0.1f, 16777217.0f};
  for (float v : vals) {
    c.x.push_back(v);
    c.y.push_back(-v);
    c.z.push_back(1.0f);
  }
  c.property("temperature_c") = vals;
  for (bool binary : {true, false}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    rc::io::writePly(path("a.ply"), c, binary);
    Cloud r;
    ASSERT_NO_THROW(r = rc::io::readPly(path("a.ply")));
    expectSameCloud(c, r);
  }
}

TEST_F(Ply, ExtraPropertiesNamedLikeColourShortNamesSurvive) {
  // "r" is a natural name for a range column; without g and b it is not a colour.
  Cloud c = randomCloud(10, 4, false);
  auto& r = c.property("r");
  for (size_t i = 0; i < r.size(); ++i) r[i] = 0.5f * float(i);
  for (bool binary : {true, false}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    rc::io::writePly(path("a.ply"), c, binary);
    const Cloud back = rc::io::readPly(path("a.ply"));
    expectSameCloud(c, back);
    ASSERT_NE(back.find("r"), nullptr);
  }
}

TEST_F(Ply, EmptyCloudRoundTrips) {
  for (bool binary : {true, false}) {
    Cloud c;
    c.property("intensity");
    rc::io::writePly(path("e.ply"), c, binary);
    const Cloud r = rc::io::readPly(path("e.ply"));
    EXPECT_EQ(r.size(), 0u);
    EXPECT_EQ(r.float_names, std::vector<std::string>{"intensity"});
  }
}

TEST_F(Ply, HandWrittenAsciiWithFacesAndOtherElements) {
  // Properties out of order and of several types; a face element with lists, and an element
  // before the vertices; CRLF line ends as Windows tools write them.
  const std::string text =
      "ply\r\n"
      "format ascii 1.0\r\n"
      "comment written by hand\r\n"
      "obj_info not a property\r\n"
      "element material 1\r\n"
      "property uchar ambient_red\r\n"
      "property float shininess\r\n"
      "element vertex 4\r\n"
      "property double z\r\n"
      "property float x\r\n"
      "property list uchar int neighbours\r\n"
      "property float y\r\n"
      "property int label\r\n"
      "property uchar red\r\n"
      "property uchar green\r\n"
      "property uchar blue\r\n"
      "element face 2\r\n"
      "property list uchar int vertex_indices\r\n"
      "element edge 1\r\n"
      "property int vertex1\r\n"
      "property int vertex2\r\n"
      "end_header\r\n"
      "12 0.75\r\n"
      "3.5 1 1 9 2 7 255 0 10\r\n"
      "-0.25 -1e3 0 2.5 -7 1 2 3\r\n"
      "0 0 3 1 2 3 0.125 0 0 0 0\r\n"
      "1e-3 4 1 0 5 100 200 250 0\r\n"
      "3 0 1 2\r\n"
      "4 0 1 2 3\r\n"
      "0 1\r\n";
  const Cloud c = rc::io::readPly(writeBytes("h.ply", text));
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c.x, (std::vector<float>{1.0f, -1000.0f, 0.0f, 4.0f}));
  EXPECT_EQ(c.y, (std::vector<float>{2.0f, 2.5f, 0.125f, 5.0f}));
  EXPECT_EQ(c.z, (std::vector<float>{3.5f, -0.25f, 0.0f, 0.001f}));
  ASSERT_EQ(c.float_names, std::vector<std::string>{"label"});
  EXPECT_EQ(c.float_values[0], (std::vector<float>{7.0f, -7.0f, 0.0f, 100.0f}));
  EXPECT_EQ(c.red, (std::vector<uint8_t>{255, 1, 0, 200}));
  EXPECT_EQ(c.green, (std::vector<uint8_t>{0, 2, 0, 250}));
  EXPECT_EQ(c.blue, (std::vector<uint8_t>{10, 3, 0, 0}));
}

TEST_F(Ply, HandWrittenAsciiWithoutFinalNewlineOrColour) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property float intensity\nend_header\n1 2 3 4\n  5\t6 7\n8";
  const Cloud c = rc::io::readPly(writeBytes("h.ply", text));
  EXPECT_EQ(c.x, (std::vector<float>{1, 5}));
  EXPECT_EQ(c.z, (std::vector<float>{3, 7}));
  EXPECT_EQ(*c.find("intensity"), (std::vector<float>{4, 8}));
  EXPECT_TRUE(c.red.empty());
}

// Appends v's bytes in big- or little-endian order.
template <class T>
void put(std::string& s, T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

std::string typedBinary(bool big) {
  std::string s = "ply\nformat ";
  s += big ? "binary_big_endian" : "binary_little_endian";
  s += " 1.0\n"
       "element vertex 3\n"
       "property float x\n"
       "property double y\n"
       "property short z\n"
       "property list uchar int idx\n"
       "property uchar red\nproperty uchar green\nproperty uchar blue\n"
       "property ushort confidence\n"
       "property int32 ring\n"
       "property uint label\n"
       "property char tiny\n"
       "element face 2\n"
       "property list uchar uint vertex_indices\n"
       "end_header\n";
  const float xs[] = {1.5f, -2.25f, 1e-20f};
  const double ys[] = {0.1, -1e6, 3.0};
  const int16_t zs[] = {-7, 32000, 0};
  const uint16_t conf[] = {65535, 1, 300};
  const int32_t ring[] = {-100000, 5, 0};
  const uint32_t label[] = {4000000000u, 1, 2};
  const int8_t tiny[] = {-128, 127, 0};
  for (int i = 0; i < 3; ++i) {
    put(s, xs[i], big);
    put(s, ys[i], big);
    put(s, zs[i], big);
    put(s, uint8_t(i), big);  // a list of i ints inside the vertex
    for (int j = 0; j < i; ++j) put(s, int32_t(1000 + j), big);
    put(s, uint8_t(10 * i), big);
    put(s, uint8_t(10 * i + 1), big);
    put(s, uint8_t(10 * i + 2), big);
    put(s, conf[i], big);
    put(s, ring[i], big);
    put(s, label[i], big);
    put(s, tiny[i], big);
  }
  put(s, uint8_t(3), big);
  for (uint32_t v : {0u, 1u, 2u}) put(s, v, big);
  put(s, uint8_t(4), big);
  for (uint32_t v : {0u, 1u, 2u, 1u}) put(s, v, big);
  return s;
}

void expectTypedCloud(const Cloud& c) {
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.x, (std::vector<float>{1.5f, -2.25f, 1e-20f}));
  EXPECT_EQ(c.y, (std::vector<float>{0.1f, -1e6f, 3.0f}));
  EXPECT_EQ(c.z, (std::vector<float>{-7.0f, 32000.0f, 0.0f}));
  EXPECT_EQ(c.red, (std::vector<uint8_t>{0, 10, 20}));
  EXPECT_EQ(c.green, (std::vector<uint8_t>{1, 11, 21}));
  EXPECT_EQ(c.blue, (std::vector<uint8_t>{2, 12, 22}));
  ASSERT_EQ(c.float_names, (std::vector<std::string>{"confidence", "ring", "label", "tiny"}));
  EXPECT_EQ(c.float_values[0], (std::vector<float>{65535.0f, 1.0f, 300.0f}));
  EXPECT_EQ(c.float_values[1], (std::vector<float>{-100000.0f, 5.0f, 0.0f}));
  EXPECT_EQ(c.float_values[2], (std::vector<float>{4e9f, 1.0f, 2.0f}));
  EXPECT_EQ(c.float_values[3], (std::vector<float>{-128.0f, 127.0f, 0.0f}));
}

TEST_F(Ply, BigEndianBinaryWithTypesListsAndFaces) {
  expectTypedCloud(rc::io::readPly(writeBytes("be.ply", typedBinary(true))));
}

TEST_F(Ply, LittleEndianBinaryWithTypesListsAndFaces) {
  expectTypedCloud(rc::io::readPly(writeBytes("le.ply", typedBinary(false))));
}

// ---- malformed files ----

const char* kGoodHeader =
    "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n";

TEST_F(Ply, MissingFileNamesThePath) {
  const std::string p = path("does-not-exist.ply");
  const std::string e = readError(p);
  EXPECT_NE(e.find("does-not-exist.ply"), std::string::npos) << e;
}

TEST_F(Ply, WrongMagicIsRejected) {
  for (const std::string& s : {std::string(""), std::string("PLY\n"), std::string("plyx\nformat ascii 1.0\n"),
                               std::string("solid cube\nfacet normal 0 0 1\n"), std::string("\x89PNG\r\n\x1a\n", 8),
                               std::string(" ply\nformat ascii 1.0\nend_header\n")}) {
    const std::string e = readError(writeBytes("m.ply", s));
    EXPECT_NE(e.find("does not start with 'ply'"), std::string::npos) << "'" << s << "': " << e;
  }
}

TEST_F(Ply, TruncatedBinaryData) {
  Cloud c = randomCloud(100, 5, true);
  rc::io::writePly(path("t.ply"), c, true);
  const std::string full = readBytes(path("t.ply"));
  const size_t data = full.find("end_header\n") + 11;
  // Cut inside a property, at a point boundary, and right after the header.
  for (size_t keep : {full.size() - 1, full.size() - 23, data + 5, data}) {
    const std::string e = readError(writeBytes("cut.ply", full.substr(0, keep)));
    EXPECT_NE(e.find("truncated"), std::string::npos) << keep << ": " << e;
    EXPECT_NE(e.find("cut.ply"), std::string::npos) << e;
  }
}

TEST_F(Ply, TruncatedAsciiData) {
  Cloud c = randomCloud(20, 6, false);
  rc::io::writePly(path("t.ply"), c, false);
  std::string full = readBytes(path("t.ply"));
  full.resize(full.size() - 30);  // loses the last point or two
  const std::string e = readError(writeBytes("cut.ply", full));
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST_F(Ply, TruncatedFaceList) {
  const std::string s = std::string(kGoodHeader).replace(std::string(kGoodHeader).find("end_header"), 10,
                                                         "element face 1\nproperty list uchar int vertex_indices\nend_header");
  std::string body;
  for (int i = 0; i < 9; ++i) put(body, float(i), false);
  put(body, uint8_t(3), false);
  put(body, int32_t(0), false);  // two of the three indices missing
  const std::string e = readError(writeBytes("f.ply", s + body));
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST_F(Ply, MissingCoordinatesAreNamed) {
  const std::string s =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float intensity\n"
      "end_header\n1 2 3\n";
  const std::string e = readError(writeBytes("noz.ply", s));
  EXPECT_NE(e.find("no x, y and z"), std::string::npos) << e;
}

TEST_F(Ply, HeaderErrorsSayWhatIsWrong) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header"},
      {"ply\nformat ascii 1.0\n", "no end_header"},
      {"ply\nformat binary_middle_endian 1.0\nelement vertex 0\nend_header\n", "unknown format"},
      {"ply\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n", "unknown format"},
      {"ply\nformat ascii 1.0\nelement vertex many\nend_header\n", "bad element"},
      {"ply\nformat ascii 1.0\nelement vertex\nend_header\n", "bad element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n", "bad property"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float\nend_header\n", "bad property"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar\nend_header\n", "bad list property"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar blob idx\nend_header\n", "bad list property"},
      {"ply\nformat ascii 1.0\nproperty float x\nelement vertex 1\nend_header\n", "before any element"},
      {"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n", "no vertex element"},
      {"ply\nformat ascii 1.0\nend_header\n", "no vertex element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 z\n",
       "non-numeric"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
       "property list uchar int idx\nend_header\n1 2 3 -1\n",
       "bad list count"},
  };
  for (const auto& [text, what] : cases) {
    const std::string e = readError(writeBytes("h.ply", text));
    EXPECT_NE(e.find(what), std::string::npos) << "file:\n" << text << "\nerror: '" << e << "', expected '" << what << "'";
  }
}

// Caps the address space for a scope, as on a small board: a multi-gigabyte allocation then fails
// here too. Not under AddressSanitizer, which needs a huge address space of its own.
struct AddressSpaceCap {
  rlimit old{};
  bool active = false;
  explicit AddressSpaceCap(uint64_t extra_bytes) {
#if !defined(__SANITIZE_ADDRESS__)
    std::ifstream statm("/proc/self/statm");
    uint64_t pages = 0;
    if (!(statm >> pages) || getrlimit(RLIMIT_AS, &old) != 0) return;
    rlimit cap = old;
    cap.rlim_cur = pages * uint64_t(sysconf(_SC_PAGESIZE)) + extra_bytes;
    if (old.rlim_cur != RLIM_INFINITY && old.rlim_cur < cap.rlim_cur) return;
    active = setrlimit(RLIMIT_AS, &cap) == 0;
#endif
  }
  ~AddressSpaceCap() {
    if (active) setrlimit(RLIMIT_AS, &old);
  }
};

TEST_F(Ply, HugeCountsInATinyFileAreAnErrorNotAnAllocation) {
  // A corrupt count must not make the reader reserve gigabytes (bad_alloc on a board with 1 GB)
  // before it finds the data missing.
  const AddressSpaceCap cap(uint64_t(1) << 30);
  for (const char* count : {"2000000000", "2147483648"}) {
    for (const char* fmt : {"binary_little_endian", "ascii"}) {
      const std::string s = std::string("ply\nformat ") + fmt + " 1.0\nelement vertex " + count +
                            "\nproperty float x\nproperty float y\nproperty float z\n"
                            "property float a\nproperty float b2\nend_header\n1 2 3 4 5\n";
      std::string e;
      try {
        rc::io::readPly(writeBytes("big.ply", s));
      } catch (const CloudError& ex) {
        e = ex.what();
      } catch (const std::exception& ex) {
        FAIL() << count << ' ' << fmt << ": not a CloudError: " << ex.what();
      }
      EXPECT_NE(e.find("truncated"), std::string::npos) << count << ' ' << fmt << ": " << e;
    }
  }
  EXPECT_NE(readError(writeBytes("big.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\n"
                                             "property float y\nproperty float z\nend_header\n")),
            "");
}

TEST_F(Ply, ElementsWithoutPropertiesTakeNoBytes) {
  // An element with a count but no properties holds nothing; a huge count must not stall the read.
  const std::string s =
      "ply\nformat ascii 1.0\nelement junk 18446744073709551615\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n1 2 3\n";
  const Cloud c = rc::io::readPly(writeBytes("j.ply", s));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.z[0], 3.0f);
}

TEST_F(Ply, NanListCountIsAnError) {
  // A float-typed list count (allowed by the grammar) holding NaN.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nproperty list float int idx\nend_header\n";
  for (int i = 0; i < 3; ++i) put(s, float(i), false);
  put(s, std::numeric_limits<float>::quiet_NaN(), false);
  const std::string e = readError(writeBytes("n.ply", s));
  EXPECT_NE(e.find("bad list count"), std::string::npos) << e;
}

TEST_F(Ply, GarbageHeadersGiveCloudErrors) {
  // Random bytes after the magic, and random corruption of a valid file: a CloudError or a
  // successful read, never another exception or a crash. Seeded, so every run is the same.
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> byte(0, 255);
  int errors = 0;
  // Few files: creating one costs milliseconds on these machines.
  for (int i = 0; i < 40; ++i) {
    std::string s = "ply\n";
    const int n = 1 + i * 97 % 3000;
    for (int k = 0; k < n; ++k) s.push_back(char(byte(rng)));
    try {
      rc::io::readPly(writeBytes("g.ply", s));
    } catch (const CloudError&) {
      ++errors;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "random header " << i << ": " << e.what();
    }
  }
  EXPECT_EQ(errors, 40);  // random bytes never make a header with end_header and x y z

  Cloud c = randomCloud(50, 7, true);
  rc::io::writePly(path("v.ply"), c, true);
  const std::string good = readBytes(path("v.ply"));
  const size_t header = good.find("end_header");
  std::uniform_int_distribution<size_t> where(0, header + 10);
  for (int i = 0; i < 150; ++i) {
    std::string s = good;
    for (int k = 0; k < 1 + i % 4; ++k) s[where(rng)] = char(byte(rng));
    try {
      rc::io::readPly(writeBytes("c.ply", s));
    } catch (const CloudError&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << "corrupt header " << i << ": " << e.what();
    }
  }
}

// ---- writing and the Cloud type ----

TEST_F(Ply, WriteRejectsInconsistentClouds) {
  Cloud c = randomCloud(5, 8, true);
  Cloud a = c;
  a.y.pop_back();
  EXPECT_THROW(rc::io::writePly(path("w.ply"), a, true), CloudError);
  a = c;
  a.float_values[1].push_back(1.0f);
  EXPECT_THROW(rc::io::writePly(path("w.ply"), a, true), CloudError);
  a = c;
  a.blue.clear();
  EXPECT_THROW(rc::io::writePly(path("w.ply"), a, true), CloudError);
  EXPECT_FALSE(fs::exists(path("w.ply")));  // checked before anything is written
  EXPECT_THROW(rc::io::writePly(path("no-such-dir/w.ply"), c, true), CloudError);
}

TEST(Cloud, PropertyAddsOrFindsAColumn) {
  Cloud c;
  c.x = {1, 2, 3};
  c.y = {1, 2, 3};
  c.z = {1, 2, 3};
  EXPECT_EQ(c.find("t"), nullptr);
  auto& t = c.property("t");
  EXPECT_EQ(t, (std::vector<float>{0, 0, 0}));
  t[1] = 5;
  EXPECT_EQ(&c.property("t"), &c.float_values[0]);
  ASSERT_NE(c.find("t"), nullptr);
  EXPECT_EQ((*c.find("t"))[1], 5.0f);
  EXPECT_EQ(c.float_names.size(), 1u);
  EXPECT_NO_THROW(c.validate());
  c.z.push_back(4);
  EXPECT_THROW(c.validate(), CloudError);
}

}  // namespace

TEST(PlyComments, RoundTrip) {
  rc::io::Cloud c;
  c.x = {1}; c.y = {2}; c.z = {3};
  c.comment = "rc-fused-sweep 1\nsweep_id 7";
  const std::string path = ::testing::TempDir() + "/comments.ply";
  rc::io::writePly(path, c);
  EXPECT_EQ(rc::io::readPly(path).comment, c.comment);
}
