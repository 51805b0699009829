// Tests of the configuration-space grid: free cells, the distance field, interpolation.
#include "drivers/maze/cspace_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/dds_env.h"

namespace trajlib::maze {
namespace {

constexpr double kRes = 0.002;

// A BRIO board as measured, read without ParseLayout's checks: as measured the boards fail its
// reachability check (see layout_test.cc), the grid's own properties hold regardless.
Layout BrioBoard(const std::string& file) {
  std::ifstream in(trajlib::testing::SourceDir() + "/drivers/maze/data/" + file);
  const nlohmann::json j = nlohmann::json::parse(in);
  auto point = [](const nlohmann::json& p) {
    return Eigen::Vector2d(p.at(0).get<double>(), p.at(1).get<double>());
  };
  Layout l;
  l.name = j.at("name").get<std::string>();
  l.width = j.at("board").at("width").get<double>();
  l.height = j.at("board").at("height").get<double>();
  l.ball_radius = j.at("ball_radius").get<double>();
  l.wall_radius = j.at("wall_radius").get<double>();
  for (const auto& w : j.at("walls")) {
    l.walls.push_back({point(w), Eigen::Vector2d(w.at(2).get<double>(), w.at(3).get<double>())});
  }
  for (const auto& h : j.at("holes")) l.holes.push_back({point(h), h.at(2).get<double>()});
  l.start = point(j.at("start"));
  l.goal_center = point(j.at("goal").at("center"));
  l.goal_radius = j.at("goal").at("radius").get<double>();
  return l;
}

// An empty 0.2 x 0.1 m board, goal on the right.
Layout EmptyBoard() {
  Layout l;
  l.name = "empty";
  l.width = 0.2;
  l.height = 0.1;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.start = {0.03, 0.05};
  l.goal_center = {0.17, 0.05};
  l.goal_radius = 0.008;
  return l;
}

// The definition of a free cell, tested cell by cell against every obstacle.
bool FreeByDefinition(const Layout& l, const Eigen::Vector2d& c, double hole_margin = 0) {
  if (c.x() > l.width || c.y() > l.height) return false;
  for (const Wall& w : l.AllWalls()) {
    if (!(DistanceToSegment(c, w.a, w.b) > l.ContactDistance(w))) return false;
  }
  for (const Hole& h : l.holes) {
    if ((c - h.center).norm() < h.radius + hole_margin) return false;
  }
  return true;
}

TEST(DistanceToSegmentTest, ProjectsOntoTheSegmentOrItsEnds) {
  const Eigen::Vector2d a(0, 0), b(1, 0);
  EXPECT_DOUBLE_EQ(DistanceToSegment({0.5, 0.3}, a, b), 0.3);
  EXPECT_DOUBLE_EQ(DistanceToSegment({0.5, -0.3}, a, b), 0.3);
  EXPECT_DOUBLE_EQ(DistanceToSegment({-0.3, 0.4}, a, b), 0.5);
  EXPECT_DOUBLE_EQ(DistanceToSegment({1.3, -0.4}, a, b), 0.5);
  EXPECT_DOUBLE_EQ(DistanceToSegment({0.2, 0.0}, a, b), 0.0);
  EXPECT_DOUBLE_EQ(DistanceToSegment({3, 4}, a, a), 5.0);  // a point
  EXPECT_DOUBLE_EQ(DistanceToSegment({1, 1}, {0, 0}, {2, 2}), 0.0);
  EXPECT_NEAR(DistanceToSegment({0, 2}, {0, 0}, {2, 2}), std::sqrt(2.0), 1e-15);
}

TEST(CSpaceGridTest, Dimensions) {
  Layout l = EmptyBoard();
  l.width = 0.276;
  l.height = 0.231;
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  EXPECT_EQ(grid.resolution(), kRes);
  EXPECT_EQ(grid.cols(), 138);  // 0.276 / 0.002 exactly, despite rounding in the quotient
  EXPECT_EQ(grid.rows(), 116);  // 115.5 rounded up
  // The half row past the top edge: its centres lie off the board.
  EXPECT_FALSE(grid.Free(50, 115));
  EXPECT_EQ(CSpaceGrid::Create(l, 0.01).value().cols(), 28);
}

TEST(CSpaceGridTest, CellOfAndCenterOf) {
  const CSpaceGrid grid = CSpaceGrid::Create(EmptyBoard()).value();
  EXPECT_EQ(grid.CellOf({0.0031, 0.0059}), Eigen::Vector2i(1, 2));
  EXPECT_TRUE(grid.CenterOf(1, 2).isApprox(Eigen::Vector2d(0.003, 0.005)));
  for (int col : {0, 17, 99}) {
    for (int row : {0, 25, 49}) {
      EXPECT_EQ(grid.CellOf(grid.CenterOf(col, row)), Eigen::Vector2i(col, row));
    }
  }
  // Clamped to the grid.
  EXPECT_EQ(grid.CellOf({-1, -1}), Eigen::Vector2i(0, 0));
  EXPECT_EQ(grid.CellOf({5, 5}), Eigen::Vector2i(99, 49));
  EXPECT_FALSE(grid.Free(-1, 3));
  EXPECT_FALSE(grid.Free(100, 3));
  EXPECT_FALSE(grid.FreeAt({std::nan(""), 0.05}));
  EXPECT_EQ(grid.DistanceToGoal({0.05, std::nan("")}), CSpaceGrid::kUnreachable);
}

TEST(CSpaceGridTest, CellsNearAWallAndAHole) {
  Layout l = EmptyBoard();
  l.walls.push_back({{0.1, 0.0}, {0.1, 0.05}});
  l.holes.push_back({{0.05, 0.07}, 0.0075});
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  // Beside the wall: cell centres at x = 0.1 +- 0.009 are 9 mm away (free), at 0.1 +- 0.007
  // 7 mm (blocked).
  EXPECT_TRUE(grid.FreeAt({0.109, 0.021}));
  EXPECT_TRUE(grid.FreeAt({0.091, 0.021}));
  EXPECT_FALSE(grid.FreeAt({0.107, 0.021}));
  EXPECT_FALSE(grid.FreeAt({0.093, 0.021}));
  EXPECT_FALSE(grid.FreeAt({0.1, 0.021}));
  // Above its end: 9 mm above is free, 7 mm blocked.
  EXPECT_TRUE(grid.FreeAt({0.101, 0.059}));
  EXPECT_FALSE(grid.FreeAt({0.101, 0.057}));
  // Along the edges (faces: the marble's centre keeps ball_radius, 6.35 mm, from them): the
  // first free row is the one whose centre is farther than that from y = 0.
  EXPECT_FALSE(grid.FreeAt({0.03, 0.005}));
  EXPECT_TRUE(grid.FreeAt({0.03, 0.007}));
  EXPECT_FALSE(grid.FreeAt({0.03, 0.095}));  // 5 mm below the top
  EXPECT_TRUE(grid.FreeAt({0.03, 0.093}));
  // The hole: centre and 7 mm from it blocked (radius 7.5 mm), 8 mm free.
  EXPECT_FALSE(grid.FreeAt({0.051, 0.071}));
  EXPECT_FALSE(grid.FreeAt({0.057, 0.071}));
  EXPECT_TRUE(grid.FreeAt({0.059, 0.071}));
  EXPECT_TRUE(grid.FreeAt({0.041, 0.071}));
  // A hole margin inflates it.
  const CSpaceGrid inflated = CSpaceGrid::Create(l, kRes, 0.003).value();
  EXPECT_FALSE(inflated.FreeAt({0.059, 0.071}));
  EXPECT_TRUE(inflated.FreeAt({0.063, 0.071}));
  // Cell by cell, the grid agrees with the definition.
  for (int row = 0; row < grid.rows(); ++row) {
    for (int col = 0; col < grid.cols(); ++col) {
      const Eigen::Vector2d c = grid.CenterOf(col, row);
      ASSERT_EQ(grid.Free(col, row), FreeByDefinition(l, c)) << col << " " << row;
      ASSERT_EQ(inflated.Free(col, row), FreeByDefinition(l, c, 0.003)) << col << " " << row;
    }
  }
}

TEST(CSpaceGridTest, BrioBoardsAgreeWithTheDefinition) {
  for (const char* name : {"brio-8-holes.json", "brio-40-holes.json"}) {
    const Layout l = BrioBoard(name);
    const CSpaceGrid grid = CSpaceGrid::Create(l).value();
    int free = 0;
    for (int row = 0; row < grid.rows(); ++row) {
      for (int col = 0; col < grid.cols(); ++col) {
        const bool f = FreeByDefinition(l, grid.CenterOf(col, row));
        ASSERT_EQ(grid.Free(col, row), f) << name << " " << col << " " << row;
        free += f;
      }
    }
    EXPECT_GT(free, 1000) << name;
  }
}

TEST(CSpaceGridTest, EmptyBoardDistanceIsTheStraightLine) {
  const Layout l = EmptyBoard();
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  auto euclid = [&](const Eigen::Vector2d& p) {
    return (p - l.goal_center).norm() - l.goal_radius;
  };
  // Along a grid axis and along a diagonal the 8-connected path is the straight line: equal
  // to within a cell or two (the goal zone's edge is resolved to a cell).
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.031, 0.051), Eigen::Vector2d(0.131, 0.011),
                                   Eigen::Vector2d(0.131, 0.089), Eigen::Vector2d(0.171, 0.089)}) {
    EXPECT_NEAR(grid.DistanceToGoal(p), euclid(p), 2 * kRes) << p.transpose();
  }
  // Elsewhere an 8-connected path is at most 8.3 % longer than the straight line.
  for (int row = 0; row < grid.rows(); ++row) {
    for (int col = 0; col < grid.cols(); ++col) {
      if (!grid.Free(col, row)) continue;
      const Eigen::Vector2d c = grid.CenterOf(col, row);
      const double d = grid.DistanceToGoal(c);
      ASSERT_TRUE(std::isfinite(d)) << col << " " << row;
      EXPECT_GE(d, euclid(c) - 2 * kRes);
      EXPECT_LE(d, 1.0824 * std::max(euclid(c), 0.0) + 2 * kRes);
    }
  }
  // In the goal zone the distance is zero.
  EXPECT_EQ(grid.DistanceToGoal(l.goal_center), 0.0);
  EXPECT_EQ(grid.DistanceToGoal(l.goal_center + Eigen::Vector2d(0.005, 0.003)), 0.0);
}

TEST(CSpaceGridTest, AWallForcesADetour) {
  Layout l = EmptyBoard();
  l.start = {0.03, 0.03};
  l.goal_center = {0.17, 0.03};
  l.walls.push_back({{0.1, 0.0}, {0.1, 0.05}});
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  const double straight = (l.start - l.goal_center).norm() - l.goal_radius;
  // The shortest way passes above the wall's inflated end at (0.1, 0.05 + 8.85 mm).
  const Eigen::Vector2d tip(0.1, 0.05 + l.contact_distance());
  const double around = 2 * (tip - l.start).norm() - l.goal_radius;
  const double d = grid.DistanceToGoal(l.start);
  ASSERT_TRUE(std::isfinite(d));
  EXPECT_GT(d, straight + 0.01);
  EXPECT_GE(d, around - 2 * kRes);
  EXPECT_LE(d, 1.0824 * around + 2 * kRes);
}

// A cost field with cost 1 per metre is the distance field; a uniform cost scales it; a costly
// band across the direct way sends the field's paths round it.
TEST(CSpaceGridTest, CostFieldsWeighTheDistance) {
  Layout l = EmptyBoard();
  l.walls.push_back({{0.1, 0.0}, {0.1, 0.05}});
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  const std::vector<double> one =
      grid.CostToGoalField([](const Eigen::Vector2d&) { return 1.0; }).value();
  const std::vector<double> three =
      grid.CostToGoalField([](const Eigen::Vector2d&) { return 3.0; }).value();
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.03, 0.03), Eigen::Vector2d(0.131, 0.089),
                                   Eigen::Vector2d(0.0415, 0.0777)}) {
    EXPECT_DOUBLE_EQ(grid.Interpolate(one, p), grid.InterpolatedDistanceToGoal(p));
    EXPECT_NEAR(grid.Interpolate(three, p), 3 * grid.InterpolatedDistanceToGoal(p), 1e-12);
  }
  EXPECT_EQ(grid.Interpolate(one, {0.1, 0.02}), CSpaceGrid::kUnreachable);  // in the wall
  // Cost 100 per metre over the wall's free end (y above 0.05): a path through there at least
  // doubles, unless the cheaper way round is short; here the band covers the only way, so the
  // field from the start is the distance plus 99 times the band's crossing at least.
  const std::vector<double> band = grid.CostToGoalField([](const Eigen::Vector2d& p) {
                                         return p.x() > 0.09 && p.x() < 0.11 ? 100.0 : 1.0;
                                       })
                                       .value();
  const double d = grid.InterpolatedDistanceToGoal(l.start);
  EXPECT_GE(grid.Interpolate(band, l.start), d + 99 * 0.02 - 2 * kRes * 100);
  for (const StatusOr<std::vector<double>>& refused :
       {grid.CostToGoalField([](const Eigen::Vector2d&) { return 0.0; }),
        grid.CostToGoalField([](const Eigen::Vector2d&) { return std::nan(""); })}) {
    EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(refused.status().message(),
              "CSpaceGrid: a cost per metre must be positive and finite");
  }
  EXPECT_EQ(grid.Interpolate({}, l.start), CSpaceGrid::kUnreachable);  // not this grid's field
}

TEST(CSpaceGridTest, CutOffRegionsAreUnreachable) {
  Layout l = EmptyBoard();
  l.walls.push_back({{0.1, 0.0}, {0.1, 0.1}});
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  EXPECT_TRUE(grid.FreeAt(l.start));
  EXPECT_EQ(grid.DistanceToGoal(l.start), CSpaceGrid::kUnreachable);
  EXPECT_EQ(grid.InterpolatedDistanceToGoal(l.start), CSpaceGrid::kUnreachable);
  EXPECT_TRUE(std::isfinite(grid.DistanceToGoal({0.13, 0.05})));
  // Blocked cells are unreachable too.
  EXPECT_EQ(grid.DistanceToGoal({0.1, 0.05}), CSpaceGrid::kUnreachable);
  EXPECT_EQ(grid.DistanceToGoal({0.001, 0.05}), CSpaceGrid::kUnreachable);
}

TEST(CSpaceGridTest, DiagonalStepsDoNotCutCorners) {
  // A diagonal line of single blocked cells across the board, (25 + k, k). An 8-connected step
  // could slip between two of them at their touching corners, the marble cannot: the line
  // separates start and goal.
  Layout l = EmptyBoard();
  const CSpaceGrid empty = CSpaceGrid::Create(l).value();
  for (int k = 0; k < empty.rows(); ++k) l.holes.push_back({empty.CenterOf(25 + k, k), 0.0011});
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  ASSERT_FALSE(grid.Free(50, 25));
  ASSERT_FALSE(grid.Free(51, 26));
  ASSERT_TRUE(grid.Free(51, 25));  // goal side
  ASSERT_TRUE(grid.Free(50, 26));  // start side, diagonal neighbour of (51, 25)
  EXPECT_TRUE(std::isfinite(grid.DistanceToGoal(grid.CenterOf(51, 25))));
  EXPECT_EQ(grid.DistanceToGoal(grid.CenterOf(50, 26)), CSpaceGrid::kUnreachable);
  EXPECT_EQ(grid.DistanceToGoal(l.start), CSpaceGrid::kUnreachable);
}

// Dijkstra's result satisfies Bellman's equation on every reachable cell: no legal step
// shortens it, and one legal step realises it.
void ExpectShortestPaths(const CSpaceGrid& grid, int min_reachable) {
  const double diag = kRes * std::sqrt(2.0);
  int reachable = 0;
  for (int row = 0; row < grid.rows(); ++row) {
    for (int col = 0; col < grid.cols(); ++col) {
      const double d = grid.DistanceToGoal(grid.CenterOf(col, row));
      if (!grid.Free(col, row)) {
        ASSERT_EQ(d, CSpaceGrid::kUnreachable);
        continue;
      }
      double best = CSpaceGrid::kUnreachable;
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          if ((dr == 0 && dc == 0) || !grid.Free(col + dc, row + dr)) continue;
          if (dr != 0 && dc != 0 && (!grid.Free(col + dc, row) || !grid.Free(col, row + dr))) {
            continue;
          }
          const double dn = grid.DistanceToGoal(grid.CenterOf(col + dc, row + dr));
          best = std::min(best, dn + (dr != 0 && dc != 0 ? diag : kRes));
        }
      }
      if (d == CSpaceGrid::kUnreachable) {
        ASSERT_EQ(best, CSpaceGrid::kUnreachable) << col << " " << row;
        continue;
      }
      ++reachable;
      ASSERT_LE(d, best + 1e-12) << col << " " << row;
      if (d > 0) {
        ASSERT_NEAR(d, best, 1e-12) << col << " " << row;
      }
    }
  }
  EXPECT_GE(reachable, min_reachable);
}

TEST(CSpaceGridTest, BrioDistanceFieldsAreShortestPaths) {
  for (const char* name : {"brio-8-holes.json", "brio-40-holes.json"}) {
    SCOPED_TRACE(name);
    // As measured the 40-hole goal pocket is closed off (86 cells); with thin walls both
    // boards' goals reach most of the board.
    Layout l = BrioBoard(name);
    ExpectShortestPaths(CSpaceGrid::Create(l).value(), 50);
    l.wall_radius = 0.0005;
    ExpectShortestPaths(CSpaceGrid::Create(l).value(), 3000);
  }
}

TEST(CSpaceGridTest, BrioEightHolesStartCorridorLeadsOn) {
  // The start corridor along the top edge leads out past walls[18]'s top end (0.0425, 0.214),
  // 17 mm below the top edge: the marble's centre needs 8.85 mm from the wall and 6.35 mm from
  // the edge (a face), 15.2 mm in all, so the gap is open and the start reaches the goal.
  const Layout l = BrioBoard("brio-8-holes.json");
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  const Eigen::Vector2d gap(0.0425, 0.2225);
  EXPECT_GT(DistanceToSegment(gap, l.walls[18].a, l.walls[18].b) + (l.height - gap.y()),
            l.contact_distance() + l.ball_radius);
  EXPECT_TRUE(grid.FreeAt(gap));
  EXPECT_TRUE(std::isfinite(grid.DistanceToGoal(l.start)));
  EXPECT_TRUE(std::isfinite(grid.DistanceToGoal({0.009, 0.197})));
}

TEST(CSpaceGridTest, TinyGoalUsesTheNearestFreeCell) {
  Layout l = EmptyBoard();
  // Between four cell centres, 1.4 mm from each: no centre inside a 0.5 mm zone.
  l.goal_center = {0.170, 0.050};
  l.goal_radius = 0.0005;
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  EXPECT_TRUE(std::isfinite(grid.DistanceToGoal(l.start)));
  EXPECT_NEAR(grid.DistanceToGoal(l.start), 0.14, 2 * kRes);
  // A goal buried in a wall stays unreachable rather than moving elsewhere.
  l.walls.push_back({{0.15, 0.05}, {0.19, 0.05}});
  const CSpaceGrid buried = CSpaceGrid::Create(l).value();
  EXPECT_EQ(buried.DistanceToGoal(l.start), CSpaceGrid::kUnreachable);
}

TEST(CSpaceGridTest, InterpolationIsBilinearBetweenCellCentres) {
  Layout l = EmptyBoard();
  l.walls.push_back({{0.1, 0.0}, {0.1, 0.05}});
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  const Eigen::Vector2d a = grid.CenterOf(20, 30), b = grid.CenterOf(21, 30);
  const Eigen::Vector2d c = grid.CenterOf(20, 31), d = grid.CenterOf(21, 31);
  // At a centre: the cell's own value (up to the weight floor, 1e-9 of a neighbour's).
  EXPECT_NEAR(grid.InterpolatedDistanceToGoal(a), grid.DistanceToGoal(a), 1e-10);
  // A quarter of the way from a to b.
  EXPECT_NEAR(grid.InterpolatedDistanceToGoal(a + 0.25 * (b - a)),
              0.75 * grid.DistanceToGoal(a) + 0.25 * grid.DistanceToGoal(b), 1e-10);
  // The middle of four.
  EXPECT_NEAR(grid.InterpolatedDistanceToGoal((a + b + c + d) / 4),
              (grid.DistanceToGoal(a) + grid.DistanceToGoal(b) + grid.DistanceToGoal(c) +
               grid.DistanceToGoal(d)) /
                  4,
              1e-10);
}

TEST(CSpaceGridTest, InterpolationLeavesOutBlockedCells) {
  Layout l = EmptyBoard();
  l.walls.push_back({{0.1, 0.0}, {0.1, 0.05}});
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  // Beside the wall: (45, 10) is free (9 mm away), (46, 10) blocked (7 mm).
  ASSERT_TRUE(grid.Free(45, 10));
  ASSERT_FALSE(grid.Free(46, 10));
  ASSERT_TRUE(grid.Free(45, 11));
  ASSERT_FALSE(grid.Free(46, 11));
  const Eigen::Vector2d a = grid.CenterOf(45, 10), b = grid.CenterOf(46, 10);
  const Eigen::Vector2d c = grid.CenterOf(45, 11);
  // Between the four centres only the free column counts, interpolated along y.
  const Eigen::Vector2d p = a + 0.6 * (b - a) + 0.25 * (c - a);
  EXPECT_NEAR(grid.InterpolatedDistanceToGoal(p),
              0.75 * grid.DistanceToGoal(a) + 0.25 * grid.DistanceToGoal(c), 1e-9);
  // Close to a blocked centre, next to free cells, the free ones decide.
  EXPECT_NEAR(grid.InterpolatedDistanceToGoal(a + 0.9 * (b - a)), grid.DistanceToGoal(a), 1e-9);
  // All four blocked: unreachable.
  EXPECT_EQ(grid.InterpolatedDistanceToGoal({0.1, 0.02}), CSpaceGrid::kUnreachable);
  // Continuous across a sweep: no jumps larger than the slope allows.
  double prev = grid.InterpolatedDistanceToGoal({0.02, 0.03});
  for (double x = 0.0201; x < 0.09; x += 0.0001) {
    const double v = grid.InterpolatedDistanceToGoal({x, 0.03});
    ASSERT_TRUE(std::isfinite(v)) << x;
    EXPECT_LE(std::abs(v - prev), 0.0002) << x;
    prev = v;
  }
}

TEST(CSpaceGridTest, RejectsBadParameters) {
  const Layout l = EmptyBoard();
  auto expect_refused = [&](double resolution, double hole_margin, const std::string& message) {
    const StatusOr<CSpaceGrid> grid = CSpaceGrid::Create(l, resolution, hole_margin);
    EXPECT_EQ(grid.status().code(), StatusCode::kInvalidArgument) << resolution;
    EXPECT_EQ(grid.status().message(), message) << resolution;
  };
  expect_refused(0.0, 0.0, "CSpaceGrid: resolution must be positive");
  expect_refused(-0.002, 0.0, "CSpaceGrid: resolution must be positive");
  expect_refused(std::nan(""), 0.0, "CSpaceGrid: resolution must be positive");
  expect_refused(kRes, -0.001, "CSpaceGrid: hole_margin must not be negative");
  expect_refused(1e-9, 0.0, "CSpaceGrid: board too large for the grid");  // 2e8 x 1e8 cells
}

}  // namespace
}  // namespace trajlib::maze
