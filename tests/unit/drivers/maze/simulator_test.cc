// Tests of the marble maze simulator: friction, restitution, tunnelling, holes, goal, noise.
#include "drivers/maze/simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/maze_layouts.h"

namespace trajlib::maze {
namespace {

Layout TestLayout() { return trajlib::testing::OneWallBoard(); }

SimParams Frictionless() {
  SimParams p;
  p.friction = 0;
  return p;
}

MazeState At(double x, double y, double dx = 0, double dy = 0) {
  MazeState s;
  s.position = Eigen::Vector2d(x, y);
  s.velocity = Eigen::Vector2d(dx, dy);
  return s;
}

TEST(MazeSimulatorTest, ConstantForceAcceleratesAgainstFriction) {
  MazeSimulator sim(TestLayout(), SimParams{});
  MazeState s = At(0.02, 0.1);
  const Eigen::Vector2d f(0.0, 0.007);
  for (int i = 0; i < 6; ++i) s = sim.Step(s, f).state;  // 0.2 s
  const double a = (0.007 - 0.02 * 0.0084 * 9.81) / 0.0084;
  EXPECT_NEAR(s.velocity.y(), a * 0.2, 1e-9);
  EXPECT_NEAR(s.position.y(), 0.1 + 0.5 * a * 0.04, 1e-9);
  EXPECT_NEAR(s.position.x(), 0.02, 1e-12);
}

TEST(MazeSimulatorTest, FrictionStopsAnUntouchedMarble) {
  MazeSimulator sim(TestLayout(), SimParams{});
  MazeState s = At(0.02, 0.02, 0.1, 0.0);
  for (int i = 0; i < 60; ++i) s = sim.Step(s, Eigen::Vector2d::Zero()).state;
  EXPECT_EQ(s.velocity.norm(), 0.0);
  // v^2 / (2 mu g)
  EXPECT_NEAR(s.position.x() - 0.02, 0.01 / (2 * 0.02 * 9.81), 1e-6);
  // A force below static friction does not move it.
  const MazeState r = sim.Step(s, Eigen::Vector2d(0.001, 0.0)).state;
  EXPECT_EQ(r.position, s.position);
}

TEST(MazeSimulatorTest, WallHitReversesNormalVelocityWithRestitution) {
  MazeSimulator sim(TestLayout(), Frictionless());
  MazeState s = At(0.12, 0.1, 0.3, 0.05);
  int hits = 0;
  for (int i = 0; i < 10 && hits == 0; ++i) {
    const StepResult r = sim.Step(s, Eigen::Vector2d::Zero());
    hits = r.wall_hits;
    s = r.state;
  }
  ASSERT_EQ(hits, 1);
  EXPECT_NEAR(s.velocity.x(), -0.7 * 0.3, 1e-9);
  EXPECT_NEAR(s.velocity.y(), 0.05, 1e-9);  // tangential unchanged
  EXPECT_LT(s.position.x(), 0.15 - TestLayout().contact_distance() + 1e-9);
}

TEST(MazeSimulatorTest, NoTunnellingAtAnySpeed) {
  // The wall divides the board: nothing may ever reach the right half.
  Layout layout = TestLayout();
  layout.walls[0] = {Eigen::Vector2d(0.15, 0.0), Eigen::Vector2d(0.15, 0.2)};
  MazeSimulator sim(layout, Frictionless());
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> y(0.06, 0.14), speed(0.5, 50.0), angle(-1.2, 1.2);
  for (int trial = 0; trial < 2000; ++trial) {
    const double a = angle(rng), v = speed(rng);
    MazeState s = At(0.10, y(rng), v * std::cos(a), v * std::sin(a));
    for (int i = 0; i < 5; ++i) {
      const StepResult r = sim.Step(s, Eigen::Vector2d::Zero());
      s = r.state;
      // Never past the wall's contact zone, never off the board.
      ASSERT_LT(s.position.x(), 0.15 - layout.contact_distance() + 1e-7)
          << "trial " << trial << " step " << i;
      ASSERT_GE(s.position.x(), layout.ball_radius - 1e-7);  // edges are faces
      ASSERT_LE(s.position.y(), layout.height - layout.ball_radius + 1e-7);
      ASSERT_GE(s.position.y(), layout.ball_radius - 1e-7);
      if (r.event != MazeEvent::kNone) break;
    }
  }
}

TEST(MazeSimulatorTest, PushedIntoAWallItSlidesAlongIt) {
  const Layout layout = TestLayout();
  MazeSimulator sim(layout, SimParams{});
  MazeState s = At(0.15 - layout.contact_distance() - 0.0001, 0.07);
  const Eigen::Vector2d f(0.005, 0.005);  // into the wall and up
  for (int i = 0; i < 10; ++i) s = sim.Step(s, f).state;
  EXPECT_GT(s.position.y(), 0.08);
  EXPECT_LE(s.position.x(), 0.15 - layout.contact_distance() + 1e-7);
  EXPECT_GT(s.position.x(), 0.15 - layout.contact_distance() - 0.001);
}

TEST(MazeSimulatorTest, HoleTakesTheMarbleWhenItsCentreEnters) {
  MazeSimulator sim(TestLayout(), Frictionless());
  // Passing 8 mm from the hole's centre (radius 7.5 mm): the ball overlaps, but its centre
  // stays out.
  MazeState s = At(0.02, 0.158, 0.2, 0.0);
  for (int i = 0; i < 10; ++i) {
    const StepResult r = sim.Step(s, Eigen::Vector2d::Zero());
    ASSERT_EQ(r.event, MazeEvent::kNone);
    s = r.state;
  }
  // Heading for the centre: taken, with the position where it entered.
  s = At(0.02, 0.15, 0.2, 0.0);
  StepResult r;
  for (int i = 0; i < 10; ++i) {
    r = sim.Step(s, Eigen::Vector2d::Zero());
    if (r.event != MazeEvent::kNone) break;
    s = r.state;
  }
  ASSERT_EQ(r.event, MazeEvent::kHole);
  EXPECT_EQ(r.hole, 0);
  EXPECT_NEAR((r.state.position - Eigen::Vector2d(0.05, 0.15)).norm(), 0.0075, 1e-9);
}

TEST(MazeSimulatorTest, GoalIsReachedWhenItsCentreEntersTheZone) {
  MazeSimulator sim(TestLayout(), Frictionless());
  MazeState s = At(0.20, 0.15, 0.3, 0.0);
  StepResult r;
  for (int i = 0; i < 20; ++i) {
    r = sim.Step(s, Eigen::Vector2d::Zero());
    if (r.event != MazeEvent::kNone) break;
    s = r.state;
  }
  ASSERT_EQ(r.event, MazeEvent::kGoal);
  EXPECT_NEAR((r.state.position - Eigen::Vector2d(0.25, 0.15)).norm(), 0.008, 1e-9);
}

TEST(MazeSimulatorTest, NoiseIsSeededAndScalesWithSpeed) {
  SimParams p;
  p.noise = 0.01;
  MazeSimulator sim(TestLayout(), p);
  std::mt19937_64 a(3), b(3), c(4);
  const MazeState moving = At(0.05, 0.1, 0.1, 0.0);
  const MazeState r1 = sim.Step(moving, Eigen::Vector2d::Zero(), &a).state;
  const MazeState r2 = sim.Step(moving, Eigen::Vector2d::Zero(), &b).state;
  const MazeState r3 = sim.Step(moving, Eigen::Vector2d::Zero(), &c).state;
  const MazeState clean = sim.Step(moving, Eigen::Vector2d::Zero(), nullptr).state;
  EXPECT_EQ(r1.position, r2.position);
  EXPECT_NE(r1.position, r3.position);
  EXPECT_NE(r1.position, clean.position);
  // At rest the noise is zero.
  const MazeState rest = At(0.05, 0.1);
  EXPECT_EQ(sim.Step(rest, Eigen::Vector2d::Zero(), &a).state.position, rest.position);
}

TEST(MazeSimulatorTest, DriverIsTheSimulatorWithItsOwnGenerator) {
  SimParams p;
  p.noise = 0.02;
  SimulatorDriver d1(TestLayout(), p, 11), d2(TestLayout(), p, 11);
  d1.Reset(At(0.05, 0.05));
  d2.Reset(At(0.05, 0.05));
  for (int i = 0; i < 30; ++i) {
    const StepResult a = d1.Step(Eigen::Vector2d(0.007, 0.0035));
    const StepResult b = d2.Step(Eigen::Vector2d(0.007, 0.0035));
    ASSERT_EQ(a.state.position, b.state.position);
    if (a.event != MazeEvent::kNone) break;
  }
  EXPECT_DOUBLE_EQ(d1.period(), 1.0 / 30.0);
}

}  // namespace
}  // namespace trajlib::maze
