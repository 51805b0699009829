// Tests of the terrain generators: determinism per seed, variety across seeds, sane heights,
// the flat start area and the features of each kind.
#include "drivers/dog/terrain_generators.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::dog {
namespace {

constexpr TerrainKind kAllKinds[] = {
    TerrainKind::kFlat,   TerrainKind::kModularRocks, TerrainKind::kTruncatedRocks,
    TerrainKind::kSlopes, TerrainKind::kGap,          TerrainKind::kBarrier};

Heightmap Make(TerrainKind kind, uint64_t seed, int boards = 2) {
  TerrainOptions o;
  o.boards = boards;
  auto m = GenerateTerrain(kind, seed, o);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return *m;
}

TEST(TerrainGeneratorsTest, NamesRoundTrip) {
  for (TerrainKind k : kAllKinds) {
    auto parsed = ParseTerrainKind(TerrainKindName(k));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, k);
  }
  auto bad = ParseTerrainKind("lava");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("modular-rocks"), std::string::npos);
}

TEST(TerrainGeneratorsTest, CourseGeometry) {
  const Heightmap m = Make(TerrainKind::kFlat, 1, 3);
  EXPECT_TRUE(m.Validate().ok());
  EXPECT_DOUBLE_EQ(m.resolution(), 0.005);
  EXPECT_EQ(m.nx(), 361);
  EXPECT_EQ(m.ny(), 121);
  EXPECT_DOUBLE_EQ(m.x0(), 0.0);
  EXPECT_NEAR(m.y0(), -0.3, 1e-12);
  EXPECT_NEAR(m.x_max(), 1.8, 1e-9);
  EXPECT_EQ(m.MinHeight(), 0.0);
  EXPECT_EQ(m.MaxHeight(), 0.0);
}

TEST(TerrainGeneratorsTest, SameSeedSameTerrainOtherSeedOtherTerrain) {
  for (TerrainKind k : kAllKinds) {
    const Heightmap a = Make(k, 42), b = Make(k, 42), c = Make(k, 43);
    EXPECT_EQ(a.heights(), b.heights()) << TerrainKindName(k);
    if (k != TerrainKind::kFlat) {
      EXPECT_NE(a.heights(), c.heights()) << TerrainKindName(k);
    }
  }
}

TEST(TerrainGeneratorsTest, HeightsInSaneRangesAndStartAreaFlat) {
  struct Range {
    TerrainKind kind;
    double lo, hi;      // bounds on every height
    double min_relief;  // the board must rise or fall at least this much
  };
  const Range ranges[] = {{TerrainKind::kModularRocks, 0.0, 0.06, 0.03},
                          {TerrainKind::kTruncatedRocks, 0.0, 0.048, 0.02},
                          {TerrainKind::kSlopes, 0.0, 0.095, 0.02},
                          {TerrainKind::kGap, -0.2, 0.0, 0.2},
                          {TerrainKind::kBarrier, 0.0, 0.11, 0.08}};
  for (const Range& r : ranges) {
    for (uint64_t seed = 0; seed < 5; ++seed) {
      const Heightmap m = Make(r.kind, seed, 3);
      ASSERT_TRUE(m.Validate().ok());
      EXPECT_GE(m.MinHeight(), r.lo) << TerrainKindName(r.kind);
      EXPECT_LE(m.MaxHeight(), r.hi) << TerrainKindName(r.kind);
      EXPECT_GE(m.MaxHeight() - m.MinHeight(), r.min_relief) << TerrainKindName(r.kind);
      for (int iy = 0; iy < m.ny(); ++iy) {
        for (int ix = 0; m.NodePosition(ix, iy).x() <= 0.3; ++ix) {
          ASSERT_EQ(m.at(ix, iy), 0.0) << TerrainKindName(r.kind) << " " << ix << "," << iy;
        }
      }
      // Under the robot's start the ground is level.
      const Eigen::Vector2d s = CourseStart();
      EXPECT_EQ(m.Normal(s.x(), s.y()), Eigen::Vector3d::UnitZ());
    }
  }
}

TEST(TerrainGeneratorsTest, RocksCoverTheBoards) {
  const Heightmap m = Make(TerrainKind::kModularRocks, 3, 2);
  int raised = 0, total = 0;
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) {
      if (m.NodePosition(ix, iy).x() <= 0.3) continue;
      ++total;
      if (m.at(ix, iy) > 0.005) ++raised;
    }
  }
  EXPECT_GT(raised, total / 2);
}

TEST(TerrainGeneratorsTest, TruncatedRocksHaveFlatTops) {
  const Heightmap m = Make(TerrainKind::kTruncatedRocks, 5, 2);
  // Many interior nodes whose four neighbours have the same height, above the ground.
  int flat_tops = 0;
  for (int iy = 1; iy + 1 < m.ny(); ++iy) {
    for (int ix = 1; ix + 1 < m.nx(); ++ix) {
      const double h = m.at(ix, iy);
      if (h > 0.005 && m.at(ix - 1, iy) == h && m.at(ix + 1, iy) == h && m.at(ix, iy - 1) == h &&
          m.at(ix, iy + 1) == h) {
        ++flat_tops;
      }
    }
  }
  EXPECT_GT(flat_tops, 200);
}

TEST(TerrainGeneratorsTest, GapAndBarrierCrossTheWholeBoard) {
  for (TerrainKind k : {TerrainKind::kGap, TerrainKind::kBarrier}) {
    const Heightmap m = Make(k, 9, 2);
    // On every row (constant y) the feature is there, on each board.
    for (int iy = 0; iy < m.ny(); iy += 10) {
      for (int board = 0; board < 2; ++board) {
        double extreme = 0;
        for (int ix = 0; ix < m.nx(); ++ix) {
          const double x = m.NodePosition(ix, iy).x();
          if (x < board * 0.6 || x > board * 0.6 + 0.6) continue;
          extreme = k == TerrainKind::kGap ? std::min(extreme, m.at(ix, iy))
                                           : std::max(extreme, m.at(ix, iy));
        }
        if (k == TerrainKind::kGap) {
          EXPECT_EQ(extreme, -0.2);
        } else {
          EXPECT_GE(extreme, 0.079);
        }
      }
    }
  }
}

TEST(TerrainGeneratorsTest, SlopesAreContinuous) {
  for (uint64_t seed = 0; seed < 10; ++seed) {
    const Heightmap m = Make(TerrainKind::kSlopes, seed, 3);
    double max_step = 0;
    for (int iy = 0; iy < m.ny(); ++iy) {
      for (int ix = 1; ix < m.nx(); ++ix) {
        max_step = std::max(max_step, std::abs(m.at(ix, iy) - m.at(ix - 1, iy)));
      }
    }
    // Ramps no steeper than 0.47 (25°): at most 2.4 mm per 5 mm cell, no cliffs.
    EXPECT_LT(max_step, 0.0024) << seed;
    EXPECT_GT(max_step, 0.0005) << seed;
  }
}

// Every board has its ramps, the first one too (after the flat start area): 0.3 m / 0.2 m is
// 1.4999... in floating point, which once rounded to a single section, flat at both ends.
TEST(TerrainGeneratorsTest, EverySlopesBoardRises) {
  const TerrainOptions o;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const Heightmap m = Make(TerrainKind::kSlopes, seed, 3);
    for (int board = 0; board < 3; ++board) {
      const double x0 = std::max(board * o.board_size, o.start_length);
      const double x1 = (board + 1) * o.board_size;
      double top = 0;
      for (int iy = 0; iy < m.ny(); ++iy) {
        for (int ix = 0; ix < m.nx(); ++ix) {
          const double x = m.NodePosition(ix, iy).x();
          if (x > x0 && x < x1) top = std::max(top, m.at(ix, iy));
        }
      }
      EXPECT_GT(top, 0.01) << "seed " << seed << " board " << board;
    }
  }
}

TEST(TerrainGeneratorsTest, BadOptionsAreErrors) {
  TerrainOptions o;
  o.boards = 0;
  EXPECT_FALSE(GenerateTerrain(TerrainKind::kFlat, 1, o).ok());
  o = {};
  o.resolution = 0;
  auto r = GenerateTerrain(TerrainKind::kFlat, 1, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("resolution"), std::string::npos);
  o = {};
  o.start_length = std::nan("");
  EXPECT_FALSE(GenerateTerrain(TerrainKind::kFlat, 1, o).ok());
}

}  // namespace
}  // namespace trajlib::dog
