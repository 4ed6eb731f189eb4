#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include "rc/io/json.hpp"

using rc::io::Json;

TEST(Json, ScalarsAndRoundTrip) {
  EXPECT_EQ(Json().dump(), "null");
  EXPECT_EQ(Json(true).dump(), "true");
  EXPECT_EQ(Json(-42).dump(), "-42");
  EXPECT_EQ(Json(size_t(7)).dump(), "7");
  EXPECT_EQ(Json(0.5).dump(), "0.5");
  EXPECT_EQ(Json(0.1).dump(), "0.1");  // the shortest form, not 0.10000000000000001
  EXPECT_EQ(Json(std::numeric_limits<double>::quiet_NaN()).dump(), "null");
  EXPECT_EQ(Json(-std::numeric_limits<double>::infinity()).dump(), "null");
  // Every double reads back as itself.
  for (double x : {1.0 / 3.0, 2.0 / 3.0 * 1e-300, 123456789.123456789, -9.87654321e17, 0.992546}) {
    EXPECT_EQ(std::strtod(Json(x).dump().c_str(), nullptr), x) << Json(x).dump();
  }
  EXPECT_EQ(Json::fixed(0.08314, 3).dump(), "0.083");
  EXPECT_EQ(Json::fixed(-0.0001, 2).dump(), "0.00");  // no negative zero
  EXPECT_EQ(Json::fixed(-1.5, 1).dump(), "-1.5");
  EXPECT_EQ(Json::sig(14830000.0, 4).dump(), "1.483e+07");
}

TEST(Json, StringsAreEscaped) {
  EXPECT_EQ(Json("a\"b\\c\n\t\x01").dump(), "\"a\\\"b\\\\c\\n\\t\\u0001\"");
  EXPECT_EQ(Json(std::string("°C")).dump(), "\"°C\"");  // UTF-8 passes through
}

TEST(Json, ObjectsKeepOrderAndReplaceInPlace) {
  Json j = Json::object();
  j.set("b", 1).set("a", 2);
  j["c"]["inner"] = "x";
  j.set("b", 3);  // replaced where it was
  j["list"] = Json::array({1, 2.5, true, Json()});
  j["rows"].push(Json::object().set("k", 1)).push(Json::object());
  j["empty"] = Json::array();
  EXPECT_EQ(j.dump(),
            "{\n"
            "  \"b\": 3,\n"
            "  \"a\": 2,\n"
            "  \"c\": {\n"
            "    \"inner\": \"x\"\n"
            "  },\n"
            "  \"list\": [1, 2.5, true, null],\n"
            "  \"rows\": [\n"
            "    {\n"
            "      \"k\": 1\n"
            "    },\n"
            "    {}\n"
            "  ],\n"
            "  \"empty\": []\n"
            "}");
  EXPECT_EQ(j.dump(-1), "{\"b\": 3, \"a\": 2, \"c\": {\"inner\": \"x\"}, \"list\": [1, 2.5, true, null], "
                        "\"rows\": [{\"k\": 1}, {}], \"empty\": []}");
  EXPECT_TRUE(j.contains("a"));
  EXPECT_FALSE(j.contains("z"));
  EXPECT_EQ(j.size(), 6u);
  EXPECT_EQ(Json(std::vector<double>{1, 2}).dump(), "[1, 2]");
}

TEST(Json, KindMistakesThrow) {
  Json a = Json::array();
  EXPECT_THROW(a["k"], std::logic_error);
  Json o = Json::object();
  EXPECT_THROW(o.push(1), std::logic_error);
}

TEST(Json, WriteFileIsWholeOrNothing) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("rc_json_" + std::to_string(::getpid()));
  const std::string path = (dir / "sub" / "r.json").string();
  rc::io::writeJsonFile(path, Json::object().set("x", 1));
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_EQ(ss.str(), "{\n  \"x\": 1\n}\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_THROW(rc::io::writeJsonFile("/proc/no/such/dir/r.json", Json()), std::runtime_error);
  fs::remove_all(dir);
}
