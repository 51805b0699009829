// Tests of modified terrains: the part before the seam kept to the bit, the part after it taken
// from the replacement, the sharp and the blended seam, and the refusals.
#include "drivers/dog/terrain_modify.h"

#include <gtest/gtest.h>

#include <cmath>

#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog {
namespace {

Heightmap Course(uint64_t seed, double runout = 0.3) {
  TerrainOptions o;
  o.boards = 2;
  auto m = GenerateTerrain(TerrainKind::kModularRocks, seed, o);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  auto r = AppendRunout(*m, runout);
  EXPECT_TRUE(r.ok());
  return *r;
}

TEST(TerrainModifyTest, SharpSeamKeepsTheBaseBeforeAndTakesTheReplacementAfter) {
  const Heightmap base(0, -0.1, 0.01, 21, 11, 1.0);
  const Heightmap repl(0, -0.1, 0.01, 21, 11, 2.0);
  auto out = ReplaceRegion(base, repl, 0.095);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  ASSERT_EQ(out->nx(), 21);
  for (int iy = 0; iy < 11; ++iy) {
    for (int ix = 0; ix < 21; ++ix) {
      EXPECT_EQ(out->at(ix, iy), ix >= 10 ? 2.0 : 1.0) << ix << "," << iy;
    }
  }
}

TEST(TerrainModifyTest, BlendedSeamRampsLinearly) {
  const Heightmap base(0, 0, 0.01, 21, 3, 0.0);
  const Heightmap repl(0, 0, 0.01, 21, 3, 0.04);
  auto out = ReplaceRegion(base, repl, 0.05, 0.04);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->at(4, 1), 0.0);            // before the seam
  EXPECT_NEAR(out->at(5, 1), 0.0, 1e-12);   // w = 0 at x_from
  EXPECT_NEAR(out->at(6, 1), 0.01, 1e-12);  // w = 1/4
  EXPECT_NEAR(out->at(8, 1), 0.03, 1e-12);  // w = 3/4
  EXPECT_NEAR(out->at(9, 1), 0.04, 1e-12);  // w = 1
  EXPECT_NEAR(out->at(20, 1), 0.04, 1e-12);
}

TEST(TerrainModifyTest, ReplacementOnAnotherGridIsSampledBilinearly) {
  const Heightmap base(0, 0, 0.01, 11, 3, 0.0);
  // z = x on a coarser grid: bilinear sampling gives z = x at every base node.
  Heightmap repl(0, 0, 0.05, 3, 2, 0.0);
  for (int iy = 0; iy < 2; ++iy) {
    for (int ix = 0; ix < 3; ++ix) repl.at(ix, iy) = 0.05 * ix;
  }
  auto out = ReplaceRegion(base, repl, 0.03);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->at(2, 1), 0.0);
  EXPECT_NEAR(out->at(3, 1), 0.03, 1e-12);
  EXPECT_NEAR(out->at(7, 2), 0.07, 1e-12);
}

TEST(TerrainModifyTest, Refusals) {
  const Heightmap base(0, 0, 0.01, 21, 11, 0.0);
  const Heightmap repl(0, 0, 0.01, 21, 11, 0.0);
  EXPECT_EQ(ReplaceRegion(base, repl, -0.01).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReplaceRegion(base, repl, 0.3).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReplaceRegion(base, repl, NAN).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReplaceRegion(base, repl, 0.1, -1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReplaceRegion(base, Heightmap(), 0.1).status().code(), StatusCode::kInvalidArgument);
  // Too short: it ends at x = 0.15, the base at 0.2.
  const Heightmap short_repl(0, 0, 0.01, 16, 11, 0.0);
  auto s = ReplaceRegion(base, short_repl, 0.1);
  ASSERT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("does not cover"), std::string::npos);
  // It starts after the first replaced node; but covering only the replaced part is enough.
  EXPECT_FALSE(ReplaceRegion(base, Heightmap(0.12, 0, 0.01, 9, 11, 0.0), 0.1).ok());
  EXPECT_TRUE(ReplaceRegion(base, Heightmap(0.1, 0, 0.01, 11, 11, 0.0), 0.1).ok());
  Heightmap nan_repl = repl;
  nan_repl.at(3, 3) = NAN;
  EXPECT_FALSE(ReplaceRegion(base, nan_repl, 0.1).ok());
}

TEST(TerrainModifyTest, NewRocksOnTheLastBoardAndRunout) {
  const Heightmap base = Course(1);
  auto out = ReplaceWithNewTerrain(base, TerrainKind::kModularRocks, 9, 0.6);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  ASSERT_EQ(out->nx(), base.nx());
  ASSERT_EQ(out->ny(), base.ny());
  int changed_after = 0, after = 0, rocky_runout = 0;
  for (int iy = 0; iy < base.ny(); ++iy) {
    for (int ix = 0; ix < base.nx(); ++ix) {
      const double x = base.NodePosition(ix, iy).x();
      if (x < 0.6 - 1e-9) {
        ASSERT_EQ(out->at(ix, iy), base.at(ix, iy)) << "changed before the seam at x = " << x;
      } else {
        ++after;
        if (std::abs(out->at(ix, iy) - base.at(ix, iy)) > 0.005) ++changed_after;
        if (x > 1.2 + 1e-9 && out->at(ix, iy) > 0.01) ++rocky_runout;
      }
    }
  }
  // New rocks: most of the replaced part differs by more than 5 mm, and the flat run-out got
  // rocks too.
  EXPECT_GT(changed_after, after / 2);
  EXPECT_GT(rocky_runout, 100);
  // Deterministic, and another seed gives other rocks.
  auto again = ReplaceWithNewTerrain(base, TerrainKind::kModularRocks, 9, 0.6);
  auto other = ReplaceWithNewTerrain(base, TerrainKind::kModularRocks, 10, 0.6);
  ASSERT_TRUE(again.ok() && other.ok());
  EXPECT_EQ(out->heights(), again->heights());
  EXPECT_NE(out->heights(), other->heights());
  // At a board joint no rock is cut: the new ground meets the seam at its board edge's level.
  const int seam = static_cast<int>(std::lround(0.6 / base.resolution()));
  for (int iy = 0; iy < base.ny(); ++iy) EXPECT_EQ(out->at(seam, iy), 0.0) << iy;
}

// The generator makes at most kMaxBoards boards; a base longer than that (8 boards and their
// run-out, say) gets new ground of 8 boards and flat ground at z = 0 beyond them.
TEST(TerrainModifyTest, NewTerrainBeyondEightBoardsIsFlat) {
  const Heightmap base(0, -0.3, 0.01, 601, 61, 0.02);  // 6 m at 2 cm high
  auto out = ReplaceWithNewTerrain(base, TerrainKind::kModularRocks, 1, 1.0);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  ASSERT_EQ(out->nx(), base.nx());
  int rocky = 0, flat_beyond = 0, beyond = 0;
  for (int iy = 0; iy < base.ny(); ++iy) {
    for (int ix = 0; ix < base.nx(); ++ix) {
      const double x = base.NodePosition(ix, iy).x();
      if (x < 1.0 - 1e-9) {
        ASSERT_EQ(out->at(ix, iy), base.at(ix, iy)) << x;
      } else if (x < 4.8 - 1e-9) {
        rocky += out->at(ix, iy) > 0.03 ? 1 : 0;
      } else if (x > 4.8 + 1e-9) {
        ++beyond;
        flat_beyond += out->at(ix, iy) == 0.0 ? 1 : 0;
      }
    }
  }
  EXPECT_GT(rocky, 1000);
  EXPECT_EQ(flat_beyond, beyond);
  // An 8-board course with its run-out, as `trajlib terrain generate --boards 8 --runout 0.3
  // --replace-after 2.4` makes it.
  TerrainOptions o;
  o.boards = 8;
  const Heightmap eight =
      AppendRunout(GenerateTerrain(TerrainKind::kModularRocks, 3, o).value(), 0.3).value();
  EXPECT_TRUE(ReplaceWithNewTerrain(eight, TerrainKind::kModularRocks, 5, 2.4).ok());
}

TEST(TerrainModifyTest, ARunoutIsFiniteAndAtMostFiveMetres) {
  const Heightmap course(0, -0.3, 0.01, 61, 61, 0.0);
  EXPECT_TRUE(AppendRunout(course, kMaxRunout).ok());
  for (double bad : {-0.1, 5.01, 1.1e7, std::nan(""), HUGE_VAL}) {
    const StatusOr<Heightmap> r = AppendRunout(course, bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.status().message().find("runout must be finite and within 0..5 m"),
              std::string::npos)
        << r.status().ToString();
  }
}

}  // namespace
}  // namespace trajlib::dog
