// Tests of the topological graph search on small hand-made graphs with a scripted gap filler.
#include "server/dog/transfer/topological_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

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

// The feet's horizontal centroid.
Eigen::Vector2d Centre12(const Stance& s) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (Leg leg : kAllLegs) c += 0.25 * s.foot_xy(leg);
  return c;
}

// A planner stand-in: ceil(distance / 0.05) steps straight to the target, landing on its stance
// when it has one; nothing crosses the wall at x in [1.0, 1.1]. Counts its calls (thread-safe),
// the most that ran at once, and the targets that came with a stance.
struct Filler {
  std::atomic<int> calls{0};
  std::atomic<int> running{0};
  std::atomic<int> most_running{0};
  std::atomic<int> with_stance{0};
  int sleep_ms = 0;
  GapPlan operator()(const Stance& from, const GapTarget& to) {
    ++calls;
    const int now = ++running;
    for (int m = most_running.load(); now > m && !most_running.compare_exchange_weak(m, now);) {
    }
    if (sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms));
    --running;
    if (to.stance.has_value()) ++with_stance;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (Leg leg : kAllLegs) c += 0.25 * from.foot_xy(leg);
    GapPlan p;
    const double lo = std::min(c.x(), to.centre.x()), hi = std::max(c.x(), to.centre.x());
    if (hi >= 1.0 && lo <= 1.1) return p;
    const int n = static_cast<int>(
        std::ceil(std::max(0.0, (to.centre - c).norm() - to.radius) / 0.05 - 1e-9));
    for (int i = 0; i < n; ++i) {
      p.steps.push_back(Step{kFL, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    }
    p.found = true;
    p.end = to.stance.value_or(At(to.centre.x(), to.centre.y()));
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
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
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
  EXPECT_GT(filler.with_stance, 0);  // gaps into steps aim at their start stance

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
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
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
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  const SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(1.3, 0), steps, f);
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.path.empty());
  EXPECT_GT(r.expansions, 0);
}

// The first test's graph.
std::vector<GraphStep> TwoChains() {
  std::vector<GraphStep> steps;
  Chain(0.3, 0.55, &steps);
  Chain(0.7, 0.9, &steps);
  steps.push_back({At(0.4, 0.5), At(0.45, 0.5), true});
  steps.push_back({At(0.6, -0.5), At(0.65, -0.5), true});
  return steps;
}

std::vector<int> PathSteps(const SearchResult& r) {
  std::vector<int> v;
  for (const PathElement& e : r.path) v.push_back(e.step);
  return v;
}

TEST(TopologicalSearchTest, BatchesOfGapsOnThreadsFindTheSamePathAsOneGapAtATime) {
  const std::vector<GraphStep> steps = TwoChains();
  Filler one_filler;
  const GapFiller one = [&](const Stance& a, const GapTarget& b) { return one_filler(a, b); };
  SearchParams sequential;
  sequential.batch_gaps = 1;
  const SearchResult base =
      SearchPath(At(0.3, 0), Eigen::Vector2d(0.98, 0), steps, one, sequential);
  ASSERT_TRUE(base.found);
  EXPECT_EQ(base.batches, base.gap_plans);
  EXPECT_EQ(one_filler.most_running, 1);

  std::vector<int> plans_by_threads;
  for (int threads : {1, 2, 4}) {
    Filler filler;
    filler.sleep_ms = 20;
    const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
    SearchParams params;
    params.batch_gaps = 4;
    params.threads = threads;
    const SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.98, 0), steps, f, params);
    ASSERT_TRUE(r.found) << threads;
    EXPECT_EQ(PathSteps(r), PathSteps(base)) << threads;
    EXPECT_DOUBLE_EQ(r.cost, base.cost) << threads;
    EXPECT_EQ(r.gap_plans, filler.calls) << threads;
    EXPECT_GE(r.gap_plans, base.gap_plans) << threads;  // the speculative ones on top
    EXPECT_LT(r.batches, r.gap_plans) << threads;       // some batches held several gaps
    if (threads == 1) {
      EXPECT_EQ(filler.most_running, 1);
    } else {
      EXPECT_GE(filler.most_running, 2) << threads;  // a batch's gaps planned at once
      EXPECT_LE(filler.most_running, threads) << threads;
    }
    plans_by_threads.push_back(r.gap_plans);
  }
  // The batches do not depend on the threads.
  EXPECT_EQ(plans_by_threads[0], plans_by_threads[1]);
  EXPECT_EQ(plans_by_threads[0], plans_by_threads[2]);
}

TEST(TopologicalSearchTest, AWeightedHeuristicPlansFewerGapsWithinItsBound) {
  // A long chain of demonstrated steps 2.5 cm apart (a crawl's centroid per step), with a copy
  // 3 cm to the side: A* plans the side chain's edges too, the weighted search fewer.
  std::vector<GraphStep> steps;
  for (double x = 0.3; x < 0.9 - 1e-9; x += 0.025) {
    steps.push_back({At(x, 0), At(x + 0.025, 0), true});
    steps.push_back({At(x, 0.03), At(x + 0.025, 0.03), true});
  }
  Filler a_filler, w_filler;
  const GapFiller a = [&](const Stance& s, const GapTarget& t) { return a_filler(s, t); };
  const GapFiller w = [&](const Stance& s, const GapTarget& t) { return w_filler(s, t); };
  SearchParams astar;
  astar.batch_gaps = 1;
  astar.heuristic_move = astar.max_centroid_move;  // admissible: A*
  astar.goal_from_every_node = false;              // the goal among the nearest only
  // Joins only into a start where the step before ended: a step 2.5 cm further on (0.10 m of
  // feet) is reached by a gap plan, as is the side chain.
  astar.stance_tolerance = 0.04;
  const SearchResult best = SearchPath(At(0.3, 0), Eigen::Vector2d(0.9, 0), steps, a, astar);
  SearchParams weighted = astar;
  weighted.heuristic_weight = 3;
  const SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.9, 0), steps, w, weighted);
  ASSERT_TRUE(best.found);
  ASSERT_TRUE(r.found);
  EXPECT_LE(r.cost, 3 * best.cost + 1e-9);
  EXPECT_LT(r.gap_plans, best.gap_plans);
}

TEST(TopologicalSearchTest, AnUnusableStepIsNeverEntered) {
  std::vector<GraphStep> steps;
  Chain(0.3, 0.5, &steps);  // 4 steps to x = 0.5
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.5, 0), steps, f);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 3);
  // The second step's stances refused on this terrain: the planner walks around it.
  steps[1].usable = false;
  r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.5, 0), steps, f);
  ASSERT_TRUE(r.found);
  for (const PathElement& e : r.path) EXPECT_NE(e.step, 1);
  EXPECT_GT(r.planned, 0);
}

TEST(TopologicalSearchTest, AStepNoPlanCanLandOnIsEnteredOnlyByAJoin) {
  std::vector<GraphStep> steps;
  Chain(0.3, 0.5, &steps);
  for (GraphStep& s : steps) s.plannable_start = false;
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  // From the chain's start every step joins the one before: played as before, no stance aimed at.
  SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.5, 0), steps, f);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 3);
  EXPECT_EQ(filler.with_stance, 0);
  // From 4 cm to the side (beyond the 3 cm gap radius) nothing joins: the planner goes
  // straight to the goal.
  r = SearchPath(At(0.3, 0.04), Eigen::Vector2d(0.5, 0), steps, f);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 0);
  EXPECT_EQ(filler.with_stance, 0);
}

TEST(TopologicalSearchTest, TheCacheTellsStanceTargetsApart) {
  GapCache cache;
  GapTarget a;
  a.centre = Eigen::Vector2d(0.5, 0);
  a.radius = 0.03;
  a.stance = At(0.5, 0);
  a.stance_tolerance = 0.08;
  GapTarget b = a;
  b.stance = At(0.5, 0.0);
  b.stance->set_foot(kFL, b.stance->foot(kFL) + Eigen::Vector3d(0.02, 0, 0));
  GapTarget goal = a;
  goal.stance.reset();
  cache.Put(At(0.3, 0), a, GapPlan{true, {}, At(0.5, 0)});
  EXPECT_NE(cache.Find(At(0.3, 0), a), nullptr);
  EXPECT_EQ(cache.Find(At(0.3, 0), b), nullptr);
  EXPECT_EQ(cache.Find(At(0.3, 0), goal), nullptr);
  EXPECT_EQ(cache.Find(At(0.31, 0), a), nullptr);
}

// Feet spread 5 cm wider each way around centroid (x, y): the same centroid as At(x, y), the
// feet 0.28 m (summed) from it.
Stance Wide(double x, double y) {
  Stance s;
  const Eigen::Vector2d offsets[4] = {{0.15, 0.12}, {0.15, -0.12}, {-0.15, 0.12}, {-0.15, -0.12}};
  for (Leg leg : kAllLegs)
    s.set_foot(leg, Eigen::Vector3d(x + offsets[leg].x(), y + offsets[leg].y(), 0));
  return s;
}

TEST(TopologicalSearchTest, TheDemonstratedMoveAndTheFeetKeepTheSearchOnTheChain) {
  // A crawl of 4 cm steps, each step's end the next one's start, and beside every step a
  // decoy at the same centroid with its feet spread wide (a gap into it needs a planner step).
  std::vector<GraphStep> steps;
  for (double x = 0.3; x < 0.98 - 1e-9; x += 0.04) {
    steps.push_back({At(x, 0), At(x + 0.04, 0), true});
    steps.push_back({Wide(x, 0), Wide(x + 0.04, 0), true});
  }
  const Eigen::Vector2d goal(0.98, 0);
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  SearchParams params;
  params.batch_gaps = 1;
  SearchResult r = SearchPath(At(0.3, 0), goal, steps, f, params);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.heuristic_move, 0.04, 1e-9);  // the demonstrated steps' median
  EXPECT_EQ(r.planned, 0);
  EXPECT_EQ(r.gap_plans, 0);  // nothing but joins taken
  // With the planner's largest move (A*) the search plans the decoys' gaps of the chain's
  // first part before it reaches the goal.
  SearchParams astar = params;
  astar.heuristic_move = astar.max_centroid_move;
  r = SearchPath(At(0.3, 0), goal, steps, f, astar);
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.heuristic_move, 0.05);
  EXPECT_EQ(r.planned, 0);
  EXPECT_GT(r.gap_plans, 0);
  // Without the feet's bound (a step moving a foot any distance) a decoy's gap looks as cheap
  // as a join: planned even with the demonstrated move.
  SearchParams centroid_only = params;
  centroid_only.max_step_length = 0;
  r = SearchPath(At(0.3, 0), goal, steps, f, centroid_only);
  ASSERT_TRUE(r.found);
  EXPECT_GT(r.gap_plans, 0);
}

TEST(TopologicalSearchTest, TheDemonstratedSuccessorIsASuccessorBeyondTheNearest) {
  // A chain, and at each step's end a dead end as near as the next step: a step whose start is
  // that end and whose end lies in the wall, from where nothing is planned. With one neighbour
  // the dead end is the nearest (listed first); the search goes on only by the chain's `next`.
  std::vector<GraphStep> steps;
  const int links = 4;
  for (int i = 0; i < links; ++i) {
    const double x = 0.3 + 0.05 * i;
    steps.push_back({At(x + 0.05, 0), At(1.05, 0), true});  // the dead end at the chain's end
  }
  for (int i = 0; i < links; ++i) {
    const double x = 0.3 + 0.05 * i;
    steps.push_back({At(x, 0), At(x + 0.05, 0), true});
  }
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  SearchParams params;
  params.neighbours = 1;
  params.goal_from_every_node = false;  // else the planner walks from the start to the goal
  const Eigen::Vector2d goal(0.3 + 0.05 * links, 0);
  SearchResult r = SearchPath(At(0.3, 0), goal, steps, f, params);
  EXPECT_FALSE(r.found);
  for (int i = 0; i + 1 < links; ++i) steps[static_cast<size_t>(links + i)].next = links + i + 1;
  filler.calls = 0;
  r = SearchPath(At(0.3, 0), goal, steps, f, params);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, links);
  EXPECT_EQ(r.planned, 0);
  EXPECT_EQ(filler.calls, 0);
}

TEST(TopologicalSearchTest, ADemonstratedCrossingIsPlayedByJoinsWhereNoPlanLeavesOrLands) {
  // A demonstration across the wall (x in [1.0, 1.1], which the filler cannot cross): 5 cm steps
  // from x = 0.8 to 1.3, each matched on its own, so that each one's start lies 1.2 cm (along
  // y) from the end of the one before: 4.8 cm of foot distance, within the gap target (3 cm,
  // 0.10 m) though not where the step before ended. The steps on the wall end (and the next
  // ones start) with a foot the planner refuses as a start: no plan leaves those ends or lands
  // on those starts. Each step's `next` is the one after it.
  std::vector<GraphStep> steps;
  for (int i = 0; i < 10; ++i) {
    const double x = 0.8 + 0.05 * i;
    const double y = (i % 2 == 0) ? 0.0 : 0.012;
    steps.push_back({At(x, y), At(x + 0.05, y), true});
    steps.back().next = i + 1 < 10 ? i + 1 : -1;
    const bool on_wall = x + 0.05 >= 0.95 && x + 0.05 <= 1.15;
    steps.back().plannable_end = !on_wall;
  }
  for (int i = 1; i < 10; ++i) {
    steps[static_cast<size_t>(i)].plannable_start = steps[static_cast<size_t>(i - 1)].plannable_end;
  }
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  const SearchResult r = SearchPath(At(0.8, 0), Eigen::Vector2d(1.3, 0), steps, f);
  ASSERT_TRUE(r.found);
  // The steps on the wall (2 to 6) played in order, each joined.
  std::vector<int> on_path = PathSteps(r);
  const auto at = std::find(on_path.begin(), on_path.end(), 2);
  ASSERT_NE(at, on_path.end());
  const size_t k = static_cast<size_t>(at - on_path.begin());
  ASSERT_LT(k + 4, r.path.size());
  for (size_t i = 0; i <= 4; ++i) {
    EXPECT_EQ(r.path[k + i].step, static_cast<int>(2 + i));
    if (i > 0) {
      EXPECT_TRUE(r.path[k + i].filler.empty()) << i;
    }
  }
  // When a join needs the feet within 4 cm (summed) of the next start, nothing crosses: the
  // wall's steps are entered and left by joins only.
  SearchParams params;
  params.stance_tolerance = 0.04;  // what a join allowed before: a foot sum of 4 cm
  EXPECT_FALSE(SearchPath(At(0.8, 0), Eigen::Vector2d(1.3, 0), steps, f, params).found);
}

TEST(TopologicalSearchTest, AJoinPastADemonstratedStepCostsItsMismatch) {
  // A crawl of 2 cm steps whose one moving foot goes 8 cm (the others stay): the start of the
  // step after next lies within the gap target of a step's end (centroid 2 cm, feet 8 cm). Each
  // step is played: a join past one would arrive 8 cm (of feet) off the start it plays.
  auto crawl = [](int i) {
    Stance s = At(0.3 + 0.02 * (i / 4) * 4, 0);
    for (int k = 0; k < i % 4; ++k) {
      const Leg leg = kAllLegs[static_cast<size_t>(k)];
      s.set_foot(leg, s.foot(leg) + Eigen::Vector3d(0.08, 0, 0));
    }
    return s;
  };
  std::vector<GraphStep> steps;
  for (int i = 0; i < 12; ++i) steps.push_back({crawl(i), crawl(i + 1), true});
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  const Eigen::Vector2d goal = Centre12(crawl(12));
  SearchParams params;
  params.goal_radius = 0.005;
  params.planned_cost = 100;  // demonstrated steps only: playing each against joining past
  params.mismatch_cost = 3;
  SearchResult r = SearchPath(crawl(0), goal, steps, f, params);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 12);
  EXPECT_EQ(r.planned, 0);
  // Without the mismatch's cost the search joins past every other step.
  params.mismatch_cost = 0;
  r = SearchPath(crawl(0), goal, steps, f, params);
  ASSERT_TRUE(r.found);
  EXPECT_LT(r.demonstrated, 12);
}

TEST(TopologicalSearchTest, AnEndNoPlanLeavesIsLeftOnlyByJoins) {
  // A chain whose second step ends where the planner refuses to start: from there only the
  // third step's start (the same stance) is entered; with the third step gone nothing is.
  std::vector<GraphStep> steps;
  Chain(0.3, 0.5, &steps);
  steps[1].plannable_end = false;
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  SearchParams params;
  params.goal_from_every_node = false;
  SearchResult r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.5, 0), steps, f, params);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 3);
  steps[2].usable = false;
  filler.calls = 0;
  r = SearchPath(At(0.3, 0), Eigen::Vector2d(0.5, 0), steps, f, params);
  ASSERT_TRUE(r.found);
  for (const PathElement& e : r.path) EXPECT_NE(e.step, 1);  // a dead end now
  // Every plan started elsewhere than at the second step's end.
  EXPECT_GT(filler.calls, 0);
}

TEST(TopologicalSearchTest, TheGoalIsReachedAcrossGroundWithoutSteps) {
  // Steps on the first part only, nothing on the new ground after x = 0.5 but dead ends (steps
  // starting there and ending in the wall, from where nothing is planned) that are nearer to a
  // step's end than the goal: the planner crosses the new ground from the last step to the goal.
  std::vector<GraphStep> steps;
  Chain(0.3, 0.5, &steps);
  for (int i = 0; i < 6; ++i) steps.push_back({At(0.55 + 0.05 * i, 0), At(1.05, 0), true});
  Filler filler;
  const GapFiller f = [&](const Stance& a, const GapTarget& b) { return filler(a, b); };
  const Eigen::Vector2d goal(0.9, 0);
  SearchParams nearest_only;
  nearest_only.goal_from_every_node = false;
  EXPECT_FALSE(SearchPath(At(0.3, 0), goal, steps, f, nearest_only).found);
  const SearchResult r = SearchPath(At(0.3, 0), goal, steps, f);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.demonstrated, 4);
  EXPECT_EQ(r.path.back().step, -1);
  EXPECT_EQ(r.path.back().filler.size(), 7u);  // 0.4 m less the 5 cm radius, 5 cm a step
}

}  // namespace
}  // namespace trajlib::dog::transfer
