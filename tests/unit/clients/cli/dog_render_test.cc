// Tests of LittleDog pictures: a generated terrain with a step library and a run, drawn and
// read back; bad requests are refused.
#include "clients/cli/dog_render.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <vector>

#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/terrain_generators.h"
#include "tests/support/dog_behaviours.h"
#include "tests/support/dog_steps.h"
#include "tests/support/png_pixels.h"
#include "tests/support/server_process.h"

namespace trajlib::cli {
namespace {

using dog::Leg;
using trajlib::testing::ShortRun;
using trajlib::testing::TwoPlanLibrary;

dog::Heightmap Rocks() {
  dog::TerrainOptions o;
  o.boards = 1;
  auto map = dog::GenerateTerrain(dog::TerrainKind::kModularRocks, 11, o);
  EXPECT_TRUE(map.ok()) << map.status().ToString();
  return std::move(map).value();
}

using Picture = trajlib::testing::PngPixels;
using trajlib::testing::ReadPng;

TEST(DogRenderTest, DrawsLegColouredTargetsOverTheTerrain) {
  const dog::Heightmap map = Rocks();
  const records::LibraryFile lib = TwoPlanLibrary(map);
  const dog::DogRunTrace run = ShortRun();
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/dog.png";
  const Status st =
      RenderDogPicture(map, &lib, &run, run.goal, run.goal_radius, "modular-rocks 11", png);
  ASSERT_TRUE(st.ok()) << st.ToString();
  const Picture pic = ReadPng(png);
  ASSERT_FALSE(pic.argb.empty());
  // The whole 0.605 m terrain at 800 px/m (484 px) fits, with its colour bar and legend, and
  // not much more.
  const Eigen::Vector2d corner = DogPicturePixel(map, {map.x_max(), map.y0()});
  EXPECT_NEAR(DogPicturePixel(map, {map.x0(), map.y_max()}).x() + 480, corner.x(), 5);
  EXPECT_GT(pic.width, corner.x() + 60);
  EXPECT_LT(pic.width, corner.x() + 200);
  EXPECT_GT(pic.height, corner.y() + 40);
  EXPECT_LT(pic.height, corner.y() + 200);

  const auto fl = pic.At(DogPicturePixel(map, {0.32, 0.075}));  // plan 1's first FL target
  EXPECT_GT(fl[0], 170);
  EXPECT_LT(fl[1], 90);
  EXPECT_LT(fl[2], 90);
  const auto hr = pic.At(DogPicturePixel(map, {0.19, 0.125}));  // plan 2's first HR target
  EXPECT_GT(hr[2], 170);
  EXPECT_LT(hr[0], 90);
  const auto hl = pic.At(DogPicturePixel(map, {0.05, -0.125}));  // the run's HL step, yellow
  EXPECT_GT(hl[0], 200);
  EXPECT_GT(hl[1], 170);
  EXPECT_LT(hl[2], 90);
  // Between the plans, nothing is drawn on the terrain: its ramp colours are greys and browns,
  // never a saturated red or blue.
  const auto ground = pic.At(DogPicturePixel(map, {0.32, 0.035}));
  EXPECT_LT(std::abs(ground[0] - ground[2]), 120);
  EXPECT_FALSE(ground[0] > 170 && ground[1] < 90);

  // SVG too, and a bare terrain.
  const std::string svg = dir.path() + "/dog.svg";
  ASSERT_TRUE(RenderDogPicture(map, nullptr, nullptr, std::nullopt, 0, "rocks", svg).ok());
  std::ifstream in(svg);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("<svg"), std::string::npos);
}

TEST(DogRenderTest, AFailedRunIsCrossedWhereItEndedAndSaysWhy) {
  const dog::Heightmap map = Rocks();
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/fell.png";
  auto black = [](const std::array<int, 3>& c) { return c[0] < 60 && c[1] < 60 && c[2] < 60; };
  auto blacks_near = [&](const Picture& pic, const Eigen::Vector2d& c, int r) {
    int n = 0;
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) n += black(pic.At(c + Eigen::Vector2d(dx, dy))) ? 1 : 0;
    }
    return n;
  };
  // The run fell with its trunk at (0.40, -0.10), off its body path (y = -0.2).
  dog::DogRunTrace run = ShortRun();
  run.fell = true;
  run.end = std::string("fell");
  run.end_position = Eigen::Vector3d(0.40, -0.10, 0.08);
  const Eigen::Vector2d end = DogPicturePixel(map, {0.40, -0.10});
  ASSERT_TRUE(RenderDogPicture(map, nullptr, &run, run.goal, run.goal_radius, "t", png).ok());
  const Picture fell = ReadPng(png);
  // A black cross: its centre and its four arms, 6 px out along the diagonals.
  EXPECT_GT(blacks_near(fell, end, 1), 4);
  for (const Eigen::Vector2d& d : {Eigen::Vector2d(6, 6), Eigen::Vector2d(-6, 6),
                                   Eigen::Vector2d(6, -6), Eigen::Vector2d(-6, -6)}) {
    EXPECT_GT(blacks_near(fell, end + d, 1), 0) << d.transpose();
  }
  // The same run reaching its goal: no cross there, and one legend row less (the reason).
  run.fell = false;
  run.reached = true;
  run.end = std::string("goal");
  ASSERT_TRUE(RenderDogPicture(map, nullptr, &run, run.goal, run.goal_radius, "t", png).ok());
  const Picture reached = ReadPng(png);
  EXPECT_EQ(blacks_near(reached, end, 1), 0);
  EXPECT_GT(fell.height, reached.height);

  // No plan, with the planner's reason: a cross, and a second row for the reason.
  run.reached = false;
  run.end = std::string("no-plan: INFEASIBLE no safe, reachable first step from the start");
  ASSERT_TRUE(RenderDogPicture(map, nullptr, &run, run.goal, run.goal_radius, "t", png).ok());
  const Picture no_plan = ReadPng(png);
  EXPECT_GT(blacks_near(no_plan, end, 1), 4);
  EXPECT_GT(no_plan.height, fell.height);

  // An older trace without an end position: the cross at its last body sample.
  run.end_position.reset();
  run.end.clear();
  run.fell = true;
  ASSERT_TRUE(RenderDogPicture(map, nullptr, &run, run.goal, run.goal_radius, "t", png).ok());
  const Picture old = ReadPng(png);
  const Eigen::Vector3d last = run.body.back().position;
  const Eigen::Vector2d last_px = DogPicturePixel(map, {last.x(), last.y()});
  for (const Eigen::Vector2d& d : {Eigen::Vector2d(6, 6), Eigen::Vector2d(-6, -6)}) {
    EXPECT_GT(blacks_near(old, last_px + d, 1), 0) << d.transpose();
  }
  EXPECT_EQ(blacks_near(old, end, 1), 0);
}

// 0.6 m x 0.6 m of level ground around the synthetic crawls: one colour under the marks.
dog::Heightmap Level() { return dog::Heightmap(-0.15, -0.25, 0.005, 121, 121, 0.0); }

// A crawl of 4 demonstrated steps, the trunk from (0, 0) along (2, 1): 1 mm and 0.5 mm a row.
dog::Recording DiagonalCrawl() {
  return trajlib::testing::CrawlRecording(0.0, 0.0, 0.001, 0.0005, 4);
}

bool Cyan(const std::array<int, 3>& c) { return c[0] < 80 && c[1] > 150 && c[2] > 170; }
bool Red(const std::array<int, 3>& c) { return c[0] > 170 && c[1] < 90 && c[2] < 90; }

// Pixels within `r` px (a square) of `c` for which `pred` holds.
int CountNear(const Picture& pic, const Eigen::Vector2d& c, int r,
              bool (*pred)(const std::array<int, 3>&)) {
  int n = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) n += pred(pic.At(c + Eigen::Vector2d(dx, dy))) ? 1 : 0;
  }
  return n;
}

TEST(DogRenderTest, DrawsABehaviourLibrarysTrunkPathAndFootholds) {
  const dog::Heightmap map = Level();
  records::LibraryFile lib = trajlib::testing::EmptyBehaviourLibrary("demos", "level");
  const std::vector<dog::BehaviourStep> steps =
      trajlib::testing::AddDemonstration(&lib, DiagonalCrawl(), "crawl.csv");
  ASSERT_EQ(steps.size(), 4u);
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/demos.png";
  const Status st = RenderDogPicture(map, &lib, nullptr, std::nullopt, 0, "level", png);
  ASSERT_TRUE(st.ok()) << st.ToString();
  const Picture pic = ReadPng(png);
  ASSERT_FALSE(pic.argb.empty());
  auto px = [&](double x, double y) { return DogPicturePixel(map, {x, y}); };

  // The trunk path: cyan where the trunk was, in the steps' rows (mid-flight of steps 0 and 2,
  // and the last step's last row), and not 10 px across the path (its normal is (-1, 2)).
  EXPECT_EQ(steps[0].first_row, 0u);
  EXPECT_EQ(steps[3].end_row, 281u);
  const Eigen::Vector2d across = Eigen::Vector2d(-1, -2).normalized() * 10;  // y down in px
  for (int row : {50, 190, 280}) {
    const Eigen::Vector2d on = px(0.001 * row, 0.0005 * row);
    EXPECT_GT(CountNear(pic, on, 1, Cyan), 2) << "row " << row;
    EXPECT_EQ(CountNear(pic, on + across, 1, Cyan), 0) << "row " << row;
    EXPECT_EQ(CountNear(pic, on - across, 1, Cyan), 0) << "row " << row;
  }
  // Before the first row and in the tail after the last touchdown (not stored): no path.
  EXPECT_EQ(CountNear(pic, px(-0.020, -0.010), 1, Cyan), 0);
  EXPECT_EQ(CountNear(pic, px(0.300, 0.150), 1, Cyan), 0);

  // Start footholds are rings, end footholds dots, in the legs' colours: FL's at the first
  // step's start is a red ring with nothing at its centre, FL's at the last step's end a red
  // dot with nothing 3.5 px beside it (a planner step's "+" would reach there).
  const Eigen::Vector2d start =
      px(steps[0].start.foot(dog::kFL).x(), steps[0].start.foot(dog::kFL).y());
  EXPECT_GT(CountNear(pic, start, 4, Red), 6);
  EXPECT_FALSE(Red(pic.At(start)));
  const Eigen::Vector3d last = steps[3].end.foot(dog::kFL);
  const Eigen::Vector2d end = px(last.x(), last.y());
  EXPECT_TRUE(Red(pic.At(end)));
  EXPECT_FALSE(Red(pic.At(end + Eigen::Vector2d(3.5, 0))));
  // A foot that stayed put through a step (FL in step 0, HR moving) shows its dot in its ring.
  const Eigen::Vector3d kept = steps[1].start.foot(dog::kFL);
  EXPECT_TRUE(Red(pic.At(px(kept.x(), kept.y()))));

  // With planner steps in the same library: those drawn as in a step library ("+" crosses),
  // the demonstration as before.
  trajlib::testing::AddCrawlPlan(&lib, map, 0.15, -0.15, 4);  // its FL target: (0.32, -0.075)
  const std::string mixed_png = dir.path() + "/mixed.png";
  ASSERT_TRUE(RenderDogPicture(map, &lib, nullptr, std::nullopt, 0, "level", mixed_png).ok());
  const Picture mixed = ReadPng(mixed_png);
  const Eigen::Vector2d target = px(0.32, -0.075);
  EXPECT_TRUE(Red(mixed.At(target)));
  EXPECT_TRUE(Red(mixed.At(target + Eigen::Vector2d(3.5, 0))));
  EXPECT_FALSE(Red(pic.At(target)));
  EXPECT_GT(CountNear(mixed, px(0.190, 0.095), 1, Cyan), 2);
  EXPECT_TRUE(Red(mixed.At(end)));
  EXPECT_FALSE(Red(mixed.At(end + Eigen::Vector2d(3.5, 0))));
}

bool SourceBlue(const std::array<int, 3>& c) {
  return c[0] < 80 && c[1] > 90 && c[1] < 160 && c[2] > 150;
}
bool SourceOrange(const std::array<int, 3>& c) {
  return c[0] > 210 && c[1] > 90 && c[1] < 170 && c[2] < 70;
}
bool FillerMagenta(const std::array<int, 3>& c) { return c[0] > 170 && c[1] < 60 && c[2] > 170; }

// Figs 4.9-4.12: a transferred library's steps in their source library's colour (crosses on the
// start footholds, moving-foot paths), a search's filler steps (no transfer) in magenta.
TEST(DogRenderTest, ColoursATransferredLibraryBySourceAndFillersApart) {
  const dog::Heightmap map = Level();
  records::LibraryFile lib = trajlib::testing::EmptyBehaviourLibrary("moved", "level");
  const std::vector<dog::BehaviourStep> a =
      trajlib::testing::AddDemonstration(&lib, DiagonalCrawl(), "a.csv");
  const std::vector<dog::BehaviourStep> b = trajlib::testing::AddDemonstration(
      &lib, trajlib::testing::CrawlRecording(0.0, -0.15, 0.001, 0.0, 4), "b.csv");
  ASSERT_EQ(lib.trajectories_size(), 2);
  trajlib::testing::TempDir dir;
  auto px = [&](double x, double y) { return DogPicturePixel(map, {x, y}); };
  const Eigen::Vector3d a0 = a[0].start.foot(dog::kFL), b0 = b[0].start.foot(dog::kHR);

  // Without transfers: the demonstrations' footholds in the legs' colours, as before.
  const std::string plain_png = dir.path() + "/plain.png";
  ASSERT_TRUE(RenderDogPicture(map, &lib, nullptr, std::nullopt, 0, "level", plain_png).ok());
  const Picture plain = ReadPng(plain_png);
  EXPECT_EQ(CountNear(plain, px(a0.x(), a0.y()), 3, SourceBlue), 0);

  lib.mutable_trajectories(0)->add_transfers()->set_library("source-a");
  lib.mutable_trajectories(1)->add_transfers()->set_library("source-b");
  trajlib::testing::AddCrawlPlan(&lib, map, 0.15, 0.15, 4);  // no transfer: a filler
  const std::string png = dir.path() + "/transferred.png";
  const Status st = RenderDogPicture(map, &lib, nullptr, std::nullopt, 0, "level", png);
  ASSERT_TRUE(st.ok()) << st.ToString();
  const Picture pic = ReadPng(png);
  // A "+" on each start foothold in the source's colour: on it and 4 px along its arms.
  for (const Eigen::Vector2d& d :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0), Eigen::Vector2d(0, 4)}) {
    EXPECT_TRUE(SourceBlue(pic.At(px(a0.x(), a0.y()) + d))) << d.transpose();
    EXPECT_TRUE(SourceOrange(pic.At(px(b0.x(), b0.y()) + d))) << d.transpose();
  }
  EXPECT_FALSE(Red(pic.At(px(a0.x(), a0.y()))));
  // The moving foot's path through the rows, mid-flight, in the source's colour.
  const dog::BehaviourStep& s = a[1];
  int moving = -1;
  for (dog::Leg leg : dog::kAllLegs) {
    if (s.moving[leg]) moving = leg;
  }
  ASSERT_GE(moving, 0);
  const dog::Vector12d mid = dog::FootCentres(s.rows[s.rows.size() / 2]);
  EXPECT_GT(CountNear(pic, px(mid(3 * moving), mid(3 * moving + 1)), 1, SourceBlue), 1);
  // The filler's targets: magenta "×" (its FL target at (0.32, 0.225)), centre and a diagonal.
  EXPECT_TRUE(FillerMagenta(pic.At(px(0.32, 0.225))));
  EXPECT_TRUE(FillerMagenta(pic.At(px(0.32, 0.225) + Eigen::Vector2d(3, 3))));
  EXPECT_FALSE(FillerMagenta(pic.At(px(0.32, 0.225) + Eigen::Vector2d(4.5, 0))));
  // The legend names both sources: its swatches make it at least as tall as the plain one.
  EXPECT_GE(pic.height, plain.height);
}

TEST(DogRenderTest, RefusesWhatItCannotDraw) {
  const dog::Heightmap map = Rocks();
  const records::LibraryFile good = TwoPlanLibrary(map);
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/dog.png";
  auto code = [&](const dog::Heightmap& m, const records::LibraryFile* lib,
                  const dog::DogRunTrace* run, const std::string& path, double radius = 0.05) {
    return RenderDogPicture(m, lib, run, Eigen::Vector2d(0.5, 0), radius, "t", path).code();
  };
  EXPECT_EQ(code(dog::Heightmap(), nullptr, nullptr, png), StatusCode::kInvalidArgument);
  EXPECT_EQ(code(map, &good, nullptr, dir.path() + "/dog.jpg"), StatusCode::kInvalidArgument);
  EXPECT_EQ(code(map, &good, nullptr, dir.path() + "/no/such/dog.png"), StatusCode::kIo);
  EXPECT_EQ(code(map, nullptr, nullptr, png, -1), StatusCode::kInvalidArgument);

  records::LibraryFile lib = good;
  lib.mutable_library()->set_robot(records::ROBOT_MAZE);
  EXPECT_EQ(code(map, &lib, nullptr, png), StatusCode::kInvalidArgument);
  lib = good;
  lib.mutable_library()->set_action_dim(2);
  EXPECT_EQ(code(map, &lib, nullptr, png), StatusCode::kInvalidArgument);
  lib = good;
  lib.mutable_library()->set_state_dim(4);
  EXPECT_EQ(code(map, &lib, nullptr, png), StatusCode::kInvalidArgument);
  lib = good;
  lib.mutable_trajectories(1)->add_states(0.1);  // no longer 12 numbers per step
  EXPECT_EQ(code(map, &lib, nullptr, png), StatusCode::kInvalidArgument);
  for (double leg : {4.0, -1.0, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    lib = good;
    lib.mutable_trajectories(1)->set_actions(8, leg);  // step 2's leg
    const Status st = RenderDogPicture(map, &lib, nullptr, std::nullopt, 0, "t", png);
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument) << leg;
    EXPECT_NE(st.message().find("leg"), std::string::npos) << st.message();
  }

  // A demonstrated step whose state is not its start feet.
  records::LibraryFile demos = trajlib::testing::EmptyBehaviourLibrary("demos", "rocks");
  ASSERT_EQ(trajlib::testing::AddDemonstration(&demos, DiagonalCrawl(), "crawl.csv").size(), 4u);
  EXPECT_TRUE(RenderDogPicture(map, &demos, nullptr, std::nullopt, 0, "t", png).ok());
  demos.mutable_trajectories(0)->set_states(12 * 2 + 1, 0.5);
  const Status bad = RenderDogPicture(map, &demos, nullptr, std::nullopt, 0, "t", png);
  EXPECT_EQ(bad.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.message().find("trajectory 0"), std::string::npos) << bad.message();
  EXPECT_NE(bad.message().find("segment 2"), std::string::npos) << bad.message();
  std::filesystem::remove(png);

  dog::DogRunTrace run = ShortRun();
  run.steps[2].leg = static_cast<Leg>(7);
  EXPECT_EQ(code(map, nullptr, &run, png), StatusCode::kInvalidArgument);
  run = ShortRun();
  run.body[3].position.x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(code(map, nullptr, &run, png), StatusCode::kInvalidArgument);

  DogPictureOptions o;
  o.pixels_per_metre = 0;
  EXPECT_EQ(RenderDogPicture(map, nullptr, nullptr, std::nullopt, 0, "t", png, o).code(),
            StatusCode::kInvalidArgument);
  o.pixels_per_metre = 1e6;  // 605 km of pixels
  EXPECT_EQ(RenderDogPicture(map, nullptr, nullptr, std::nullopt, 0, "t", png, o).code(),
            StatusCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(png));  // nothing was written for a refused request
}

}  // namespace
}  // namespace trajlib::cli
