// The measurement of thesis 2.4: backups until a policy solves a maze, from scratch (value
// iteration) and with transfer (generalized policy iteration from a classifier's policy),
// over pools of random mazes.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "drivers/maze/maze_generator.h"
#include "idl/status.h"
#include "server/maze/dp/local_features.h"
#include "server/maze/dp/maze_mdp.h"
#include "server/maze/dp/policy_iteration.h"
#include "server/maze/dp/trial.h"

namespace trajlib::maze::dp {

/// 2.4: 200 sweeps, then a trial every 50 sweeps, up to 1000 sweeps.
struct SolveProtocol {
  int first_trial = 200;
  int trial_every = 50;
  int max_sweeps = 1000;
  TrialOptions trial;
};

struct SolveResult {
  bool solved = false;
  int sweeps = 0;        ///< sweeps made (at the successful trial, or max_sweeps)
  uint64_t backups = 0;  ///< backups made by then
  TrialResult trial;     ///< the last trial
};

/// Runs `sweep` (returning its backups) and `trial` on `protocol`'s schedule until a trial
/// solves the maze or max_sweeps is reached. The first error of `trial` ends it.
StatusOr<SolveResult> SolveByProtocol(const std::function<uint64_t()>& sweep,
                                      const std::function<StatusOr<TrialResult>()>& trial,
                                      const SolveProtocol& protocol);

/// What every ch. 2 experiment over maze pools sets (exp-dp-transfer's ExperimentOptions,
/// exp-maze-compare's CompareOptions): the pools (MakeMazePools), the DP world, the local
/// features and policy iteration, the solve protocol, and how training mazes are solved.
struct MazePoolOptions {
  uint64_t seed = 1;
  int train_pool = 30;  ///< training mazes generated
  int test_pool = 10;   ///< test mazes generated
  GeneratorOptions maze;
  DpParams dp;
  FeatureParams features;
  GpiOptions gpi;
  /// The solve protocol of 2.4 (its trial noiseless) for value iteration and transfer.
  SolveProtocol protocol;
  /// Value-iteration sweeps for a training maze: it is solved by the protocol and then swept
  /// up to this many sweeps in all, so that its policy is settled before it is described.
  int train_sweeps = 400;
  std::ostream* progress = nullptr;  ///< progress lines, when set

  /// Writes `line` and a newline to progress, when set.
  void Report(const std::string& line) const;
};

struct ExperimentOptions : MazePoolOptions {
  int train = 15;  ///< classifiers with 1 … train training mazes are measured
  int test = 10;   ///< test mazes used (the first of the pool)
  /// Training sequences to run, 1-based: sequence k takes the pool from maze (k−1)·15 on
  /// (cyclically), so the thesis's two sequences use disjoint halves of the 30 mazes.
  std::vector<int> sequences = {1, 2};
  bool goal_valued_only = true;  ///< see DescribeSolvedMaze
};

struct TestMazeResult {
  int maze = 0;
  SolveResult scratch;
  /// Per sequence, per training-maze count (1-based): the transfer run and its relative
  /// computation (transfer backups ÷ scratch backups; censored runs count their backups).
  std::map<int, std::map<int, SolveResult>> transfer;
  std::map<int, std::map<int, double>> relative;
};

struct ExperimentResult {
  std::vector<TestMazeResult> tests;
  /// Mean over test mazes per sequence and count, and over sequences too.
  std::map<int, std::map<int, double>> relative_by_sequence;
  std::map<int, double> relative;
  // Measurements.
  size_t states = 0;
  int actions = 0;
  double precompute_seconds = 0;  ///< mean per maze (transitions)
  double vi_sweep_ms = 0;         ///< mean time of one value-iteration sweep
  double gpi_sweep_ms = 0;        ///< mean time of one policy-iteration sweep
  size_t transition_bytes = 0;    ///< one maze
  size_t classifier_pairs = 0;    ///< the largest classifier built
  size_t classifier_data_bytes = 0;
  size_t classifier_memory_bytes = 0;
  double classifier_build_seconds = 0;
  int unsolved_scratch = 0;
  int unsolved_transfer = 0;
};

/// Generates the pools (MakeMazePools from options.seed), solves the training
/// mazes a sequence needs by value iteration, and for every test maze measures value
/// iteration from scratch and transfer with 1 … train training mazes per sequence.
/// kInvalidArgument for counts out of range (train > train_pool, test > test_pool, a sequence
/// < 1) or a maze the generator cannot make.
StatusOr<ExperimentResult> RunTransferExperiment(const ExperimentOptions& options);

}  // namespace trajlib::maze::dp
