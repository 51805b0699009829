// Tests of the OMPL control planners on the maze model: plans reach the goal, names and
// parameters are checked, impossible starts are refused.
#include "server/maze/ompl_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "tests/support/maze_plans.h"

namespace trajlib::maze {
namespace {

using trajlib::testing::ReachesGoal;

// An open 0.2 x 0.12 m board with one wall to go round.
Layout SmallMaze() {
  Layout l;
  l.name = "small";
  l.width = 0.2;
  l.height = 0.12;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.walls.push_back({Eigen::Vector2d(0.1, 0.0), Eigen::Vector2d(0.1, 0.07)});
  l.start = Eigen::Vector2d(0.03, 0.02);
  l.goal_center = Eigen::Vector2d(0.17, 0.02);
  l.goal_radius = 0.01;
  return l;
}

TEST(OmplPlannerTest, SstAndRrtReachTheGoal) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  for (const char* name : {"sst", "rrt"}) {
    OmplPlannerOptions o{name};
    o.params.emplace("goal_bias", "0.2");
    auto planner = OmplPlanner::Create(&sim, &grid, o);
    ASSERT_TRUE(planner.ok()) << planner.status().ToString();
    EXPECT_EQ((*planner)->name(), name);
    MazeState s;
    s.position = layout.start;
    // SST is anytime: it improves its solution until the time is up, so it gets 2 s.
    PlannerLimits limits;
    limits.time = std::chrono::seconds(std::string(name) == "sst" ? 2 : 20);
    const PlanResult plan = (*planner)->Plan(s, limits);
    ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << name << ": " << plan.message;
    std::printf("%s: %zu steps, %llu vertices, %.2f s\n", name, plan.steps.size(),
                static_cast<unsigned long long>(plan.expansions), plan.seconds);
    EXPECT_TRUE(ReachesGoal(sim, plan)) << name;
    for (const PlannedStep& st : plan.steps) {
      EXPECT_LE(std::abs(st.action.x()), 0.007 + 1e-12);
      EXPECT_LE(std::abs(st.action.y()), 0.007 + 1e-12);
    }
  }
}

TEST(OmplPlannerTest, NamesParametersAndStartsAreChecked) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  const OmplPlannerOptions prm{"prm"};  // (built, not assigned: GCC 12's -Wrestrict misfires)
  EXPECT_EQ(OmplPlanner::Create(&sim, &grid, prm).status().code(), StatusCode::kInvalidArgument);
  OmplPlannerOptions unknown_param;
  unknown_param.params.emplace("no_such_param", "1");
  EXPECT_EQ(OmplPlanner::Create(&sim, &grid, unknown_param).status().code(),
            StatusCode::kInvalidArgument);
  auto planner = OmplPlanner::Create(&sim, &grid, OmplPlannerOptions{});
  ASSERT_TRUE(planner.ok());
  MazeState in_wall;
  in_wall.position = Eigen::Vector2d(0.1, 0.03);
  EXPECT_EQ((*planner)->Plan(in_wall, {}).status, PlannerStatus::kInvalidStart);
  MazeState nan;
  nan.position = Eigen::Vector2d(NAN, 0.03);
  EXPECT_EQ((*planner)->Plan(nan, {}).status, PlannerStatus::kInvalidStart);
}

}  // namespace
}  // namespace trajlib::maze
