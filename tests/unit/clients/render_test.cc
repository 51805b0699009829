// Tests of library pictures: PNG and SVG files are written, bad requests are refused.
#include "clients/cli/render.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/support/server_process.h"

namespace trajlib::cli {
namespace {

records::LibraryFile MazeLibrary() {
  records::LibraryFile f;
  f.mutable_library()->set_name("pic");
  f.mutable_library()->set_robot(records::ROBOT_MAZE);
  records::Trajectory* t = f.add_trajectories();
  t->set_state_dim(4);
  t->set_action_dim(2);
  for (int i = 0; i < 20; ++i) {
    for (double v : {0.14 - 0.005 * i, 0.222, -0.1, 0.0}) t->add_states(v);
    for (double v : {-0.0035, 0.0}) t->add_actions(v);
  }
  return f;
}

TEST(RenderTest, WritesPngAndSvg) {
  auto layout =
      maze::LoadLayout(trajlib::testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  ASSERT_TRUE(layout.ok()) << layout.status().ToString();
  trajlib::testing::TempDir dir;
  ASSERT_TRUE(RenderMazeLibrary(*layout, MazeLibrary(), dir.path() + "/a.png").ok());
  std::ifstream png(dir.path() + "/a.png", std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  ASSERT_TRUE(RenderMazeLibrary(*layout, MazeLibrary(), dir.path() + "/a.svg").ok());
  std::ifstream svg(dir.path() + "/a.svg");
  const std::string text((std::istreambuf_iterator<char>(svg)), {});
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(dir.path() + "/a.png"), 1000u);
}

TEST(RenderTest, RefusesWhatItCannotDraw) {
  auto layout =
      maze::LoadLayout(trajlib::testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  ASSERT_TRUE(layout.ok());
  trajlib::testing::TempDir dir;
  EXPECT_EQ(RenderMazeLibrary(*layout, MazeLibrary(), dir.path() + "/a.jpg").code(),
            StatusCode::kInvalidArgument);
  records::LibraryFile dog = MazeLibrary();
  dog.mutable_library()->set_robot(records::ROBOT_DOG);
  EXPECT_EQ(RenderMazeLibrary(*layout, dog, dir.path() + "/a.png").code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(RenderMazeLibrary(*layout, MazeLibrary(), dir.path() + "/no/such/a.png").code(),
            StatusCode::kIo);
}

}  // namespace
}  // namespace trajlib::cli
