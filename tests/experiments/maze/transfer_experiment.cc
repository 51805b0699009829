// The transfer experiment of thesis 2.4.
#include "tests/experiments/maze/transfer_experiment.h"

#include <chrono>
#include <memory>
#include <string>

#include "server/maze/dp/policy_classifier.h"
#include "server/maze/dp/transfer.h"
#include "server/maze/dp/value_iteration.h"
#include "tests/experiments/maze/maze_pools.h"

namespace trajlib::maze::dp {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string EndName(const TrialResult& t) {
  std::string s;
  s.append(t.end == MazeEvent::kGoal ? "goal" : (t.end == MazeEvent::kHole ? "hole" : "timeout"));
  s.append(" at step ");
  s.append(std::to_string(t.steps));
  return s;
}

std::string Num(double v) {
  std::string s = std::to_string(v);
  return s;
}

}  // namespace

StatusOr<SolveResult> SolveByProtocol(const std::function<uint64_t()>& sweep,
                                      const std::function<StatusOr<TrialResult>()>& trial,
                                      const SolveProtocol& p) {
  SolveResult out;
  int next_trial = p.first_trial;
  while (out.sweeps < p.max_sweeps) {
    out.backups += sweep();
    ++out.sweeps;
    if (out.sweeps == next_trial) {
      TRAJLIB_ASSIGN_OR_RETURN(out.trial, trial());
      if (out.trial.solved) {
        out.solved = true;
        return out;
      }
      next_trial += p.trial_every;
    }
  }
  return out;
}

void MazePoolOptions::Report(const std::string& line) const {
  if (progress != nullptr) *progress << line << std::endl;
}

StatusOr<ExperimentResult> RunTransferExperiment(const ExperimentOptions& o) {
  if (o.train < 1 || o.train > o.train_pool || o.test < 1 || o.test > o.test_pool) {
    return Status::InvalidArgument("transfer experiment: train/test counts out of range");
  }
  for (int k : o.sequences) {
    if (k < 1) return Status::InvalidArgument("transfer experiment: sequences are 1-based");
  }
  TRAJLIB_ASSIGN_OR_RETURN(MazePools pools,
                           MakeMazePools(o.seed, o.train_pool, o.test_pool, o.maze));
  const std::vector<Layout>& train_pool = pools.train;
  const std::vector<Layout>& test_pool = pools.test;
  ExperimentResult result;
  double precompute = 0, vi_time = 0, gpi_time = 0;
  int precomputed = 0;
  uint64_t vi_sweeps = 0, gpi_sweeps = 0;

  auto build_mdp = [&](const Layout& l) -> StatusOr<std::unique_ptr<MazeMdp>> {
    const auto t0 = Clock::now();
    TRAJLIB_ASSIGN_OR_RETURN(MazeMdp made, MazeMdp::Create(l, o.dp));
    auto mdp = std::make_unique<MazeMdp>(std::move(made));
    precompute += Seconds(t0, Clock::now());
    ++precomputed;
    result.states = mdp->num_states();
    result.actions = mdp->num_actions();
    result.transition_bytes = mdp->TransitionBytes();
    return mdp;
  };
  auto solve_vi = [&](const MazeMdp& mdp, ValueIteration* vi) {
    return SolveByProtocol(
        [&] {
          const auto t0 = Clock::now();
          const uint64_t b = vi->Sweep();
          vi_time += Seconds(t0, Clock::now());
          ++vi_sweeps;
          return b;
        },
        [&] { return RunTrial(mdp, GreedyPolicy(mdp, vi->value().values), o.protocol.trial); },
        o.protocol);
  };

  // Training mazes each sequence needs, solved once each.
  const int half = o.train_pool / 2 > 0 ? o.train_pool / 2 : 1;
  auto pool_index = [&](int sequence, int j) { return ((sequence - 1) * half + j) % o.train_pool; };
  std::map<int, LocalPairs> pairs;
  for (int k : o.sequences) {
    for (int j = 0; j < o.train; ++j) {
      const int m = pool_index(k, j);
      if (pairs.count(m) != 0) continue;
      TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<MazeMdp> mdp,
                               build_mdp(train_pool[static_cast<size_t>(m)]));
      ValueIteration vi(*mdp);
      TRAJLIB_ASSIGN_OR_RETURN(const SolveResult r, solve_vi(*mdp, &vi));
      while (vi.sweeps() < o.train_sweeps) vi.Sweep();
      const LocalFeatures features(train_pool[static_cast<size_t>(m)], o.features);
      TRAJLIB_ASSIGN_OR_RETURN(pairs[m], DescribeSolvedMaze(*mdp, features, vi.policy(), vi.value(),
                                                            o.goal_valued_only));
      o.Report("train maze " + std::to_string(m) + ": " + (r.solved ? "solved" : "UNSOLVED") +
               " after " + std::to_string(r.sweeps) + " sweeps; " +
               std::to_string(pairs[m].size()) + " pairs");
    }
  }

  // Test mazes: the models, value iteration from scratch, the local descriptions.
  std::vector<std::unique_ptr<MazeMdp>> test_mdps;
  std::vector<MazeDescription> descriptions;
  for (int t = 0; t < o.test; ++t) {
    const Layout& l = test_pool[static_cast<size_t>(t)];
    TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<MazeMdp> mdp, build_mdp(l));
    test_mdps.push_back(std::move(mdp));
    ValueIteration vi(*test_mdps.back());
    TestMazeResult tr;
    tr.maze = t;
    TRAJLIB_ASSIGN_OR_RETURN(tr.scratch, solve_vi(*test_mdps.back(), &vi));
    if (!tr.scratch.solved) ++result.unsolved_scratch;
    result.tests.push_back(tr);
    const LocalFeatures features(l, o.features);
    descriptions.push_back(DescribeMaze(*test_mdps.back(), features));
    o.Report("test maze " + std::to_string(t) + ": value iteration " +
             (tr.scratch.solved ? "solved" : "UNSOLVED") + " after " +
             std::to_string(tr.scratch.sweeps) + " sweeps, " + std::to_string(tr.scratch.backups) +
             " backups");
  }

  // Transfer: per sequence, classifiers over the first n training mazes.
  for (int k : o.sequences) {
    TRAJLIB_ASSIGN_OR_RETURN(PolicyClassifier classifier,
                             PolicyClassifier::Create(FeatureDimension(o.features.description)));
    for (int n = 1; n <= o.train; ++n) {
      TRAJLIB_RETURN_IF_ERROR(AddPairs(pairs[pool_index(k, n - 1)], &classifier));
      const auto t0 = Clock::now();
      classifier.Build();
      const double build = Seconds(t0, Clock::now());
      if (classifier.size() >= result.classifier_pairs) {
        result.classifier_pairs = classifier.size();
        result.classifier_data_bytes = classifier.DataBytes();
        result.classifier_memory_bytes = classifier.MemoryBytes();
        result.classifier_build_seconds = build;
      }
      double sum = 0;
      for (int t = 0; t < o.test; ++t) {
        const MazeMdp& mdp = *test_mdps[static_cast<size_t>(t)];
        GpiOptions gpi = o.gpi;
        // A distinct stream per (sequence, count, test maze).
        gpi.seed = o.gpi.seed ^ (static_cast<uint64_t>(k) << 40) ^
                   (static_cast<uint64_t>(n) << 20) ^ static_cast<uint64_t>(t + 1);
        TRAJLIB_ASSIGN_OR_RETURN(
            std::vector<uint8_t> initial,
            InitialPolicy(mdp, descriptions[static_cast<size_t>(t)], classifier));
        TRAJLIB_ASSIGN_OR_RETURN(const std::unique_ptr<GeneralizedPolicyIteration> pi,
                                 GeneralizedPolicyIteration::Create(mdp, std::move(initial), gpi));
        TRAJLIB_ASSIGN_OR_RETURN(const SolveResult r,
                                 SolveByProtocol(
                                     [&] {
                                       const auto s0 = Clock::now();
                                       const uint64_t b = pi->Sweep();
                                       gpi_time += Seconds(s0, Clock::now());
                                       ++gpi_sweeps;
                                       return b;
                                     },
                                     [&] {
                                       return RunTrial(mdp, GreedyPolicy(mdp, pi->value().values),
                                                       o.protocol.trial);
                                     },
                                     o.protocol));
        TestMazeResult& tr = result.tests[static_cast<size_t>(t)];
        if (!r.solved) ++result.unsolved_transfer;
        tr.transfer[k][n] = r;
        const double rel = static_cast<double>(r.backups) / static_cast<double>(tr.scratch.backups);
        tr.relative[k][n] = rel;
        sum += rel;
        size_t goal_valued = 0;
        for (float f : pi->value().from_goal) goal_valued += f >= 0.5f ? 1 : 0;
        o.Report("sequence " + std::to_string(k) + ", " + std::to_string(n) +
                 " training mazes, test maze " + std::to_string(t) + ": " +
                 (r.solved ? "solved" : "UNSOLVED") + " after " + std::to_string(r.sweeps) +
                 " sweeps, relative " + Num(rel) + " (goal-valued states " +
                 std::to_string(goal_valued) + ", full updates accepted " +
                 std::to_string(pi->accepted()) + "/" + std::to_string(pi->attempted()) +
                 ", last trial " + EndName(r.trial) + ")");
      }
      result.relative_by_sequence[k][n] = sum / o.test;
    }
  }
  for (int n = 1; n <= o.train; ++n) {
    double sum = 0;
    for (int k : o.sequences) sum += result.relative_by_sequence[k][n];
    result.relative[n] = sum / static_cast<double>(o.sequences.size());
  }
  result.precompute_seconds = precomputed > 0 ? precompute / precomputed : 0;
  result.vi_sweep_ms = vi_sweeps > 0 ? 1000 * vi_time / static_cast<double>(vi_sweeps) : 0;
  result.gpi_sweep_ms = gpi_sweeps > 0 ? 1000 * gpi_time / static_cast<double>(gpi_sweeps) : 0;
  return result;
}

}  // namespace trajlib::maze::dp
