// Tests of maze pictures: PNG and SVG files are written, bad requests are refused, and the
// pixels read back show what the picture promises (the legend in the margin, arrows on the
// board, a trial's start and end marked, thinned arrows).
#include "clients/cli/render.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/support/png_pixels.h"
#include "tests/support/server_process.h"

namespace trajlib::cli {
namespace {

using trajlib::testing::Inked;
using trajlib::testing::PngPixels;
using trajlib::testing::ReadPng;
using Rgb = PngPixels::Rgb;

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

maze::Layout Board() {
  auto layout =
      maze::LoadLayout(trajlib::testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  EXPECT_TRUE(layout.ok()) << layout.status().ToString();
  return std::move(layout).value();
}

maze::TrialTrace Trace(const std::string& end) {
  maze::TrialTrace trace;
  trace.maze = std::string("brio-8-holes");
  trace.library = std::string("pic");
  trace.end = end;
  trace.period_s = 1.0 / 30;
  return trace;
}

void AddStep(maze::TrialTrace* trace, double x, double y, double fx, double fy) {
  trace->steps.push_back({{x, y, 0.0, 0.0}, {fx, fy}, 0, 0.5});
}

bool Red(const Rgb& c) { return c[0] > 150 && c[1] < 90 && c[2] < 90; }
bool Magenta(const Rgb& c) { return c[0] > 150 && c[1] < 90 && c[2] > 140; }
bool DarkGreen(const Rgb& c) { return c[1] > 80 && c[0] < 60 && c[2] < 90; }

// The board's rectangle in the picture, pixels: left, top, right, bottom.
std::array<double, 4> BoardRect(const maze::Layout& layout) {
  const Eigen::Vector2d tl = MazePicturePixel(layout, {0, layout.height});
  const Eigen::Vector2d br = MazePicturePixel(layout, {layout.width, 0});
  return {tl.x(), tl.y(), br.x(), br.y()};
}

// Pixels matching `pred` within `r` px of picture point `c`.
int Near(const PngPixels& pic, const Eigen::Vector2d& c, int r,
         const std::function<bool(const Rgb&)>& pred) {
  const int x = static_cast<int>(c.x()), y = static_cast<int>(c.y());
  return pic.Count(x - r, y - r, x + r + 1, y + r + 1, pred);
}

TEST(RenderTest, WritesPngAndSvg) {
  const maze::Layout layout = Board();
  trajlib::testing::TempDir dir;
  ASSERT_TRUE(RenderMazeLibrary(layout, MazeLibrary(), dir.path() + "/a.png").ok());
  std::ifstream png(dir.path() + "/a.png", std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  ASSERT_TRUE(RenderMazeLibrary(layout, MazeLibrary(), dir.path() + "/a.svg").ok());
  std::ifstream svg(dir.path() + "/a.svg");
  const std::string text((std::istreambuf_iterator<char>(svg)), {});
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(dir.path() + "/a.png"), 1000u);
}

TEST(RenderTest, RefusesWhatItCannotDraw) {
  const maze::Layout layout = Board();
  trajlib::testing::TempDir dir;
  EXPECT_EQ(RenderMazeLibrary(layout, MazeLibrary(), dir.path() + "/a.jpg").code(),
            StatusCode::kInvalidArgument);
  records::LibraryFile dog = MazeLibrary();
  dog.mutable_library()->set_robot(records::ROBOT_DOG);
  EXPECT_EQ(RenderMazeLibrary(layout, dog, dir.path() + "/a.png").code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(RenderMazeLibrary(layout, MazeLibrary(), dir.path() + "/no/such/a.png").code(),
            StatusCode::kIo);
  RenderOptions bad;
  bad.longest_arrow_m = 0;
  EXPECT_EQ(RenderMazeLibrary(layout, MazeLibrary(), dir.path() + "/a.png", bad).code(),
            StatusCode::kInvalidArgument);
  bad = RenderOptions();
  bad.arrow_spacing_m = -1;
  maze::TrialTrace trace = Trace("goal");
  AddStep(&trace, 0.1, 0.1, 0, 0);
  EXPECT_EQ(RenderMazeTrace(layout, MazeLibrary(), trace, dir.path() + "/a.png", bad).code(),
            StatusCode::kInvalidArgument);
}

TEST(RenderTest, TraceDrawsTheMarblesPathOverTheLibrary) {
  const maze::Layout layout = Board();
  records::LibraryFile lib = MazeLibrary();
  lib.mutable_trajectories(0)->set_id(3);
  // The marble runs left along y = 0.215, 7 mm below the library's path, each period answered
  // by the library's step i.
  maze::TrialTrace trace = Trace("timeout");
  for (int i = 0; i < 20; ++i) {
    trace.steps.push_back(
        {{0.14 - 0.005 * i, 0.215, -0.1, 0.0}, {0.0, 0.0}, (3ull << 32) | i, 0.7});
  }
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/trace.png";
  ASSERT_TRUE(RenderMazeTrace(layout, lib, trace, png).ok());
  const PngPixels pic = ReadPng(png);
  // On the marble's path: the trace's blue. Beside it, on the wooden board: no blue.
  const Rgb on = pic.At(MazePicturePixel(layout, {0.1025, 0.215}));
  EXPECT_GT(on[2], 150);
  EXPECT_LT(on[0], 100);
  const Rgb wood = pic.At(MazePicturePixel(layout, {0.1025, 0.205}));
  EXPECT_GT(wood[0], 200);
  EXPECT_LT(wood[2], 200);
  // The library under the trial is pale: its path's pixels stay close to the wood.
  const Rgb faint = pic.At(MazePicturePixel(layout, {0.1025, 0.222}));
  EXPECT_GT(faint[0], 170) << faint[0] << "," << faint[1] << "," << faint[2];

  trace.steps.clear();
  EXPECT_EQ(RenderMazeTrace(layout, lib, trace, png).code(), StatusCode::kInvalidArgument);
}

TEST(RenderTest, LegendIsDrawnInTheMarginBelowTheBoard) {
  const maze::Layout layout = Board();
  const auto board = BoardRect(layout);
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/lib.png";
  ASSERT_TRUE(RenderMazeLibrary(layout, MazeLibrary(), png).ok());
  const PngPixels pic = ReadPng(png);
  const int below = static_cast<int>(board[3]) + 4;
  ASSERT_GT(pic.height, below + 40) << "no room for a legend below the board";
  const int ink = pic.Count(0, below, pic.width, pic.height, Inked);
  EXPECT_GT(ink, 500);  // symbols and their names
  // The action arrow's symbol in the first trajectory's red.
  EXPECT_GT(pic.Count(0, below, pic.width, pic.height, Red), 0);

  // A trial's legend holds its end mark: a hole ringed in magenta.
  maze::TrialTrace trace = Trace("hole");
  const Eigen::Vector2d hole = layout.holes[1].center;
  AddStep(&trace, hole.x() + 0.02, hole.y(), -0.005, 0);
  AddStep(&trace, hole.x() + 0.005, hole.y(), -0.005, 0);
  trace.hole = 1;
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), trace, png).ok());
  const PngPixels trial = ReadPng(png);
  EXPECT_GT(trial.Count(0, below, trial.width, trial.height, Inked), 500);
  EXPECT_GT(trial.Count(0, below, trial.width, trial.height, Magenta), 10);
}

TEST(RenderTest, HugeActionsStayOnTheBoard) {
  const maze::Layout layout = Board();
  const auto board = BoardRect(layout);
  // 100 N at states 8 mm from each edge (a marble touching the wall), pointing off the board,
  // and a small one in the middle.
  maze::TrialTrace trace = Trace("timeout");
  AddStep(&trace, 0.008, 0.10, -100, 0);
  AddStep(&trace, layout.width - 0.008, 0.10, 100, 30);
  AddStep(&trace, 0.10, 0.008, 0, -100);
  AddStep(&trace, 0.20, layout.height - 0.008, 20, 100);
  AddStep(&trace, 0.14, 0.11, 0.007, 0);
  records::LibraryFile lib = MazeLibrary();
  for (int i = 0; i < lib.trajectories(0).actions_size(); ++i) {
    lib.mutable_trajectories(0)->set_actions(i, i % 2 == 0 ? -500.0 : 200.0);
  }
  trajlib::testing::TempDir dir;
  const std::string trial_png = dir.path() + "/trial.png", lib_png = dir.path() + "/lib.png";
  ASSERT_TRUE(RenderMazeTrace(layout, lib, trace, trial_png).ok());
  ASSERT_TRUE(RenderMazeLibrary(layout, lib, lib_png).ok());
  for (const std::string& png : {trial_png, lib_png}) {
    const PngPixels pic = ReadPng(png);
    // Around the board, above the legend: no arrow pixel.
    const int l = static_cast<int>(board[0]), t = static_cast<int>(board[1]);
    const int r = static_cast<int>(std::ceil(board[2])), b = static_cast<int>(std::ceil(board[3]));
    const int legend = b + 10;
    EXPECT_EQ(pic.Count(0, t - 10, l, legend, Red), 0) << png << ": left of the board";
    EXPECT_EQ(pic.Count(r, t - 10, pic.width, legend, Red), 0) << png << ": right of it";
    EXPECT_EQ(pic.Count(0, t - 10, pic.width, t, Red), 0) << png << ": above it";
    EXPECT_EQ(pic.Count(0, b, pic.width, legend, Red), 0) << png << ": below it";
    // The arrows are there, on the board.
    EXPECT_GT(pic.Count(l, t, r, b, Red), 20) << png;
  }
}

TEST(RenderTest, ArrowsAreScaledByTheLargestInView) {
  const maze::Layout layout = Board();
  // One arrow of 0.007 N to the right from the middle of an open stretch of the board.
  maze::TrialTrace trace = Trace("timeout");
  const Eigen::Vector2d p(0.205, 0.075);
  AddStep(&trace, p.x(), p.y(), 0.007, 0);
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/trial.png";
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), trace, png).ok());
  const PngPixels pic = ReadPng(png);
  const RenderOptions o;
  auto red_at = [&](double dx) {
    return Near(pic, MazePicturePixel(layout, p + Eigen::Vector2d(dx, 0)), 1, Red);
  };
  EXPECT_GT(red_at(0.5 * o.longest_arrow_m), 0);
  EXPECT_GT(red_at(0.9 * o.longest_arrow_m), 0);
  EXPECT_EQ(red_at(1.4 * o.longest_arrow_m), 0);
}

TEST(RenderTest, TrialEndsAreMarkedWhereTheyHappened) {
  const maze::Layout layout = Board();
  const RenderOptions o;
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/end.png";
  // The ring's four compass points around centre `c` of radius `r` (m) drawn 10 px out.
  auto ring_points = [&](const Eigen::Vector2d& c, double r) {
    const double d = r + 10 / o.pixels_per_metre;
    return std::vector<Eigen::Vector2d>{MazePicturePixel(layout, c + Eigen::Vector2d(d, 0)),
                                        MazePicturePixel(layout, c + Eigen::Vector2d(-d, 0)),
                                        MazePicturePixel(layout, c + Eigen::Vector2d(0, d)),
                                        MazePicturePixel(layout, c + Eigen::Vector2d(0, -d))};
  };

  // Fell in hole 4: that hole ringed in magenta, hole 5 not.
  const maze::Hole& h4 = layout.holes[4];
  const maze::Hole& h5 = layout.holes[5];
  maze::TrialTrace fell = Trace("hole");
  AddStep(&fell, layout.start.x(), layout.start.y(), 0.005, 0);
  AddStep(&fell, h4.center.x() - 0.004, h4.center.y() + 0.002, 0.005, 0);
  fell.hole = 4;
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), fell, png).ok());
  PngPixels pic = ReadPng(png);
  for (const Eigen::Vector2d& q : ring_points(h4.center, h4.radius)) {
    EXPECT_GT(Near(pic, q, 1, Magenta), 0) << "around hole 4 at " << q.transpose();
  }
  for (const Eigen::Vector2d& q : ring_points(h5.center, h5.radius)) {
    EXPECT_EQ(Near(pic, q, 1, Magenta), 0) << "around hole 5 at " << q.transpose();
  }
  // The start: a pale disc, lighter than the wood, a little off its centre.
  const Rgb start = pic.At(MazePicturePixel(layout, layout.start + Eigen::Vector2d(0, 0.004)));
  EXPECT_GT(start[2], 205) << start[0] << "," << start[1] << "," << start[2];

  // An older trace without the hole's index: the hole nearest its last state.
  fell.hole = -1;
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), fell, png).ok());
  pic = ReadPng(png);
  for (const Eigen::Vector2d& q : ring_points(h4.center, h4.radius)) {
    EXPECT_GT(Near(pic, q, 1, Magenta), 0) << "around hole 4 at " << q.transpose();
  }

  // Reached the goal: the goal zone ringed in green (above and to both sides; the board's
  // edge cuts the ring below it).
  maze::TrialTrace goal = Trace("goal");
  AddStep(&goal, layout.goal_center.x() + 0.03, layout.goal_center.y() + 0.01, -0.005, 0);
  AddStep(&goal, layout.goal_center.x() + 0.005, layout.goal_center.y(), -0.005, 0);
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), goal, png).ok());
  pic = ReadPng(png);
  const auto around_goal = ring_points(layout.goal_center, layout.goal_radius);
  for (size_t i : {0, 1, 2}) {
    EXPECT_GT(Near(pic, around_goal[i], 1, DarkGreen), 0) << around_goal[i].transpose();
  }
  for (const Eigen::Vector2d& q : ring_points(h4.center, h4.radius)) {
    EXPECT_EQ(Near(pic, q, 1, Magenta), 0);
  }

  // A time-out: a magenta cross where the marble was at the end.
  maze::TrialTrace timeout = Trace("timeout");
  const Eigen::Vector2d last(0.205, 0.075);
  AddStep(&timeout, last.x() - 0.01, last.y(), 0.001, 0);
  AddStep(&timeout, last.x(), last.y(), 0.001, 0);
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), timeout, png).ok());
  pic = ReadPng(png);
  EXPECT_GT(Near(pic, MazePicturePixel(layout, last), 1, Magenta), 0);
  EXPECT_GT(Near(pic, MazePicturePixel(layout, last + Eigen::Vector2d(0.002, 0.002)), 1, Magenta),
            0);
}

TEST(RenderTest, ALongTrialIsThinnedToOneArrowPerSpacing) {
  const maze::Layout layout = Board();
  // The marble lingers at one place for 200 periods: first pushed right, then up.
  maze::TrialTrace trace = Trace("timeout");
  const Eigen::Vector2d p(0.205, 0.075);
  AddStep(&trace, p.x(), p.y(), 0.007, 0);
  for (int i = 0; i < 199; ++i) AddStep(&trace, p.x(), p.y() + 1e-5 * (i % 3), 0, 0.007);
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/long.png";
  const Eigen::Vector2d right = MazePicturePixel(layout, p + Eigen::Vector2d(0.008, 0));
  const Eigen::Vector2d up = MazePicturePixel(layout, p + Eigen::Vector2d(0, 0.008));
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), trace, png).ok());
  PngPixels pic = ReadPng(png);
  EXPECT_GT(Near(pic, right, 1, Red), 0);
  EXPECT_EQ(Near(pic, up, 1, Red), 0) << "the later arrows at the same place are left out";
  // Without thinning every period's arrow is drawn.
  RenderOptions every;
  every.arrow_spacing_m = 0;
  ASSERT_TRUE(RenderMazeTrace(layout, MazeLibrary(), trace, png, every).ok());
  pic = ReadPng(png);
  EXPECT_GT(Near(pic, right, 1, Red), 0);
  EXPECT_GT(Near(pic, up, 1, Red), 0);
}

TEST(RenderTest, LearningCurvesHaveALegendBelowThePlot) {
  trajlib::testing::TempDir dir;
  const std::string png = dir.path() + "/curves.png";
  std::vector<std::vector<bool>> sequences(2, std::vector<bool>(30, true));
  sequences[1][12] = false;
  ASSERT_TRUE(RenderLearningCurves(sequences, "maze A", png).ok());
  const PngPixels pic = ReadPng(png);
  // Below the axis label (the plot ends at 342 px, its label at 380): the two sequences'
  // colour swatches, red and blue.
  ASSERT_GT(pic.height, 392);
  EXPECT_GT(pic.Count(0, 388, pic.width, pic.height, Red), 0);
  EXPECT_GT(pic.Count(0, 388, pic.width, pic.height,
                      [](const Rgb& c) { return c[2] > 150 && c[0] < 80; }),
            0);
  EXPECT_EQ(RenderLearningCurves({}, "t", png).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace trajlib::cli
