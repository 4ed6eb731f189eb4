#include <rc/io/pcd.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

using namespace rc::io;

namespace {

std::string tmpPath(const std::string& name) {
  return ::testing::TempDir() + "/rc_pcd_" + std::to_string(::getpid()) + "_" + name;
}

Cloud sample(size_t n) {
  Cloud c;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-5, 5);
  for (size_t i = 0; i < n; ++i) {
    c.x.push_back(u(rng));
    c.y.push_back(u(rng));
    c.z.push_back(float(i % 7) * 0.25f);  // repetitive: compresses
    c.red.push_back(uint8_t(i * 3));
    c.green.push_back(uint8_t(i * 5));
    c.blue.push_back(uint8_t(255 - i));
  }
  c.property("temperature");
  c.property("intensity");
  auto& t = c.float_values[0];
  auto& in = c.float_values[1];
  for (size_t i = 0; i < n; ++i) t[i] = i % 5 == 0 ? NAN : 20.0f + 0.01f * float(i), in[i] = float(i % 100);
  c.comment = "made by test_pcd";
  return c;
}

void expectSame(const Cloud& a, const Cloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]);
    ASSERT_EQ(a.y[i], b.y[i]);
    ASSERT_EQ(a.z[i], b.z[i]);
    ASSERT_EQ(a.red[i], b.red[i]);
    ASSERT_EQ(a.green[i], b.green[i]);
    ASSERT_EQ(a.blue[i], b.blue[i]);
  }
  ASSERT_EQ(a.float_names, b.float_names);
  for (size_t k = 0; k < a.float_values.size(); ++k)
    for (size_t i = 0; i < a.size(); ++i) {
      const float p = a.float_values[k][i], q = b.float_values[k][i];
      if (std::isnan(p)) ASSERT_TRUE(std::isnan(q)) << i;
      else ASSERT_EQ(p, q) << a.float_names[k] << " " << i;
    }
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream o(path, std::ios::binary);
  o << text;
}

}  // namespace

TEST(Pcd, LzfRoundTripAndCorruption) {
  std::mt19937 rng(3);
  std::vector<char> data(100000);
  for (size_t i = 0; i < data.size(); ++i) data[i] = char(i % 3000 < 1500 ? rng() % 256 : (i / 7) % 13);
  const auto z = lzfCompress(data.data(), data.size());
  EXPECT_LT(z.size(), data.size());
  EXPECT_EQ(lzfDecompress(z.data(), z.size(), data.size()), data);
  // A hand-made stream: literal "abc", then a back reference of length 6 at distance 3.
  const char s[] = {2, 'a', 'b', 'c', char((4 << 5) | 0), 2};
  const auto o = lzfDecompress(s, sizeof s, 9);
  EXPECT_EQ(std::string(o.begin(), o.end()), "abcabcabc");
  EXPECT_THROW(lzfDecompress(s, sizeof s, 8), CloudError);
  const char bad[] = {char((1 << 5) | 0), 9};  // reference before the start
  EXPECT_THROW(lzfDecompress(bad, sizeof bad, 3), CloudError);
}

TEST(Pcd, RoundTripsInAllThreeFormats) {
  const Cloud c = sample(5000);
  for (PcdFormat f : {PcdFormat::Ascii, PcdFormat::Binary, PcdFormat::BinaryCompressed}) {
    const std::string p = tmpPath("rt.pcd");
    writePcd(p, c, f);
    const Cloud r = readPcd(p);
    expectSame(c, r);
    EXPECT_EQ(r.comment, "made by test_pcd");
    std::remove(p.c_str());
  }
}

TEST(Pcd, ReadsPclStyleFiles) {
  // What PCL writes for PointXYZRGBNormal-like data: rgb as float bits, padding "_", COUNT > 1,
  // U8 and I16 fields, an organized cloud (WIDTH x HEIGHT).
  const std::string p = tmpPath("pcl.pcd");
  {
    std::ofstream o(p, std::ios::binary);
    o << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z _ rgb label h\n"
         "SIZE 4 4 8 4 4 1 2\nTYPE F F F U F U I\nCOUNT 1 1 1 1 1 1 2\nWIDTH 2\nHEIGHT 2\n"
         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary\n";
    for (int i = 0; i < 4; ++i) {
      const float x = float(i), y = -float(i);
      const double z = 0.5 * i;
      const uint32_t pad = 0, rgb = (uint32_t(10 * i) << 16) | (uint32_t(20 * i) << 8) | uint32_t(30 * i);
      const uint8_t label = uint8_t(7 + i);
      const int16_t h[2] = {int16_t(-i), int16_t(100 * i)};
      o.write(reinterpret_cast<const char*>(&x), 4);
      o.write(reinterpret_cast<const char*>(&y), 4);
      o.write(reinterpret_cast<const char*>(&z), 8);
      o.write(reinterpret_cast<const char*>(&pad), 4);
      o.write(reinterpret_cast<const char*>(&rgb), 4);
      o.write(reinterpret_cast<const char*>(&label), 1);
      o.write(reinterpret_cast<const char*>(h), 4);
    }
  }
  const Cloud c = readPcd(p);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c.z[3], 1.5f);
  EXPECT_EQ(c.red[2], 20);
  EXPECT_EQ(c.green[2], 40);
  EXPECT_EQ(c.blue[3], 90);
  ASSERT_NE(c.find("label"), nullptr);
  EXPECT_EQ((*c.find("label"))[1], 8);
  ASSERT_NE(c.find("h_1"), nullptr);
  EXPECT_EQ((*c.find("h_1"))[3], 300);
  EXPECT_EQ((*c.find("h_0"))[3], -3);
  EXPECT_EQ(c.find("_"), nullptr);
  // ASCII with rgb as a packed integer and nan.
  const std::string q = tmpPath("pcl_ascii.pcd");
  writeText(q, "VERSION .7\nFIELDS x y z rgb intensity\nSIZE 4 4 4 4 4\nTYPE F F F U F\nCOUNT 1 1 1 1 1\n"
               "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 16711680 0.5\nnan nan nan 255 7\n");
  const Cloud a = readPcd(q);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.red[0], 255);
  EXPECT_EQ(a.blue[1], 255);
  EXPECT_TRUE(std::isnan(a.x[1]));
  EXPECT_EQ((*a.find("intensity"))[1], 7.0f);
  std::remove(p.c_str());
  std::remove(q.c_str());
}

TEST(Pcd, BadFilesAreCloudErrors) {
  EXPECT_THROW(readPcd(tmpPath("missing.pcd")), CloudError);
  const std::string p = tmpPath("bad.pcd");
  writeText(p, "");
  EXPECT_THROW(readPcd(p), CloudError);
  writeText(p, "FIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_THROW(readPcd(p), CloudError);  // no x y z
  writeText(p, "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 3\nDATA ascii\n1 2 3\n");
  EXPECT_THROW(readPcd(p), CloudError);  // truncated ascii
  writeText(p, "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1000000000\nDATA binary\n123456789012");
  EXPECT_THROW(readPcd(p), CloudError);  // truncated binary, no huge allocation
  writeText(p, "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nCOUNT 1 1 1\nPOINTS 1\nDATA binary\n123456789012");
  EXPECT_THROW(readPcd(p), CloudError);  // bad type
  writeText(p, "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA lzma\n");
  EXPECT_THROW(readPcd(p), CloudError);
  // Corrupt compressed payload.
  const Cloud c = sample(100);
  writePcd(p, c, PcdFormat::BinaryCompressed);
  {
    std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-40, std::ios::end);
    const char junk[8] = {char(0xff), char(0xff), char(0xff), char(0xff), char(0xff), char(0xff), char(0xff), char(0xff)};
    f.write(junk, 8);
  }
  EXPECT_THROW(readPcd(p), CloudError);
  EXPECT_THROW(readCloud(tmpPath("x.xyz")), CloudError);
  std::remove(p.c_str());
}

TEST(Pcd, ReadCloudByExtension) {
  const Cloud c = sample(50);
  const std::string a = tmpPath("e.PCD"), b = tmpPath("e.ply");
  writeCloud(a, c);
  writeCloud(b, c);
  expectSame(readCloud(a), readCloud(b));
  std::remove(a.c_str());
  std::remove(b.c_str());
}
