// A quick, reduced comparison experiment (small mazes, short protocol, few trials): each method's
// figures are consistent with what it did, and the report has its keys.
#include "tests/experiments/maze/compare_experiment.h"

#include <gtest/gtest.h>

#include "tests/experiments/maze/compare_report.h"
#include "tests/experiments/maze/maze_pools.h"
#include "tests/experiments/maze/small_mazes.h"

namespace trajlib::maze::dp {
namespace {

CompareOptions Reduced() {
  CompareOptions o;
  testing::UseSmallMazes(&o);
  o.train_pool = 2;
  o.test_pool = 2;
  o.train = 1;
  o.test = 2;
  o.trials = 4;
  // Noise at which the first plan of both small mazes fails its first trial, so that the
  // library grows.
  o.noise = 0.02;
  o.max_growth = 8;
  o.max_library_trials = 12;
  o.learning_trials = 8;
  return o;
}

void ExpectRobustness(const Robustness& r, int trials, const char* what) {
  EXPECT_EQ(r.trials, trials) << what;
  EXPECT_GE(r.successes, 0) << what;
  EXPECT_EQ(r.successes + r.holes + r.timeouts, trials) << what;  // every trial ends somehow
  EXPECT_GE(r.rate(), 0.0) << what;
  EXPECT_LE(r.rate(), 1.0) << what;
  EXPECT_DOUBLE_EQ(r.rate(), static_cast<double>(r.successes) / trials) << what;
}

TEST(MazePoolsTest, TestPoolFollowsTheTrainingPool) {
  GeneratorOptions g;
  g.width = 0.12;
  g.height = 0.08;
  g.walls = 3;
  g.holes = 2;
  const auto a = MakeMazePools(5, 2, 3, g);
  const auto b = MakeMazePools(5, 2, 1, g);
  const auto c = MakeMazePools(5, 1, 1, g);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_EQ(a->train.size(), 2u);
  ASSERT_EQ(a->test.size(), 3u);
  EXPECT_EQ(LayoutToJson(a->test[0]), LayoutToJson(b->test[0]));
  EXPECT_NE(LayoutToJson(a->test[0]), LayoutToJson(c->test[0]));
  EXPECT_FALSE(MakeMazePools(5, -1, 1, g).ok());
}

TEST(CompareExperimentTest, ReducedComparisonRuns) {
  const CompareOptions o = Reduced();
  const auto r = RunCompareExperiment(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->mazes.size(), 2u);
  ASSERT_GT(r->states, 0u);
  ASSERT_EQ(r->actions, 9);
  EXPECT_GT(r->classifier_pairs, 0u);
  int library_successes = 0;
  int grown = 0;
  for (const CompareMazeResult& m : r->mazes) {
    SCOPED_TRACE(m.maze);
    // Value iteration solves the small maze; every sweep backs up every (state, action).
    const DpRun& vi = m.value_iteration;
    EXPECT_TRUE(vi.solved);
    EXPECT_GE(vi.sweeps, o.protocol.first_trial);
    EXPECT_EQ(vi.backups, static_cast<uint64_t>(vi.sweeps) * r->states * 9u);
    EXPECT_GT(vi.seconds(), 0.0);
    EXPECT_GT(vi.trial_steps, 0);
    ExpectRobustness(vi.noisy, o.trials, "value iteration");
    // Transfer: policy evaluation sweeps cost one backup per state plus a few full updates.
    const DpRun& tr = m.transfer;
    EXPECT_GT(tr.sweeps, 0);
    EXPECT_GT(tr.init_seconds, 0.0);
    EXPECT_LT(tr.backups, static_cast<uint64_t>(tr.sweeps) * r->states * 9u);
    EXPECT_GE(tr.backups, static_cast<uint64_t>(tr.sweeps) * r->states);
    ExpectRobustness(tr.noisy, o.trials, "transfer");
    // The library: planned from the start, grown within its limits.
    const LibraryRun& l = m.library;
    ASSERT_TRUE(l.planned) << l.first_status;
    EXPECT_EQ(l.first_status, "EXACT_SOLUTION");
    EXPECT_GT(l.first_plan_steps, 0);
    EXPECT_GE(l.trajectories, 1);
    EXPECT_LE(l.trajectories, o.max_growth);
    EXPECT_GE(l.plans, l.trajectories);
    EXPECT_GE(l.pairs, static_cast<size_t>(l.first_plan_steps));
    EXPECT_GE(l.trials, 1);
    // The first plan, then at most one plan per failed trial.
    EXPECT_LE(l.trajectories, l.solved ? l.trials : l.trials + 1);
    if (l.learned_trajectories > 1) ++grown;  // before the first success or while learning
    EXPECT_LE(l.trials, o.max_library_trials);
    EXPECT_GT(l.seconds(), 0.0);
    EXPECT_GE(l.seconds(), l.first_plan_seconds);
    EXPECT_GT(l.build_seconds, 0.0);
    ExpectRobustness(l.noisy, o.trials, "library");
    ExpectRobustness(l.single, o.trials, "single trajectory");
    // Learning goes on from the first success to learning_trials, only growing.
    ExpectRobustness(l.learned, o.trials, "library after learning");
    EXPECT_GE(l.learned_trials, l.trials);
    EXPECT_LE(l.learned_trials, std::max(l.trials, o.learning_trials));
    EXPECT_GE(l.learned_trajectories, l.trajectories);
    EXPECT_LE(l.learned_trajectories, o.max_growth);
    EXPECT_GE(l.learned_pairs, l.pairs);
    EXPECT_GE(l.learned_seconds, l.seconds());
    if (l.solved) {
      ++library_successes;
      EXPECT_EQ(l.learned_trials, std::max(l.trials, o.learning_trials));
    } else {
      EXPECT_EQ(l.learned_trials, l.trials);  // no learning without a first success
    }
  }
  EXPECT_GE(library_successes, 1);
  EXPECT_GE(grown, 1);  // growth from a failed trial's last states was exercised

  const nlohmann::json j = CompareToJson(o, *r);
  for (const char* key : {"seed", "noise", "trials", "train", "mazes", "summary", "astar"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["seed"], std::to_string(o.seed));  // a 64-bit seed is a string in JSON
  ASSERT_EQ(j["mazes"].size(), 2u);
  for (const char* key :
       {"value_iteration", "transfer", "trajectory_library", "single_trajectory"}) {
    if (std::string(key) == "trajectory_library") {
      EXPECT_TRUE(j["mazes"][0][key].contains("learned"));
    }
    EXPECT_TRUE(j["mazes"][0].contains(key)) << key;
    ASSERT_TRUE(j["summary"].contains(key)) << key;
    EXPECT_TRUE(j["summary"][key].contains("mean_success_rate")) << key;
    EXPECT_TRUE(j["summary"][key].contains("median_seconds")) << key;
  }
  EXPECT_TRUE(j["summary"].contains("library_after_learning"));
  EXPECT_TRUE(j["summary"]["value_iteration"].contains("mean_backups"));
  EXPECT_EQ(j["summary"]["value_iteration"]["solved"].get<int>(), 2);
  EXPECT_EQ(j["mazes"][1]["value_iteration"]["backups"].get<uint64_t>(),
            r->mazes[1].value_iteration.backups);
  const CompareSummary s = Summarize(*r);
  EXPECT_DOUBLE_EQ(
      s.value_iteration.mean_success,
      (r->mazes[0].value_iteration.noisy.rate() + r->mazes[1].value_iteration.noisy.rate()) / 2);

  CompareOptions bad = o;
  bad.train = 3;  // more than the training pool
  EXPECT_FALSE(RunCompareExperiment(bad).ok());
  bad = o;
  bad.trials = 0;
  EXPECT_FALSE(RunCompareExperiment(bad).ok());
}

TEST(CompareExperimentTest, MedianOfOddAndEvenCounts) {
  EXPECT_DOUBLE_EQ(Median({}), 0.0);
  EXPECT_DOUBLE_EQ(Median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(Median({4, 1, 3, 2}), 2.5);
}

}  // namespace
}  // namespace trajlib::maze::dp
