// The report of the comparison experiment: per-maze figures and the per-method summary, as
// JSON (exp-maze-compare --json) and as a table.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>

#include "tests/experiments/maze/compare_experiment.h"

namespace trajlib::maze::dp {

/// One method's summary over the test mazes. Times are over the mazes the method solved
/// (none: 0); backups and success rates over all of them (unsolved runs count their backups and
/// the noisy trials of the policy they ended with).
struct MethodSummary {
  int mazes = 0;
  int solved = 0;
  double median_seconds = 0;
  double mean_seconds = 0;
  double median_backups = 0;  ///< DP methods only
  double mean_backups = 0;
  double mean_success = 0;  ///< mean over mazes of the noisy success rate
};

/// The summaries of value iteration, transfer, the library and the single trajectory. For the
/// single trajectory "solved" is "planned from the start" and the time that plan's.
struct CompareSummary {
  MethodSummary value_iteration;
  MethodSummary transfer;
  MethodSummary trajectory_library;
  /// The library after learning_trials trials: time = its planning and builds up to then.
  MethodSummary library_after_learning;
  MethodSummary single_trajectory;
};

CompareSummary Summarize(const CompareResult& result);

/// {"seed","noise","trials","train","world":{...},"astar":{...},"states","actions",
/// "mazes":[{"maze","name","mdp_seconds","grower_seconds","value_iteration","transfer",
/// "trajectory_library","single_trajectory"}],"summary":{"value_iteration","transfer",
/// "trajectory_library","library_after_learning","single_trajectory"}}, each summary a
/// MethodSummary (backups for the DP methods only). "seed" is a decimal string.
nlohmann::json CompareToJson(const CompareOptions& options, const CompareResult& result);

/// The per-maze table and the summary, as text.
void PrintCompareTable(const CompareOptions& options, const CompareResult& result,
                       std::ostream& out);

}  // namespace trajlib::maze::dp
