// The comparison experiment's report.
#include "tests/experiments/maze/compare_report.h"

#include <cstdio>
#include <string>
#include <vector>

namespace trajlib::maze::dp {
namespace {

double Mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

/// Summary of one method from per-maze (solved, seconds, backups, success rate).
struct Sample {
  bool solved = false;
  double seconds = 0;
  double backups = 0;
  double success = 0;
};

MethodSummary Summary(const std::vector<Sample>& samples) {
  MethodSummary s;
  std::vector<double> seconds, backups, success;
  for (const Sample& x : samples) {
    ++s.mazes;
    if (x.solved) {
      ++s.solved;
      seconds.push_back(x.seconds);
    }
    backups.push_back(x.backups);
    success.push_back(x.success);
  }
  s.median_seconds = Median(seconds);
  s.mean_seconds = Mean(seconds);
  s.median_backups = Median(backups);
  s.mean_backups = Mean(backups);
  s.mean_success = Mean(success);
  return s;
}

nlohmann::json RobustnessJson(const Robustness& r) {
  return {{"trials", r.trials},
          {"successes", r.successes},
          {"holes", r.holes},
          {"timeouts", r.timeouts},
          {"success_rate", r.rate()}};
}

nlohmann::json DpJson(const DpRun& r) {
  return {{"solved", r.solved},
          {"sweeps", r.sweeps},
          {"backups", r.backups},
          {"seconds", r.seconds()},
          {"init_seconds", r.init_seconds},
          {"sweep_seconds", r.sweep_seconds},
          {"trial_seconds", r.trial_seconds},
          {"trial_steps", r.trial_steps},
          {"noisy", RobustnessJson(r.noisy)},
          {"success_rate", r.noisy.rate()}};
}

nlohmann::json SummaryJson(const MethodSummary& s, bool backups) {
  nlohmann::json j = {{"mazes", s.mazes},
                      {"solved", s.solved},
                      {"median_seconds", s.median_seconds},
                      {"mean_seconds", s.mean_seconds},
                      {"mean_success_rate", s.mean_success}};
  if (backups) {
    j["median_backups"] = s.median_backups;
    j["mean_backups"] = s.mean_backups;
  }
  return j;
}

std::string Format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return std::string(buf);
}

std::string Cell(const char* fmt, double a, int width) {
  std::string s = Format(fmt, a);
  if (static_cast<int>(s.size()) < width) s.insert(0, static_cast<size_t>(width) - s.size(), ' ');
  return s;
}

void SummaryLine(const char* name, const MethodSummary& s, bool backups, std::ostream& out) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "  %-20s solved %2d/%-2d  time to first success: median %8.3f s, mean %8.3f s",
                name, s.solved, s.mazes, s.median_seconds, s.mean_seconds);
  out << buf;
  if (backups) {
    std::snprintf(buf, sizeof buf, "  backups: median %.3g, mean %.3g", s.median_backups,
                  s.mean_backups);
    out << buf;
  }
  std::snprintf(buf, sizeof buf, "  success under noise %.1f %%\n", 100 * s.mean_success);
  out << buf;
}

}  // namespace

CompareSummary Summarize(const CompareResult& result) {
  std::vector<Sample> vi, tr, lib, learned, single;
  for (const CompareMazeResult& m : result.mazes) {
    vi.push_back({m.value_iteration.solved, m.value_iteration.seconds(),
                  static_cast<double>(m.value_iteration.backups), m.value_iteration.noisy.rate()});
    tr.push_back({m.transfer.solved, m.transfer.seconds(), static_cast<double>(m.transfer.backups),
                  m.transfer.noisy.rate()});
    lib.push_back({m.library.solved, m.library.seconds(), 0, m.library.noisy.rate()});
    learned.push_back({m.library.solved, m.library.learned_seconds, 0, m.library.learned.rate()});
    single.push_back({m.library.planned, m.library.first_plan_seconds, 0, m.library.single.rate()});
  }
  CompareSummary s;
  s.value_iteration = Summary(vi);
  s.transfer = Summary(tr);
  s.trajectory_library = Summary(lib);
  s.library_after_learning = Summary(learned);
  s.single_trajectory = Summary(single);
  return s;
}

nlohmann::json CompareToJson(const CompareOptions& o, const CompareResult& r) {
  nlohmann::json j;
  j["seed"] = std::to_string(o.seed);  // a 64-bit seed as a string, as in every --json document
  j["noise"] = o.noise;
  j["trials"] = o.trials;
  j["train"] = o.train;
  j["states"] = r.states;
  j["actions"] = r.actions;
  j["classifier_pairs"] = r.classifier_pairs;
  j["train_seconds"] = r.train_seconds;
  double mdp = 0, grower = 0;
  for (const CompareMazeResult& m : r.mazes) {
    mdp += m.mdp_seconds;
    grower += m.grower_seconds;
  }
  const double n = r.mazes.empty() ? 1.0 : static_cast<double>(r.mazes.size());
  j["mdp_seconds_mean"] = mdp / n;
  j["grower_seconds_mean"] = grower / n;
  j["world"] = {{"period", o.dp.period},
                {"substeps", o.dp.substeps},
                {"friction", o.dp.friction},
                {"max_force", o.dp.max_force}};
  j["astar"] = {{"max_force", o.astar.max_force},
                {"force_resolution", o.astar.force_resolution},
                {"heuristic_weight", o.astar.heuristic_weight},
                {"hole_cost", o.astar.hole_cost},
                {"position_bin", o.astar.position_bin},
                {"velocity_bin", o.astar.velocity_bin},
                {"plan_seconds", o.limits.time.count()},
                {"max_expansions", o.limits.max_expansions}};
  j["max_growth"] = o.max_growth;
  j["learning_trials"] = o.learning_trials;
  nlohmann::json mazes = nlohmann::json::array();
  for (const CompareMazeResult& m : r.mazes) {
    const LibraryRun& l = m.library;
    nlohmann::json x;
    x["maze"] = m.maze;
    x["name"] = m.name;
    x["mdp_seconds"] = m.mdp_seconds;
    x["grower_seconds"] = m.grower_seconds;
    x["value_iteration"] = DpJson(m.value_iteration);
    x["transfer"] = DpJson(m.transfer);
    x["trajectory_library"] = {{"planned", l.planned},
                               {"first_status", l.first_status},
                               {"solved", l.solved},
                               {"seconds", l.seconds()},
                               {"planning_seconds", l.planning_seconds},
                               {"build_seconds", l.build_seconds},
                               {"trial_seconds", l.trial_seconds},
                               {"trials", l.trials},
                               {"trajectories", l.trajectories},
                               {"pairs", l.pairs},
                               {"plans", l.plans},
                               {"noisy", RobustnessJson(l.noisy)},
                               {"success_rate", l.noisy.rate()},
                               {"learned",
                                {{"trials", l.learned_trials},
                                 {"trajectories", l.learned_trajectories},
                                 {"pairs", l.learned_pairs},
                                 {"seconds", l.learned_seconds},
                                 {"noisy", RobustnessJson(l.learned)},
                                 {"success_rate", l.learned.rate()}}}};
    x["single_trajectory"] = {{"planned", l.planned},
                              {"seconds", l.first_plan_seconds},
                              {"steps", l.first_plan_steps},
                              {"noisy", RobustnessJson(l.single)},
                              {"success_rate", l.single.rate()}};
    mazes.push_back(x);
  }
  j["mazes"] = mazes;
  const CompareSummary s = Summarize(r);
  j["summary"] = {{"value_iteration", SummaryJson(s.value_iteration, true)},
                  {"transfer", SummaryJson(s.transfer, true)},
                  {"trajectory_library", SummaryJson(s.trajectory_library, false)},
                  {"library_after_learning", SummaryJson(s.library_after_learning, false)},
                  {"single_trajectory", SummaryJson(s.single_trajectory, false)}};
  return j;
}

void PrintCompareTable(const CompareOptions& o, const CompareResult& r, std::ostream& out) {
  out << "world: period " << o.dp.period << " s, friction " << o.dp.friction << ", forces 0/±"
      << o.dp.max_force * 1e3 << " mN per axis; noise " << o.noise << " N per m/s, " << o.trials
      << " trials; " << r.states << " states x " << r.actions << " actions; transfer from "
      << o.train << " training mazes (" << r.classifier_pairs << " pairs)\n";
  out << "A*: 9 actions of 0/±" << o.astar.max_force * 1e3 << " mN, heuristic weight "
      << o.astar.heuristic_weight << ", hole cost " << o.astar.hole_cost << ", bins "
      << o.astar.position_bin * 1e3 << " mm, " << o.astar.velocity_bin * 1e3 << " mm/s, "
      << o.limits.time.count() << " s per plan; library grown to " << o.max_growth
      << " trajectories at most\n";
  out << "maze |  value iteration: s    backups  noisy |  transfer: s    backups  noisy |"
         "  library: s  trials trajs  noisy | learned: trials trajs  noisy | single noisy\n";
  for (const CompareMazeResult& m : r.mazes) {
    const DpRun& vi = m.value_iteration;
    const DpRun& tr = m.transfer;
    const LibraryRun& l = m.library;
    out << Cell("%.0f", m.maze, 4) << " | " << (vi.solved ? ' ' : '*')
        << Cell("%.2f", vi.seconds(), 17) << Cell("%.3g", static_cast<double>(vi.backups), 11)
        << Cell("%.2f", vi.noisy.rate(), 7) << " | " << (tr.solved ? ' ' : '*')
        << Cell("%.2f", tr.seconds(), 10) << Cell("%.3g", static_cast<double>(tr.backups), 11)
        << Cell("%.2f", tr.noisy.rate(), 7) << " | " << (l.solved ? ' ' : '*')
        << Cell("%.3f", l.seconds(), 10) << Cell("%.0f", l.trials, 8)
        << Cell("%.0f", l.trajectories, 6) << Cell("%.2f", l.noisy.rate(), 7) << " | "
        << Cell("%.0f", l.learned_trials, 15) << Cell("%.0f", l.learned_trajectories, 6)
        << Cell("%.2f", l.learned.rate(), 7) << " | " << Cell("%.2f", l.single.rate(), 12) << "\n";
  }
  out << "(* not solved: the time is until giving up; noisy: success rate over the noisy trials "
         "of the final policy)\n";
  double mdp = 0, grower = 0;
  for (const CompareMazeResult& m : r.mazes) {
    mdp += m.mdp_seconds;
    grower += m.grower_seconds;
  }
  const double n = r.mazes.empty() ? 1.0 : static_cast<double>(r.mazes.size());
  out << "models, not in the times: MDP transitions " << Format("%.2f", mdp / n)
      << " s per maze (value iteration, transfer); c-space grid " << Format("%.3f", grower / n)
      << " s per maze (library); training for transfer " << Format("%.1f", r.train_seconds)
      << " s in all\n";
  const CompareSummary s = Summarize(r);
  out << "summary (times over solved mazes; backups and success over all):\n";
  SummaryLine("value iteration", s.value_iteration, true, out);
  SummaryLine("transfer", s.transfer, true, out);
  SummaryLine("trajectory library", s.trajectory_library, false, out);
  SummaryLine("library after learning", s.library_after_learning, false, out);
  SummaryLine("single trajectory", s.single_trajectory, false, out);
}

}  // namespace trajlib::maze::dp
