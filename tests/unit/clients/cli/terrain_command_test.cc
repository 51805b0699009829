// Tests of `trajlib terrain generate` (clients/cli/terrain_command.cc), run as the built
// program: no server is started, so a command that tried to connect would fail.
#include <gtest/gtest.h>

#include <cmath>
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

// --replace-after X --replace-seed K: the course before X as generated, the part after it new
// rocks; the same options give the same file, and the flags go together.
TEST(TerrainCommandTest, ReplacesTheLastPartByNewRocks) {
  TempDir dir;
  const std::string base = dir.path() + "/base.pcd", mod = dir.path() + "/mod.pcd";
  const std::string course =
      "terrain generate --kind modular-rocks --boards 2 --seed 1 --runout 0.3";
  auto b = RunProgram(dir.path(), "trajlib", course + " -o " + base);
  ASSERT_EQ(b.code, 0) << b.err;
  auto m = RunProgram(dir.path(), "trajlib",
                      course + " --replace-after 0.6 --replace-seed 9 -o " + mod + " --json");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(m.out.find("\"replaced\":{\"after_m\":0.6,\"kind\":\"modular-rocks\",\"seam_m\":0.0,"
                       "\"seed\":\"9\"}"),
            std::string::npos)
      << m.out;
  auto a = ImportPointCloud(base), c = ImportPointCloud(mod);
  ASSERT_TRUE(a.ok() && c.ok());
  ASSERT_EQ(a->map.nx(), c->map.nx());
  int kept = 0, before = 0, changed = 0, after = 0;
  for (int iy = 0; iy < a->map.ny(); ++iy) {
    for (int ix = 0; ix < a->map.nx(); ++ix) {
      const bool same = std::abs(a->map.at(ix, iy) - c->map.at(ix, iy)) < 1e-4;
      if (a->map.NodePosition(ix, iy).x() < 0.6 - 1e-9) {
        ++before;
        kept += same;
      } else {
        ++after;
        changed += !same;
      }
    }
  }
  EXPECT_EQ(kept, before);
  EXPECT_GT(changed, after / 2);
  auto text = RunProgram(dir.path(), "trajlib",
                         course + " --replace-after 0.6 --replace-seed 9 -o " + base);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("replaced from x = 0.600 m by modular-rocks seed 9 (sharp seam)"),
            std::string::npos)
      << text.out;
  EXPECT_EQ(Slurp(base), Slurp(mod));
  auto alone = RunProgram(dir.path(), "trajlib", course + " --replace-after 0.6 -o " + base);
  EXPECT_EQ(alone.code, 1);
  EXPECT_NE(alone.err.find("replace-seed"), std::string::npos) << alone.err;
  auto outside =
      RunProgram(dir.path(), "trajlib", course + " --replace-after 2 --replace-seed 1 -o " + base);
  EXPECT_EQ(outside.code, 1);
  EXPECT_NE(outside.err.find("x_from"), std::string::npos) << outside.err;
}

}  // namespace
}  // namespace trajlib::dog
