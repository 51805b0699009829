// Tests of maze library growth: the initial trajectories, planning from a stall, backing up
// after a failure, and turning plans into trajectory records.
#include "server/maze/library_growth.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/support/dds_env.h"

namespace trajlib::maze {
namespace {

std::string BrioEight() {
  std::ifstream f(trajlib::testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(MazeGrowerTest, InitialPlansFromTheStartAndNearItsPath) {
  auto grower = MazeGrower::Create(BrioEight());
  ASSERT_TRUE(grower.ok()) << grower.status().ToString();
  PlannerLimits limits;
  limits.time = std::chrono::seconds(10);
  auto report = (*grower)->Initial(3, 42, limits);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  ASSERT_GE(report->trajectories.size(), 2u);
  EXPECT_LE(report->trajectories.size(), 4u);
  EXPECT_GE(report->tried, report->trajectories.size());
  const records::Trajectory& first = report->trajectories[0];
  EXPECT_EQ(first.origin(), records::ORIGIN_PLANNER);
  EXPECT_EQ(first.state_dim(), 4u);
  EXPECT_EQ(first.action_dim(), 2u);
  EXPECT_EQ(first.states_size() / 4, first.actions_size() / 2);
  // It starts at the layout's start, at rest.
  EXPECT_DOUBLE_EQ(first.states(0), (*grower)->layout().start.x());
  EXPECT_DOUBLE_EQ(first.states(1), (*grower)->layout().start.y());
  EXPECT_EQ(first.states(2), 0.0);
  // The same seed gives the same trajectories.
  auto again = (*grower)->Initial(3, 42, limits);
  ASSERT_TRUE(again.ok());
  ASSERT_EQ(again->trajectories.size(), report->trajectories.size());
  EXPECT_EQ(again->trajectories.back().states_size(), report->trajectories.back().states_size());
}

TEST(MazeGrowerTest, AFirstPlanOutOfBudgetIsTriedAgainRelaxedAndTheRefusalSaysHowCloseItCame) {
  // The thesis's A* (weight 15) within 20 expansions: both tries run out, deterministically.
  auto grower = MazeGrower::Create(BrioEight(), AStarParams{});
  ASSERT_TRUE(grower.ok()) << grower.status().ToString();
  PlannerLimits limits;
  limits.time = std::chrono::seconds(10);
  limits.max_expansions = 20;
  auto report = (*grower)->Initial(0, 1, limits);
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.status().code(), StatusCode::kFailedPrecondition);
  const std::string m = report.status().message();
  EXPECT_NE(m.find("A* (heuristic x15, 10 s): TIMEOUT: no plan within the expansion limit"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("; then A* (heuristic x45, 30 s): TIMEOUT"), std::string::npos) << m;
  const size_t at = m.find("the closest the search came is ");
  ASSERT_NE(at, std::string::npos) << m;
  const double closest = std::stod(m.substr(at + 31));
  const CSpaceGrid& grid = (*grower)->grid();
  EXPECT_GT(closest, 0.0);
  EXPECT_LT(closest, grid.InterpolatedDistanceToGoal((*grower)->layout().start)) << m;
}

TEST(MazeGrowerTest, TheNearPathPlansShareOnePlansTimeLimit) {
  // 1000 extras at some 30 ms a plan would take half a minute; they get 0.5 s in all.
  auto grower = MazeGrower::Create(BrioEight(), AStarParams{});
  ASSERT_TRUE(grower.ok()) << grower.status().ToString();
  PlannerLimits limits;
  limits.time = std::chrono::milliseconds(500);
  const auto started = std::chrono::steady_clock::now();
  auto report = (*grower)->Initial(1000, 7, limits);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  EXPECT_GE(report->trajectories.size(), 2u);
  EXPECT_LT(report->trajectories.size(), 1001u);
  EXPECT_LT(seconds, 5.0) << report->tried << " plans";
}

TEST(MazeGrowerTest, FromBacksUpPastImpossibleStates) {
  auto grower = MazeGrower::Create(BrioEight());
  ASSERT_TRUE(grower.ok());
  const Layout& l = (*grower)->layout();
  // Latest first: inside a hole (impossible), NaN (impossible), then a good state.
  const std::vector<double> states = {
      l.holes[0].center.x(), l.holes[0].center.y(), 0, 0, NAN, 0.1, 0, 0,
      l.start.x(),           l.start.y(),           0, 0};
  PlannerLimits limits;
  limits.time = std::chrono::seconds(10);
  auto report = (*grower)->From(states, limits);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  ASSERT_EQ(report->trajectories.size(), 1u);
  EXPECT_EQ(report->tried, 1u);  // the impossible ones are skipped, not counted as plans
  EXPECT_DOUBLE_EQ(report->trajectories[0].states(0), l.start.x());
  EXPECT_EQ((*grower)->From(std::vector<double>{1, 2, 3}, limits).status().code(),
            StatusCode::kInvalidArgument);
  auto none = (*grower)->From(
      std::vector<double>{l.holes[1].center.x(), l.holes[1].center.y(), 0, 0}, limits);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->trajectories.empty());
  EXPECT_EQ(none->last_status, PlannerStatus::kInvalidStart);
}

// A stopping server sets the limits' stop flag: growth ends with the plans it has, instead of
// planning a thousand more.
TEST(MazeGrowerTest, AStopEndsGrowthWithThePlansItHas) {
  auto grower = MazeGrower::Create(BrioEight());
  ASSERT_TRUE(grower.ok());
  std::atomic<bool> stop{false};
  PlannerLimits limits;
  limits.time = std::chrono::seconds(60);
  limits.stop = &stop;
  const auto began = std::chrono::steady_clock::now();
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    stop = true;
  });
  auto report = (*grower)->Initial(1000, 42, limits);
  stopper.join();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  EXPECT_LT(seconds, 5.0);
  EXPECT_GE(report->trajectories.size(), 1u);
  EXPECT_LT(report->trajectories.size(), 1001u);
  // Stopped before it starts: no plan from the start.
  auto after = (*grower)->Initial(1, 42, limits);
  EXPECT_EQ(after.status().code(), StatusCode::kFailedPrecondition);
  const std::vector<double> from = {(*grower)->layout().start.x(), (*grower)->layout().start.y(), 0,
                                    0};
  auto planned = (*grower)->From(from, limits);
  ASSERT_TRUE(planned.ok());
  EXPECT_TRUE(planned->trajectories.empty());
}

// The whole request's deadline ends growth as the stop flag does.
TEST(MazeGrowerTest, ARequestDeadlineEndsGrowthWithThePlansItHas) {
  auto grower = MazeGrower::Create(BrioEight());
  ASSERT_TRUE(grower.ok());
  PlannerLimits limits;
  limits.time = std::chrono::seconds(60);
  const auto began = std::chrono::steady_clock::now();
  limits.deadline = began + std::chrono::milliseconds(500);
  auto report = (*grower)->Initial(1000, 42, limits);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  EXPECT_LT(seconds, 5.0);
  EXPECT_GE(report->trajectories.size(), 1u);
  EXPECT_LT(report->trajectories.size(), 1001u);
  EXPECT_TRUE(limits.PastDeadline());
}

TEST(MazeGrowerTest, BadLayoutIsRejected) {
  EXPECT_EQ(MazeGrower::Create("{").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(MazeGrower::Create("{}").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace trajlib::maze
