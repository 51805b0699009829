// Tests of appendix A step execution with perfect tracking (no simulator): body targets inside
// the support triangles, flight feet above the terrain, joint commands reaching their targets,
// and the flight slowing down for a foot that stays low.
#include "drivers/dog/sim/step_execution.h"

#include <gtest/gtest.h>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/sim/crawl_gait.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog::sim {
namespace {

struct Start {
  Eigen::Isometry3d trunk;
  Vector12d feet;
};

Start HomeOn(const Heightmap& terrain, double x, double y) {
  Start s;
  s.trunk = Eigen::Isometry3d(Eigen::Translation3d(x, y, 0));
  Vector12d feet = FootPositions(s.trunk, HomeJointAngles());
  double z = -1e9;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d f = feet.segment<3>(3 * leg);
    z = std::max(z, terrain.Height(f.x(), f.y()) + kFootRadius - f.z());
  }
  s.trunk.translation().z() = z;
  for (Leg leg : kAllLegs) feet[3 * leg + 2] += z;
  s.feet = feet;
  return s;
}

StepParams Perfect() {
  StepParams p;
  p.body_gain = 0;  // measured == desired (one period late): nothing to correct
  p.flight_foot_gain = 0;
  return p;
}

// Runs the executor with measured state = commanded state; calls check() every period.
template <typename Check>
int RunPerfect(StepExecutor& ex, const Start& start, std::vector<Footstep> steps, Check check) {
  ex.Start(start.trunk, start.feet, std::move(steps));
  Vector12d q = HomeJointAngles();
  Eigen::Isometry3d trunk = start.trunk;
  int ticks = 0;
  while (!ex.done() && ticks < 20000) {
    q = ex.Update(trunk, q, 0.01);
    trunk = ex.desired_trunk();
    check(ex, q);
    ++ticks;
  }
  return ticks;
}

TEST(DogStepExecutionTest, BodyTargetsLieInsideTheSupportTriangleByTheMargin) {
  const Heightmap flat(-0.5, -0.5, 0.01, 251, 101, 0.0);
  const Start start = HomeOn(flat, 0, 0);
  StepExecutor ex(flat, Perfect());
  const std::vector<Footstep> steps = CrawlSteps(flat, start.feet, 0.6);
  int last = -1, checked = 0;
  const double margin = Perfect().margin;
  RunPerfect(ex, start, steps, [&](const StepExecutor& e, const Vector12d&) {
    if (e.done() || e.step_index() == last) return;
    last = e.step_index();
    const Leg leg = e.steps()[last].leg;
    EXPECT_GE(SupportMargin(e.b1_prime().head<2>(), e.footholds(), leg), margin - 1e-6) << last;
    EXPECT_GE(SupportMargin(e.b2_prime().head<2>(), e.footholds(), leg), margin - 1e-6) << last;
    EXPECT_NEAR(e.b1_prime().z(), kHomeTrunkHeight, 1e-9);
    ++checked;
  });
  EXPECT_TRUE(ex.done());
  EXPECT_EQ(checked, static_cast<int>(steps.size()));
  EXPECT_EQ(ex.ik_failures(), 0);
  // The body ends 0.6 m ahead.
  EXPECT_NEAR(ex.desired_trunk().translation().x(), 0.6, 0.03);
}

// Over modular rocks: the body is kept in its triangle whenever a foot is in the air, the flight
// foot never goes below the terrain, and the joint commands put every foot where it is wanted.
TEST(DogStepExecutionTest, FlightFeetStayAboveTheTerrainAndCommandsReachTheFeet) {
  StatusOr<Heightmap> rocks = GenerateTerrain(TerrainKind::kModularRocks, 11);
  ASSERT_TRUE(rocks.ok()) << rocks.status().ToString();
  const Eigen::Vector2d s0 = CourseStart();
  const Start start = HomeOn(*rocks, s0.x(), s0.y());
  StepExecutor ex(*rocks, Perfect());
  int flight_ticks = 0;
  double min_margin = 1;
  RunPerfect(
      ex, start, CrawlSteps(*rocks, start.feet, 0.5),
      [&](const StepExecutor& e, const Vector12d& q) {
        if (e.phase() == StepPhase::kFlight) {
          const Leg leg = e.steps()[e.step_index()].leg;
          const Eigen::Vector3d f = e.desired_foot(leg);
          EXPECT_GT(f.z() - rocks->Height(f.x(), f.y()) - kFootRadius, -1e-3);
          min_margin = std::min(min_margin, SupportMargin(e.desired_trunk().translation().head<2>(),
                                                          e.footholds(), leg));
          ++flight_ticks;
        }
        for (Leg leg : kAllLegs) {
          const Eigen::Vector3d fk = FootPosition(e.desired_trunk(), leg, q.segment<3>(3 * leg));
          EXPECT_LT((fk - e.desired_foot(leg)).norm(), 1e-6) << LegName(leg);
        }
      });
  EXPECT_TRUE(ex.done());
  EXPECT_GT(flight_ticks, 50);
  EXPECT_GT(min_margin, Perfect().margin - 1e-3);
  EXPECT_EQ(ex.ik_failures(), 0);
}

// A foot sent 5 cm further out than its home place: at the top of its path its hip roll runs
// out, which lowering the body only makes worse. The body is lowered only as far as that helps
// (before, it went down the whole 4 cm and the foot, holding its last command meanwhile, was
// pressed to the ground and dragged), and the foot follows its path as closely as the leg
// allows, then lands on its target.
TEST(DogStepExecutionTest, AFlightFootOutOfHipRollReachKeepsTheBodyUpAndStaysNearItsPath) {
  const Heightmap flat(-0.5, -0.5, 0.005, 201, 201, 0.0);
  const Start start = HomeOn(flat, 0, 0);
  Eigen::Vector3d target = start.feet.segment<3>(3 * kHL);
  target += Eigen::Vector3d(0.04, 0.05, 0);
  StepExecutor ex(flat, Perfect());
  int out_of_reach = 0;
  double max_drop = 0, max_off_path = 0;
  RunPerfect(ex, start, {{kHL, target}}, [&](const StepExecutor& e, const Vector12d& q) {
    if (e.phase() != StepPhase::kFlight) return;
    const Eigen::Vector3d want = e.desired_foot(kHL);
    if (!InverseKinematics(e.desired_trunk(), kHL, want).ok()) ++out_of_reach;
    max_drop = std::max(max_drop, e.reach_drop());
    const Eigen::Vector3d fk = FootPosition(e.desired_trunk(), kHL, q.segment<3>(3 * kHL));
    max_off_path = std::max(max_off_path, (fk - want).norm());
  });
  ASSERT_TRUE(ex.done());
  EXPECT_GT(out_of_reach, 0);  // the premise: part of the path is out of the leg's reach
  EXPECT_LE(max_drop, 0.01 + 1e-9);
  EXPECT_LT(max_off_path, 0.015);  // 1.2 cm here; 3.9 cm holding the last command
  const Eigen::Isometry3d end = ex.desired_trunk();
  StatusOr<Eigen::Vector3d> landed = InverseKinematics(end, kHL, target);
  EXPECT_TRUE(landed.ok()) << landed.status().ToString();
}

TEST(DogStepExecutionTest, FlightSlowsWhileTheFootStaysLow) {
  const Heightmap flat(-0.5, -0.5, 0.01, 151, 101, 0.0);
  const Start start = HomeOn(flat, 0, 0);
  const std::vector<Footstep> steps = {
      {kFL, FootholdOn(flat, start.feet[0] + 0.06, start.feet[1])}};
  auto ticks_with = [&](bool stuck) {
    StepExecutor ex(flat, Perfect());
    ex.Start(start.trunk, start.feet, steps);
    Vector12d q = HomeJointAngles();
    int ticks = 0;
    while (!ex.done() && ticks < 1000) {
      // A stuck foot: the measured FL joints stay at home (foot on the ground).
      Vector12d measured = q;
      if (stuck) measured.segment<3>(0) = HomeAngles(kFL);
      q = ex.Update(ex.desired_trunk(), measured, 0.01);
      ++ticks;
    }
    return std::pair{ticks, ex.slowed_time()};
  };
  const auto [free_ticks, free_slowed] = ticks_with(false);
  const auto [stuck_ticks, stuck_slowed] = ticks_with(true);
  EXPECT_DOUBLE_EQ(free_slowed, 0.0);
  EXPECT_GT(stuck_slowed, 0.3);
  EXPECT_GT(stuck_ticks, free_ticks + 30);
}

// Appendix D: with the measured body offset from the desired one, the global flight-foot
// controller brings the flight foot onto its global target horizontally; an offset that would
// need the foot pushed down (the measured body too high) is not integrated (anti-wind-up).
TEST(DogStepExecutionTest, GlobalFlightFootControllerCorrectsBodyOffsetsButNotDownwards) {
  const Heightmap flat(-0.5, -0.5, 0.01, 151, 101, 0.0);
  const Start start = HomeOn(flat, 0, 0);
  const Footstep step{kFL, FootholdOn(flat, start.feet[0] + 0.08, start.feet[1])};
  // Foot error (measured pose x FK(command) - target) just before the foot lands.
  auto landing_error = [&](double gain, const Eigen::Vector3d& offset) {
    StepParams p = Perfect();
    p.flight_foot_gain = gain;
    StepExecutor ex(flat, p);
    ex.Start(start.trunk, start.feet, {step});
    Vector12d q = HomeJointAngles();
    Eigen::Vector3d err = Eigen::Vector3d::Zero();
    for (int i = 0; i < 1000 && !ex.done(); ++i) {
      Eigen::Isometry3d measured = ex.desired_trunk();
      measured.translation() += offset;
      q = ex.Update(measured, q, 0.01);
      if (ex.phase() == StepPhase::kFlight) {
        measured = ex.desired_trunk();
        measured.translation() += offset;
        err = FootPosition(measured, kFL, q.segment<3>(0)) - step.target;
      }
    }
    return err;
  };
  const Eigen::Vector3d side(0.01, -0.008, 0);
  EXPECT_GT(landing_error(0, side).norm(), 0.009);
  EXPECT_LT(landing_error(0.1, side).norm(), 0.002);
  const Eigen::Vector3d up(0, 0, 0.01);
  EXPECT_NEAR(landing_error(0.1, up).z(), 0.01, 0.001);
  const Eigen::Vector3d down(0, 0, -0.01);
  EXPECT_LT(landing_error(0.1, down).norm(), 0.002);
}

TEST(DogStepExecutionTest, NoStepsIsDoneAtOnce) {
  const Heightmap flat(-0.5, -0.5, 0.01, 101, 101, 0.0);
  const Start start = HomeOn(flat, 0, 0);
  StepExecutor ex(flat);
  ex.Start(start.trunk, start.feet, {});
  EXPECT_TRUE(ex.done());
  const Vector12d q = ex.Update(start.trunk, HomeJointAngles(), 0.01);
  EXPECT_LT((q - HomeJointAngles()).cwiseAbs().maxCoeff(), 1e-6);
}

// A client that decides after every step (thesis 3.4.2) gives the executor one step and the
// probable next at a time; the body's desired path must then be the same as with the whole
// sequence at once (Continue plans from where the body is), and slowed steps take longer.
TEST(DogStepExecutionTest, ContinuingStepByStepFollowsTheSameBodyPath) {
  const Heightmap flat(-0.5, -0.5, 0.01, 251, 101, 0.0);
  const Start start = HomeOn(flat, 0, 0);
  const std::vector<Footstep> steps = CrawlSteps(flat, start.feet, 0.3);
  ASSERT_GE(steps.size(), 8u);

  StepExecutor whole(flat, Perfect());
  std::vector<Eigen::Vector3d> path;
  RunPerfect(whole, start, steps, [&](const StepExecutor& ex, const Vector12d&) {
    path.push_back(ex.desired_trunk().translation());
  });

  StepExecutor piecewise(flat, Perfect());
  piecewise.Start(start.trunk, start.feet, {});
  Vector12d q = HomeJointAngles();
  Eigen::Isometry3d trunk = start.trunk;
  std::vector<Eigen::Vector3d> stepped;
  for (size_t i = 0; i < steps.size(); ++i) {
    std::vector<Footstep> next = {steps[i]};
    if (i + 1 < steps.size()) next.push_back(steps[i + 1]);
    piecewise.Continue(next);
    const int index = piecewise.step_index();
    int ticks = 0;
    while (piecewise.step_index() == index && ticks++ < 5000) {
      q = piecewise.Update(trunk, q, 0.01);
      trunk = piecewise.desired_trunk();
      stepped.push_back(trunk.translation());
    }
    ASSERT_EQ(piecewise.step_index(), index + 1) << "step " << i;
    EXPECT_TRUE(piecewise.footholds().segment<3>(3 * steps[i].leg).isApprox(steps[i].target));
  }
  // The same number of periods and the same body path, to numerical noise.
  ASSERT_NEAR(static_cast<double>(stepped.size()), static_cast<double>(path.size()), 2.0);
  double worst = 0;
  for (size_t k = 0; k < std::min(path.size(), stepped.size()); ++k) {
    worst = std::max(worst, (path[k] - stepped[k]).norm());
  }
  EXPECT_LT(worst, 1e-3);

  // A step at 0.5 of the speeds takes about twice as long.
  StepExecutor slow(flat, Perfect());
  std::vector<Footstep> halved = steps;
  for (Footstep& f : halved) f.speed = 0.5;
  const int slow_ticks =
      RunPerfect(slow, start, halved, [](const StepExecutor&, const Vector12d&) {});
  EXPECT_GT(slow_ticks, 1.8 * static_cast<double>(path.size()));
}

}  // namespace
}  // namespace trajlib::dog::sim
