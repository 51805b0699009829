// Tests of library pictures: PNG and SVG files are written, bad requests are refused.
#include "clients/cli/render.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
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

// The colour of the PNG's pixel at board position (x, y) (metres), as 0..255 RGB.
std::array<int, 3> PixelAt(const std::string& png, const maze::Layout& layout, double x, double y) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(png.c_str());
  EXPECT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  const RenderOptions o;
  const int px = static_cast<int>(20 + x * o.pixels_per_metre);
  const int py = static_cast<int>(20 + (layout.height - y) * o.pixels_per_metre);
  cairo_surface_flush(s);
  const unsigned char* row =
      cairo_image_surface_get_data(s) + py * cairo_image_surface_get_stride(s);
  const uint32_t argb = reinterpret_cast<const uint32_t*>(row)[px];
  cairo_surface_destroy(s);
  return {static_cast<int>((argb >> 16) & 0xff), static_cast<int>((argb >> 8) & 0xff),
          static_cast<int>(argb & 0xff)};
}

TEST(RenderTest, TraceDrawsTheMarblesPathOverTheLibrary) {
  auto layout =
      maze::LoadLayout(trajlib::testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  ASSERT_TRUE(layout.ok());
  records::LibraryFile lib = MazeLibrary();
  lib.mutable_trajectories(0)->set_id(3);
  // The marble runs left along y = 0.215, 7 mm below the library's path, each period answered
  // by the library's step i.
  maze::TrialTrace trace;
  trace.maze = layout->name;
  trace.library = std::string("pic");
  trace.end = std::string("timeout");
  for (int i = 0; i < 20; ++i) {
    trace.steps.push_back(
        {{0.14 - 0.005 * i, 0.215, -0.1, 0.0}, {0.0, 0.0}, (3ull << 32) | i, 0.7});
  }
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/trace.png";
  ASSERT_TRUE(RenderMazeTrace(*layout, lib, trace, png).ok());
  // On the marble's path: the trace's blue. Beside it, on the wooden board: no blue.
  const auto on = PixelAt(png, *layout, 0.1025, 0.215);
  EXPECT_GT(on[2], 150);
  EXPECT_LT(on[0], 100);
  const auto wood = PixelAt(png, *layout, 0.1025, 0.205);
  EXPECT_GT(wood[0], 200);
  EXPECT_LT(wood[2], 200);

  trace.steps.clear();
  EXPECT_EQ(RenderMazeTrace(*layout, lib, trace, png).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace trajlib::cli
