// exp-maze-learning: thesis fig 3.4. K sequences of N starts, each with a fresh library that
// grows from experience, against a trajlib-server (its own on a temporary store unless --domain
// names a running one); successes per 10 starts, library size, the baseline, and the plot.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cli/render.h"
#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "clients/maze/maze_run.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/rig/maze_rig.h"
#include "drivers/maze/simulator.h"
#include "idl/plural.h"
#include "tests/experiments/common/own_server.h"

namespace {

using trajlib::Status;
namespace mc = trajlib::maze_client;

std::vector<int> PerTen(const std::vector<bool>& s) {
  std::vector<int> out;
  for (size_t i = 0; i + 10 <= s.size(); i += 10) {
    int n = 0;
    for (size_t j = i; j < i + 10; ++j) n += s[j] ? 1 : 0;
    out.push_back(n);
  }
  return out;
}

/// The command line.
struct Args {
  std::string maze_file;
  int starts = 100, sequences = 3, baseline_starts = 20;
  double noise = mc::kDefaultNoise;
  uint64_t seed = 1;
  int64_t domain = -1;
  bool as_json = false, feedback = true, model_update = false;
  uint32_t extra = 5;
  std::string plot, driver = "sim";
  std::vector<double> tracking;  // --tracking KP,KD; empty: the clients' default
  bool no_tracking = false;
  std::vector<std::string> server_flags;
};

void AddOptions(CLI::App& app, Args* a) {
  app.add_option("--maze", a->maze_file, "maze layout JSON")->required()->check(CLI::ExistingFile);
  app.add_option("--starts", a->starts, "starts per sequence")->capture_default_str();
  app.add_option("--sequences", a->sequences, "sequences, each with a fresh library")
      ->capture_default_str();
  app.add_option("--noise", a->noise, "force noise, N per m/s of speed (the sim driver's)")
      ->capture_default_str();
  app.add_option("--driver", a->driver,
                 "sim (the 1.2.1 simulator) or hardware (the MuJoCo stand-in of the physical rig, "
                 "default options; its camera noise is seeded per start)")
      ->check(CLI::IsMember({"sim", "hardware"}))
      ->capture_default_str();
  app.add_option("--seed", a->seed, "seed (sequence k uses seed + k)")->capture_default_str();
  app.add_option("--extra", a->extra, "initial trajectories near the first path")
      ->capture_default_str();
  app.add_option("--baseline-starts", a->baseline_starts,
                 "starts following only the first trajectory (no growth, no feedback); 0: skip")
      ->capture_default_str();
  app.add_flag("!--no-feedback", a->feedback, "do not discount the segments of failed trials");
  app.add_flag("--model-update", a->model_update,
               "send each trial's observed (state, action, next state) with its feedback and grow "
               "on the simulator corrected by them (thesis 3.3.2)");
  CLI::Option* tracking =
      app.add_option("--tracking", a->tracking, mc::kTrackingHelp)->delimiter(',')->expected(2);
  app.add_flag("--no-tracking", a->no_tracking, mc::kNoTrackingHelp)->excludes(tracking);
  app.add_option("--domain", a->domain, "DDS domain of a running server (default: start one)");
  app.add_option("--plot", a->plot, "learning curves picture (.png or .svg)");
  app.add_option(
      "--server-flag", a->server_flags,
      "a flag for the program's own trajlib-server, e.g. --server-flag=--hole-cost-speed "
      "--server-flag=0.15 (repeatable; not with --domain)");
  app.add_flag("--json", a->as_json, "print one JSON document");
}

/// What the experiment works with once the server is up.
struct Experiment {
  const Args& args;
  const trajlib::maze::Layout& layout;
  trajlib::client::Client& client;
  mc::RunOptions tracked;  ///< the tracking gains every library is created with
  std::string tag;         ///< prefix of the libraries' names
};

/// `n` starts on a fresh library `ro.library` (deleted first), start i seeded from (seed, i).
trajlib::StatusOr<std::vector<mc::StartResult>> RunSequence(const Experiment& e, int n,
                                                            const mc::RunOptions& ro, uint64_t seed,
                                                            const std::string& what) {
  (void)e.client.DeleteLibrary(ro.library);
  trajlib::client::Progress& progress = trajlib::client::Progress::OnStderr();
  mc::RunOptions with_progress = ro;
  with_progress.progress = &progress;
  mc::MazeRun run(e.client, e.layout, with_progress);
  TRAJLIB_RETURN_IF_ERROR(run.Prepare().status());
  trajlib::maze::SimParams params;
  params.noise = e.args.noise;
  std::vector<mc::StartResult> results;
  for (int i = 0; i < n; ++i) {
    progress.Show(what + ": start " + std::to_string(i + 1) + "/" + std::to_string(n));
    std::unique_ptr<trajlib::maze::MazeDriver> d;
    if (e.args.driver == "hardware") {
      trajlib::maze::rig::RigOptions o;
      o.camera.seed = mc::StartSeed(seed, i);
      TRAJLIB_ASSIGN_OR_RETURN(d, trajlib::maze::rig::MazeRig::Create(e.layout, o));
    } else {
      d = std::make_unique<trajlib::maze::SimulatorDriver>(e.layout, params,
                                                           mc::StartSeed(seed, i));
    }
    TRAJLIB_ASSIGN_OR_RETURN(mc::StartResult r, run.RunStart(i, *d));
    results.push_back(r);
  }
  progress.Clear();
  return results;
}

/// The learning sequences: each one's successes per 10 and library sizes go to out["sequences"],
/// the mean successes per 10 after the first 10 starts to
/// out["mean_successes_per_10_after_10"]; returns every sequence's successes (the curves).
trajlib::StatusOr<std::vector<std::vector<bool>>> RunSequences(const Experiment& e,
                                                               nlohmann::json* out) {
  const Args& a = e.args;
  std::vector<std::vector<bool>> curves;
  double later = 0;
  int later_n = 0;
  std::vector<double> goal_seconds;  // board time to goal of every successful trial
  const double period = trajlib::maze::SimParams{}.period;
  for (int k = 0; k < a.sequences; ++k) {
    mc::RunOptions ro;
    ro.library = e.tag + "-" + std::to_string(k);
    ro.seed = a.seed + static_cast<uint64_t>(k);
    ro.extra = a.extra;
    ro.feedback = a.feedback;
    ro.model_update = a.model_update;
    ro.tracking_kp = e.tracked.tracking_kp;
    ro.tracking_kd = e.tracked.tracking_kd;
    auto results =
        RunSequence(e, a.starts, ro, ro.seed,
                    "sequence " + std::to_string(k + 1) + "/" + std::to_string(a.sequences));
    if (!results.ok()) return results.status().WithContext("sequence " + std::to_string(k));
    std::vector<bool> success;
    nlohmann::json pairs = nlohmann::json::array();
    for (const mc::StartResult& r : *results) {
      success.push_back(r.success);
      pairs.push_back(r.library_pairs);
      if (r.success) goal_seconds.push_back(r.steps * period);
    }
    for (size_t i = 10; i < success.size(); ++i) {
      later += success[i] ? 1 : 0;
      ++later_n;
    }
    const std::vector<int> per10 = PerTen(success);
    (*out)["sequences"].push_back({{"successes_per_10", per10}, {"library_pairs", pairs}});
    if (!a.as_json) {
      std::string line = "sequence " + std::to_string(k) + ":";
      for (int v : per10) line += " " + std::to_string(v);
      line += "  (successes per 10 starts; library " +
              trajlib::Plural(results->back().library_pairs, "pair") + " at the end)";
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    }
    curves.push_back(success);
    (void)e.client.DeleteLibrary(ro.library);
  }
  (*out)["mean_successes_per_10_after_10"] = later_n > 0 ? 10.0 * later / later_n : 0;
  std::sort(goal_seconds.begin(), goal_seconds.end());
  const double median_goal_s = goal_seconds.empty() ? 0.0 : goal_seconds[goal_seconds.size() / 2];
  (*out)["median_time_to_goal_s"] = median_goal_s;
  (*out)["successful_trials"] = goal_seconds.size();
  if (!a.as_json) {
    std::printf("median time to goal of the %s: %.1f s of board time\n",
                trajlib::Plural(goal_seconds.size(), "successful trial").c_str(), median_goal_s);
  }
  return curves;
}

/// The baseline: the first trajectory alone, no growth, no feedback; out["baseline"].
Status RunBaseline(const Experiment& e, nlohmann::json* out) {
  const Args& a = e.args;
  mc::RunOptions ro;
  ro.library = e.tag + "-baseline";
  ro.seed = a.seed;
  ro.extra = 0;
  ro.growth = false;
  ro.feedback = false;
  ro.tracking_kp = e.tracked.tracking_kp;  // the same policy, from one trajectory
  ro.tracking_kd = e.tracked.tracking_kd;
  auto results = RunSequence(e, a.baseline_starts, ro, a.seed + 1000, "baseline");
  if (!results.ok()) return results.status().WithContext("baseline");
  int ok = 0;
  for (const mc::StartResult& r : *results) ok += r.success ? 1 : 0;
  (*out)["baseline"] = {{"starts", a.baseline_starts}, {"successes", ok}};
  (void)e.client.DeleteLibrary(ro.library);
  if (!a.as_json) {
    std::printf("baseline (first trajectory only): %d of %s succeed\n", ok,
                trajlib::Plural(a.baseline_starts, "start").c_str());
  }
  return Status::Ok();
}

/// Fig 3.4 to `plot` (its directory made when missing).
Status DrawCurves(const std::vector<std::vector<bool>>& curves, const std::string& layout_name,
                  int sequences, const std::string& plot) {
  const std::filesystem::path dir = std::filesystem::path(plot).parent_path();
  std::filesystem::create_directories(dir.empty() ? "." : dir);
  return trajlib::cli::RenderLearningCurves(
      curves, layout_name + ": successes per 10 starts, " + trajlib::Plural(sequences, "sequence"),
      plot);
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{
      "exp-maze-learning: learning curves of growing trajectory libraries (thesis fig "
      "3.4): K sequences of N starts, each with a fresh library."};
  AddOptions(app, &a);
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-maze-learning")) {
    return *exit;
  }
  // Every error: its line on stderr and, with --json, its document on stdout.
  auto fail = [&a](const Status& s) {
    return trajlib::client::ReportError("exp-maze-learning", s, a.as_json);
  };

  mc::RunOptions tracked;
  if (a.no_tracking) a.tracking = {0, 0};
  if (!a.tracking.empty()) {
    if (const Status st = mc::SetTracking(a.tracking, &tracked); !st.ok()) return fail(st);
  }
  a.tracking = {tracked.tracking_kp, tracked.tracking_kd};  // what the libraries get, recorded
  auto layout = trajlib::maze::LoadLayout(a.maze_file);
  if (!layout.ok()) return fail(layout.status());
  if (a.plot.empty()) a.plot = "var/exp-maze-learning-" + layout->name + ".png";
  trajlib::client::OwnServer own;
  auto client =
      trajlib::client::ConnectOrStart(a.domain, "exp-maze-learning", &own, a.server_flags);
  if (!client.ok()) return fail(client.status());
  const Experiment e{a, *layout, **client, tracked, "exp-" + std::to_string(getpid())};

  nlohmann::json out = {{"maze", layout->name},
                        {"driver", a.driver},
                        {"starts", a.starts},
                        {"noise", a.noise},
                        {"seed", trajlib::client::IdJson(a.seed)},
                        {"feedback", a.feedback},
                        {"extra", a.extra},
                        {"model_update", a.model_update},
                        {"tracking", a.tracking},
                        {"server_flags", a.server_flags}};
  auto curves = RunSequences(e, &out);
  if (!curves.ok()) return fail(curves.status());
  if (a.baseline_starts > 0) {
    if (const Status st = RunBaseline(e, &out); !st.ok()) return fail(st);
  }
  if (const Status st = DrawCurves(*curves, layout->name, a.sequences, a.plot); !st.ok()) {
    return fail(st);
  }
  out["plot"] = a.plot;
  if (a.as_json) {
    trajlib::client::PrintJson(out, 2);
  } else {
    std::printf("mean successes per 10 after the first 10 starts: %.2f\nplot: %s\n",
                out["mean_successes_per_10_after_10"].get<double>(), a.plot.c_str());
  }
  return 0;
}
