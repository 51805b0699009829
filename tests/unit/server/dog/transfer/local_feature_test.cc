// Tests of the 464-sample local heightmap feature (thesis 4.4.1, fig 4.4).
#include "server/dog/transfer/local_feature.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace trajlib::dog::transfer {
namespace {

// A plane z = 0.3 x − 0.2 y + 0.05 on [−1, 1]² at 5 mm (exact under bilinear interpolation).
Heightmap Plane() {
  Heightmap m(-1, -1, 0.005, 401, 401);
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) {
      const Eigen::Vector2d p = m.NodePosition(ix, iy);
      m.at(ix, iy) = 0.3 * p.x() - 0.2 * p.y() + 0.05;
    }
  }
  return m;
}

TEST(LocalFeatureTest, TheGridIs29By16At12MmCentredOnTheOrigin) {
  EXPECT_EQ(kFeatureSize, 464);
  EXPECT_NEAR(FeaturePoint(0).x(), -0.168, 1e-12);
  EXPECT_NEAR(FeaturePoint(0).y(), -0.09, 1e-12);
  EXPECT_NEAR(FeaturePoint(kFeatureSize - 1).x(), 0.168, 1e-12);
  EXPECT_NEAR(FeaturePoint(kFeatureSize - 1).y(), 0.09, 1e-12);
  // x fastest.
  EXPECT_NEAR(FeaturePoint(1).x() - FeaturePoint(0).x(), kFeatureSpacing, 1e-12);
  EXPECT_NEAR(FeaturePoint(kFeatureNx).y() - FeaturePoint(0).y(), kFeatureSpacing, 1e-12);
}

TEST(LocalFeatureTest, APlaneGivesItsHandComputedHeightsMinusTheirMean) {
  const Heightmap m = Plane();
  const double x = 0.2, y = -0.1, yaw = 0.7;
  Feature f;
  const double mean = SampleFeature(m, x, y, yaw, &f);
  // The grid is symmetric about the origin, so the mean is the plane's height there.
  EXPECT_NEAR(mean, 0.3 * x - 0.2 * y + 0.05, 1e-12);
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (int i = 0; i < kFeatureSize; ++i) {
    const Eigen::Vector2d p = FeaturePoint(i);
    const double wx = c * p.x() - s * p.y(), wy = s * p.x() + c * p.y();
    ASSERT_NEAR(f[i], 0.3 * wx - 0.2 * wy, 1e-12) << i;
  }
  EXPECT_NEAR(f.sum(), 0.0, 1e-12);
  EXPECT_TRUE(FeatureInside(m, x, y, yaw));
}

TEST(LocalFeatureTest, AStepUpTurnsWithTheFrame) {
  // Flat with a 5 cm step up for x > 0.
  Heightmap m(-1, -1, 0.005, 401, 401);
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) m.at(ix, iy) = m.NodePosition(ix, iy).x() > 0 ? 0.05 : 0;
  }
  Feature ahead, behind;
  SampleFeature(m, 0, 0, 0, &ahead);                  // the step ahead of the frame
  SampleFeature(m, 0, 0, std::numbers::pi, &behind);  // the same place facing back
  EXPECT_GT(ahead[kFeatureSize - 1], 0.02);           // front-left corner is high
  EXPECT_LT(behind[kFeatureSize - 1], -0.02);         // now it is low
  // Facing back, sample (ix, iy) sees what sample (28 − ix, 15 − iy) saw facing ahead.
  for (int iy = 0; iy < kFeatureNy; ++iy) {
    for (int ix = 0; ix < kFeatureNx; ++ix) {
      const int mirrored = (kFeatureNy - 1 - iy) * kFeatureNx + (kFeatureNx - 1 - ix);
      ASSERT_NEAR(behind[iy * kFeatureNx + ix], ahead[mirrored], 1e-9) << ix << ", " << iy;
    }
  }
}

TEST(LocalFeatureTest, FeaturesOnGridKeepOnlyWindowsOnTheTerrain) {
  Heightmap m(0, 0, 0.01, 61, 31);               // 0.6 m × 0.3 m
  EXPECT_FALSE(FeatureInside(m, 0.1, 0.15, 0));  // the window reaches x < 0
  EXPECT_TRUE(FeatureInside(m, 0.3, 0.15, 0));
  EXPECT_FALSE(FeatureInside(m, 0.3, 0.15, std::numbers::pi / 2));  // 0.336 m across 0.3 m
  const Eigen::MatrixXd f = FeaturesOnGrid(m, 0.05);
  EXPECT_EQ(f.rows(), kFeatureSize);
  // x in {0.2, 0.25, 0.3, 0.35, 0.4} (0.168 from either end), y in {0.1, 0.15, 0.2} (0.09).
  EXPECT_EQ(f.cols(), 5 * 3);
}

// The grid is counted, not stepped: far from the origin, where x + 0.05 == x, it still ends.
TEST(LocalFeatureTest, TheGridOfOriginsIsCountedAlsoFarFromTheOrigin) {
  const Heightmap m(0, 0, 0.01, 61, 31);
  const GridSize g = OriginGrid(m, 0.05);
  EXPECT_EQ(g.nx, 13u);  // 0, 0.05, ..., 0.6
  EXPECT_EQ(g.ny, 7u);   // 0, 0.05, ..., 0.3
  EXPECT_EQ(g.count(), 13u * 7u);
  // 2 m across, which at 1e17 m (a double's spacing there is 16 m) is no distance at all.
  const Heightmap far(1e17, 1e17, 1.0, 3, 3);
  const GridSize f = OriginGrid(far, 0.05);
  EXPECT_GE(f.nx, 1u);
  EXPECT_LE(f.nx, 41u);
  EXPECT_LE(static_cast<std::size_t>(FeaturesOnGrid(far, 0.05).cols()), f.count());
}

}  // namespace
}  // namespace trajlib::dog::transfer
