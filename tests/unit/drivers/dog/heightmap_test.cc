// Tests of heightmaps: interpolation at and between nodes, clamping, normals, checks.
#include "drivers/dog/heightmap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace trajlib::dog {
namespace {

Heightmap Ramp() {
  // h = 0.1 x + 0.2 y + 0.01 x y on a 5 x 4 grid at 0.05 m from (−0.1, 0.2).
  Heightmap m(-0.1, 0.2, 0.05, 5, 4);
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) {
      const Eigen::Vector2d p = m.NodePosition(ix, iy);
      m.at(ix, iy) = 0.1 * p.x() + 0.2 * p.y() + 0.01 * p.x() * p.y();
    }
  }
  return m;
}

TEST(HeightmapTest, LayoutIsRowMajorWithXFastest) {
  Heightmap m(0, 0, 0.1, 3, 2);
  m.at(2, 1) = 7;
  EXPECT_EQ(m.heights()[1 * 3 + 2], 7);
  EXPECT_DOUBLE_EQ(m.x_max(), 0.2);
  EXPECT_DOUBLE_EQ(m.y_max(), 0.1);
}

TEST(HeightmapTest, ExactAtNodes) {
  const Heightmap m = Ramp();
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) {
      const Eigen::Vector2d p = m.NodePosition(ix, iy);
      EXPECT_DOUBLE_EQ(m.Height(p), m.at(ix, iy)) << ix << "," << iy;
    }
  }
}

TEST(HeightmapTest, LinearBetweenNodes) {
  const Heightmap m = Ramp();
  // Along a grid line the interpolant is linear between the two nodes.
  const Eigen::Vector2d a = m.NodePosition(1, 2), b = m.NodePosition(2, 2);
  for (double t : {0.1, 0.25, 0.5, 0.9}) {
    EXPECT_NEAR(m.Height(a + t * (b - a)), (1 - t) * m.at(1, 2) + t * m.at(2, 2), 1e-14);
  }
  // Inside a cell it is the bilinear function, which reproduces x y exactly.
  const double x = -0.03, y = 0.27;
  EXPECT_NEAR(m.Height(x, y), 0.1 * x + 0.2 * y + 0.01 * x * y, 1e-14);
}

TEST(HeightmapTest, ClampsOutsideAndReportsContainment) {
  const Heightmap m = Ramp();
  EXPECT_TRUE(m.Contains(-0.1, 0.2));
  EXPECT_TRUE(m.Contains(0.1, 0.35));
  EXPECT_FALSE(m.Contains(-0.11, 0.3));
  EXPECT_FALSE(m.Contains(0.0, 0.36));
  EXPECT_DOUBLE_EQ(m.Height(-5, -5), m.at(0, 0));
  EXPECT_DOUBLE_EQ(m.Height(5, 5), m.at(4, 3));
  EXPECT_DOUBLE_EQ(m.Height(0.0, 5), m.Height(0.0, m.y_max()));
  EXPECT_EQ(m.NearestNode(0.026, 9), Eigen::Vector2i(3, 3));
}

TEST(HeightmapTest, NormalsOfASlope) {
  // A plane rising 0.3 in x and falling 0.1 in y.
  Heightmap m(0, 0, 0.01, 30, 20);
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) {
      const Eigen::Vector2d p = m.NodePosition(ix, iy);
      m.at(ix, iy) = 0.3 * p.x() - 0.1 * p.y();
    }
  }
  const Eigen::Vector3d expected = Eigen::Vector3d(-0.3, 0.1, 1).normalized();
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.1, 0.1), Eigen::Vector2d(0.0, 0.0),
                                   Eigen::Vector2d(0.29, 0.19), Eigen::Vector2d(0.123, 0.077)}) {
    EXPECT_LT((m.Normal(p.x(), p.y()) - expected).norm(), 1e-12) << p.transpose();
  }
  const Eigen::Vector3d flat = Heightmap(0, 0, 0.01, 4, 4, 0.2).Normal(0.01, 0.02);
  EXPECT_EQ(flat, Eigen::Vector3d::UnitZ());
}

TEST(HeightmapTest, MinMax) {
  const Heightmap m = Ramp();
  EXPECT_DOUBLE_EQ(m.MinHeight(), m.at(0, 0));
  EXPECT_DOUBLE_EQ(m.MaxHeight(), m.at(4, 3));
}

TEST(HeightmapTest, ValidateRejectsBadNumbers) {
  EXPECT_TRUE(Ramp().Validate().ok());
  Heightmap m = Ramp();
  m.at(3, 2) = std::numeric_limits<double>::quiet_NaN();
  const Status s = m.Validate("scan.pcd");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("scan.pcd"), std::string::npos);
  EXPECT_NE(s.message().find("(3, 2)"), std::string::npos) << s.message();
  EXPECT_FALSE(Heightmap(0, 0, 0.0, 2, 2).Validate().ok());
  EXPECT_FALSE(Heightmap(0, 0, -0.1, 2, 2).Validate().ok());
  EXPECT_FALSE(Heightmap().Validate().ok());
}

}  // namespace
}  // namespace trajlib::dog
