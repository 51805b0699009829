// Tests of `trajlib render --terrain-file` (clients/cli/dog_render_command.cc), run as the built
// program: no server is started, so a command that tried to connect would fail.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "clients/cli/library_file.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/io/run_trace.h"
#include "tests/support/dog_behaviours.h"
#include "tests/support/dog_steps.h"
#include "tests/support/server_process.h"

namespace trajlib::cli {
namespace {

using trajlib::testing::RunProgram;
using trajlib::testing::TempDir;

bool IsPng(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[8] = {};
  f.read(magic, 8);
  return f && std::string(magic + 1, 3) == "PNG";
}

// `trajlib terrain generate` of one board of modular rocks into `dir`/rocks.pcd.
std::string GenerateRocks(const TempDir& dir) {
  const std::string pcd = dir.path() + "/rocks.pcd";
  auto gen = RunProgram(dir.path(), "trajlib",
                        "terrain generate --kind modular-rocks --boards 1 --seed 3 -o " + pcd);
  EXPECT_EQ(gen.code, 0) << gen.err;
  return pcd;
}

TEST(DogRenderCommandTest, DrawsAGeneratedTerrainWithoutAServer) {
  TempDir dir;
  const std::string pcd = GenerateRocks(dir);
  const std::string png = dir.path() + "/rocks.png";
  auto run = RunProgram(dir.path(), "trajlib", "render --terrain-file " + pcd + " -o " + png);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("drew " + pcd + " to " + png), std::string::npos) << run.out;
  EXPECT_TRUE(IsPng(png));
  EXPECT_GT(std::filesystem::file_size(png), 10000u);
}

TEST(DogRenderCommandTest, DrawsALibraryAndARunFromFiles) {
  TempDir dir;
  const std::string pcd = GenerateRocks(dir);
  auto terrain = dog::ImportPointCloud(pcd);
  ASSERT_TRUE(terrain.ok()) << terrain.status().ToString();
  const std::string lib = dir.path() + "/steps.pb", trace = dir.path() + "/run.json";
  ASSERT_TRUE(WriteLibraryFile(trajlib::testing::TwoPlanLibrary(terrain->map), lib).ok());
  ASSERT_TRUE(dog::WriteDogRunTrace(trajlib::testing::ShortRun(), trace).ok());
  const std::string png = dir.path() + "/all.png";
  auto run = RunProgram(dir.path(), "trajlib",
                        "render --terrain-file " + pcd + " --library-file " + lib + " --run " +
                            trace + " -o " + png + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("\"plans\":2"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("\"run_steps\":4"), std::string::npos) << run.out;
  EXPECT_TRUE(IsPng(png));
  // An explicit goal replaces the run's.
  auto goal = RunProgram(dir.path(), "trajlib",
                         "render --terrain-file " + pcd + " --run " + trace +
                             " --goal 0.4,0.1 --goal-radius 0.03 -o " + dir.path() + "/g.svg");
  ASSERT_EQ(goal.code, 0) << goal.err;
}

TEST(DogRenderCommandTest, DrawsABehaviourLibraryFromFiles) {
  TempDir dir;
  const std::string pcd = GenerateRocks(dir);
  // Two demonstrations (4 and 3 steps) and a plan of planner steps in one library.
  records::LibraryFile demos = trajlib::testing::EmptyBehaviourLibrary("demos", "rocks");
  ASSERT_EQ(trajlib::testing::AddDemonstration(
                &demos, trajlib::testing::CrawlRecording(0.0, 0.0, 0.001, 0, 4), "a.csv")
                .size(),
            4u);
  ASSERT_EQ(trajlib::testing::AddDemonstration(
                &demos, trajlib::testing::CrawlRecording(0.0, 0.1, 0.001, 0, 3), "b.csv")
                .size(),
            3u);
  const std::string lib = dir.path() + "/demos.pb", png = dir.path() + "/demos.png";
  ASSERT_TRUE(WriteLibraryFile(demos, lib).ok());
  auto run = RunProgram(dir.path(), "trajlib",
                        "render --terrain-file " + pcd + " --library-file " + lib + " -o " + png);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("with " + lib + " (2 demonstrations of 7 steps, 0 plans) to " + png),
            std::string::npos)
      << run.out;
  EXPECT_TRUE(IsPng(png));
  trajlib::testing::AddCrawlPlan(&demos, dog::Heightmap(-0.3, -0.3, 0.01, 61, 61), 0.1, -0.1, 4);
  ASSERT_TRUE(WriteLibraryFile(demos, lib).ok());
  run = RunProgram(
      dir.path(), "trajlib",
      "render --terrain-file " + pcd + " --library-file " + lib + " -o " + png + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("\"plans\":1"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("\"demonstrations\":2"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("\"demonstrated_steps\":7"), std::string::npos) << run.out;
}

TEST(DogRenderCommandTest, BadInputFailsWithOneClearLine) {
  TempDir dir;
  const std::string missing = dir.path() + "/no-such-terrain.pcd";
  auto pcd = RunProgram(dir.path(), "trajlib",
                        "render --terrain-file " + missing + " -o " + dir.path() + "/x.png");
  EXPECT_EQ(pcd.code, 1);
  EXPECT_NE(pcd.err.find("NOT_FOUND"), std::string::npos) << pcd.err;
  EXPECT_NE(pcd.err.find(missing), std::string::npos) << pcd.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/x.png"));

  const std::string rocks = GenerateRocks(dir);
  auto goal =
      RunProgram(dir.path(), "trajlib",
                 "render --terrain-file " + rocks + " --goal 0.4 -o " + dir.path() + "/x.png");
  EXPECT_EQ(goal.code, 1);
  EXPECT_NE(goal.err.find("--goal"), std::string::npos) << goal.err;
  auto ext = RunProgram(dir.path(), "trajlib",
                        "render --terrain-file " + rocks + " -o " + dir.path() + "/x.jpg");
  EXPECT_EQ(ext.code, 1);
  EXPECT_NE(ext.err.find("write .png or .svg"), std::string::npos) << ext.err;
  auto lib = RunProgram(dir.path(), "trajlib",
                        "render --terrain-file " + rocks + " --library-file " + dir.path() +
                            "/none.pb -o " + dir.path() + "/x.png");
  EXPECT_EQ(lib.code, 1);
  EXPECT_NE(lib.err.find("none.pb"), std::string::npos) << lib.err;
  // A maze library file is not a step library.
  const std::string csv = dir.path() + "/maze.csv";
  { std::ofstream(csv) << "trajectory,x,y,dx,dy,fx,fy\n0,0.1,0.1,0,0,0.001,0\n"; }
  auto maze = RunProgram(
      dir.path(), "trajlib",
      "render --terrain-file " + rocks + " --library-file " + csv + " -o " + dir.path() + "/x.png");
  EXPECT_EQ(maze.code, 1);
  EXPECT_NE(maze.err.find("not a dog step library"), std::string::npos) << maze.err;

  // Neither a maze library nor a terrain; dog options without a terrain; both.
  auto none = RunProgram(dir.path(), "trajlib", "render -o " + dir.path() + "/x.png");
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.err.find("--terrain-file"), std::string::npos) << none.err;
  auto alone = RunProgram(dir.path(), "trajlib",
                          "render --run " + dir.path() + "/r.json -o " + dir.path() + "/x.png");
  EXPECT_NE(alone.code, 0);
  auto both = RunProgram(dir.path(), "trajlib",
                         "render lib --terrain-file " + rocks + " -o " + dir.path() + "/x.png");
  EXPECT_NE(both.code, 0);
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/x.png"));
}

}  // namespace
}  // namespace trajlib::cli
