// A quick, reduced transfer experiment (small mazes, short protocol) and the solve protocol.
#include "tests/experiments/maze/transfer_experiment.h"

#include <gtest/gtest.h>

#include "tests/experiments/maze/small_mazes.h"

namespace trajlib::maze::dp {
namespace {

TEST(SolveProtocolTest, TrialsOnScheduleUntilSolved) {
  SolveProtocol p;
  int sweeps = 0;
  std::vector<int> trials_at;
  const SolveResult r = SolveByProtocol(
                            [&] {
                              ++sweeps;
                              return uint64_t{10};
                            },
                            [&] {
                              trials_at.push_back(sweeps);
                              TrialResult t;
                              t.solved = sweeps >= 300;
                              return t;
                            },
                            p)
                            .value();
  EXPECT_TRUE(r.solved);
  EXPECT_EQ(r.sweeps, 300);
  EXPECT_EQ(r.backups, 3000u);
  EXPECT_EQ(trials_at, (std::vector<int>{200, 250, 300}));
  // Never solved: stops at max_sweeps.
  const SolveResult never =
      SolveByProtocol([] { return uint64_t{1}; }, [] { return TrialResult{}; }, p).value();
  EXPECT_FALSE(never.solved);
  EXPECT_EQ(never.sweeps, 1000);
}

TEST(TransferExperimentTest, ReducedExperimentRuns) {
  ExperimentOptions o;
  testing::UseSmallMazes(&o);
  o.train_pool = 2;
  o.test_pool = 1;
  o.train = 2;
  o.test = 1;
  o.sequences = {1};
  const auto r = RunTransferExperiment(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->tests.size(), 1u);
  EXPECT_TRUE(r->tests[0].scratch.solved);
  ASSERT_EQ(r->relative.size(), 2u);
  for (const auto& [n, rel] : r->relative) {
    EXPECT_GT(rel, 0.0) << n;
    EXPECT_LE(rel, 1.0) << n;  // GPI sweeps cost far less than VI sweeps
  }
  EXPECT_GT(r->classifier_pairs, 0u);
  o.train = 3;  // more than the pool
  EXPECT_FALSE(RunTransferExperiment(o).ok());
}

}  // namespace
}  // namespace trajlib::maze::dp
