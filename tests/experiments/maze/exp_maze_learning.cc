// exp-maze-learning: thesis fig 3.4. K sequences of N starts, each with a fresh library that
// grows from experience, against a trajlib-server (its own on a temporary store unless --domain
// names a running one); successes per 10 starts, library size, the baseline, and the plot.
#include <unistd.h>

#include <CLI/CLI.hpp>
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
#include "tests/experiments/common/own_server.h"
#include "clients/maze/maze_run.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/rig/maze_rig.h"
#include "drivers/maze/simulator.h"

namespace {

using trajlib::Status;
namespace mc = trajlib::maze_client;

int Fail(const Status& s) {
  std::fprintf(stderr, "exp-maze-learning: %s\n", s.ToString().c_str());
  return 1;
}

std::vector<int> PerTen(const std::vector<bool>& s) {
  std::vector<int> out;
  for (size_t i = 0; i + 10 <= s.size(); i += 10) {
    int n = 0;
    for (size_t j = i; j < i + 10; ++j) n += s[j] ? 1 : 0;
    out.push_back(n);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string maze_file;
  int starts = 100, sequences = 3, baseline_starts = 20;
  double noise = mc::kDefaultNoise;
  uint64_t seed = 1;
  int64_t domain = -1;
  bool as_json = false, feedback = true, model_update = false;
  uint32_t extra = 5;
  std::string plot, driver = "sim";
  CLI::App app{
      "exp-maze-learning: learning curves of growing trajectory libraries (thesis fig "
      "3.4): K sequences of N starts, each with a fresh library."};
  app.add_option("--maze", maze_file, "maze layout JSON")->required()->check(CLI::ExistingFile);
  app.add_option("--starts", starts, "starts per sequence")->capture_default_str();
  app.add_option("--sequences", sequences, "sequences, each with a fresh library")
      ->capture_default_str();
  app.add_option("--noise", noise, "force noise, N per m/s of speed (the sim driver's)")
      ->capture_default_str();
  app.add_option("--driver", driver,
                 "sim (the 1.2.1 simulator) or hardware (the MuJoCo stand-in of the physical rig, "
                 "default options; its camera noise is seeded per start)")
      ->check(CLI::IsMember({"sim", "hardware"}))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed (sequence k uses seed + k)")->capture_default_str();
  app.add_option("--extra", extra, "initial trajectories near the first path")
      ->capture_default_str();
  app.add_option("--baseline-starts", baseline_starts,
                 "starts following only the first trajectory (no growth, no feedback); 0: skip")
      ->capture_default_str();
  app.add_flag("!--no-feedback", feedback, "do not discount the segments of failed trials");
  app.add_flag("--model-update", model_update,
               "send each trial's observed (state, action, next state) with its feedback and grow "
               "on the simulator corrected by them (thesis 3.3.2)");
  std::vector<double> tracking = {0, 0};
  app.add_option("--tracking", tracking, mc::kTrackingHelp)->delimiter(',')->expected(2);
  app.add_option("--domain", domain, "DDS domain of a running server (default: start one)");
  app.add_option("--plot", plot, "learning curves picture (.png or .svg)");
  std::vector<std::string> server_flags;
  app.add_option(
      "--server-flag", server_flags,
      "a flag for the program's own trajlib-server, e.g. --server-flag=--hole-cost-speed "
      "--server-flag=0.15 (repeatable; not with --domain)");
  app.add_flag("--json", as_json, "print one JSON document");
  CLI11_PARSE(app, argc, argv);

  mc::RunOptions tracked;  // the tracking gains every sequence's library is created with
  if (const trajlib::Status st = mc::SetTracking(tracking, &tracked); !st.ok()) return Fail(st);
  auto layout = trajlib::maze::LoadLayout(maze_file);
  if (!layout.ok()) return Fail(layout.status());
  if (plot.empty()) plot = "var/exp-maze-learning-" + layout->name + ".png";
  trajlib::client::OwnServer own;
  auto client = trajlib::client::ConnectOrStart(domain, "exp-maze-learning", &own, server_flags);
  if (!client.ok()) return Fail(client.status());

  const std::string tag = "exp-" + std::to_string(getpid());
  auto run_sequence = [&](const std::string& name, int n, const mc::RunOptions& ro,
                          uint64_t s) -> trajlib::StatusOr<std::vector<mc::StartResult>> {
    (void)(*client)->DeleteLibrary(name);
    mc::MazeRun run(**client, *layout, ro);
    TRAJLIB_RETURN_IF_ERROR(run.Prepare().status());
    trajlib::maze::SimParams params;
    params.noise = noise;
    std::vector<mc::StartResult> results;
    for (int i = 0; i < n; ++i) {
      std::unique_ptr<trajlib::maze::MazeDriver> d;
      if (driver == "hardware") {
        trajlib::maze::rig::RigOptions o;
        o.camera.seed = mc::StartSeed(s, i);
        TRAJLIB_ASSIGN_OR_RETURN(d, trajlib::maze::rig::MazeRig::Create(*layout, o));
      } else {
        d = std::make_unique<trajlib::maze::SimulatorDriver>(*layout, params, mc::StartSeed(s, i));
      }
      TRAJLIB_ASSIGN_OR_RETURN(mc::StartResult r, run.RunStart(i, *d));
      results.push_back(r);
    }
    return results;
  };

  nlohmann::json out = {{"maze", layout->name}, {"driver", driver},
                        {"starts", starts},     {"noise", noise},
                        {"seed", seed},         {"feedback", feedback},
                        {"extra", extra},       {"model_update", model_update},
                        {"tracking", tracking}, {"server_flags", server_flags}};
  std::vector<std::vector<bool>> curves;
  double later = 0;
  int later_n = 0;
  for (int k = 0; k < sequences; ++k) {
    mc::RunOptions ro;
    ro.library = tag + "-" + std::to_string(k);
    ro.seed = seed + static_cast<uint64_t>(k);
    ro.extra = extra;
    ro.feedback = feedback;
    ro.model_update = model_update;
    ro.tracking_kp = tracked.tracking_kp;
    ro.tracking_kd = tracked.tracking_kd;
    auto results = run_sequence(ro.library, starts, ro, ro.seed);
    if (!results.ok()) return Fail(results.status().WithContext("sequence " + std::to_string(k)));
    std::vector<bool> success;
    nlohmann::json pairs = nlohmann::json::array();
    for (const mc::StartResult& r : *results) {
      success.push_back(r.success);
      pairs.push_back(r.library_pairs);
    }
    for (size_t i = 10; i < success.size(); ++i) {
      later += success[i] ? 1 : 0;
      ++later_n;
    }
    const std::vector<int> per10 = PerTen(success);
    out["sequences"].push_back({{"successes_per_10", per10}, {"library_pairs", pairs}});
    if (!as_json) {
      std::printf("sequence %d:", k);
      for (int v : per10) std::printf(" %d", v);
      std::printf("  (successes per 10 starts; library %llu pairs at the end)\n",
                  static_cast<unsigned long long>(results->back().library_pairs));
    }
    curves.push_back(success);
    (void)(*client)->DeleteLibrary(ro.library);
  }
  const double mean_later = later_n > 0 ? 10.0 * later / later_n : 0;
  out["mean_successes_per_10_after_10"] = mean_later;
  if (baseline_starts > 0) {
    mc::RunOptions ro;
    ro.library = tag + "-baseline";
    ro.seed = seed;
    ro.extra = 0;
    ro.growth = false;
    ro.feedback = false;
    ro.tracking_kp = tracked.tracking_kp;  // the same policy, from one trajectory
    ro.tracking_kd = tracked.tracking_kd;
    auto results = run_sequence(ro.library, baseline_starts, ro, seed + 1000);
    if (!results.ok()) return Fail(results.status().WithContext("baseline"));
    int ok = 0;
    for (const mc::StartResult& r : *results) ok += r.success ? 1 : 0;
    out["baseline"] = {{"starts", baseline_starts}, {"successes", ok}};
    (void)(*client)->DeleteLibrary(ro.library);
    if (!as_json) {
      std::printf("baseline (first trajectory only): %d of %d starts succeed\n", ok,
                  baseline_starts);
    }
  }
  std::filesystem::create_directories(std::filesystem::path(plot).parent_path().empty()
                                          ? "."
                                          : std::filesystem::path(plot).parent_path());
  const Status drawn = trajlib::cli::RenderLearningCurves(
      curves,
      layout->name + ": successes per 10 starts, " + std::to_string(sequences) + " sequences",
      plot);
  if (!drawn.ok()) return Fail(drawn);
  out["plot"] = plot;
  if (as_json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("mean successes per 10 after the first 10 starts: %.2f\nplot: %s\n", mean_later,
                plot.c_str());
  }
  return 0;
}
