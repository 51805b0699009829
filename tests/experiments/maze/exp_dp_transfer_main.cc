// exp-dp-transfer: the transfer experiment of thesis 2.4 (fig 2.4; figs 2.5-2.7 by options).
#include <CLI/CLI.hpp>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "tests/experiments/maze/transfer_experiment.h"

namespace {

using trajlib::maze::dp::Description;
using trajlib::maze::dp::ExperimentOptions;
using trajlib::maze::dp::ExperimentResult;

nlohmann::json ToJson(const ExperimentOptions& o, const ExperimentResult& r) {
  nlohmann::json j;
  nlohmann::json rel = nlohmann::json::object();
  for (const auto& [n, v] : r.relative) rel[std::to_string(n)] = v;
  j["relative_computation"] = rel;
  nlohmann::json seq = nlohmann::json::object();
  for (const auto& [k, m] : r.relative_by_sequence) {
    nlohmann::json s = nlohmann::json::object();
    for (const auto& [n, v] : m) s[std::to_string(n)] = v;
    seq[std::to_string(k)] = s;
  }
  j["relative_computation_by_sequence"] = seq;
  nlohmann::json tests = nlohmann::json::array();
  for (const auto& t : r.tests) {
    nlohmann::json x;
    x["maze"] = t.maze;
    x["scratch"] = {{"solved", t.scratch.solved},
                    {"sweeps", t.scratch.sweeps},
                    {"backups", t.scratch.backups},
                    {"trial_steps", t.scratch.trial.steps}};
    nlohmann::json tr = nlohmann::json::object();
    for (const auto& [k, m] : t.transfer) {
      nlohmann::json s = nlohmann::json::object();
      for (const auto& [n, res] : m) {
        s[std::to_string(n)] = {{"solved", res.solved},
                                {"sweeps", res.sweeps},
                                {"backups", res.backups},
                                {"relative", t.relative.at(k).at(n)}};
      }
      tr[std::to_string(k)] = s;
    }
    x["transfer"] = tr;
    tests.push_back(x);
  }
  j["tests"] = tests;
  j["seed"] = trajlib::client::IdJson(o.seed);
  j["states"] = r.states;
  j["actions"] = r.actions;
  j["full_update_fraction"] = o.gpi.full_update_fraction;
  j["description"] = o.features.description == Description::kMotion ? "motion" : "goal";
  j["precompute_seconds_per_maze"] = r.precompute_seconds;
  j["transition_bytes_per_maze"] = r.transition_bytes;
  j["vi_sweep_ms"] = r.vi_sweep_ms;
  j["gpi_sweep_ms"] = r.gpi_sweep_ms;
  j["classifier"] = {{"pairs", r.classifier_pairs},
                     {"data_bytes", r.classifier_data_bytes},
                     {"memory_bytes", r.classifier_memory_bytes},
                     {"memory_over_data", r.classifier_data_bytes > 0
                                              ? static_cast<double>(r.classifier_memory_bytes) /
                                                    static_cast<double>(r.classifier_data_bytes)
                                              : 0.0},
                     {"build_seconds", r.classifier_build_seconds}};
  j["unsolved_scratch"] = r.unsolved_scratch;
  j["unsolved_transfer"] = r.unsolved_transfer;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Transfer of value-function policies between marble mazes (Stolle 2008, ch. 2): backups "
      "until a policy solves each test maze, transfer relative to value iteration"};
  ExperimentOptions o;
  int sequence = 0;
  bool json = false;
  std::string description = "motion";
  int actions = 9;
  app.add_option("--train", o.train, "training mazes (classifiers with 1..N are measured)");
  app.add_option("--test", o.test, "test mazes");
  app.add_option("--sequence", sequence, "run only training sequence K (1 or 2); 0: both");
  app.add_flag("--json", json, "print one JSON document on stdout");
  app.add_option("--seed", o.seed, "seed of the maze pools and the random full updates");
  app.add_option("--train-pool", o.train_pool, "training mazes generated (30)");
  app.add_option("--test-pool", o.test_pool, "test mazes generated (10)");
  app.add_option("--description", description, "local description: motion (2.3.1) or goal (2.5)")
      ->check(CLI::IsMember({"motion", "goal"}));
  app.add_option("--actions", actions, "9 or 25 actions (fig 2.6)")->check(CLI::IsMember({9, 25}));
  app.add_option("--full-updates", o.gpi.full_update_fraction,
                 "fraction of states fully updated per sweep (0.005; fig 2.7)");
  app.add_option("--train-sweeps", o.train_sweeps, "value-iteration sweeps per training maze");
  app.add_option("--speed-weight", o.features.speed_weight, "weight of speed in the features");
  app.add_option("--distance-scale", o.features.distance_scale, "squashing length scale (m)");
  app.add_option("--max-sweeps", o.protocol.max_sweeps, "sweeps before giving up (1000)");
  app.add_option("--first-trial", o.protocol.first_trial, "sweeps before the first trial (200)");
  app.add_option("--trial-every", o.protocol.trial_every, "sweeps between trials (50)");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-dp-transfer")) {
    return *exit;
  }
  if (sequence != 0) o.sequences = {sequence};
  o.gpi.seed = o.seed;
  o.features.description =
      description == "motion" ? Description::kMotion : Description::kGoalAligned;
  o.dp.action_levels = actions == 25 ? 5 : 3;
  o.progress = &std::cerr;
  std::cerr << "exp-dp-transfer: seed " << o.seed << ", " << o.train << " training and " << o.test
            << " test mazes" << std::endl;
  auto result = trajlib::maze::dp::RunTransferExperiment(o);
  if (!result.ok()) return trajlib::client::ReportError("exp-dp-transfer", result.status(), json);
  const nlohmann::json j = ToJson(o, *result);
  if (json) {
    trajlib::client::PrintJson(j, 2);
  } else {
    std::cout << "states " << result->states << ", actions " << result->actions << "\n";
    std::cout << "value-iteration sweep " << result->vi_sweep_ms << " ms, transitions "
              << result->transition_bytes / 1e6 << " MB per maze, precompute "
              << result->precompute_seconds << " s per maze\n";
    std::cout << "relative computation (mean over test mazes):\n";
    for (const auto& [n, v] : result->relative) std::cout << "  " << n << ": " << v << "\n";
  }
  return 0;
}
