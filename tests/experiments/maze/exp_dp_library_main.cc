// exp-dp-library: solves one marble maze by value iteration and writes the grid policy as a
// value-policy library file for `trajlib import` (a DP policy served like any other).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/maze_generator.h"
#include "server/maze/dp/dp_library.h"
#include "server/maze/dp/maze_mdp.h"
#include "server/maze/dp/trial.h"
#include "server/maze/dp/value_iteration.h"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

const char* EndName(trajlib::maze::MazeEvent e) {
  switch (e) {
    case trajlib::maze::MazeEvent::kGoal:
      return "goal";
    case trajlib::maze::MazeEvent::kHole:
      return "hole";
    case trajlib::maze::MazeEvent::kNone:
      break;
  }
  return "timeout";
}

}  // namespace

int main(int argc, char** argv) {
  namespace dp = trajlib::maze::dp;
  CLI::App app{
      "Solves one marble maze by value iteration (thesis 2.3) and writes its grid policy as a "
      "library of kind value-policy (one state/action pair per free grid node), for `trajlib "
      "import FILE --name N --robot maze` and `trajlib-maze --no-growth`"};
  std::string maze_file, out_file, layout_out;
  uint64_t seed = 1;
  int sweeps = 400, actions = 9, trials = 10;
  double trial_noise = 0.01;
  bool client_physics = false, json = false;
  dp::DpParams params;
  dp::DpLibraryOptions lib;
  app.add_option("--maze", maze_file, "layout JSON (default: a generated maze, see --seed)");
  app.add_option("--seed", seed, "seed of the generated maze (GenerateMaze)")
      ->capture_default_str();
  app.add_option("--write-library", out_file, "library file to write (binary records.LibraryFile)")
      ->required();
  app.add_option("--write-layout", layout_out,
                 "layout JSON to write (default for a generated maze: FILE's name + .json)");
  app.add_option("--name", lib.name, "library name in the file")->capture_default_str();
  app.add_option("--sweeps", sweeps, "value-iteration sweeps")->capture_default_str();
  app.add_option("--actions", actions, "9 or 25 actions")->check(CLI::IsMember({9, 25}));
  app.add_option("--period", params.period, "DP period, s")->capture_default_str();
  app.add_option("--substeps", params.substeps, "integration steps per period")
      ->capture_default_str();
  app.add_option("--friction", params.friction, "DP model friction")->capture_default_str();
  app.add_option("--max-force", params.max_force, "largest force per axis, N")
      ->capture_default_str();
  app.add_option("--max-speed", params.grid.max_speed, "grid speed range per axis, m/s")
      ->capture_default_str();
  app.add_flag("--client-physics", client_physics,
               "model the simulator trajlib-maze runs: 1/30 s, 4 substeps, friction 0.02, max "
               "force 1.475 mN + the friction force (3.12 mN, so that the marble accelerates as "
               "in 2.3) and speeds up to 100 mm/s (4x the states); --max-force and "
               "--max-speed override the last two");
  app.add_option("--trials", trials, "noisy trials in the DP's own model to report")
      ->capture_default_str();
  app.add_option("--trial-noise", trial_noise, "force noise of those trials, N per m/s")
      ->capture_default_str();
  app.add_flag("--json", json, "print one JSON document on stdout");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-dp-library")) {
    return *exit;
  }
  // Every error: its line on stderr and, with --json, its document on stdout.
  auto fail = [&json](const trajlib::Status& s) {
    return trajlib::client::ReportError("exp-dp-library", s, json);
  };
  if (client_physics) {
    const trajlib::maze::SimParams sim;
    params.period = sim.period;
    params.substeps = sim.substeps;
    params.friction = sim.friction;
    if (app.count("--max-force") == 0) {
      params.max_force = 0.001475 + sim.friction * sim.mass * sim.gravity;
    }
    // At ±50 mm/s the grid clamps the faster marble of these forces onto its fastest nodes,
    // and the policy drives into holes (see tests/experiments/RESULTS.md).
    if (app.count("--max-speed") == 0) params.grid.max_speed = 0.1;
  }
  params.action_levels = actions == 25 ? 5 : 3;
  if (sweeps < 1) return fail(trajlib::Status::InvalidArgument("--sweeps must be at least 1"));

  trajlib::StatusOr<trajlib::maze::Layout> layout = trajlib::Status::Internal("no layout");
  const bool generated = maze_file.empty();
  if (generated) {
    layout = trajlib::maze::GenerateMaze(seed);
    if (layout_out.empty()) layout_out = out_file + ".json";
  } else {
    layout = trajlib::maze::LoadLayout(maze_file);
  }
  if (!layout.ok()) return fail(layout.status());

  const auto t0 = Clock::now();
  trajlib::StatusOr<dp::MazeMdp> made = dp::MazeMdp::Create(*layout, params);
  if (!made.ok()) return fail(made.status());
  const auto mdp = std::make_unique<dp::MazeMdp>(std::move(made).value());
  const auto t1 = Clock::now();
  dp::ValueIteration vi(*mdp);
  for (int i = 0; i < sweeps; ++i) vi.Sweep();
  const auto t2 = Clock::now();
  std::cerr << "exp-dp-library: " << layout->name << ": " << mdp->num_states() << " states, "
            << mdp->num_actions() << " actions, transitions " << Seconds(t0, t1) << " s, " << sweeps
            << " sweeps " << Seconds(t1, t2) << " s (last change " << vi.last_change() << ")"
            << std::endl;

  // The policy that is served: the greedy action at each node over the final values.
  auto file = dp::MakeDpLibraryFromValues(*mdp, vi.value().values, lib);
  if (!file.ok()) return fail(file.status());
  {
    std::ofstream out(out_file, std::ios::binary | std::ios::trunc);
    if (!out || !file->SerializeToOstream(&out) || !out.flush()) {
      return fail(trajlib::Status::Io(out_file + ": cannot be written"));
    }
  }
  if (!layout_out.empty()) {
    std::ofstream out(layout_out, std::ios::binary | std::ios::trunc);
    out << trajlib::maze::LayoutToJson(*layout) << "\n";
    if (!out.flush()) return fail(trajlib::Status::Io(layout_out + ": cannot be written"));
  }
  size_t pairs = 0;
  for (const auto& t : file->trajectories()) pairs += static_cast<size_t>(t.actions_size()) / 2;

  // Trials in the DP's own model with the grid policy (nearest node), noiseless and noisy: what
  // the library should do when the client's simulator has the same physics.
  std::vector<uint8_t> greedy(mdp->num_states());
  for (uint32_t i = 0; i < greedy.size(); ++i) {
    greedy[i] = static_cast<uint8_t>(dp::GreedyNodeAction(*mdp, vi.value().values, i));
  }
  // For comparison the greedy policy of 2.4, which interpolates the values from the state
  // itself instead of taking the nearest node's action.
  const dp::TrialPolicy grid = dp::GridPolicy(*mdp, greedy);
  const dp::TrialPolicy interpolated = dp::GreedyPolicy(*mdp, vi.value().values);
  const trajlib::StatusOr<dp::TrialResult> clean_trial = dp::RunTrial(*mdp, grid);
  if (!clean_trial.ok()) return fail(clean_trial.status());
  const trajlib::StatusOr<dp::TrialResult> clean_interpolated_trial =
      dp::RunTrial(*mdp, interpolated);
  if (!clean_interpolated_trial.ok()) return fail(clean_interpolated_trial.status());
  const dp::TrialResult& clean = *clean_trial;
  const dp::TrialResult& clean_interpolated = *clean_interpolated_trial;
  int solved = 0, solved_interpolated = 0;
  for (int k = 0; k < trials; ++k) {
    dp::TrialOptions o;
    o.noise = trial_noise;
    o.seed = static_cast<uint64_t>(k) + 1;
    const trajlib::StatusOr<dp::TrialResult> g = dp::RunTrial(*mdp, grid, o);
    const trajlib::StatusOr<dp::TrialResult> i = dp::RunTrial(*mdp, interpolated, o);
    if (!g.ok()) return fail(g.status());
    if (!i.ok()) return fail(i.status());
    solved += g->solved ? 1 : 0;
    solved_interpolated += i->solved ? 1 : 0;
  }

  nlohmann::json j{
      {"maze", layout->name},
      {"generated", generated},
      {"library_file", out_file},
      {"layout_file", layout_out},
      {"states", mdp->num_states()},
      {"actions", mdp->num_actions()},
      {"period", params.period},
      {"substeps", params.substeps},
      {"friction", params.friction},
      {"max_force", params.max_force},
      {"max_speed", params.grid.max_speed},
      {"sweeps", sweeps},
      {"last_change", vi.last_change()},
      {"transitions_s", Seconds(t0, t1)},
      {"sweeps_s", Seconds(t1, t2)},
      {"trajectories", file->trajectories_size()},
      {"pairs", pairs},
      {"bytes", file->ByteSizeLong()},
      {"noiseless_trial", {{"end", EndName(clean.end)}, {"steps", clean.steps}}},
      {"noisy_trials", trials},
      {"noisy_trial_noise", trial_noise},
      {"noisy_solved", solved},
      {"interpolated_noiseless_trial",
       {{"end", EndName(clean_interpolated.end)}, {"steps", clean_interpolated.steps}}},
      {"interpolated_noisy_solved", solved_interpolated}};
  if (json) {
    trajlib::client::PrintJson(j, 2);
  } else {
    std::printf("%s: %zu pairs in %d trajectories, %.1f MB -> %s%s%s\n", layout->name.c_str(),
                pairs, file->trajectories_size(), static_cast<double>(file->ByteSizeLong()) / 1e6,
                out_file.c_str(), layout_out.empty() ? "" : ", layout -> ", layout_out.c_str());
    std::printf("grid policy in the DP's model: noiseless %s after %d steps; noise %g: %d/%d\n",
                EndName(clean.end), clean.steps, trial_noise, solved, trials);
    std::printf("interpolated greedy policy: noiseless %s after %d steps; noise %g: %d/%d\n",
                EndName(clean_interpolated.end), clean_interpolated.steps, trial_noise,
                solved_interpolated, trials);
  }
  return 0;
}
