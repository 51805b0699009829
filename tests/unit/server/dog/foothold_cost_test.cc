// Tests of server/dog/foothold_cost.h on hand-made heightmaps.
#include "server/dog/foothold_cost.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::dog {
namespace {

constexpr double kRes = 0.005;

// 0.4 m × 0.4 m, x and y in [0, 0.4].
Heightmap Flat() { return Heightmap(0.0, 0.0, kRes, 81, 81, 0.0); }

Heightmap Ramp(double angle) {
  Heightmap map = Flat();
  for (int iy = 0; iy < map.ny(); ++iy) {
    for (int ix = 0; ix < map.nx(); ++ix)
      map.at(ix, iy) = std::tan(angle) * map.NodePosition(ix, iy).x();
  }
  return map;
}

// A 0.2 m deep trench for x in [0.2, 0.3].
Heightmap Trench() {
  Heightmap map = Flat();
  for (int iy = 0; iy < map.ny(); ++iy) {
    for (int ix = 0; ix < map.nx(); ++ix) {
      const double x = map.NodePosition(ix, iy).x();
      if (x >= 0.2 && x <= 0.3) map.at(ix, iy) = -0.2;
    }
  }
  return map;
}

// Checkerboard of ±amplitude on the nodes.
Heightmap Checkerboard(double amplitude) {
  Heightmap map = Flat();
  for (int iy = 0; iy < map.ny(); ++iy) {
    for (int ix = 0; ix < map.nx(); ++ix) map.at(ix, iy) = ((ix + iy) % 2 ? 1 : -1) * amplitude;
  }
  return map;
}

TEST(FootholdCostTest, FlatGroundIsFree) {
  const Heightmap map = Flat();
  const FootholdCost cost = FootholdCost::Create(&map).value();
  const FootholdFeatures f = cost.Features(0.2, 0.2);
  EXPECT_TRUE(f.on_terrain);
  EXPECT_NEAR(f.slope, 0, 1e-12);
  EXPECT_NEAR(f.roughness, 0, 1e-12);
  EXPECT_NEAR(f.edge_height, 0, 1e-12);
  EXPECT_EQ(cost.Cost(0.2, 0.2), 0.0);
  EXPECT_EQ(cost.Cost(0.2012, 0.1987), 0.0);  // between nodes
}

TEST(FootholdCostTest, SlopeIsMeasuredAndWeighted) {
  const double angle = 20.0 * M_PI / 180.0;
  const Heightmap map = Ramp(angle);
  const FootholdCost cost = FootholdCost::Create(&map).value();
  const FootholdFeatures f = cost.Features(0.2, 0.2);
  EXPECT_NEAR(f.slope, angle, 1e-9);
  EXPECT_NEAR(f.roughness, 0, 1e-9);
  EXPECT_NEAR(f.edge_height, 0, 1e-9);  // a uniform slope has no edge
  const double s = angle / cost.params().max_slope;
  EXPECT_NEAR(cost.Cost(0.2, 0.2), s * s, 1e-9);
}

TEST(FootholdCostTest, TooSteepIsForbidden) {
  const Heightmap map = Ramp(35.0 * M_PI / 180.0);
  const FootholdCost cost = FootholdCost::Create(&map).value();
  EXPECT_EQ(cost.Cost(0.2, 0.2), FootholdCost::kForbidden);
}

TEST(FootholdCostTest, TrenchRimIsForbiddenWithinTheEdgeRadius) {
  const Heightmap map = Trench();
  const FootholdCost cost = FootholdCost::Create(&map).value();
  // 2 cm before the rim (x = 0.18): the trench lies within the 3 cm edge radius.
  EXPECT_EQ(cost.Cost(0.18, 0.2), FootholdCost::kForbidden);
  EXPECT_GT(cost.Features(0.18, 0.2).edge_height, 0.1);
  // Inside the trench, near its middle, the floor is flat but 5 cm from both rims: allowed by
  // the cost (the planner's reachability rules out the depth).
  EXPECT_EQ(cost.Cost(0.25, 0.2), 0.0);
  // 4 cm clear of the rim: free.
  EXPECT_EQ(cost.Cost(0.155, 0.2), 0.0);
  EXPECT_EQ(cost.Cost(0.345, 0.2), 0.0);
}

TEST(FootholdCostTest, RoughnessAboveTheLimitIsForbidden) {
  const Heightmap rough = Checkerboard(0.01);
  const FootholdCost rough_cost = FootholdCost::Create(&rough).value();
  EXPECT_NEAR(rough_cost.Features(0.2, 0.2).roughness, 0.01, 0.002);
  EXPECT_EQ(rough_cost.Cost(0.2, 0.2), FootholdCost::kForbidden);

  const Heightmap fine = Checkerboard(0.002);
  const FootholdCost fine_cost = FootholdCost::Create(&fine).value();
  const double c = fine_cost.Cost(0.2, 0.2);
  EXPECT_GT(c, 0.0);
  EXPECT_LT(c, 1.0);
}

TEST(FootholdCostTest, OffTheTerrainOrNotFiniteIsForbidden) {
  const Heightmap map = Flat();
  const FootholdCost cost = FootholdCost::Create(&map).value();
  EXPECT_FALSE(cost.Features(-0.01, 0.2).on_terrain);
  EXPECT_EQ(cost.Cost(-0.01, 0.2), FootholdCost::kForbidden);
  EXPECT_EQ(cost.Cost(0.2, 0.41), FootholdCost::kForbidden);
  EXPECT_EQ(cost.Cost(std::nan(""), 0.2), FootholdCost::kForbidden);
}

TEST(FootholdCostTest, NearTheMapBoundaryIsForbidden) {
  // What lies beyond the map is unknown (in the simulator a floor below it): within the 3 cm
  // edge radius of any side a foothold is forbidden, even on flat ground.
  const Heightmap map = Flat();
  const FootholdCost cost = FootholdCost::Create(&map).value();
  EXPECT_EQ(cost.Cost(0.2, 0.0), FootholdCost::kForbidden);
  EXPECT_EQ(cost.Cost(0.2, 0.39), FootholdCost::kForbidden);
  EXPECT_EQ(cost.Cost(0.02, 0.2), FootholdCost::kForbidden);
  EXPECT_EQ(cost.Cost(0.385, 0.2), FootholdCost::kForbidden);
  EXPECT_NEAR(cost.Features(0.02, 0.3).border, 0.02, 1e-12);
  EXPECT_EQ(cost.Cost(0.2, 0.03), 0.0);
  EXPECT_EQ(cost.Cost(0.37, 0.2), 0.0);
}

TEST(FootholdCostTest, WeightsScaleTheCost) {
  const Heightmap map = Ramp(15.0 * M_PI / 180.0);
  FootholdCostParams params;
  params.slope_weight = 4.0;
  const FootholdCost heavy = FootholdCost::Create(&map, params).value();
  const FootholdCost normal = FootholdCost::Create(&map).value();
  EXPECT_NEAR(heavy.Cost(0.2, 0.2), 4.0 * normal.Cost(0.2, 0.2), 1e-9);
}

TEST(FootholdCostTest, BadConstructionIsRefused) {
  const StatusOr<FootholdCost> null = FootholdCost::Create(nullptr);
  EXPECT_EQ(null.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(null.status().message(), "FootholdCost: terrain is null or empty");
  const Heightmap empty;
  const StatusOr<FootholdCost> none = FootholdCost::Create(&empty);
  EXPECT_EQ(none.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(none.status().message(), "FootholdCost: terrain is null or empty");
  const Heightmap map = Flat();
  FootholdCostParams params;
  params.edge_radius = 0;
  EXPECT_EQ(params.Validate().code(), StatusCode::kInvalidArgument);
  const StatusOr<FootholdCost> bad = FootholdCost::Create(&map, params);
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().message(), "FootholdCost: radii and maxima must be positive");
}

}  // namespace
}  // namespace trajlib::dog
