// Tests of model update (thesis 3.3.2): the stored state change within the cutoff, the simulator
// beyond it, events along a stored change, and planning on the updated model.
#include "server/maze/updated_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "server/maze/library_growth.h"
#include "tests/support/dds_env.h"
#include "tests/support/maze_layouts.h"

namespace trajlib::maze {
namespace {

Layout TestLayout() { return trajlib::testing::OneWallBoard(); }

MazeState At(double x, double y, double dx = 0, double dy = 0) {
  MazeState s;
  s.position = Eigen::Vector2d(x, y);
  s.velocity = Eigen::Vector2d(dx, dy);
  return s;
}

// One observed transition: from `s` under `a`, to `s` + (dp, dv).
void Observe(std::vector<double>* o, const MazeState& s, const Eigen::Vector2d& a,
             const Eigen::Vector2d& dp, const Eigen::Vector2d& dv) {
  const MazeState n = At(s.position.x() + dp.x(), s.position.y() + dp.y(), s.velocity.x() + dv.x(),
                         s.velocity.y() + dv.y());
  for (double v : {s.position.x(), s.position.y(), s.velocity.x(), s.velocity.y(), a.x(), a.y(),
                   n.position.x(), n.position.y(), n.velocity.x(), n.velocity.y()}) {
    o->push_back(v);
  }
}

void ExpectSameStep(const StepResult& a, const StepResult& b) {
  EXPECT_EQ(a.event, b.event);
  EXPECT_DOUBLE_EQ(a.state.position.x(), b.state.position.x());
  EXPECT_DOUBLE_EQ(a.state.position.y(), b.state.position.y());
  EXPECT_DOUBLE_EQ(a.state.velocity.x(), b.state.velocity.x());
  EXPECT_DOUBLE_EQ(a.state.velocity.y(), b.state.velocity.y());
}

TEST(UpdatedModelTest, WithoutObservationsItIsTheSimulator) {
  const MazeSimulator sim(TestLayout(), SimParams{});
  auto model = UpdatedModel::Create(&sim, {});
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  EXPECT_EQ((*model)->size(), 0u);
  const MazeState s = At(0.08, 0.08, 0.05, -0.02);
  const Eigen::Vector2d a(0.0035, 0.007);
  ExpectSameStep((*model)->Step(s, a), sim.Step(s, a));
  EXPECT_EQ((*model)->Nearest(s, a), -1);
  EXPECT_EQ((*model)->simulated_steps(), 1u);
  EXPECT_EQ((*model)->observed_steps(), 0u);
}

TEST(UpdatedModelTest, StoredChangeWithinTheCutoffSimulatorBeyondIt) {
  const MazeSimulator sim(TestLayout(), SimParams{});
  const MazeState s = At(0.08, 0.08, 0.05, 0.0);
  const Eigen::Vector2d a(0.0035, 0.0);
  // A change the simulator would never give for this push: sideways, and faster.
  const Eigen::Vector2d dp(0.001, 0.003), dv(0.02, 0.09);
  std::vector<double> o;
  Observe(&o, s, a, dp, dv);
  Observe(&o, At(0.12, 0.03), Eigen::Vector2d(0, 0.007), {0, 0.001}, {0, 0.03});
  auto made = UpdatedModel::Create(&sim, o);
  ASSERT_TRUE(made.ok()) << made.status().ToString();
  const UpdatedModel& model = **made;
  EXPECT_EQ(model.size(), 2u);

  // At the observed state: the stored change.
  double d = -1;
  EXPECT_EQ(model.Nearest(s, a, &d), 0);
  EXPECT_NEAR(d, 0, 1e-12);
  StepResult r = model.Step(s, a);
  EXPECT_EQ(r.event, MazeEvent::kNone);
  EXPECT_NEAR(r.state.position.x(), 0.081, 1e-12);
  EXPECT_NEAR(r.state.position.y(), 0.083, 1e-12);
  EXPECT_NEAR(r.state.velocity.x(), 0.07, 1e-12);
  EXPECT_NEAR(r.state.velocity.y(), 0.09, 1e-12);

  // 6 mm and 0.05 m/s away: distance sqrt(0.6^2 + 0.5^2) = 0.78 < 1, the change is applied to
  // this state.
  const MazeState near = At(0.086, 0.08, 0.1, 0.0);
  EXPECT_EQ(model.Nearest(near, a, &d), 0);
  EXPECT_NEAR(d, std::hypot(0.6, 0.5), 1e-9);
  r = model.Step(near, a);
  EXPECT_NEAR(r.state.position.x(), 0.087, 1e-12);
  EXPECT_NEAR(r.state.velocity.y(), 0.09, 1e-12);

  // 1.1 cm away (distance 1.1): the simulator.
  const MazeState far = At(0.091, 0.08, 0.05, 0.0);
  EXPECT_EQ(model.Nearest(far, a, &d), -1);
  EXPECT_NEAR(d, 1.1, 1e-9);
  ExpectSameStep(model.Step(far, a), sim.Step(far, a));

  // Another action (3.5 mN apart: distance 3500): the simulator.
  const Eigen::Vector2d other(0.0035, 0.0035);
  EXPECT_EQ(model.Nearest(s, other), -1);
  ExpectSameStep(model.Step(s, other), sim.Step(s, other));

  EXPECT_EQ(model.observed_steps(), 2u);
  EXPECT_EQ(model.simulated_steps(), 2u);
}

TEST(UpdatedModelTest, StoredChangeIntoAHoleOrTheGoalEndsThere) {
  const Layout l = TestLayout();
  const MazeSimulator sim(l, SimParams{});
  std::vector<double> o;
  // 1.5 cm below the hole's centre, moving 2 cm up in one period.
  const MazeState below = At(0.05, 0.135, 0, 0.3);
  Observe(&o, below, Eigen::Vector2d(0, 0.007), {0, 0.02}, {0, 0.05});
  const MazeState left_of_goal = At(0.235, 0.15, 0.3, 0);
  Observe(&o, left_of_goal, Eigen::Vector2d(0.007, 0), {0.02, 0}, {0.05, 0});
  auto model = UpdatedModel::Create(&sim, o);
  ASSERT_TRUE(model.ok());
  StepResult r = (*model)->Step(below, Eigen::Vector2d(0, 0.007));
  EXPECT_EQ(r.event, MazeEvent::kHole);
  EXPECT_EQ(r.hole, 0);
  EXPECT_NEAR(r.state.position.y(), 0.15 - 0.0075, 1e-9);  // where the centre entered
  r = (*model)->Step(left_of_goal, Eigen::Vector2d(0.007, 0));
  EXPECT_EQ(r.event, MazeEvent::kGoal);
  EXPECT_NEAR(r.state.position.x(), 0.25 - 0.008, 1e-9);
}

TEST(UpdatedModelTest, StoredChangeThroughAWallLeavesItToTheSimulator) {
  const Layout l = TestLayout();
  const MazeSimulator sim(l, SimParams{});
  // 1.2 cm left of the wall at x = 0.15, observed moving 1.5 cm right: through the wall.
  const MazeState s = At(0.138, 0.1, 0.4, 0);
  const Eigen::Vector2d a(0.007, 0);
  std::vector<double> o;
  Observe(&o, s, a, {0.015, 0}, {0.05, 0});
  auto model = UpdatedModel::Create(&sim, o);
  ASSERT_TRUE(model.ok());
  EXPECT_EQ((*model)->Nearest(s, a), 0);
  const StepResult r = (*model)->Step(s, a);
  ExpectSameStep(r, sim.Step(s, a));
  EXPECT_LT(r.state.position.x(), 0.15);
  EXPECT_EQ((*model)->observed_steps(), 0u);
}

TEST(UpdatedModelTest, CreateRejectsMalformedObservations) {
  const MazeSimulator sim(TestLayout(), SimParams{});
  std::vector<double> o(kObservationWidth + 3, 0.0);
  auto bad = UpdatedModel::Create(&sim, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("13 numbers"), std::string::npos);
  o.resize(2 * kObservationWidth, 0.0);
  o[kObservationWidth + 4] = NAN;
  bad = UpdatedModel::Create(&sim, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("observation 1 number 4"), std::string::npos)
      << bad.status().message();
  ModelUpdateParams p;
  p.cutoff = 0;
  EXPECT_FALSE(UpdatedModel::Create(&sim, {}, p).ok());
  EXPECT_FALSE(UpdatedModel::Create(nullptr, {}).ok());
}

std::string BrioEight() {
  std::ifstream f(trajlib::testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The grower plans on the model it is given: observations along the simulator's own plan
// (here, the plan's transitions shifted by 1 mm, which the look-up finds) are used by A*.
TEST(UpdatedModelTest, GrowthPlansOnTheUpdatedModel) {
  auto grower = MazeGrower::Create(BrioEight());
  ASSERT_TRUE(grower.ok()) << grower.status().ToString();
  PlannerLimits limits;
  limits.time = std::chrono::seconds(10);
  auto plain = (*grower)->Initial(0, 1, limits);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  ASSERT_EQ(plain->trajectories.size(), 1u);
  const records::Trajectory& t = plain->trajectories[0];
  // The plan's own transitions as observations: the updated model then agrees with the
  // simulator along it, and A* takes those steps from the observations.
  std::vector<double> o;
  const int n = t.states_size() / 4;
  for (int i = 0; i + 1 < n; ++i) {
    for (int k = 0; k < 4; ++k) o.push_back(t.states(4 * i + k));
    o.push_back(t.actions(2 * i));
    o.push_back(t.actions(2 * i + 1));
    for (int k = 0; k < 4; ++k) o.push_back(t.states(4 * (i + 1) + k));
  }
  auto model = UpdatedModel::Create(&(*grower)->model(), o);
  ASSERT_TRUE(model.ok());
  auto updated = (*grower)->Initial(0, 1, limits, model->get());
  ASSERT_TRUE(updated.ok()) << updated.status().ToString();
  ASSERT_EQ(updated->trajectories.size(), 1u);
  EXPECT_GT((*model)->observed_steps(), 0u);
  EXPECT_NE(updated->trajectories[0].note().find("updated model"), std::string::npos);
}

}  // namespace
}  // namespace trajlib::maze
