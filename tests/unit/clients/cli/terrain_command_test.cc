// Tests of `trajlib terrain generate` (clients/cli/terrain_command.cc), run as the built
// program: no server is started, so a command that tried to connect would fail.
#include <gtest/gtest.h>

#include <string>

#include "drivers/dog/io/point_cloud_io.h"
#include "tests/support/server_process.h"

namespace trajlib::dog {
namespace {

using trajlib::testing::RunProgram;
using trajlib::testing::Slurp;
using trajlib::testing::TempDir;

TEST(TerrainCommandTest, GeneratesTheSameCourseForTheSameSeed) {
  TempDir dir;
  const std::string a = dir.path() + "/a.pcd", b = dir.path() + "/b.pcd";
  auto run = RunProgram(dir.path(), "trajlib",
                        "terrain generate --kind truncated-rocks --boards 2 --seed 5 -o " + a);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("seed 5 (given)\n"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("truncated-rocks: 2 boards, 1.200 x 0.600 m"), std::string::npos)
      << run.out;
  auto again = RunProgram(dir.path(), "trajlib",
                          "terrain generate --kind truncated-rocks --boards 2 --seed 5 -o " + b);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(Slurp(a), Slurp(b));
  auto imported = ImportPointCloud(a);
  ASSERT_TRUE(imported.ok()) << imported.status().ToString();
  EXPECT_EQ(imported->map.nx(), 241);
  EXPECT_EQ(imported->map.ny(), 121);
  EXPECT_GT(imported->map.MaxHeight(), 0.01);
}

TEST(TerrainCommandTest, PrintsADrawnSeedAndHonoursResolutionAndJson) {
  TempDir dir;
  const std::string f = dir.path() + "/s.pcd";
  auto run =
      RunProgram(dir.path(), "trajlib",
                 "terrain generate --kind slopes --boards 2 --resolution 0.01 -o " + f + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("\"seed\":"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("\"nodes\":[121,61]"), std::string::npos) << run.out;
  RasterOptions o;
  o.resolution = 0.01;
  auto imported = ImportPointCloud(f, o);
  ASSERT_TRUE(imported.ok()) << imported.status().ToString();
  EXPECT_EQ(imported->map.nx(), 121);
}

// A drawn seed is printed with the flag that repeats the course; one board is "1 board".
TEST(TerrainCommandTest, ADrawnSeedSaysHowToRepeatIt) {
  TempDir dir;
  const std::string f = dir.path() + "/d.pcd", g = dir.path() + "/g.pcd";
  auto run =
      RunProgram(dir.path(), "trajlib", "terrain generate --kind modular-rocks --boards 1 -o " + f);
  ASSERT_EQ(run.code, 0) << run.err;
  const size_t at = run.out.find("seed ");
  ASSERT_EQ(at, 0u) << run.out;
  const std::string seed = run.out.substr(5, run.out.find(' ', 5) - 5);
  EXPECT_NE(run.out.find("seed " + seed + " (drawn; --seed " + seed + " repeats it)\n"),
            std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("modular-rocks: 1 board, "), std::string::npos) << run.out;
  auto again =
      RunProgram(dir.path(), "trajlib",
                 "terrain generate --kind modular-rocks --boards 1 --seed " + seed + " -o " + g);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(Slurp(f), Slurp(g));
}

TEST(TerrainCommandTest, BadArgumentsFailWithOneLine) {
  TempDir dir;
  auto kind = RunProgram(dir.path(), "trajlib", "terrain generate --kind lava -o x.pcd");
  EXPECT_NE(kind.code, 0);
  auto ext =
      RunProgram(dir.path(), "trajlib", "terrain generate --kind flat -o " + dir.path() + "/x.txt");
  EXPECT_EQ(ext.code, 1);
  EXPECT_NE(ext.err.find("does not end in .pcd"), std::string::npos) << ext.err;
  auto boards = RunProgram(dir.path(), "trajlib",
                           "terrain generate --kind flat --boards 0 -o " + dir.path() + "/x.pcd");
  EXPECT_EQ(boards.code, 1);
  EXPECT_NE(boards.err.find("boards"), std::string::npos) << boards.err;
  auto dirout = RunProgram(dir.path(), "trajlib",
                           "terrain generate --kind flat -o " + dir.path() + "/no/such/x.pcd");
  EXPECT_EQ(dirout.code, 1);
  EXPECT_NE(dirout.err.find("IO"), std::string::npos) << dirout.err;
}

}  // namespace
}  // namespace trajlib::dog
