// Tests of drivers/maze/rig/camera.h.
#include "drivers/maze/rig/camera.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::maze::rig {
namespace {

constexpr double kPeriod = 1.0 / 30.0;

// Records a ball that jumps from x = 0 to x = 0.01 at t = 0.5 s, every ms, and takes frames.
std::vector<double> StepResponse(double latency) {
  CameraOptions o;
  o.noise = 0;
  o.latency = latency;
  Camera cam = Camera::Create(o).value();
  cam.Reset(0, {0, 0});
  std::vector<double> frames;
  int next = 1;
  for (int ms = 1; ms <= 1000; ++ms) {
    const double t = ms * 1e-3;
    cam.Record(t, {t >= 0.5 ? 0.01 : 0.0, 0});
    if (t + 1e-12 >= next * kPeriod) {
      frames.push_back(cam.Frame(next * kPeriod).position.x());
      ++next;
    }
  }
  return frames;
}

TEST(CameraTest, AStepChangeShowsUpOneFrameLate) {
  const std::vector<double> now = StepResponse(0);
  const std::vector<double> late = StepResponse(0.033);
  ASSERT_EQ(now.size(), late.size());
  size_t first_now = 0, first_late = 0;
  while (first_now < now.size() && now[first_now] < 0.005) ++first_now;
  while (first_late < late.size() && late[first_late] < 0.005) ++first_late;
  ASSERT_LT(first_late, late.size());
  EXPECT_EQ(first_late, first_now + 1);
}

TEST(CameraTest, VelocityIsTheDifferenceOfTheLastTwoFrames) {
  CameraOptions o;
  o.noise = 0;
  o.latency = 0;
  Camera cam = Camera::Create(o).value();
  cam.Reset(0, {0, 0});
  cam.Record(kPeriod, {0.003, -0.001});
  const MazeState s = cam.Frame(kPeriod);
  EXPECT_NEAR(s.velocity.x(), 0.003 / kPeriod, 1e-9);
  EXPECT_NEAR(s.velocity.y(), -0.001 / kPeriod, 1e-9);
}

TEST(CameraTest, SameSeedSameNoiseAndItsSpreadIsTheOption) {
  CameraOptions o;
  o.noise = 0.0005;
  o.seed = 7;
  Camera a = Camera::Create(o).value(), b = Camera::Create(o).value();
  o.seed = 8;
  Camera c = Camera::Create(o).value();
  a.Reset(0, {0.1, 0.1});
  b.Reset(0, {0.1, 0.1});
  c.Reset(0, {0.1, 0.1});
  double sum2 = 0;
  bool differs = false;
  const int n = 2000;
  for (int k = 1; k <= n; ++k) {
    const double t = k * kPeriod;
    a.Record(t, {0.1, 0.1});
    b.Record(t, {0.1, 0.1});
    c.Record(t, {0.1, 0.1});
    const Eigen::Vector2d pa = a.Frame(t).position, pb = b.Frame(t).position;
    EXPECT_EQ(pa, pb);
    differs = differs || c.Frame(t).position != pa;
    sum2 += (pa - Eigen::Vector2d(0.1, 0.1)).squaredNorm();
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(std::sqrt(sum2 / (2 * n)), 0.0005, 0.00005);
}

TEST(CameraTest, BadOptionsAreRejected) {
  CameraOptions o;
  o.latency = -1;
  EXPECT_FALSE(ValidateCameraOptions(o).ok());
  const StatusOr<Camera> refused = Camera::Create(o);
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(refused.status().message(), "camera latency must be finite and not negative");
  EXPECT_EQ(refused.status(), ValidateCameraOptions(o));
  o = CameraOptions{};
  o.period = 0;
  EXPECT_FALSE(ValidateCameraOptions(o).ok());
  o = CameraOptions{};
  o.noise = std::nan("");
  EXPECT_FALSE(ValidateCameraOptions(o).ok());
}

}  // namespace
}  // namespace trajlib::maze::rig
