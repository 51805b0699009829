// trajlib-maze: the robot-side marble-maze client; runs trials against a trajlib server's library
// and grows it from experience (thesis 3.3).

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/maze/maze_run.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/rig/maze_rig.h"
#include "drivers/maze/simulator.h"
#include "drivers/maze/trace.h"
#include "idl/dds/participant.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::client::Client;
using trajlib::maze_client::MazeRun;
using trajlib::maze_client::StartResult;

// One line on stderr, whatever the message holds: scripts read the first line as the reason.
int Fail(const std::string& message, int code = 1) {
  std::string line = message;
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::fprintf(stderr, "trajlib-maze: %s\n", line.c_str());
  return code;
}
int Fail(const Status& s) { return Fail(s.ToString()); }

std::string Outcome(const StartResult& r) {
  switch (r.end) {
    case trajlib::maze_client::TrialEnd::kGoal:
      return "success (goal)";
    case trajlib::maze_client::TrialEnd::kHole:
      return "failure (hole " + std::to_string(r.hole) + ")";
    case trajlib::maze_client::TrialEnd::kTimeout:
      return "failure (timeout)";
  }
  return "?";
}

json StartJson(const StartResult& r, uint64_t seed) {
  return json{{"index", r.index},
              {"success", r.success},
              {"end", trajlib::maze_client::TrialEndName(r.end)},
              {"hole", r.hole},
              {"steps", r.steps},
              {"stalls", r.stalls},
              {"added", r.added},
              {"discounted", r.discounted},
              {"observed", r.observed},
              {"model_steps", r.model_steps},
              {"growth_timeouts", r.growth_timeouts},
              {"final_distance", r.final_distance},
              {"library_trajectories", r.library_trajectories},
              {"library_pairs", r.library_pairs},
              {"seed", seed}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "trajlib-maze: run marble-maze trials against a trajlib server's trajectory library.\n"
      "Each start puts the marble at the layout's start at rest and follows the library's policy "
      "until the goal, a hole or --max-steps; stalls and failures discount the segments used "
      "and, unless --no-growth, ask the server to plan new trajectories (thesis 3.3.1). The "
      "library is created for the layout if it does not exist, and grown from the start if it "
      "is empty.\nExit status 0 when the run completed (whatever its successes); 1 and one "
      "line on stderr on an error."};
  std::string maze_file, config, driver = "sim";
  trajlib::maze_client::RunOptions run;
  trajlib::client::ClientOptions options;
  int starts = 10;
  double noise = trajlib::maze_client::kDefaultNoise;
  double timeout_s = 10, grow_timeout_s = 300, policy_timeout_s = 2;
  bool no_growth = false, no_feedback = false, as_json = false, verbose = false;
  app.add_option("--maze", maze_file, "maze layout JSON (e.g. drivers/maze/data/brio-8-holes.json)")
      ->required();
  app.add_option("--library", run.library, "library name on the server")->required();
  app.add_option("--domain", options.domain, "DDS domain id of the server")->capture_default_str();
  app.add_option("--config", config, "Cyclone DDS XML configuration (default: $CYCLONEDDS_URI)");
  app.add_option("--timeout", timeout_s, "seconds to wait for the server")->capture_default_str();
  app.add_option("--policy-timeout", policy_timeout_s,
                 "seconds a policy query may take, retries included, before the run ends with an "
                 "error (the marble is not controlled meanwhile)")
      ->capture_default_str()
      ->check(trajlib::client::FiniteNumber())
      ->check(CLI::Range(0.01, 3600.0));
  app.add_option("--grow-timeout", grow_timeout_s, "seconds to wait for one growth request")
      ->capture_default_str();
  app.add_option("--starts", starts, "number of trials")->capture_default_str();
  app.add_option("--noise", noise,
                 "force noise, standard deviation per unit of speed (N per m/s); the default "
                 "makes the single first trajectory fail at least half of the starts")
      ->capture_default_str();
  app.add_option("--seed", run.seed, "seed of the noise and of the initial growth")
      ->capture_default_str();
  app.add_option("--driver", driver,
                 "sim (the 1.2.1 simulator) or hardware (the MuJoCo stand-in of the physical "
                 "rig: rolling marble, speed-limited servos, 30 Hz camera; --noise does not "
                 "apply to it)")
      ->check(CLI::IsMember({"sim", "hardware"}))
      ->capture_default_str();
  trajlib::maze::rig::RigOptions rig;
  std::string conversion = "sliding";
  app.add_option("--rig-latency", rig.camera.latency, "hardware: camera latency, s")
      ->capture_default_str();
  app.add_option("--rig-camera-noise", rig.camera.noise,
                 "hardware: camera position noise, standard deviation per axis, m")
      ->capture_default_str();
  app.add_option("--rig-servo-speed", rig.servo_speed, "hardware: largest tilt speed, rad/s")
      ->capture_default_str();
  app.add_option("--rig-servo-acceleration", rig.servo_acceleration,
                 "hardware: largest tilt acceleration, rad/s^2")
      ->capture_default_str();
  app.add_flag("--rig-compensate-latency", rig.compensate_latency,
               "hardware: report the camera's position extrapolated by velocity * latency");
  app.add_option("--rig-conversion", conversion,
                 "hardware: force to tilt as a rolling ball ((5/7) m g sin) or as the sliding "
                 "block (m g sin)")
      ->check(CLI::IsMember({"rolling", "sliding"}))
      ->capture_default_str();
  app.add_option("--extra", run.extra,
                 "trajectories from random states near the first path when the library is "
                 "empty")
      ->capture_default_str();
  app.add_flag("--no-growth", no_growth,
               "never ask for new trajectories after the initial ones (feedback still "
               "discounts)");
  app.add_flag("--no-feedback", no_feedback,
               "never report outcomes, so nothing is discounted (with --no-growth --extra 0 on a "
               "fresh library: the baseline of following the first trajectory alone)");
  app.add_option("--max-steps", run.max_steps, "control periods before a trial counts as failed")
      ->capture_default_str();
  app.add_option("--stall-steps", run.stall_steps,
                 "a stall is less than 5 mm of progress over this many steps (0: never)")
      ->capture_default_str();
  app.add_option("--plan-time", run.plan_time_s, "time limit per plan, s (0: the server's)")
      ->capture_default_str();
  app.add_flag("--realtime", run.realtime, "pace the loop at the driver's period (1/30 s)");
  app.add_flag("--model-update", run.model_update,
               "model update (thesis 3.3.2): send each trial's observed (state, action, next "
               "state) with its feedback, and ask growth to plan on the simulator corrected by "
               "the library's observations");
  std::vector<double> tracking = {0, 0};
  app.add_option("--tracking", tracking, trajlib::maze_client::kTrackingHelp)
      ->delimiter(',')
      ->expected(2);
  std::string trace_file;
  app.add_option("--trace", trace_file,
                 "write every start's states, actions and library segments to this JSON file "
                 "(draw one with `trajlib render LIBRARY --trace FILE`)");
  app.add_flag("--json", as_json, "print only one JSON document on stdout");
  app.add_flag("-v,--verbose", verbose,
               "with --json, report stalls, feedback and growth on stderr as they happen");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "trajlib-maze")) {
    return *exit;
  }
  run.growth = !no_growth;
  run.feedback = !no_feedback;
  run.trace = !trace_file.empty();

  // Local input first: a bad file or flag never reaches the server.
  if (starts < 1) return Fail("--starts must be at least 1");
  if (!std::isfinite(noise) || noise < 0) return Fail("--noise must be finite and not negative");
  if (run.max_steps < 1) return Fail("--max-steps must be at least 1");
  if (run.stall_steps < 0) return Fail("--stall-steps must not be negative");
  if (const Status st = trajlib::maze_client::SetTracking(tracking, &run); !st.ok()) {
    return Fail(st.message());
  }
  if (!std::isfinite(run.plan_time_s) || run.plan_time_s < 0 || run.plan_time_s > 3600) {
    return Fail("--plan-time must be in 0..3600 s");
  }
  if (!(timeout_s >= 0.001 && timeout_s <= 86400)) {
    return Fail("--timeout must be between 0.001 and 86400 s");
  }
  if (!(grow_timeout_s >= 0.001 && grow_timeout_s <= 1e6)) {
    return Fail("--grow-timeout must be between 0.001 and 1e6 s");
  }
  if (!trace_file.empty()) {
    const std::string why = trajlib::client::UnwritableOutput(trace_file, "--trace");
    if (!why.empty()) return Fail(why);
  }
  auto layout = trajlib::maze::LoadLayout(maze_file);
  if (!layout.ok()) return Fail("--maze: " + layout.status().message());
  rig.conversion = conversion == "sliding" ? trajlib::maze::rig::TiltConversion::kSlidingBlock
                                           : trajlib::maze::rig::TiltConversion::kRollingBall;
  if (driver == "hardware") {
    const Status st = trajlib::maze::rig::ValidateRigOptions(rig);
    if (!st.ok()) return Fail(st);
  }
  if (!config.empty()) {
    const Status st = trajlib::dds::UseConfigFile(config);
    if (!st.ok()) return Fail(st);
  }
  options.connect_timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  options.call_timeout =
      std::max<std::chrono::nanoseconds>(options.call_timeout, options.connect_timeout * 3);
  options.grow_timeout = std::chrono::milliseconds(static_cast<int64_t>(grow_timeout_s * 1000));
  options.policy_timeout = std::chrono::milliseconds(static_cast<int64_t>(policy_timeout_s * 1000));
  options.policy_first_attempt = options.policy_timeout / 10;

  auto connected = Client::Connect(options);
  if (!connected.ok()) return Fail(connected.status());
  // Events tell a person what the loop does; with --json stdout holds only the document.
  MazeRun::EventSink events;
  if (!as_json) {
    events = [](const std::string& line) { std::printf("  %s\n", line.c_str()); };
  } else if (verbose) {
    events = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  }
  MazeRun maze_run(**connected, *layout, run, events);

  if (!as_json) {
    std::string what;
    if (driver == "sim") {
      char buf[64];
      std::snprintf(buf, sizeof buf, "noise %g N per m/s", noise);
      what.append(buf);
    } else {
      char buf[128];
      std::snprintf(buf, sizeof buf, "hardware stand-in (latency %g s, camera noise %g m, %s)",
                    rig.camera.latency, rig.camera.noise, conversion.c_str());
      what.append(buf);
    }
    std::printf("trajlib-maze: %s, library '%s', %d start%s, %s, seed %llu%s%s%s\n",
                layout->name.c_str(), run.library.c_str(), starts, starts == 1 ? "" : "s",
                what.c_str(), static_cast<unsigned long long>(run.seed),
                run.growth ? "" : ", no growth", run.feedback ? "" : ", no feedback",
                run.model_update ? ", model update" : "");
    std::fflush(stdout);
  }
  auto prepared = maze_run.Prepare();
  if (!prepared.ok()) return Fail(prepared.status());
  if (!as_json) {
    std::printf("library '%s': %llu trajectories, %llu pairs\n", run.library.c_str(),
                static_cast<unsigned long long>(prepared->summary.trajectories()),
                static_cast<unsigned long long>(prepared->summary.pairs()));
    std::fflush(stdout);
  }

  trajlib::maze::SimParams params;
  params.noise = noise;
  std::vector<StartResult> results;
  json start_docs = json::array();
  int successes = 0;
  for (int i = 0; i < starts; ++i) {
    const uint64_t seed = trajlib::maze_client::StartSeed(run.seed, i);
    // Each start has its own driver: the simulator's force noise or the stand-in's camera
    // noise seeded from the start's seed.
    std::unique_ptr<trajlib::maze::MazeDriver> start_driver;
    if (driver == "hardware") {
      trajlib::maze::rig::RigOptions o = rig;
      o.camera.seed = seed;
      auto made = trajlib::maze::rig::MazeRig::Create(*layout, o);
      if (!made.ok()) return Fail(made.status().WithContext("--driver hardware"));
      start_driver = std::move(*made);
    } else {
      start_driver = std::make_unique<trajlib::maze::SimulatorDriver>(*layout, params, seed);
    }
    auto r = maze_run.RunStart(i, *start_driver);
    if (!r.ok()) return Fail(r.status().WithContext("start " + std::to_string(i)));
    successes += r->success ? 1 : 0;
    start_docs.push_back(StartJson(*r, seed));
    if (!as_json) {
      std::printf(
          "start %3d: %-17s %4d steps, %d stall%s, +%u trajector%s; library %llu "
          "trajectories, %llu pairs\n",
          i, Outcome(*r).c_str(), r->steps, r->stalls, r->stalls == 1 ? "" : "s", r->added,
          r->added == 1 ? "y" : "ies", static_cast<unsigned long long>(r->library_trajectories),
          static_cast<unsigned long long>(r->library_pairs));
      std::fflush(stdout);
    }
    results.push_back(*r);
    if (!as_json && results.size() % 10 == 0) {
      std::printf("starts %zu-%zu: %d/10 successes\n", results.size() - 9, results.size(),
                  trajlib::maze_client::SuccessesPer10(results).back());
      std::fflush(stdout);
    }
  }
  if (!trace_file.empty()) {
    std::vector<trajlib::maze::TrialTrace> traces;
    for (const StartResult& r : results) traces.push_back(r.trace);
    std::ofstream out(trace_file, std::ios::binary | std::ios::trunc);
    out << trajlib::maze::TracesToJson(traces) << "\n";
    if (!out.flush()) return Fail(trajlib::Status::Io(trace_file + ": cannot be written"));
  }
  const std::vector<int> per10 = trajlib::maze_client::SuccessesPer10(results);
  if (as_json) {
    json doc{
        {"starts", start_docs},
        {"successes_per_10", per10},
        {"successes", successes},
        {"maze", layout->name},
        {"library", run.library},
        {"library_created", prepared->created},
        {"noise", noise},
        {"driver", driver},
        {"seed", run.seed},
        {"growth", run.growth},
        {"feedback", run.feedback},
        {"model_update", run.model_update},
        // The library's tracking (its own when it existed already): 8 gains or none.
        {"tracking_gains",
         std::vector<double>(prepared->summary.library().tracking().gains().begin(),
                             prepared->summary.library().tracking().gains().end())},
        {"extra", run.extra},
        {"max_steps", run.max_steps},
        // Following the first trajectories only: the baseline the library has to beat.
        {"baseline", !run.growth && !run.feedback && prepared->initial_growth && run.extra == 0}};
    if (driver == "hardware") {
      doc["rig"] =
          json{{"latency", rig.camera.latency},  {"camera_noise", rig.camera.noise},
               {"conversion", conversion},       {"compensate_latency", rig.compensate_latency},
               {"servo_speed", rig.servo_speed}, {"servo_acceleration", rig.servo_acceleration}};
    }
    if (prepared->initial_growth) {
      doc["initial_growth"] = json{{"added", prepared->grow.added},
                                   {"tried", prepared->grow.tried},
                                   {"planner_status", prepared->grow.planner_status},
                                   {"pairs", prepared->grow.pairs},
                                   {"planning_s", prepared->grow.planning_s}};
    }
    std::cout << doc.dump() << "\n";
  } else {
    std::printf("%d/%d successes", successes, starts);
    if (!per10.empty()) {
      std::printf("; per 10 starts:");
      for (int n : per10) std::printf(" %d", n);
    }
    std::printf("\n");
  }
  return 0;
}
