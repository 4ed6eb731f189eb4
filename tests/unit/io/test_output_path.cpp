// safeOutputPath: a client-named file stays inside the output folder.
#include <gtest/gtest.h>
#include <rc/io/output_path.hpp>

using rc::io::OutputPathError;
using rc::io::safeOutputPath;

TEST(OutputPath, InsideTheFolderOnly) {
  EXPECT_EQ(safeOutputPath("/data/out", "sweep.ply"), "/data/out/sweep.ply");
  EXPECT_EQ(safeOutputPath("/data/out", "a/./b/map.PCD"), "/data/out/a/b/map.PCD");
  EXPECT_EQ(safeOutputPath("out", "x.pcd"), "out/x.pcd");
  for (const char* bad : {"", "../escape.ply", "a/../../x.ply", "/tmp/abs.ply", "\\abs.ply", "noext", "x.txt", ".ply"})
    EXPECT_THROW(safeOutputPath("/data/out", bad), OutputPathError) << bad;
  EXPECT_THROW(safeOutputPath("/data/out", std::string("a\0b.ply", 7)), OutputPathError);
  try {
    safeOutputPath("/data/out", "x.txt", {".ply", ".pcd", ".json"});
    FAIL();
  } catch (const OutputPathError& e) {
    EXPECT_STREQ(e.what(), "'x.txt' must end in .ply, .pcd or .json");
  }
}
