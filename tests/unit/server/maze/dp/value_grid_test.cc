// Tests of the state grid and its multilinear interpolation.
#include "server/maze/dp/value_grid.h"

#include <gtest/gtest.h>

#include <string>

namespace trajlib::maze::dp {
namespace {

TEST(ValueGridTest, ThesisBoardHasAbout380kStates) {
  const ValueGrid g = ValueGrid::Create(0.289, 0.184).value();
  EXPECT_EQ(g.nx(), 96);
  EXPECT_EQ(g.ny(), 61);
  EXPECT_EQ(g.nvx(), 8);
  EXPECT_EQ(g.nvy(), 8);
  EXPECT_EQ(g.size(), 374784u);
  EXPECT_NEAR(g.spacing(2), 0.0125, 1e-12);
}

TEST(ValueGridTest, IndexAndStateRoundTrip) {
  const ValueGrid g = ValueGrid::Create(0.05, 0.03).value();
  for (uint32_t i = 0; i < g.size(); i += 7) {
    const auto c = g.Coordinates(i);
    EXPECT_EQ(g.Index(c[0], c[1], c[2], c[3]), i);
    EXPECT_EQ(g.Nearest(g.StateOf(i)), i);
  }
  const MazeState s = g.StateOf(g.Index(0, 0, 0, 0));
  EXPECT_NEAR(s.position.x(), 0.0015, 1e-4);
  EXPECT_NEAR(s.velocity.x(), -0.04375, 1e-12);
}

TEST(ValueGridTest, InterpolationIsExactAtNodes) {
  const ValueGrid g = ValueGrid::Create(0.03, 0.021).value();
  std::vector<float> v(g.size());
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>((i * 7919) % 1000) - 500.0f;
  for (uint32_t i = 0; i < g.size(); ++i) {
    EXPECT_FLOAT_EQ(g.Interpolate(v, g.Locate(g.StateOf(i))), v[i]) << i;
  }
}

TEST(ValueGridTest, InterpolationIsLinearBetweenNodes) {
  const ValueGrid g = ValueGrid::Create(0.03, 0.021).value();
  // A function multilinear in the four coordinates is reproduced everywhere in the box.
  auto f = [](const MazeState& s) {
    return 3.0 + 100 * s.position.x() - 50 * s.position.y() + 20 * s.velocity.x() +
           7 * s.velocity.y() + 1000 * s.position.x() * s.velocity.y();
  };
  std::vector<float> v(g.size());
  for (uint32_t i = 0; i < g.size(); ++i) v[i] = static_cast<float>(f(g.StateOf(i)));
  MazeState a = g.StateOf(g.Index(2, 3, 1, 4));
  MazeState b = g.StateOf(g.Index(3, 4, 2, 5));
  for (double t : {0.1, 0.25, 0.5, 0.9}) {
    MazeState s;
    s.position = a.position + t * (b.position - a.position);
    s.velocity = a.velocity + (1 - t) * (b.velocity - a.velocity);
    EXPECT_NEAR(g.Interpolate(v, g.Locate(s)), f(s), 1e-4) << t;
  }
  // Halfway between two nodes along dx: the mean.
  MazeState m = g.StateOf(g.Index(1, 1, 3, 3));
  m.velocity.x() += 0.5 * g.spacing(2);
  EXPECT_NEAR(g.Interpolate(v, g.Locate(m)),
              0.5 * (v[g.Index(1, 1, 3, 3)] + v[g.Index(1, 1, 4, 3)]), 1e-4);
}

TEST(ValueGridTest, CornersWeightsSumToOne) {
  const ValueGrid g = ValueGrid::Create(0.03, 0.021).value();
  MazeState s;
  s.position = {0.0123, 0.0071};
  s.velocity = {0.013, -0.022};
  std::array<uint32_t, 16> idx{};
  std::array<float, 16> w{};
  g.Corners(g.Locate(s), &idx, &w);
  float sum = 0;
  for (float x : w) sum += x;
  EXPECT_NEAR(sum, 1.0f, 1e-6);
  for (uint32_t i : idx) EXPECT_LT(i, g.size());
}

TEST(ValueGridTest, OutsideStatesAreClamped) {
  const ValueGrid g = ValueGrid::Create(0.03, 0.021).value();
  std::vector<float> v(g.size(), 0.0f);
  v[g.Index(g.nx() - 1, 0, g.nvx() - 1, 0)] = 5.0f;
  MazeState s = g.StateOf(g.Index(g.nx() - 1, 0, g.nvx() - 1, 0));
  s.position.x() += 1.0;
  s.velocity.x() = 3.0;  // far above max_speed
  s.position.y() = -1.0;
  EXPECT_FLOAT_EQ(g.Interpolate(v, g.Locate(s)), 5.0f);
}

TEST(ValueGridTest, BadSizesAreRefused) {
  auto expect_refused = [](const StatusOr<ValueGrid>& grid, const std::string& message) {
    EXPECT_EQ(grid.status().code(), StatusCode::kInvalidArgument) << message;
    EXPECT_EQ(grid.status().message(), message);
  };
  expect_refused(ValueGrid::Create(0.0, 0.1),
                 "ValueGrid: extents and resolutions must be positive");
  expect_refused(ValueGrid::Create(0.003, 0.1),
                 "ValueGrid: need 2 to 10^6 cells per axis");  // one cell
  GridResolution r;
  r.velocity = -1;
  expect_refused(ValueGrid::Create(0.1, 0.1, r),
                 "ValueGrid: extents and resolutions must be positive");
}

}  // namespace
}  // namespace trajlib::maze::dp
