// The thesis's central comparison (ch. 1, 3) on the mazes of 2.4: time to a first
// successful policy and success under noise for value iteration, transfer-initialised policy
// iteration and a trajectory library grown from A* plans, all in the ch. 2 world.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "drivers/maze/maze_generator.h"
#include "idl/status.h"
#include "server/maze/astar_planner.h"
#include "server/maze/dp/local_features.h"
#include "server/maze/dp/maze_mdp.h"
#include "server/maze/dp/policy_iteration.h"
#include "server/maze/planner.h"
#include "tests/experiments/maze/transfer_experiment.h"

namespace trajlib::maze::dp {

/// The A* parameters of the comparison: AStarParams' defaults with max_force =
/// force_resolution = dp.max_force, so that A*'s 9 actions are the DP's 9 (0 and ±max_force per
/// axis), and a velocity pruning bin of 4 mm/s, two periods of full force in this world (1/60
/// s, 0.127 m/s² net: 2.1 mm/s a period; the ch. 3 world's is 21 mm/s). The default bin, 12.5
/// mm/s, is six such periods: a node's children stay in its bin, are pruned, and A* can exhaust
/// its search at the start. The default heuristic weight and hole cost (15, 1e-3) are kept
/// (chosen by exp-maze-compare; see tests/experiments/RESULTS.md).
AStarParams CompareAStarParams(const DpParams& dp);

/// The pools have exp-dp-transfer's sizes, so that test maze i is the same maze for the same
/// seed; the test pool is enlarged to `test` when that is larger (later test mazes do not
/// change earlier ones).
struct CompareOptions : MazePoolOptions {
  int train = 5;  ///< training mazes for transfer: the first of the training pool
  int test = 10;  ///< test mazes: the first of the test pool
  /// Force noise of the robustness trials (SimParams::noise, N per m/s) and of the library's
  /// trials, and their count: trial k (1-based) has noise seed k.
  double noise = 0.003;
  int trials = 20;
  /// A* for the library and its budget per plan. The default is CompareAStarParams of the
  /// default DpParams: set it again after changing dp.max_force.
  AStarParams astar = CompareAStarParams(DpParams{});
  PlannerLimits limits;
  /// Library growth: trajectories in the library at most (the first plan included), and
  /// trials before giving up.
  int max_growth = 30;
  int max_library_trials = 60;
  /// After its first success the library goes on learning as a robot's would: more noisy
  /// trials, growing after each failure, up to this many library trials in all (the first
  /// ones included); then its success under noise is measured again (LibraryRun::learned).
  /// The library's own trials use noise seeds 1001, 1002, ..., never the robustness trials'
  /// 1..trials. 0: no learning beyond the first success.
  int learning_trials = 30;
  /// After a failed trial, growth plans from every `backup_stride`-th of the last
  /// `failure_steps` states, latest first (trajlib-maze's 60 and 3 at 30 Hz: 2 s in steps of
  /// 0.1 s), and adds the first plan found.
  int failure_steps = 120;
  int backup_stride = 6;
};

/// Successes of a frozen policy over a series of noisy trials.
struct Robustness {
  int trials = 0;
  int successes = 0;
  int holes = 0;     ///< trials that ended in a hole
  int timeouts = 0;  ///< trials that gave up at max_steps
  double rate() const { return trials > 0 ? static_cast<double>(successes) / trials : 0.0; }
};

/// Value iteration or transfer on one test maze. Times are wall-clock seconds on this
/// maze; `seconds()` is the time to the first successful policy (or to giving up).
struct DpRun {
  bool solved = false;
  int sweeps = 0;
  uint64_t backups = 0;
  double init_seconds = 0;   ///< transfer: the test maze's local features and initial policy
  double sweep_seconds = 0;  ///< the sweeps
  double trial_seconds = 0;  ///< the protocol's noiseless trials
  int trial_steps = 0;       ///< of the last protocol trial
  /// The greedy policy over the values at the end (the one the last trial ran), noisy.
  Robustness noisy;
  double seconds() const { return init_seconds + sweep_seconds + trial_seconds; }
};

/// The trajectory library on one test maze.
struct LibraryRun {
  bool planned = false;      ///< A* found a plan from the start
  std::string first_status;  ///< PlannerStatusName of the plan from the start
  bool solved = false;       ///< a noisy trial succeeded before the growth limits
  int trials = 0;        ///< noisy trials until the first success (or giving up), the last included
  int trajectories = 0;  ///< in the library at that point
  size_t pairs = 0;
  int plans = 0;  ///< A* plans attempted (impossible states not counted), learning's too
  double planning_seconds = 0;    ///< all plans, the first and learning's included
  double build_seconds = 0;       ///< PolicyLibrary::Build of every library version
  double trial_seconds = 0;       ///< all the library's trials (not part of seconds())
  double first_plan_seconds = 0;  ///< the plan from the start
  int first_plan_steps = 0;
  /// The library at its first success, frozen, over the robustness trials.
  Robustness noisy;
  /// After learning (CompareOptions::learning_trials): its trials, trajectories and pairs, the
  /// planning and build time up to then (the first success's included), and its success.
  int learned_trials = 0;
  int learned_trajectories = 0;
  size_t learned_pairs = 0;
  double learned_seconds = 0;
  Robustness learned;
  /// The first plan alone (a library of one trajectory): the single-trajectory baseline.
  Robustness single;
  /// Planning and builds until the first success (or giving up); learning's come after.
  double first_seconds = 0;
  double seconds() const { return first_seconds; }
};

struct CompareMazeResult {
  int maze = 0;
  std::string name;
  double mdp_seconds = 0;     ///< MazeMdp construction (the DP methods' model)
  double grower_seconds = 0;  ///< MazeGrower construction (the planner's c-space grid)
  DpRun value_iteration;
  DpRun transfer;
  LibraryRun library;
};

struct CompareResult {
  std::vector<CompareMazeResult> mazes;
  size_t states = 0;
  int actions = 0;
  size_t classifier_pairs = 0;
  double train_seconds = 0;  ///< solving and describing the training mazes (not per maze)
};

/// Generates the pools, solves the first `train` training mazes by value iteration (the
/// protocol, then up to train_sweeps) and builds the transfer classifier from them; then per
/// test maze: value iteration from scratch by the protocol, transfer-initialised policy
/// iteration by the protocol, and the library (an A* plan from the start on the noiseless
/// simulator of the DP's physics, then trials of the nearest-neighbour policy of
/// core::PolicyLibrary with noise seeds 1, 2, ..., growing from the last states before each
/// failure until a trial succeeds or the limits are hit). Every method's final policy then runs
/// the same `trials` noisy trials (seeds 1..trials); so does the library's first plan alone.
/// Library actions are mapped to the nearest DP action (they are the same 9 forces).
/// kInvalidArgument for counts out of range (train < 1 or > train_pool, test < 1, trials < 1,
/// max_growth < 1, noise negative) or a maze the generator cannot make.
StatusOr<CompareResult> RunCompareExperiment(const CompareOptions& options);

/// The median of `values` (0 when empty).
double Median(std::vector<double> values);

}  // namespace trajlib::maze::dp
