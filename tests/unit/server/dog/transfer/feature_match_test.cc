// Tests of Algorithm 1's matching: a step finds its own place on a moved copy of its terrain.
#include "server/dog/transfer/feature_match.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "drivers/dog/terrain_modify.h"
#include "server/dog/transfer/default_basis.h"
#include "tests/support/dog_terrains.h"

namespace trajlib::dog::transfer {
namespace {

using testing::MovedTerrain;

Heightmap Rocks() { return testing::RocksCourse(3); }

// Feet of a stance around (x, y) heading `yaw`, standing on `terrain`.
Stance StanceAt(const Heightmap& terrain, double x, double y, double yaw) {
  Stance s;
  const Eigen::Rotation2Dd r(yaw);
  const Eigen::Vector2d offsets[4] = {{0.1, 0.07}, {0.1, -0.07}, {-0.1, 0.07}, {-0.1, -0.07}};
  for (Leg leg : kAllLegs) {
    const Eigen::Vector2d p = Eigen::Vector2d(x, y) + r * offsets[leg];
    s.set_foot(leg, Eigen::Vector3d(p.x(), p.y(), terrain.Height(p) + 0.01));
  }
  return s;
}

TEST(FeatureMatchTest, AStepLandsOnTheShiftAndRotationOfItsTerrain) {
  const Heightmap source = Rocks();
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.03), 0.95).value();
  const double turn = 0.3;  // rad
  const Eigen::Vector2d shift(0.2, -0.1);
  const Heightmap target = MovedTerrain(source, turn, shift);
  MatchParams params;
  params.max_error = 1e9;  // keep every best match
  TargetFeatures features = TargetFeatures::Create(target, basis, params).value();
  // Three steps on the rocks (x in 0.3 .. 1.2), headings around +x.
  for (const auto& [x, y, yaw] :
       {std::tuple{0.6, 0.0, 0.0}, std::tuple{0.9, 0.08, 0.2}, std::tuple{0.75, -0.1, -0.15}}) {
    const SourceStep step = MakeSourceStep(source, StanceAt(source, x, y, yaw)).value();
    double error = 0;
    const std::optional<Match> m = features.Best(step, &error);
    ASSERT_TRUE(m.has_value());
    const Eigen::Vector2d expected = Eigen::Rotation2Dd(turn) * Eigen::Vector2d(x, y) + shift;
    EXPECT_LT((m->frame.origin.head<2>() - expected).norm(), 0.01) << x << ", " << y;
    EXPECT_LT(std::abs(std::remainder(m->frame.yaw - (yaw + turn), 2 * std::numbers::pi)),
              2 * std::numbers::pi / 180)
        << x << ", " << y;
    // The moved start lands on the same terrain under each foot.
    const Stance moved = MoveStance(step.start, m->motion);
    for (Leg leg : kAllLegs) {
      EXPECT_NEAR(moved.foot(leg).z() - target.Height(moved.foot_xy(leg)),
                  step.start.foot(leg).z() - source.Height(step.start.foot_xy(leg)), 0.01);
    }
  }
  EXPECT_GT(features.yaw_tables(), 0);
}

TEST(FeatureMatchTest, ADiscardedStepIsAboveTheThreshold) {
  const Heightmap source = Rocks();
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.03), 0.95).value();
  // A flat target: no rocks anywhere, so a rock step's best error is large.
  const Heightmap flat(0, -0.3, 0.005, 241, 121);
  MatchParams params;
  TargetFeatures features = TargetFeatures::Create(flat, basis, params).value();
  const SourceStep step = MakeSourceStep(source, StanceAt(source, 0.9, 0.0, 0.0)).value();
  double error = 0;
  EXPECT_FALSE(features.Best(step, &error).has_value());
  EXPECT_GT(error, params.max_error);
  params.max_error = 2 * error;
  TargetFeatures loose = TargetFeatures::Create(flat, basis, params).value();
  EXPECT_TRUE(loose.Best(step).has_value());
}

// The calibrated threshold (fig 4.10): on a course whose part from x = 0.6 m on is new rocks, a
// step on the unchanged part matches back at its place, steps on the new rocks are discarded.
TEST(FeatureMatchTest, KeepsUnchangedGroundAndDiscardsNewRocks) {
  const Heightmap source = Rocks();
  // The server's basis (all terrain kinds, 14 components): with a basis of these rocks alone,
  // new rocks lie farther from every pose.
  const PcaBasis basis = FitBasis(DefaultBasisTerrains()).value();
  const Heightmap target =
      ReplaceWithNewTerrain(source, TerrainKind::kModularRocks, 9, 0.6).value();
  TargetFeatures features = TargetFeatures::Create(target, basis, MatchParams{}).value();
  const SourceStep kept = MakeSourceStep(source, StanceAt(source, 0.38, 0.02, 0.1)).value();
  double error = 0;
  const std::optional<Match> m = features.Best(kept, &error);
  ASSERT_TRUE(m.has_value()) << error;
  EXPECT_LT((m->frame.origin.head<2>() - kept.frame.origin.head<2>()).norm(), 0.005);
  // Steps all over the new rocks: with the former threshold, 464 * (4 mm)^2, at least half of
  // them found a place to match.
  int matched = 0;
  for (double x = 0.75; x <= 1.05 + 1e-9; x += 0.05) {
    for (double y : {-0.1, 0.0, 0.1}) {
      const SourceStep step = MakeSourceStep(source, StanceAt(source, x, y, 0.0)).value();
      if (features.Best(step, &error).has_value()) {
        ++matched;
        ADD_FAILURE() << "a step at (" << x << ", " << y << ") matched, error " << error;
      }
    }
  }
  EXPECT_EQ(matched, 0);
}

TEST(FeatureMatchTest, RefusesBadParamsAndStepsOffTheirTerrain) {
  const Heightmap source = Rocks();
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.05), 0.95).value();
  MatchParams bad;
  bad.position_step = 0;
  EXPECT_FALSE(TargetFeatures::Create(source, basis, bad).ok());
  // A target of more than kMaxTargetOrigins origins: 20 m x 4 m at 2 cm is 1001 x 201.
  const StatusOr<TargetFeatures> large =
      TargetFeatures::Create(Heightmap(0, 0, 0.05, 401, 81, 0.0), basis, MatchParams{});
  ASSERT_FALSE(large.ok());
  EXPECT_EQ(large.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(large.status().message().find("201201 frame origins"), std::string::npos)
      << large.status().ToString();
  EXPECT_FALSE(MakeSourceStep(source, StanceAt(source, -0.05, 0.0, 0.0)).ok());  // origin off
  EXPECT_TRUE(
      MakeSourceStep(source, StanceAt(source, 0.05, 0.0, 0.0)).ok());  // window past the edge
}

}  // namespace
}  // namespace trajlib::dog::transfer
