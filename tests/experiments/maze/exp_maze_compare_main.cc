// exp-maze-compare: the thesis's central comparison on the ch. 2 mazes.
#include <CLI/CLI.hpp>
#include <chrono>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "tests/experiments/maze/compare_experiment.h"
#include "tests/experiments/maze/compare_report.h"

int main(int argc, char** argv) {
  CLI::App app{
      "The central comparison of Stolle 2008 on the marble mazes of ch. 2: time to a first "
      "successful policy and success rate under noise for value iteration, transfer-initialised "
      "policy iteration and a trajectory library grown from A* plans, all in the ch. 2 world "
      "(1/60 s, friction 0.005, 9 actions of 0/±1.475 mN per axis)"};
  trajlib::maze::dp::CompareOptions o;
  bool json = false;
  std::string json_file;
  double plan_seconds = o.limits.time.count();
  app.add_option("--test", o.test, "test mazes (the first of exp-dp-transfer's test pool)");
  app.add_option("--train", o.train, "training mazes for transfer (5)");
  app.add_option("--seed", o.seed, "seed of the maze pools (as exp-dp-transfer's)");
  app.add_option("--noise", o.noise, "force noise of the trials, N per m/s (0.003)");
  app.add_option("--trials", o.trials, "noisy trials per policy (20; seeds 1..K)");
  app.add_option("--max-growth", o.max_growth, "trajectories in a library at most (30)");
  app.add_option("--max-library-trials", o.max_library_trials,
                 "library trials before giving up (60)");
  app.add_option("--learning-trials", o.learning_trials,
                 "after its first success the library goes on learning up to this many trials "
                 "in all, and is measured again (30; 0: not)");
  app.add_option("--heuristic-weight", o.astar.heuristic_weight, "A* heuristic weight (15)");
  app.add_option("--hole-cost", o.astar.hole_cost, "A* hole cost (1e-3)");
  app.add_option("--velocity-bin", o.astar.velocity_bin, "A* velocity pruning bin, m/s (0.004)");
  app.add_option("--position-bin", o.astar.position_bin, "A* position pruning bin, m (0.003)");
  app.add_option("--plan-seconds", plan_seconds, "time limit of one A* plan (5)");
  app.add_option("--max-sweeps", o.protocol.max_sweeps, "sweeps before giving up (1000)");
  app.add_flag("--json", json, "print one JSON document on stdout");
  app.add_option("--write-json", json_file, "also write the JSON document to this file");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-maze-compare")) {
    return *exit;
  }
  o.limits.time = std::chrono::duration<double>(plan_seconds);
  o.gpi.seed = o.seed;
  o.progress = &std::cerr;
  std::cerr << "exp-maze-compare: seed " << o.seed << ", " << o.train << " training and " << o.test
            << " test mazes, noise " << o.noise << " N per m/s, " << o.trials << " trials"
            << std::endl;
  const auto t0 = std::chrono::steady_clock::now();
  auto result = trajlib::maze::dp::RunCompareExperiment(o);
  if (!result.ok()) return trajlib::client::ReportError("exp-maze-compare", result.status(), json);
  std::cerr << "exp-maze-compare: done in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s"
            << std::endl;
  const nlohmann::json doc = trajlib::maze::dp::CompareToJson(o, *result);
  if (!json_file.empty()) {
    std::ofstream f(json_file);
    f << doc.dump(2) << std::endl;
    if (!f) {
      return trajlib::client::ReportError("exp-maze-compare",
                                          trajlib::Status::Io("cannot write " + json_file), json);
    }
  }
  if (json) {
    trajlib::client::PrintJson(doc, 2);
  } else {
    trajlib::maze::dp::PrintCompareTable(o, *result, std::cout);
  }
  return 0;
}
