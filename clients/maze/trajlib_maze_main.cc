// trajlib-maze: the robot-side marble-maze client; runs trials against a trajlib server's library
// and grows it from experience (thesis 3.3).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "clients/maze/maze_run.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/rig/maze_rig.h"
#include "drivers/maze/simulator.h"
#include "drivers/maze/trace.h"
#include "idl/dds/participant.h"
#include "idl/dds/security.h"
#include "idl/plural.h"

namespace {

using json = nlohmann::json;
using trajlib::Plural;
using trajlib::Status;
using trajlib::StatusOr;
using trajlib::client::Client;
using trajlib::client::Progress;
using trajlib::maze_client::MazeRun;
using trajlib::maze_client::StartResult;
namespace maze = trajlib::maze;
namespace rig = trajlib::maze::rig;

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
              {"seed", trajlib::client::IdJson(seed)}};
}

/// The command line of trajlib-maze.
struct Args {
  std::string maze_file;
  std::string config;    ///< Cyclone DDS XML (empty: $CYCLONEDDS_URI)
  std::string security;  ///< security folder (empty: DDS Security off)
  std::string driver = "sim";
  trajlib::maze_client::RunOptions run;
  trajlib::client::ClientOptions client;
  int starts = 10;
  double noise = trajlib::maze_client::kDefaultNoise;
  double timeout_s = 10, grow_timeout_s = 300, policy_timeout_s = 2;
  bool no_growth = false, no_feedback = false, as_json = false, verbose = false;
  trajlib::maze::rig::RigOptions rig;
  std::string conversion = "sliding";
  std::vector<double> tracking;  ///< --tracking KP,KD; empty when not given
  bool no_tracking = false;
  std::string trace_file;
};

constexpr const char* kAbout =
    "trajlib-maze: run marble-maze trials against a trajlib server's trajectory library.\n"
    "Each start puts the marble at the layout's start at rest and follows the library's policy "
    "until the goal, a hole or --max-steps; stalls and failures discount the segments used "
    "and, unless --no-growth, ask the server to plan new trajectories (thesis 3.3.1). The "
    "library is created for the layout if it does not exist, and grown from the start if it "
    "is empty.\nExit status 0 when the run completed (whatever its successes); 1 and one "
    "line on stderr on an error (with --json also {\"error\": {\"code\", \"message\"}} on "
    "stdout).";

/// --maze, --library and how to reach the server.
void AddServerOptions(CLI::App& app, Args* a) {
  app.add_option("--maze", a->maze_file,
                 "maze layout JSON (e.g. drivers/maze/data/brio-8-holes.json)")
      ->required();
  app.add_option("--library", a->run.library, "library name on the server")->required();
  app.add_option("--domain", a->client.domain, "DDS domain id of the server")
      ->capture_default_str();
  app.add_option("--config", a->config, "Cyclone DDS XML configuration (default: $CYCLONEDDS_URI)");
  app.add_option("--security", a->security,
                 "this robot's security folder (deploy/security/make-certs DIR/robot): DDS "
                 "Security on");
  app.add_option("--timeout", a->timeout_s, "seconds to wait for the server")
      ->capture_default_str();
  app.add_option("--policy-timeout", a->policy_timeout_s,
                 "seconds a policy query may take, retries included, before the run ends with an "
                 "error (the marble is not controlled meanwhile)")
      ->capture_default_str()
      ->check(trajlib::client::FiniteNumber())
      ->check(CLI::Range(0.01, 3600.0));
  app.add_option("--grow-timeout", a->grow_timeout_s, "seconds to wait for one growth request")
      ->capture_default_str();
}

/// The starts and the driver that runs them (the simulator, or the rig's stand-in).
void AddTrialOptions(CLI::App& app, Args* a) {
  app.add_option("--starts", a->starts, "number of trials")->capture_default_str();
  app.add_option("--noise", a->noise,
                 "force noise, standard deviation per unit of speed (N per m/s); the default "
                 "makes the single first trajectory fail at least half of the starts")
      ->capture_default_str();
  app.add_option("--seed", a->run.seed, "seed of the noise and of the initial growth")
      ->capture_default_str();
  app.add_option("--driver", a->driver,
                 "sim (the 1.2.1 simulator) or hardware (the MuJoCo stand-in of the physical "
                 "rig: rolling marble, speed-limited servos, 30 Hz camera; --noise does not "
                 "apply to it)")
      ->check(CLI::IsMember({"sim", "hardware"}))
      ->capture_default_str();
  rig::RigOptions& r = a->rig;
  app.add_option("--rig-latency", r.camera.latency, "hardware: camera latency, s")
      ->capture_default_str();
  app.add_option("--rig-camera-noise", r.camera.noise,
                 "hardware: camera position noise, standard deviation per axis, m")
      ->capture_default_str();
  app.add_option("--rig-servo-speed", r.servo_speed, "hardware: largest tilt speed, rad/s")
      ->capture_default_str();
  app.add_option("--rig-servo-acceleration", r.servo_acceleration,
                 "hardware: largest tilt acceleration, rad/s^2")
      ->capture_default_str();
  app.add_flag("--rig-compensate-latency", r.compensate_latency,
               "hardware: report the camera's position extrapolated by velocity * latency");
  app.add_option("--rig-conversion", a->conversion,
                 "hardware: force to tilt as a rolling ball ((5/7) m g sin) or as the sliding "
                 "block (m g sin)")
      ->check(CLI::IsMember({"rolling", "sliding"}))
      ->capture_default_str();
}

/// How the library is grown and followed (RunOptions).
void AddLearningOptions(CLI::App& app, Args* a) {
  trajlib::maze_client::RunOptions& run = a->run;
  app.add_option("--extra", run.extra,
                 "trajectories from random states near the first path when the library is "
                 "empty")
      ->capture_default_str();
  app.add_flag("--no-growth", a->no_growth,
               "never ask for new trajectories after the initial ones (feedback still "
               "discounts)");
  app.add_flag("--no-feedback", a->no_feedback,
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
  CLI::Option* tracking =
      app.add_option("--tracking", a->tracking, trajlib::maze_client::kTrackingHelp)
          ->delimiter(',')
          ->expected(2);
  app.add_flag("--no-tracking", a->no_tracking, trajlib::maze_client::kNoTrackingHelp)
      ->excludes(tracking);
}

/// What is written: the trace file, the JSON document, the events.
void AddOutputOptions(CLI::App& app, Args* a) {
  app.add_option("--trace", a->trace_file,
                 "write every start's states, actions and library segments to this JSON file "
                 "(draw one with `trajlib render LIBRARY --trace FILE`)");
  app.add_flag("--json", a->as_json, "print only one JSON document on stdout");
  app.add_flag("-v,--verbose", a->verbose,
               "with --json, report stalls, feedback and growth on stderr as they happen");
}

/// Checks the flags and reads the layout, before anything reaches the server; completes
/// a->run and a->rig from the flags. kInvalidArgument for a flag out of range or a --trace
/// that cannot be written; the layout's error (with "--maze" in front) and the rig's otherwise.
Status CheckInputs(Args* a, std::optional<maze::Layout>* layout) {
  trajlib::maze_client::RunOptions& run = a->run;
  run.growth = !a->no_growth;
  run.feedback = !a->no_feedback;
  run.trace = !a->trace_file.empty();
  auto invalid = [](const char* why) { return Status::InvalidArgument(why); };
  if (a->starts < 1) return invalid("--starts must be at least 1");
  if (!std::isfinite(a->noise) || a->noise < 0) {
    return invalid("--noise must be finite and not negative");
  }
  // 10^6 control periods are 4.6 h of a trial at 60 Hz; a trial's states are held in memory.
  if (run.max_steps < 1 || run.max_steps > 1'000'000) {
    return invalid("--max-steps must be in 1..1000000");
  }
  if (run.stall_steps < 0) return invalid("--stall-steps must not be negative");
  if (a->no_tracking) a->tracking = {0, 0};
  if (!a->tracking.empty()) {
    TRAJLIB_RETURN_IF_ERROR(trajlib::maze_client::SetTracking(a->tracking, &run));
  }
  if (!std::isfinite(run.plan_time_s) || run.plan_time_s < 0 || run.plan_time_s > 3600) {
    return invalid("--plan-time must be in 0..3600 s");
  }
  if (!(a->timeout_s >= 0.001 && a->timeout_s <= 86400)) {
    return invalid("--timeout must be between 0.001 and 86400 s");
  }
  if (!(a->grow_timeout_s >= 0.001 && a->grow_timeout_s <= 1e6)) {
    return invalid("--grow-timeout must be between 0.001 and 1e6 s");
  }
  if (!a->trace_file.empty()) {
    const std::string why = trajlib::client::UnwritableOutput(a->trace_file, "--trace");
    if (!why.empty()) return Status::InvalidArgument(why);
  }
  StatusOr<maze::Layout> loaded = maze::LoadLayout(a->maze_file);
  if (!loaded.ok()) return loaded.status().WithContext("--maze");
  *layout = std::move(loaded).value();
  a->rig.conversion = a->conversion == "sliding" ? rig::TiltConversion::kSlidingBlock
                                                 : rig::TiltConversion::kRollingBall;
  if (a->driver == "hardware") TRAJLIB_RETURN_IF_ERROR(rig::ValidateRigOptions(a->rig));
  return Status::Ok();
}

/// The DDS configuration, the client's deadlines from the flags, and the connection.
StatusOr<std::unique_ptr<Client>> Connect(Args* a) {
  if (!a->config.empty()) TRAJLIB_RETURN_IF_ERROR(trajlib::dds::UseConfigFile(a->config));
  if (!a->security.empty()) TRAJLIB_RETURN_IF_ERROR(trajlib::dds::UseSecurity(a->security, false));
  trajlib::client::ClientOptions& o = a->client;
  o.connect_timeout = std::chrono::milliseconds(static_cast<int64_t>(a->timeout_s * 1000));
  o.call_timeout = std::max<std::chrono::nanoseconds>(o.call_timeout, o.connect_timeout * 3);
  o.grow_timeout = std::chrono::milliseconds(static_cast<int64_t>(a->grow_timeout_s * 1000));
  o.policy_timeout = std::chrono::milliseconds(static_cast<int64_t>(a->policy_timeout_s * 1000));
  o.policy_first_attempt = o.policy_timeout / 10;
  o.on_server_wait =
      trajlib::client::ServerWaitProgress(Progress::OnStderr(), o.domain, o.connect_timeout);
  return Client::Connect(o);
}

/// Events tell a person what the loop does; with --json stdout holds only the document.
/// Each goes past the progress line, which stays below them.
MazeRun::EventSink Events(const Args& a) {
  if (!a.as_json) {
    return [](const std::string& line) { Progress::OnStderr().Print(stdout, "  " + line); };
  }
  if (a.verbose) {
    return [](const std::string& line) { Progress::OnStderr().Print(stderr, line); };
  }
  return nullptr;
}

/// The first line without --json: the layout, the library, the starts, the driver, the seed.
void PrintHeader(const Args& a, const maze::Layout& layout) {
  const trajlib::maze_client::RunOptions& run = a.run;
  std::string what;
  if (a.driver == "sim") {
    char buf[64];
    std::snprintf(buf, sizeof buf, "noise %g N per m/s", a.noise);
    what.append(buf);
  } else {
    char buf[128];
    std::snprintf(buf, sizeof buf, "hardware stand-in (latency %g s, camera noise %g m, %s)",
                  a.rig.camera.latency, a.rig.camera.noise, a.conversion.c_str());
    what.append(buf);
  }
  std::printf("trajlib-maze: %s, library '%s', %s, %s, seed %llu%s%s%s\n", layout.name.c_str(),
              run.library.c_str(), Plural(a.starts, "start").c_str(), what.c_str(),
              static_cast<unsigned long long>(run.seed), run.growth ? "" : ", no growth",
              run.feedback ? "" : ", no feedback", run.model_update ? ", model update" : "");
  std::fflush(stdout);
}

/// Start `index`'s driver: the simulator's force noise or the stand-in's camera noise seeded
/// from the start's seed.
StatusOr<std::unique_ptr<maze::MazeDriver>> DriverFor(const Args& a, const maze::Layout& layout,
                                                      uint64_t seed) {
  if (a.driver == "hardware") {
    rig::RigOptions o = a.rig;
    o.camera.seed = seed;
    auto made = rig::MazeRig::Create(layout, o);
    if (!made.ok()) return made.status().WithContext("--driver hardware");
    return std::unique_ptr<maze::MazeDriver>(std::move(*made));
  }
  maze::SimParams params;
  params.noise = a.noise;
  return std::unique_ptr<maze::MazeDriver>(
      std::make_unique<maze::SimulatorDriver>(layout, params, seed));
}

/// Runs the starts, printing a line for each (and the successes of every 10) without --json.
StatusOr<std::vector<StartResult>> RunStarts(const Args& a, const maze::Layout& layout,
                                             MazeRun& maze_run) {
  std::vector<StartResult> results;
  Progress& progress = Progress::OnStderr();
  int successes = 0;
  for (int i = 0; i < a.starts; ++i) {
    progress.Show("start " + std::to_string(i + 1) + "/" + std::to_string(a.starts) + ", " +
                  std::to_string(successes) + " reached the goal");
    const uint64_t seed = trajlib::maze_client::StartSeed(a.run.seed, i);
    TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<maze::MazeDriver> driver, DriverFor(a, layout, seed));
    auto r = maze_run.RunStart(i, *driver);
    if (!r.ok()) return r.status().WithContext("start " + std::to_string(i));
    successes += r->success ? 1 : 0;
    if (!a.as_json) {
      char line[256];
      std::snprintf(line, sizeof line, "start %3d: %-17s %4d steps, %s, +%s; library %s, %s", i,
                    Outcome(*r).c_str(), r->steps, Plural(r->stalls, "stall").c_str(),
                    Plural(r->added, "trajectory", "trajectories").c_str(),
                    Plural(r->library_trajectories, "trajectory", "trajectories").c_str(),
                    Plural(r->library_pairs, "pair").c_str());
      progress.Print(stdout, line);
    }
    results.push_back(*r);
    if (!a.as_json && results.size() % 10 == 0) {
      progress.Print(stdout,
                     "starts " + std::to_string(results.size() - 9) + "-" +
                         std::to_string(results.size()) + ": " +
                         std::to_string(trajlib::maze_client::SuccessesPer10(results).back()) +
                         "/10 successes");
    }
  }
  progress.Clear();
  return results;
}

/// --trace: every start's trial.
Status WriteTraces(const std::string& path, const std::vector<StartResult>& results) {
  std::vector<maze::TrialTrace> traces;
  for (const StartResult& r : results) traces.push_back(r.trace);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << maze::TracesToJson(traces) << "\n";
  if (!out.flush()) return Status::Io(path + ": cannot be written");
  return Status::Ok();
}

/// The --json document: every start, the successes, the settings and the library's.
json ReportJson(const Args& a, const maze::Layout& layout,
                const trajlib::maze_client::PrepareResult& prepared,
                const std::vector<StartResult>& results) {
  const trajlib::maze_client::RunOptions& run = a.run;
  json start_docs = json::array();
  int successes = 0;
  for (size_t i = 0; i < results.size(); ++i) {
    successes += results[i].success ? 1 : 0;
    start_docs.push_back(
        StartJson(results[i], trajlib::maze_client::StartSeed(run.seed, static_cast<int>(i))));
  }
  const auto& gains = prepared.summary.library().tracking().gains();
  json doc{{"starts", start_docs},
           {"successes_per_10", trajlib::maze_client::SuccessesPer10(results)},
           {"successes", successes},
           {"maze", layout.name},
           {"library", run.library},
           {"library_created", prepared.created},
           {"noise", a.noise},
           {"driver", a.driver},
           {"seed", trajlib::client::IdJson(run.seed)},
           {"growth", run.growth},
           {"feedback", run.feedback},
           {"model_update", run.model_update},
           // The library's tracking (its own when it existed already): 8 gains or none.
           {"tracking_gains", std::vector<double>(gains.begin(), gains.end())},
           {"extra", run.extra},
           {"max_steps", run.max_steps},
           // Following the first trajectories only: the baseline the library has to beat.
           {"baseline", !run.growth && !run.feedback && prepared.initial_growth && run.extra == 0}};
  if (a.driver == "hardware") {
    const rig::RigOptions& r = a.rig;
    doc["rig"] = json{{"latency", r.camera.latency},  {"camera_noise", r.camera.noise},
                      {"conversion", a.conversion},   {"compensate_latency", r.compensate_latency},
                      {"servo_speed", r.servo_speed}, {"servo_acceleration", r.servo_acceleration}};
  }
  if (prepared.initial_growth) {
    doc["initial_growth"] = json{{"added", prepared.grow.added},
                                 {"tried", prepared.grow.tried},
                                 {"planner_status", prepared.grow.planner_status},
                                 {"pairs", prepared.grow.pairs},
                                 {"planning_s", prepared.grow.planning_s}};
  }
  return doc;
}

/// The last line without --json: successes, and per block of 10 starts.
void PrintReport(const Args& a, const std::vector<StartResult>& results) {
  int successes = 0;
  for (const StartResult& r : results) successes += r.success ? 1 : 0;
  const std::vector<int> per10 = trajlib::maze_client::SuccessesPer10(results);
  std::printf("%d/%d successes", successes, a.starts);
  if (!per10.empty()) {
    std::printf("; per 10 starts:");
    for (int n : per10) std::printf(" %d", n);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{kAbout};
  Args a;
  AddServerOptions(app, &a);
  AddTrialOptions(app, &a);
  AddLearningOptions(app, &a);
  AddOutputOptions(app, &a);
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "trajlib-maze")) {
    return *exit;
  }
  // Every error: its line on stderr and, with --json, its document on stdout.
  auto fail = [&a](const Status& s) {
    return trajlib::client::ReportError("trajlib-maze", s, a.as_json);
  };
  // Local input first: a bad file or flag never reaches the server.
  std::optional<maze::Layout> layout;
  if (const Status st = CheckInputs(&a, &layout); !st.ok()) return fail(st);
  auto connected = Connect(&a);
  if (!connected.ok()) return fail(connected.status());
  a.run.progress = &Progress::OnStderr();
  MazeRun maze_run(**connected, *layout, a.run, Events(a));
  if (!a.as_json) PrintHeader(a, *layout);
  auto prepared = maze_run.Prepare();
  if (!prepared.ok()) return fail(prepared.status());
  if (!a.as_json) {
    std::printf("library '%s': %s, %s\n", a.run.library.c_str(),
                Plural(prepared->summary.trajectories(), "trajectory", "trajectories").c_str(),
                Plural(prepared->summary.pairs(), "pair").c_str());
    std::fflush(stdout);
  }
  auto results = RunStarts(a, *layout, maze_run);
  if (!results.ok()) return fail(results.status());
  if (!a.trace_file.empty()) {
    if (const Status st = WriteTraces(a.trace_file, *results); !st.ok()) return fail(st);
  }
  if (a.as_json) {
    trajlib::client::PrintJson(ReportJson(a, *layout, *prepared, *results));
  } else {
    PrintReport(a, *results);
  }
  return 0;
}
