// bench-maze-planner: the A* planner of thesis 3.3.1 with and without the action multiplier, on
// the same start states (node expansions, time, plan length); then A* against OMPL's SST and RRT
// on the first of those starts (success, time, steps to the goal).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "drivers/maze/cspace_grid.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/simulator.h"
#include "server/maze/astar_planner.h"
#include "server/maze/ompl_planner.h"
#include "server/maze/planner_presets.h"
#include "tests/bench/bench_support.h"

namespace {

using namespace trajlib::maze;

struct Run {
  bool solved = false;
  uint64_t expansions = 0;
  double seconds = 0;
  size_t steps = 0;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string maze = std::string(TRAJLIB_SOURCE_DIR) + "/drivers/maze/data/brio-8-holes.json";
  int queries = 20;
  uint64_t seed = 20080331;
  double time_limit = 20;
  std::string preset = trajlib::maze::DefaultPlannerPreset().name;
  double weight = 0, hole_cost = -1;  // the preset's unless given
  bool as_json = false;
  int ompl_queries = 5;
  double ompl_time = 5;
  CLI::App app{
      "bench-maze-planner: A* (thesis 3.3.1) with and without the action multiplier on "
      "the same start states: the layout's start and random free states at rest."};
  app.add_option("--maze", maze, "layout file")->capture_default_str();
  app.add_option("--queries", queries, "start states (the first is the layout's start)")
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the random start states")->capture_default_str();
  app.add_option("--time-limit", time_limit, "seconds per plan")->capture_default_str();
  app.add_option(
         "--maze-planner", preset,
         "the A* settings: a trajlib-server preset (" + trajlib::maze::PlannerPresetNames() + ")")
      ->capture_default_str();
  app.add_option("--weight", weight, "heuristic weight (default: the preset's)");
  app.add_flag("--json", as_json, "print one JSON document");
  app.add_option("--hole-cost", hole_cost,
                 "A* hole cost (/ squared distance; default: the preset's)");
  app.add_option("--ompl-queries", ompl_queries,
                 "starts (the first of the A* ones) planned with SST and RRT too; 0: none")
      ->capture_default_str();
  app.add_option("--ompl-time", ompl_time,
                 "OMPL time limit per plan (s); SST spends all of it improving its plan")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  auto found = trajlib::maze::FindPlannerPreset(preset);
  if (!found.ok()) {
    std::fprintf(stderr, "bench-maze-planner: %s\n", found.status().ToString().c_str());
    return 1;
  }
  if (weight <= 0) weight = found->astar.heuristic_weight;
  if (hole_cost < 0) hole_cost = found->astar.hole_cost;
  auto layout = LoadLayout(maze);
  if (!layout.ok()) {
    std::fprintf(stderr, "bench-maze-planner: %s\n", layout.status().ToString().c_str());
    return 1;
  }
  const MazeSimulator model(*layout, SimParams{});
  const auto made_grid = CSpaceGrid::Create(*layout);
  if (!made_grid.ok()) {
    std::fprintf(stderr, "bench-maze-planner: %s\n", made_grid.status().ToString().c_str());
    return 1;
  }
  const CSpaceGrid& grid = *made_grid;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, layout->width), uy(0, layout->height);
  std::vector<MazeState> starts;
  MazeState s0;
  s0.position = layout->start;
  starts.push_back(s0);
  while (static_cast<int>(starts.size()) < queries) {
    MazeState s;
    s.position = Eigen::Vector2d(ux(rng), uy(rng));
    if (grid.FreeAt(s.position) && std::isfinite(grid.DistanceToGoal(s.position))) {
      starts.push_back(s);
    }
  }
  PlannerLimits limits;
  limits.time = std::chrono::duration<double>(time_limit);
  limits.max_expansions = 5000000;

  std::vector<Run> with(starts.size()), without(starts.size());
  for (int mode = 0; mode < 2; ++mode) {
    AStarParams params = found->astar;
    params.heuristic_weight = weight;
    params.hole_cost = hole_cost;
    params.action_multiplier = mode == 0;
    const auto planner = AStarPlanner::Create(&model, &grid, params);
    if (!planner.ok()) {
      std::fprintf(stderr, "bench-maze-planner: %s\n", planner.status().ToString().c_str());
      return 1;
    }
    for (size_t i = 0; i < starts.size(); ++i) {
      const PlanResult r = (*planner)->Plan(starts[i], limits);
      Run& run = mode == 0 ? with[i] : without[i];
      run.solved = r.status == PlannerStatus::kExactSolution;
      run.expansions = r.expansions;
      run.seconds = r.seconds;
      run.steps = r.steps.size();
      if (!as_json) {
        std::fprintf(stderr, "%s multiplier, start %zu: %s, %llu expansions, %.3f s, %zu steps\n",
                     mode == 0 ? "with" : "without", i, PlannerStatusName(r.status),
                     static_cast<unsigned long long>(r.expansions), r.seconds, r.steps.size());
      }
    }
  }
  // A* (with the multiplier, as above) against OMPL's control planners on the same starts.
  struct Row {
    std::string planner;
    int solved = 0;
    double seconds = 0;  // total over the solved starts
    size_t steps = 0;    // total over the solved starts
  };
  std::vector<Row> rows;
  const size_t n_ompl = std::min(starts.size(), static_cast<size_t>(std::max(0, ompl_queries)));
  if (n_ompl > 0) {
    Row astar{"astar"};
    for (size_t i = 0; i < n_ompl; ++i) {
      if (!with[i].solved) continue;
      ++astar.solved;
      astar.seconds += with[i].seconds;
      astar.steps += with[i].steps;
    }
    rows.push_back(astar);
    for (const char* name : {"sst", "rrt"}) {
      OmplPlannerOptions o;
      o.planner = name;
      o.seed = seed;
      auto planner = OmplPlanner::Create(&model, &grid, o);
      if (!planner.ok()) {
        std::fprintf(stderr, "bench-maze-planner: %s\n", planner.status().ToString().c_str());
        return 1;
      }
      PlannerLimits ompl_limits;
      ompl_limits.time = std::chrono::duration<double>(ompl_time);
      Row row{name};
      for (size_t i = 0; i < n_ompl; ++i) {
        const PlanResult r = (*planner)->Plan(starts[i], ompl_limits);
        const bool solved = r.status == PlannerStatus::kExactSolution;
        if (!as_json) {
          std::fprintf(stderr, "%s, start %zu: %s, %.3f s, %zu steps\n", name, i,
                       PlannerStatusName(r.status), r.seconds, r.steps.size());
        }
        if (!solved) continue;
        ++row.solved;
        row.seconds += r.seconds;
        row.steps += r.steps.size();
      }
      rows.push_back(row);
    }
  }
  auto mean = [](double total, int n) { return n > 0 ? total / n : 0.0; };

  // Ratios over the starts both variants solved.
  std::vector<double> expansion_ratio, time_ratio, length_ratio;
  uint64_t exp_with = 0, exp_without = 0;
  int solved_with = 0, solved_without = 0, both = 0;
  for (size_t i = 0; i < starts.size(); ++i) {
    solved_with += with[i].solved;
    solved_without += without[i].solved;
    if (!with[i].solved || !without[i].solved) continue;
    ++both;
    exp_with += with[i].expansions;
    exp_without += without[i].expansions;
    expansion_ratio.push_back(static_cast<double>(without[i].expansions) /
                              std::max<uint64_t>(1, with[i].expansions));
    time_ratio.push_back(without[i].seconds / std::max(1e-9, with[i].seconds));
    length_ratio.push_back(static_cast<double>(with[i].steps) /
                           std::max<size_t>(1, without[i].steps));
  }
  const double total_ratio = exp_with > 0 ? static_cast<double>(exp_without) / exp_with : 0;
  const trajlib::bench::MachineInfo machine = trajlib::bench::Machine();
  if (as_json) {
    nlohmann::json j = {{"maze", layout->name},
                        {"queries", starts.size()},
                        {"seed", seed},
                        {"maze_planner", preset},
                        {"heuristic_weight", weight},
                        {"hole_cost", hole_cost},
                        {"solved_with_multiplier", solved_with},
                        {"solved_without_multiplier", solved_without},
                        {"solved_by_both", both},
                        {"multiplier_expansion_ratio", total_ratio},
                        {"median_expansion_ratio", Median(expansion_ratio)},
                        {"median_time_ratio", Median(time_ratio)},
                        {"median_plan_length_ratio", Median(length_ratio)},
                        {"machine", machine.cpu},
                        {"ompl_queries", n_ompl},
                        {"ompl_time_limit_s", ompl_time}};
    nlohmann::json planners = nlohmann::json::object();
    for (const Row& r : rows) {
      planners[r.planner] = {{"solved", r.solved},
                             {"mean_seconds", mean(r.seconds, r.solved)},
                             {"mean_steps", mean(static_cast<double>(r.steps), r.solved)}};
    }
    j["planners"] = planners;
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf(
        "bench-maze-planner: %s, %zu starts (seed %llu), %s preset, heuristic weight %.1f\n",
        layout->name.c_str(), starts.size(), static_cast<unsigned long long>(seed), preset.c_str(),
        weight);
    std::printf("machine: %u cpus, %s, %s\n", machine.nproc, machine.cpu.c_str(),
                machine.kernel.c_str());
    std::printf("solved: %d with the multiplier, %d without, %d by both\n", solved_with,
                solved_without, both);
    std::printf("node expansions without / with the multiplier: %.1fx in total, %.1fx median\n",
                total_ratio, Median(expansion_ratio));
    std::printf(
        "planning time without / with: %.1fx median; plan length with / without: %.2fx "
        "median\n",
        Median(time_ratio), Median(length_ratio));
    if (!rows.empty()) {
      std::printf("on the first %zu starts (OMPL limit %.1f s per plan):\n", n_ompl, ompl_time);
      std::printf("  %-6s %7s %11s %11s\n", "", "solved", "mean s", "mean steps");
      for (const Row& r : rows) {
        std::printf("  %-6s %4d/%zu %11.3f %11.0f\n", r.planner.c_str(), r.solved, n_ompl,
                    mean(r.seconds, r.solved), mean(static_cast<double>(r.steps), r.solved));
      }
    }
  }
  return 0;
}
