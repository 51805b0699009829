// Tests of the topological graph search on small hand-made graphs with a scripted gap filler.
#include "server/dog/transfer/topological_search.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::dog::transfer {
namespace {

// Feet in a rectangle around centroid (x, y), heading +x.
Stance At(double x, double y) {
  Stance s;
  const Eigen::Vector2d offsets[4] = {{0.1, 0.07}, {0.1, -0.07}, {-0.1, 0.07}, {-0.1, -0.07}};
  for (Leg leg : kAllLegs)
    s.set_foot(leg, Eigen::Vector3d(x + offsets[leg].x(), y + offsets[leg].y(), 0));
  return s;
}

// A planner stand-in: ceil(distance / 0.05) steps straight to the target; nothing crosses the
// wall at x in [1.0, 1.1]. Counts its calls.
struct Filler {
  int calls = 0;
  GapPlan operator()(const Stance& from, const Eigen::Vector2d& to, double radius) {
    ++calls;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (Leg leg : kAllLegs) c += 0.25 * from.foot_xy(leg);
    GapPlan p;
    const double lo = std::min(c.x(), to.x()), hi = std::max(c.x(), to.x());
    if (hi >= 1.0 && lo <= 1.1) return p;
    const int n =
        static_cast<int>(std::ceil(std::max(0.0, (to - c).norm() - radius) / 0.05 - 1e-9));
    for (int i = 0; i < n; ++i) {
      p.steps.push_back(Step{kFL, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    }
    p.found = true;
    p.end = At(to.x(), to.y());
    return p;
  }
};

// Demonstrated steps each moving the centroid by 5 cm along y = 0 from x0 to x1.
void Chain(double x0, double x1, std::vector<GraphStep>* steps) {
  for (double x = x0; x < x1 - 1e-9; x += 0.05) steps->push_back({At(x, 0), At(x + 0.05, 0), true});
}

TEST(TopologicalSearchTest, PlaysTheChainsFillsTheGapAndSkipsSpuriousSteps) {
  std::vector<GraphStep> steps;
  Chain(0.3, 0.55, &steps);  // 5 steps
  Chain(0.7, 0.9, &steps);   // 4 steps, 15 cm beyond the first chain's end
  // Spurious matches far to the side.
  steps.push_back({At(0.4, 0.5), At(0.45, 0.5), true});
  steps.push_back({At(0.6, -0.5), At(0.65, -0.5), true});
  Filler filler;
  const GapFiller f = [&](const Stance& a, const Eigen::Vector2d& b, double r) {
    return filler(a, b, r);
  };
  GapCache cache;
  const SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.98, 0), steps, f, {}, &cache);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 9);
  // The gap of 0.15 m (less the 3 cm radius): 3 planner steps; to the goal 8 cm beyond x = 0.9
  // (less its 5 cm radius): 1.
  EXPECT_EQ(r.planned, 4);
  EXPECT_DOUBLE_EQ(r.cost, 9 * 1.0 + 4 * 3.0);
  ASSERT_EQ(r.path.size(), 10u);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(r.path[static_cast<size_t>(i)].step, i);
  EXPECT_EQ(r.path[5].filler.size(), 3u);
  EXPECT_TRUE(r.path[0].filler.empty());
  EXPECT_EQ(r.path.back().step, -1);
  EXPECT_EQ(r.path.back().filler.size(), 1u);
  EXPECT_GT(r.gap_plans, 0);
  EXPECT_EQ(r.gap_plans, filler.calls);

  // Once the gaps are cached the same search plans nothing.
  filler.calls = 0;
  const SearchResult again = SearchPath(At(0.3, 0), Eigen::Vector2d(0.98, 0), steps, f, {}, &cache);
  ASSERT_TRUE(again.found);
  EXPECT_EQ(filler.calls, 0);
  EXPECT_EQ(again.gap_plans, 0);
  EXPECT_DOUBLE_EQ(again.cost, r.cost);
}

TEST(TopologicalSearchTest, PlannerStepsCostMoreSoADemonstratedDetourCanWin) {
  // From x = 0.3 to the goal at 0.5: the planner alone needs 3 steps (cost 9); a chain of 4
  // demonstrated steps gets there at cost 4.
  std::vector<GraphStep> steps;
  Chain(0.3, 0.5, &steps);
  Filler filler;
  const GapFiller f = [&](const Stance& a, const Eigen::Vector2d& b, double r) {
    return filler(a, b, r);
  };
  SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.5, 0), steps, f);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 3);  // the last step ends within the goal radius of 0.5
  EXPECT_EQ(r.planned, 0);
  // With planner steps as cheap as demonstrated ones, planning straight there is as good or better.
  SearchParams cheap;
  cheap.planned_cost = 0.5;
  r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.5, 0), steps, f, cheap);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 0);
  EXPECT_EQ(r.planned, 3);
}

TEST(TopologicalSearchTest, AGoalBehindAWallIsNotFound) {
  std::vector<GraphStep> steps;
  Chain(0.3, 0.9, &steps);
  Filler filler;
  const GapFiller f = [&](const Stance& a, const Eigen::Vector2d& b, double r) {
    return filler(a, b, r);
  };
  const SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(1.3, 0), steps, f);
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.path.empty());
  EXPECT_GT(r.expansions, 0);
}

}  // namespace
}  // namespace trajlib::dog::transfer
