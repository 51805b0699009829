// Tests of drivers/maze/rig/maze_rig.h: the MuJoCo hardware stand-in.
#include "drivers/maze/rig/maze_rig.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::maze::rig {
namespace {

constexpr double kG = 9.81, kMass = 0.0084, kR = 0.00635, kWallR = 0.0025;

// A 0.2 x 0.1 m board; `wall` adds one across it at x = 0.1.
Layout Board(bool wall, bool hole, Eigen::Vector2d goal = {0.19, 0.09}) {
  Layout l;
  l.name = "test";
  l.width = 0.2;
  l.height = 0.1;
  l.ball_radius = kR;
  l.wall_radius = kWallR;
  if (wall) l.walls.push_back(Wall{{0.1, 0.0}, {0.1, 0.1}});
  if (hole) l.holes.push_back(Hole{{0.15, 0.05}, 0.0075});
  l.start = {0.05, 0.05};
  l.goal_center = goal;
  l.goal_radius = 0.008;
  return l;
}

RigOptions Exact() {
  RigOptions o;
  o.camera.noise = 0;
  o.camera.latency = 0;
  return o;
}

std::unique_ptr<MazeRig> Make(const Layout& l, const RigOptions& o) {
  auto r = MazeRig::Create(l, o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? std::move(*r) : nullptr;
}

MazeState At(double x, double y, double vx = 0, double vy = 0) {
  MazeState s;
  s.position = {x, y};
  s.velocity = {vx, vy};
  return s;
}

TEST(MazeRigTest, LevelBoardKeepsTheBallAtRest) {
  auto rig = Make(Board(false, false), Exact());
  ASSERT_NE(rig, nullptr);
  for (int k = 0; k < 60; ++k) {
    const StepResult r = rig->Step({0, 0});
    ASSERT_EQ(r.event, MazeEvent::kNone);
  }
  EXPECT_LT((rig->true_state().position - Eigen::Vector2d(0.05, 0.05)).norm(), 1e-4);
  EXPECT_LT(rig->true_state().velocity.norm(), 1e-3);
}

// Acceleration between frames 6 and 18 (0.2-0.6 s; the servo has settled), from the true state.
Eigen::Vector2d Acceleration(MazeRig& rig, const Eigen::Vector2d& force, const MazeState& start) {
  rig.Reset(start);
  Eigen::Vector2d v0(0, 0);
  double t0 = 0;
  for (int k = 0; k < 18; ++k) {
    EXPECT_EQ(rig.Step(force).event, MazeEvent::kNone);
    if (k == 5) {
      v0 = rig.true_state().velocity;
      t0 = rig.time();
    }
  }
  return (rig.true_state().velocity - v0) / (rig.time() - t0);
}

TEST(MazeRigTest, ConstantTiltAcceleratesAtFiveSeventhsOfGSinTheta) {
  RigOptions o = Exact();
  o.physics.rolling_resistance = 0;
  o.conversion = TiltConversion::kSlidingBlock;
  Layout l = Board(false, false);
  l.width = 1.0;
  l.height = 1.0;
  auto rig = Make(l, o);
  ASSERT_NE(rig, nullptr);
  for (const Eigen::Vector2d& f :
       {Eigen::Vector2d(0.004, 0), Eigen::Vector2d(0, -0.006), Eigen::Vector2d(-0.003, 0.003)}) {
    const Eigen::Vector2d a = Acceleration(*rig, f, At(0.5, 0.5));
    const Eigen::Vector2d expected = 5.0 / 7.0 * BoardGravity(rig->tilt(), kG);
    EXPECT_NEAR(a.norm() / expected.norm(), 1.0, 0.03) << f.transpose();
    // Along the force: the sliding block's f / m, cut to 5/7 by the rolling.
    EXPECT_GT(a.normalized().dot(f.normalized()), std::cos(0.02)) << a.transpose();
    EXPECT_NEAR(a.norm(), 5.0 / 7.0 * f.norm() / kMass, 0.03 * f.norm() / kMass);
  }
}

TEST(MazeRigTest, RollingBallConversionReproducesThePlannedAcceleration) {
  RigOptions o = Exact();
  o.physics.rolling_resistance = 0;
  o.conversion = TiltConversion::kRollingBall;
  Layout l = Board(false, false);
  l.width = 1.0;
  l.height = 1.0;
  auto rig = Make(l, o);
  ASSERT_NE(rig, nullptr);
  const Eigen::Vector2d f(0.0035, 0.0035);
  const Eigen::Vector2d a = Acceleration(*rig, f, At(0.3, 0.3));
  EXPECT_TRUE(a.isApprox(f / kMass, 0.03)) << a.transpose();
}

TEST(MazeRigTest, BallBouncesFromAWallAndNeverPassesThrough) {
  auto rig = Make(Board(true, false), Exact());
  ASSERT_NE(rig, nullptr);
  const double contact_x = 0.1 - kR - kWallR;
  // 1 m/s, faster than any planned motion, straight at the wall.
  rig->Reset(At(0.05, 0.05, 1.0, 0));
  int hits = 0;
  bool reversed = false;
  for (int k = 0; k < 60; ++k) {
    const StepResult r = rig->Step({0, 0});
    hits += r.wall_hits;
    const MazeState s = rig->true_state();
    ASSERT_LT(s.position.x(), contact_x + 0.0005) << "frame " << k;
    if (hits > 0 && s.velocity.x() < -0.05) reversed = true;
  }
  EXPECT_GE(hits, 1);
  EXPECT_TRUE(reversed);
}

TEST(MazeRigTest, BallPushedIntoAWallStopsAtIt) {
  auto rig = Make(Board(true, false), Exact());
  ASSERT_NE(rig, nullptr);
  for (int k = 0; k < 90; ++k) rig->Step({0.005, 0});
  const MazeState s = rig->true_state();
  EXPECT_NEAR(s.position.x(), 0.1 - kR - kWallR, 0.0005);
  EXPECT_LT(s.velocity.norm(), 0.005);
}

TEST(MazeRigTest, HoleTakesTheBallWhenItsCentreEnters) {
  auto rig = Make(Board(false, true), Exact());
  ASSERT_NE(rig, nullptr);
  StepResult r;
  int k = 0;
  for (; k < 90 && r.event == MazeEvent::kNone; ++k) r = rig->Step({0.004, 0});
  ASSERT_EQ(r.event, MazeEvent::kHole);
  EXPECT_EQ(r.hole, 0);
  EXPECT_LT((r.state.position - Eigen::Vector2d(0.15, 0.05)).norm(), 0.0075);
  EXPECT_GT((r.state.position - Eigen::Vector2d(0.15, 0.05)).norm(), 0.0075 - 0.002);
  // The marble is gone until Reset.
  const StepResult again = rig->Step({-0.004, 0});
  EXPECT_EQ(again.event, MazeEvent::kHole);
  rig->Reset(At(0.05, 0.05));
  EXPECT_EQ(rig->Step({0, 0}).event, MazeEvent::kNone);
}

TEST(MazeRigTest, GoalIsReachedWhenTheCentreEntersTheZone) {
  auto rig = Make(Board(false, false, {0.15, 0.05}), Exact());
  ASSERT_NE(rig, nullptr);
  StepResult r;
  for (int k = 0; k < 90 && r.event == MazeEvent::kNone; ++k) r = rig->Step({0.004, 0});
  ASSERT_EQ(r.event, MazeEvent::kGoal);
  EXPECT_EQ(r.hole, -1);
  EXPECT_LT((r.state.position - Eigen::Vector2d(0.15, 0.05)).norm(), 0.008);
}

// Frames of a roll from rest under +x, with the given camera latency and no noise.
std::vector<Eigen::Vector2d> Frames(double latency) {
  RigOptions o = Exact();
  o.camera.latency = latency;
  auto rig = Make(Board(false, false), o);
  std::vector<Eigen::Vector2d> out;
  for (int k = 0; k < 20; ++k) out.push_back(rig->Step({0.003, 0.001}).state.position);
  return out;
}

TEST(MazeRigTest, CameraReportsOneFrameLateAtTheDefaultLatency) {
  const std::vector<Eigen::Vector2d> now = Frames(0);
  const std::vector<Eigen::Vector2d> one = Frames(1.0 / 30.0);
  const std::vector<Eigen::Vector2d> dflt = Frames(RigOptions{}.camera.latency);
  for (size_t k = 1; k < now.size(); ++k) {
    EXPECT_LT((one[k] - now[k - 1]).norm(), 1e-9) << k;
    EXPECT_LT((dflt[k] - now[k - 1]).norm(), 5e-5) << k;  // 0.3 ms of motion
  }
  EXPECT_GT((now.back() - now.front()).norm(), 0.01);  // it did move
}

TEST(MazeRigTest, SameSeedSameRunOtherSeedOtherNoise) {
  RigOptions o;  // default noise and latency
  o.camera.seed = 42;
  auto a = Make(Board(false, false), o);
  auto b = Make(Board(false, false), o);
  o.camera.seed = 43;
  auto c = Make(Board(false, false), o);
  bool differs = false;
  for (int k = 0; k < 30; ++k) {
    const Eigen::Vector2d f(0.002, 0.001);
    const MazeState sa = a->Step(f).state, sb = b->Step(f).state, sc = c->Step(f).state;
    EXPECT_EQ(sa.position, sb.position);
    EXPECT_EQ(sa.velocity, sb.velocity);
    differs = differs || sa.position != sc.position;
    EXPECT_LT((sa.position - a->true_state().position).norm(), 0.01);
  }
  EXPECT_TRUE(differs);
}

TEST(MazeRigTest, ServosMoveNoFasterThanTheirSpeed) {
  RigOptions o = Exact();
  o.servo_speed = 1.0;          // rad/s
  o.servo_acceleration = 1000;  // not the limit here
  auto rig = Make(Board(false, false), o);
  ASSERT_NE(rig, nullptr);
  rig->Step({0.01, 0});
  EXPECT_GT(rig->tilt_target().about_y, 0.1);
  EXPECT_LT(rig->tilt().about_y, 1.0 / 30.0 + 1e-3);
  EXPECT_GT(rig->tilt().about_y, 0.5 / 30.0);
}

TEST(MazeRigTest, ServosAccelerateNoFasterThanTheirLimit) {
  RigOptions o = Exact();
  o.servo_acceleration = 10;  // rad/s^2
  auto rig = Make(Board(false, false), o);
  ASSERT_NE(rig, nullptr);
  rig->Step({0, 0.007});
  const double bound = 0.5 * 10 / (30.0 * 30.0);
  EXPECT_LT(std::abs(rig->tilt().about_x), bound + 1e-4);
  EXPECT_GT(std::abs(rig->tilt().about_x), 0.3 * bound);
  EXPECT_LT(rig->tilt().about_x, 0);  // +y force lowers the +y side
}

TEST(MazeRigTest, CreateRejectsBadOptions) {
  RigOptions o;
  o.servo_speed = 0;
  EXPECT_EQ(MazeRig::Create(Board(false, false), o).status().code(), StatusCode::kInvalidArgument);
  o = RigOptions{};
  o.camera.latency = -0.1;
  EXPECT_EQ(MazeRig::Create(Board(false, false), o).status().code(), StatusCode::kInvalidArgument);
  o = RigOptions{};
  o.max_tilt = 2;
  EXPECT_FALSE(MazeRig::Create(Board(false, false), o).ok());
}

}  // namespace
}  // namespace trajlib::maze::rig
