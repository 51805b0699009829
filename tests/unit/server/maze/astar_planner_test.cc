// Tests of the A* planner: plans reach the goal in the noiseless simulator, the action
// multiplier, and every documented status.
#include "server/maze/astar_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "drivers/maze/layout.h"
#include "tests/support/dds_env.h"
#include "tests/support/maze_plans.h"

namespace trajlib::maze {
namespace {

using trajlib::testing::ReachesGoal;

// A 0.2 x 0.12 m board: start bottom left, goal top right, a wall in between that forces a
// detour, and a hole beside the direct line.
Layout SmallMaze() {
  Layout l;
  l.name = "small";
  l.width = 0.2;
  l.height = 0.12;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.walls.push_back({Eigen::Vector2d(0.1, 0.0), Eigen::Vector2d(0.1, 0.08)});
  l.holes.push_back({Eigen::Vector2d(0.05, 0.07), 0.0075});
  l.start = Eigen::Vector2d(0.03, 0.02);
  l.goal_center = Eigen::Vector2d(0.17, 0.02);
  l.goal_radius = 0.008;
  return l;
}

// The planner; fails the test (and gives null) when Create refuses.
std::unique_ptr<AStarPlanner> MakePlanner(const MazeModel* model, const CSpaceGrid* grid,
                                          const AStarParams& params) {
  StatusOr<std::unique_ptr<AStarPlanner>> planner = AStarPlanner::Create(model, grid, params);
  EXPECT_TRUE(planner.ok()) << planner.status().ToString();
  return planner.ok() ? std::move(planner).value() : nullptr;
}

MazeState AtRest(const Eigen::Vector2d& p) {
  MazeState s;
  s.position = p;
  return s;
}

TEST(AStarPlannerTest, PlansReachTheGoalWithAndWithoutTheMultiplier) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  for (bool multiplier : {true, false}) {
    AStarParams params;
    params.action_multiplier = multiplier;
    const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, params);
    ASSERT_NE(planner_owned, nullptr);
    const AStarPlanner& planner = *planner_owned;
    const PlanResult plan = planner.Plan(AtRest(layout.start), {});
    ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
    EXPECT_TRUE(ReachesGoal(sim, plan)) << "multiplier " << multiplier;
    EXPECT_GT(plan.expansions, 0u);
    // The plan goes round the wall's free end (y > 0.08).
    double max_y = 0;
    for (const PlannedStep& s : plan.steps) max_y = std::max(max_y, s.state.position.y());
    EXPECT_GT(max_y, 0.08);
  }
}

// A growth request may plan from any finite state: one of absurd speed (a fuzzer's, 3.6e281 m/s)
// ends with a status, its search bins clamped (the fixed crash fuzz-handlers found is in
// tests/fuzz/crashes-fixed/handlers and runs under UBSan in the fuzz build).
TEST(AStarPlannerTest, AStartOfAbsurdSpeedEndsWithAStatus) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  const std::unique_ptr<AStarPlanner> planner = MakePlanner(&sim, &grid, AStarParams{});
  ASSERT_NE(planner, nullptr);
  MazeState fast = AtRest(layout.start);
  fast.velocity = Eigen::Vector2d(3.6e281, -1e300);
  PlannerLimits limits;
  limits.time = std::chrono::milliseconds(200);
  const PlanResult plan = planner->Plan(fast, limits);
  EXPECT_NE(plan.status, PlannerStatus::kExactSolution) << plan.message;
  // Faster still (fuzz-handlers, a "from" growth request): the model's steps overflow to
  // inf - inf, and such a successor is dropped, not binned (UBSan: a NaN converted to an
  // integer). The gcc build did not trap on it: the input kept in
  // tests/fuzz/crashes-fixed/handlers/ under the fuzz build is what fails without the fix.
  MazeState faster = AtRest(layout.start);
  faster.velocity = Eigen::Vector2d(-1.741518656579445e+308, 8.742026348942032e+245);
  const PlanResult overflow = planner->Plan(faster, limits);
  EXPECT_NE(overflow.status, PlannerStatus::kExactSolution) << overflow.message;
  for (const PlannedStep& s : overflow.steps) {
    EXPECT_TRUE(s.state.position.allFinite() && s.state.velocity.allFinite());
  }
}

TEST(AStarPlannerTest, ActionsAreTheTwentyFiveOfTheThesis) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, AStarParams{});
  ASSERT_NE(planner_owned, nullptr);
  const AStarPlanner& planner = *planner_owned;
  const PlanResult plan = planner.Plan(AtRest(layout.start), {});
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution);
  for (const PlannedStep& s : plan.steps) {
    for (double f : {s.action.x(), s.action.y()}) {
      EXPECT_LE(std::abs(f), 0.007 + 1e-12);
      EXPECT_NEAR(std::remainder(f, 0.0035), 0.0, 1e-12);
    }
  }
}

TEST(AStarPlannerTest, CostsGrowNearHoles) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  const AStarParams params;
  const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, params);
  ASSERT_NE(planner_owned, nullptr);
  const AStarPlanner& planner = *planner_owned;
  const double near = planner.StepCost(Eigen::Vector2d(0.05, 0.0875),
                                       Eigen::Vector2d::Zero());  // 1 cm from the rim
  const double far = planner.StepCost(Eigen::Vector2d(0.18, 0.1), Eigen::Vector2d::Zero());
  EXPECT_NEAR(near, params.step_cost + params.hole_cost / (0.01 * 0.01), 1e-9);
  EXPECT_GT(near, far);
  EXPECT_LT(far, params.step_cost + params.hole_cost / (0.05 * 0.05));
  EXPECT_GT(planner.Heuristic(layout.start), planner.Heuristic(Eigen::Vector2d(0.15, 0.1)));
}

// With hole_cost_speed the hole cost of a period is proportional to the speed: none at rest,
// the per-period cost at the reference speed, twice that at twice the speed.
TEST(AStarPlannerTest, HoleCostPerDistanceScalesWithSpeedOnlyWhenOn) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  AStarParams per_period;
  AStarParams per_distance = per_period;
  per_distance.hole_cost_speed = 0.15;
  const std::unique_ptr<AStarPlanner> a_owned = MakePlanner(&sim, &grid, per_period);
  ASSERT_NE(a_owned, nullptr);
  const AStarPlanner& a = *a_owned;
  const std::unique_ptr<AStarPlanner> b_owned = MakePlanner(&sim, &grid, per_distance);
  ASSERT_NE(b_owned, nullptr);
  const AStarPlanner& b = *b_owned;
  const Eigen::Vector2d p(0.05, 0.0875);  // 1 cm from a hole's rim
  const double hole = per_period.hole_cost / (0.01 * 0.01);
  const Eigen::Vector2d slow(0.0, 0.0), ref(0.09, 0.12), fast(0.18, -0.24);  // 0, 0.15, 0.3 m/s
  EXPECT_NEAR(a.StepCost(p, slow), per_period.step_cost + hole, 1e-9);
  EXPECT_NEAR(a.StepCost(p, fast), per_period.step_cost + hole, 1e-9);
  EXPECT_NEAR(b.StepCost(p, slow), per_period.step_cost, 1e-9);
  EXPECT_NEAR(b.StepCost(p, ref), per_period.step_cost + hole, 1e-9);
  EXPECT_NEAR(b.StepCost(p, fast), per_period.step_cost + 2 * hole, 1e-9);
}

// With an exponent of 2 the speed factor is squared: a quarter of the per-period cost at half
// the reference speed, four times at twice; the hole heuristic stays at least the plain one
// (a period never costs less than step_cost) and the planner still plans with it.
TEST(AStarPlannerTest, HoleCostSpeedExponentSquaresTheSpeedFactor) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  AStarParams squared;
  squared.hole_cost = 1e-4;
  squared.hole_cost_speed = 0.15;
  squared.hole_cost_speed_exponent = 2;
  const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, squared);
  ASSERT_NE(planner_owned, nullptr);
  const AStarPlanner& planner = *planner_owned;
  const Eigen::Vector2d p(0.05, 0.0875);  // 1 cm from a hole's rim
  const double hole = squared.hole_cost / (0.01 * 0.01);
  EXPECT_NEAR(planner.StepCost(p, Eigen::Vector2d(0.045, 0.06)), 1 + 0.25 * hole, 1e-9);
  EXPECT_NEAR(planner.StepCost(p, Eigen::Vector2d(0.09, 0.12)), 1 + hole, 1e-9);
  EXPECT_NEAR(planner.StepCost(p, Eigen::Vector2d(0.18, -0.24)), 1 + 4 * hole, 1e-9);

  AStarParams plain;
  plain.heuristic_weight = 3;
  plain.hole_cost = 1e-4;
  plain.distance_per_period = 0.008;  // a top speed of 0.24 m/s
  AStarParams holes = plain;
  holes.hole_heuristic = true;
  holes.hole_cost_speed = 0.15;
  holes.hole_cost_speed_exponent = 2;
  const std::unique_ptr<AStarPlanner> a_owned = MakePlanner(&sim, &grid, plain);
  ASSERT_NE(a_owned, nullptr);
  const AStarPlanner& a = *a_owned;
  const std::unique_ptr<AStarPlanner> b_owned = MakePlanner(&sim, &grid, holes);
  ASSERT_NE(b_owned, nullptr);
  const AStarPlanner& b = *b_owned;
  EXPECT_GT(b.Heuristic(layout.start), a.Heuristic(layout.start));
  // The field against one built here by brute force: per free cell, the least over 4,000
  // speeds up to the top of (1 / v + hole (v / 0.15)^2 / v) / period, a metre's cost.
  const double period = sim.period(), top = 0.008 / period;
  const std::vector<double> brute =
      grid.CostToGoalField([&](const Eigen::Vector2d& q) {
            double d = std::numeric_limits<double>::infinity();
            for (const Hole& h : layout.holes) d = std::min(d, (q - h.center).norm() - h.radius);
            const double hole = holes.hole_cost / std::pow(std::max(d, 0.001), 2);
            double least = std::numeric_limits<double>::infinity();
            for (int k = 1; k <= 4000; ++k) {
              const double v = top * k / 4000;
              least = std::min(least, (1 / v + hole * (v / 0.15) * (v / 0.15) / v) / period);
            }
            return least;
          })
          .value();
  int compared = 0;
  for (int row = 0; row < grid.rows(); ++row) {
    for (int col = 0; col < grid.cols(); ++col) {
      const Eigen::Vector2d c = grid.CenterOf(col, row);
      if (std::isinf(a.Heuristic(c))) continue;
      EXPECT_GE(b.Heuristic(c), a.Heuristic(c) - 1e-9);
      const double expected = 3 * grid.Interpolate(brute, c);
      EXPECT_NEAR(b.Heuristic(c), expected, 1e-4 * expected + 1e-9) << c.transpose();
      ++compared;
    }
  }
  EXPECT_GT(compared, 100);
  const PlanResult plan = b.Plan(AtRest(layout.start), {});
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  EXPECT_TRUE(ReachesGoal(sim, plan));

  AStarParams bad = squared;
  bad.hole_cost_speed_exponent = 0.5;
  const auto refused_bad = AStarPlanner::Create(&sim, &grid, bad);
  EXPECT_EQ(refused_bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(refused_bad.status().message(),
            "AStarParams::hole_cost_speed_exponent must be at least 1");
  EXPECT_EQ(bad.Validate(), refused_bad.status());
  AStarParams crawl = holes;  // a crawl past a hole would cost nothing per metre
  crawl.step_cost = 0;
  const auto refused_crawl = AStarPlanner::Create(&sim, &grid, crawl);
  EXPECT_EQ(refused_crawl.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(
      refused_crawl.status().message(),
      "AStarParams: the hole heuristic with hole_cost_speed_exponent > 1 needs step_cost > 0");
}

// The hole heuristic is the distance heuristic plus the least hole cost on the way: equal far
// from the holes' influence, larger where the way passes holes, zero in the goal; and the
// planner still plans with it.
TEST(AStarPlannerTest, HoleHeuristicAddsTheHoleCostOnTheWay) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  AStarParams plain;
  plain.heuristic_weight = 1;
  plain.hole_cost = 1e-4;
  plain.distance_per_period = 0.008;
  AStarParams holes = plain;
  holes.hole_heuristic = true;
  const std::unique_ptr<AStarPlanner> a_owned = MakePlanner(&sim, &grid, plain);
  ASSERT_NE(a_owned, nullptr);
  const AStarPlanner& a = *a_owned;
  const std::unique_ptr<AStarPlanner> b_owned = MakePlanner(&sim, &grid, holes);
  ASSERT_NE(b_owned, nullptr);
  const AStarPlanner& b = *b_owned;
  EXPECT_EQ(b.Heuristic(layout.goal_center), 0.0);
  // The way from the start passes the hole on its way round the wall's free end: the hole
  // cost per metre there is hole_cost / d^2 per distance_per_period, 10 % more than the plain
  // heuristic in all.
  const double ha = a.Heuristic(layout.start), hb = b.Heuristic(layout.start);
  EXPECT_GT(hb, ha * 1.05);
  // Every cell: at least the plain heuristic (the hole cost is never negative).
  for (int row = 0; row < grid.rows(); ++row) {
    for (int col = 0; col < grid.cols(); ++col) {
      const Eigen::Vector2d c = grid.CenterOf(col, row);
      const double pa = a.Heuristic(c), pb = b.Heuristic(c);
      if (std::isinf(pa)) {
        EXPECT_TRUE(std::isinf(pb));
      } else {
        EXPECT_GE(pb, pa - 1e-9) << c.transpose();
      }
    }
  }
  // With the hole cost per distance a metre's hole cost is over hole_cost_speed * period
  // instead of over distance_per_period: larger when that is shorter, smaller when longer.
  AStarParams slow = holes, fast = holes;
  slow.hole_cost_speed = 0.15;  // 5 mm per period, under the 8 mm above
  fast.hole_cost_speed = 0.48;  // 16 mm per period
  const std::unique_ptr<AStarPlanner> c_owned = MakePlanner(&sim, &grid, slow);
  ASSERT_NE(c_owned, nullptr);
  const AStarPlanner& c = *c_owned;
  const std::unique_ptr<AStarPlanner> d_owned = MakePlanner(&sim, &grid, fast);
  ASSERT_NE(d_owned, nullptr);
  const AStarPlanner& d = *d_owned;
  EXPECT_GT(c.Heuristic(layout.start), hb);
  EXPECT_LT(d.Heuristic(layout.start), hb);
  EXPECT_GT(d.Heuristic(layout.start), ha);
  holes.heuristic_weight = 3;
  const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, holes);
  ASSERT_NE(planner_owned, nullptr);
  const AStarPlanner& planner = *planner_owned;
  const PlanResult plan = planner.Plan(AtRest(layout.start), {});
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  EXPECT_TRUE(ReachesGoal(sim, plan));
}

TEST(AStarPlannerTest, WallCostGrowsWithNearnessToWallsOnlyWhenOn) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  AStarParams off;
  off.hole_cost = 0;
  AStarParams on = off;
  on.wall_cost = 1e-5;
  const std::unique_ptr<AStarPlanner> without_owned = MakePlanner(&sim, &grid, off);
  ASSERT_NE(without_owned, nullptr);
  const AStarPlanner& without = *without_owned;
  const std::unique_ptr<AStarPlanner> with_owned = MakePlanner(&sim, &grid, on);
  ASSERT_NE(with_owned, nullptr);
  const AStarPlanner& with = *with_owned;
  // 1 cm of clearance above the bottom edge (contact at ball_radius), far from other walls.
  const Eigen::Vector2d p(0.18, layout.ball_radius + 0.01);
  EXPECT_DOUBLE_EQ(without.StepCost(p, Eigen::Vector2d::Zero()), off.step_cost);
  EXPECT_GT(with.StepCost(p, Eigen::Vector2d::Zero()), off.step_cost);
  EXPECT_LE(with.StepCost(p, Eigen::Vector2d::Zero()),
            off.step_cost + on.wall_cost / (0.01 * 0.01) + 1e-9);
  const Eigen::Vector2d closer(0.18, layout.ball_radius + 0.003);
  EXPECT_GT(with.StepCost(closer, Eigen::Vector2d::Zero()),
            with.StepCost(p, Eigen::Vector2d::Zero()));
}

TEST(AStarPlannerTest, ImpossibleStartsAreRejected) {
  const Layout layout = SmallMaze();
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, AStarParams{});
  ASSERT_NE(planner_owned, nullptr);
  const AStarPlanner& planner = *planner_owned;
  EXPECT_EQ(planner.Plan(AtRest(Eigen::Vector2d(NAN, 0.02)), {}).status,
            PlannerStatus::kInvalidStart);
  EXPECT_EQ(planner.Plan(AtRest(Eigen::Vector2d(0.1, 0.04)), {}).status,
            PlannerStatus::kInvalidStart);  // in the wall
  EXPECT_EQ(planner.Plan(AtRest(Eigen::Vector2d(0.05, 0.07)), {}).status,
            PlannerStatus::kInvalidStart);  // in the hole
  EXPECT_EQ(planner.Plan(AtRest(Eigen::Vector2d(0.3, 0.02)), {}).status,
            PlannerStatus::kInvalidStart);  // off the board
  MazeState fast = AtRest(layout.start);
  fast.velocity.x() = INFINITY;
  const PlanResult r = planner.Plan(fast, {});
  EXPECT_EQ(r.status, PlannerStatus::kInvalidStart);
  EXPECT_FALSE(r.message.empty());
}

TEST(AStarPlannerTest, WalledOffGoalIsInfeasibleAndBudgetsTimeOut) {
  Layout layout = SmallMaze();
  layout.walls.push_back({Eigen::Vector2d(0.1, 0.08), Eigen::Vector2d(0.1, 0.12)});
  const MazeSimulator sim(layout, SimParams{});
  const CSpaceGrid grid = CSpaceGrid::Create(layout).value();
  const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, AStarParams{});
  ASSERT_NE(planner_owned, nullptr);
  const AStarPlanner& planner = *planner_owned;
  EXPECT_EQ(planner.Plan(AtRest(layout.start), {}).status, PlannerStatus::kInfeasible);

  const Layout open = SmallMaze();
  const MazeSimulator sim2(open, SimParams{});
  const CSpaceGrid grid2 = CSpaceGrid::Create(open).value();
  const std::unique_ptr<AStarPlanner> planner2_owned = MakePlanner(&sim2, &grid2, AStarParams{});
  ASSERT_NE(planner2_owned, nullptr);
  const AStarPlanner& planner2 = *planner2_owned;
  PlannerLimits tiny;
  tiny.max_expansions = 3;
  EXPECT_EQ(planner2.Plan(AtRest(open.start), tiny).status, PlannerStatus::kTimeout);
}

TEST(AStarPlannerTest, PlansOnTheBrioBoards) {
  // brio-40-holes does not load as measured (see LayoutTest.BrioBoardsAsMeasured).
  for (const char* file : {"brio-8-holes.json"}) {
    auto layout = LoadLayout(trajlib::testing::SourceDir() + "/drivers/maze/data/" + file);
    ASSERT_TRUE(layout.ok()) << layout.status().ToString();
    const MazeSimulator sim(*layout, SimParams{});
    const CSpaceGrid grid = CSpaceGrid::Create(*layout).value();
    const std::unique_ptr<AStarPlanner> planner_owned = MakePlanner(&sim, &grid, AStarParams{});
    ASSERT_NE(planner_owned, nullptr);
    const AStarPlanner& planner = *planner_owned;
    PlannerLimits limits;
    limits.time = std::chrono::seconds(20);
    const PlanResult plan = planner.Plan(AtRest(layout->start), limits);
    ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << file << ": " << plan.message;
    EXPECT_TRUE(ReachesGoal(sim, plan)) << file;
    std::printf("%s: %zu steps (%.1f s of marble time), %llu expansions, %.2f s\n", file,
                plan.steps.size(), plan.steps.size() / 30.0,
                static_cast<unsigned long long>(plan.expansions), plan.seconds);
  }
}

}  // namespace
}  // namespace trajlib::maze
