// Tests of the random maze generator: determinism, validity over many seeds, option checks.
#include "drivers/maze/maze_generator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "drivers/maze/cspace_grid.h"

namespace trajlib::maze {
namespace {

bool StartsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// The option must be rejected as an invalid argument whose message starts with its name.
void ExpectBadOption(const GeneratorOptions& o, const std::string& name) {
  const StatusOr<Layout> l = GenerateMaze(1, o);
  ASSERT_FALSE(l.ok()) << name;
  EXPECT_EQ(l.status().code(), StatusCode::kInvalidArgument) << l.status().ToString();
  EXPECT_TRUE(StartsWith(l.status().message(), name + " ")) << l.status().message();
}

TEST(MazeGeneratorTest, SameSeedSameMaze) {
  const StatusOr<Layout> a = GenerateMaze(42);
  const StatusOr<Layout> b = GenerateMaze(42);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(LayoutToJson(*a), LayoutToJson(*b));
  EXPECT_EQ(a->name, "random-42");
}

TEST(MazeGeneratorTest, DifferentSeedsDiffer) {
  const StatusOr<Layout> a = GenerateMaze(1);
  const StatusOr<Layout> b = GenerateMaze(2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NE(a->walls[0].a, b->walls[0].a);
  EXPECT_NE(a->start, b->start);
  EXPECT_NE(a->holes[0].center, b->holes[0].center);
}

TEST(MazeGeneratorTest, ManySeedsGiveValidSolvableMazes) {
  const GeneratorOptions o;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    SCOPED_TRACE(seed);
    const StatusOr<Layout> l = GenerateMaze(seed, o);
    ASSERT_TRUE(l.ok()) << l.status().ToString();
    EXPECT_EQ(l->name, "random-" + std::to_string(seed));
    EXPECT_EQ(l->width, o.width);
    EXPECT_EQ(l->height, o.height);
    EXPECT_EQ(l->ball_radius, o.ball_radius);
    EXPECT_EQ(l->wall_radius, o.wall_radius);
    ASSERT_EQ(l->walls.size(), static_cast<size_t>(o.walls));
    ASSERT_EQ(l->holes.size(), static_cast<size_t>(o.holes));
    for (const Wall& w : l->walls) {
      EXPECT_TRUE(w.a.x() == w.b.x() || w.a.y() == w.b.y()) << "not axis-aligned";
      const double len = (w.b - w.a).norm();
      EXPECT_GE(len, o.min_wall_length - 1e-12);
      EXPECT_LE(len, o.max_wall_length + 1e-12);
    }
    for (const Hole& h : l->holes) EXPECT_EQ(h.radius, o.hole_radius);
    // Start and goal near opposite short ends of the 289 x 184 mm board.
    EXPECT_LT(l->start.x(), 0.25 * o.width);
    EXPECT_GT(l->goal_center.x(), 0.75 * o.width);
    // Through the parser's checks, from its JSON.
    const StatusOr<Layout> parsed = ParseLayout(LayoutToJson(*l), "generated");
    ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
    // Reachable from the start's own cell (the start keeps a margin from every obstacle).
    const CSpaceGrid grid = CSpaceGrid::Create(*l).value();
    EXPECT_TRUE(grid.FreeAt(l->start));
    EXPECT_TRUE(std::isfinite(grid.DistanceToGoal(l->start)));
    // The recorded corridor runs from start to goal through free space.
    ASSERT_GE(l->waypoints.size(), 3u);
    EXPECT_EQ(l->waypoints.front(), l->start);
    EXPECT_EQ(l->waypoints.back(), l->goal_center);
    for (size_t i = 0; i + 1 < l->waypoints.size(); ++i) {
      for (double t = 0; t <= 1; t += 0.05) {
        const Eigen::Vector2d p = l->waypoints[i] + t * (l->waypoints[i + 1] - l->waypoints[i]);
        for (const Wall& w : l->AllWalls()) {
          ASSERT_GT(DistanceToSegment(p, w.a, w.b), l->contact_distance());
        }
        for (const Hole& h : l->holes) ASSERT_GT((p - h.center).norm(), h.radius);
      }
    }
  }
}

TEST(MazeGeneratorTest, TallBoardsRunBottomToTop) {
  GeneratorOptions o;
  o.width = 0.184;
  o.height = 0.289;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const StatusOr<Layout> l = GenerateMaze(seed, o);
    ASSERT_TRUE(l.ok()) << l.status().ToString();
    EXPECT_LT(l->start.y(), 0.25 * o.height);
    EXPECT_GT(l->goal_center.y(), 0.75 * o.height);
    EXPECT_EQ(l->walls.size(), 10u);
  }
}

TEST(MazeGeneratorTest, OtherSizesAndCounts) {
  GeneratorOptions o;
  o.walls = 0;
  o.holes = 0;
  StatusOr<Layout> l = GenerateMaze(7, o);
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  EXPECT_TRUE(l->walls.empty());
  EXPECT_TRUE(l->holes.empty());
  // A crowded board and a small marble still work.
  o = GeneratorOptions();
  o.walls = 25;
  o.holes = 25;
  o.ball_radius = 0.002;
  o.wall_radius = 0.001;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    l = GenerateMaze(seed, o);
    ASSERT_TRUE(l.ok()) << seed << ": " << l.status().ToString();
    EXPECT_EQ(l->walls.size(), 25u);
    EXPECT_EQ(l->holes.size(), 25u);
  }
}

TEST(MazeGeneratorTest, RejectsBadOptions) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  GeneratorOptions o;
  o.width = -0.289;
  ExpectBadOption(o, "width");
  o = {};
  o.height = nan;
  ExpectBadOption(o, "height");
  o = {};
  o.height = 0.02;  // narrower than the marble's corridor
  ExpectBadOption(o, "height");
  o = {};
  o.width = 0.02;  // now the short side
  ExpectBadOption(o, "width");
  o = {};
  o.width = 6;
  ExpectBadOption(o, "width");
  o = {};
  o.ball_radius = 0;
  ExpectBadOption(o, "ball_radius");
  o = {};
  o.ball_radius = 0.08;  // too big for a 184 mm board
  ExpectBadOption(o, "height");
  o = {};
  o.wall_radius = -0.001;
  ExpectBadOption(o, "wall_radius");
  o = {};
  o.hole_radius = -1;
  ExpectBadOption(o, "hole_radius");
  o = {};
  o.walls = -1;
  ExpectBadOption(o, "walls");
  o = {};
  o.holes = -3;
  ExpectBadOption(o, "holes");
  o = {};
  o.min_wall_length = 0;
  ExpectBadOption(o, "min_wall_length");
  o = {};
  o.min_wall_length = 0.5;
  o.max_wall_length = 0.6;
  ExpectBadOption(o, "min_wall_length");
  o = {};
  o.max_wall_length = 0.02;  // below min_wall_length 0.03
  ExpectBadOption(o, "max_wall_length");
  o = {};
  o.holes = 500;  // cannot fit on the board
  ExpectBadOption(o, "holes:");
}

}  // namespace
}  // namespace trajlib::maze
