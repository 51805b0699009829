// `trajlib-dog run` (see run_command.h).
#include "clients/dog/run_command.h"

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <utility>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "clients/dog/dog_run.h"
#include "clients/dog/dog_run_json.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/participant.h"
#include "idl/dds/security.h"
#include "idl/plural.h"

namespace trajlib::dog {
namespace {

using json = nlohmann::json;

// True when two heightmaps are the same grid with heights within 1 mm.
bool SameTerrain(const Heightmap& a, const Heightmap& b) {
  if (a.nx() != b.nx() || a.ny() != b.ny() || std::abs(a.resolution() - b.resolution()) > 1e-9 ||
      std::abs(a.x0() - b.x0()) > 1e-6 || std::abs(a.y0() - b.y0()) > 1e-6) {
    return false;
  }
  for (size_t i = 0; i < a.heights().size(); ++i) {
    if (std::abs(a.heights()[i] - b.heights()[i]) > 1e-3) return false;
  }
  return true;
}

// The run's start (x, y, yaw; by default 0.15 m into the terrain, mid y) and whether it and the
// goal lie on `terrain`: kInvalidArgument naming the flag otherwise.
StatusOr<Eigen::Vector3d> StartOn(const RunCommandArgs& a, const Heightmap& terrain) {
  Eigen::Vector3d start(terrain.x0() + 0.15, 0.5 * (terrain.y0() + terrain.y_max()), 0);
  if (a.start.size() == 3) start = {a.start[0], a.start[1], a.start[2]};
  auto on_terrain = [&](double x, double y) {
    return x >= terrain.x0() && x <= terrain.x_max() && y >= terrain.y0() && y <= terrain.y_max();
  };
  if (!on_terrain(start.x(), start.y())) {
    return Status::InvalidArgument("--start " + std::to_string(start.x()) + "," +
                                   std::to_string(start.y()) + " is off the terrain");
  }
  if (!on_terrain(a.goal[0], a.goal[1])) {
    return Status::InvalidArgument("--goal " + std::to_string(a.goal[0]) + "," +
                                   std::to_string(a.goal[1]) + " is off the terrain");
  }
  return start;
}

// The terrain to walk on: the stored one, checked against --terrain-file when given; a file
// whose terrain the store lacks is imported first.
StatusOr<Heightmap> TerrainFor(client::Client& client, const RunCommandArgs& a) {
  std::optional<Heightmap> from_file;
  if (!a.terrain_file.empty()) {
    client::Progress::OnStderr().Tick("reading " + a.terrain_file);
    StatusOr<PointCloudImport> read = ImportPointCloud(a.terrain_file);
    client::Progress::OnStderr().EndTick();
    TRAJLIB_ASSIGN_OR_RETURN(PointCloudImport imported, std::move(read));
    from_file = std::move(imported.map);
  }
  StatusOr<records::Terrain> stored = client.GetTerrain(a.terrain);
  if (!stored.ok() && stored.status().code() == StatusCode::kNotFound && from_file) {
    // Checked before the import: a run refused for its ends changes nothing on the server.
    TRAJLIB_RETURN_IF_ERROR(StartOn(a, *from_file).status());
    records::Terrain t = TerrainToRecord(*from_file, a.terrain, a.terrain_file);
    TRAJLIB_RETURN_IF_ERROR(client.ImportTerrain(t, false));
    std::fprintf(stderr, "trajlib-dog: imported %s as terrain '%s'\n", a.terrain_file.c_str(),
                 a.terrain.c_str());
    return *from_file;
  }
  if (!stored.ok()) return stored.status();
  TRAJLIB_ASSIGN_OR_RETURN(Heightmap map, TerrainFromRecord(*stored));
  if (from_file && !SameTerrain(*from_file, map)) {
    return Status::FailedPrecondition(a.terrain_file + " is not the stored terrain '" + a.terrain +
                                      "' (store it with `trajlib terrain import " + a.terrain_file +
                                      " --name " + a.terrain +
                                      " --replace`, or leave out --terrain-file)");
  }
  return map;
}

// The step library: created on the terrain when missing.
Status EnsureLibrary(client::Client& client, const RunCommandArgs& a) {
  StatusOr<records::LibrarySummary> got = client.GetLibrary(a.library);
  if (got.ok()) {
    if (got->library().environment_id() != a.terrain) {
      return Status::FailedPrecondition("library '" + a.library + "' is for terrain '" +
                                        got->library().environment_id() + "', not '" + a.terrain +
                                        "'");
    }
    return Status::Ok();
  }
  if (got.status().code() != StatusCode::kNotFound) return got.status();
  records::Library lib;
  lib.set_name(a.library);
  lib.set_robot(records::ROBOT_DOG);
  lib.set_kind("step");
  lib.set_environment_id(a.terrain);
  lib.set_description("LittleDog steps on " + a.terrain + " (trajlib-dog run)");
  StatusOr<uint64_t> made = client.CreateLibrary(lib);
  if (!made.ok()) return made.status();
  std::fprintf(stderr, "trajlib-dog: created step library '%s' on terrain '%s'\n",
               a.library.c_str(), a.terrain.c_str());
  return Status::Ok();
}

// The world on `terrain`, its trunk Reset at --start (default: 0.15 m into the terrain, middle
// of y). kInvalidArgument for a start or goal off the terrain.
StatusOr<sim::DogWorld> WorldFor(const RunCommandArgs& a, const Heightmap& terrain) {
  TRAJLIB_ASSIGN_OR_RETURN(const Eigen::Vector3d start, StartOn(a, terrain));
  sim::WorldOptions wo;
  wo.seed = a.seed;
  wo.disturbances.servo_noise = !a.ideal;
  wo.disturbances.mocap_noise = !a.ideal;
  wo.disturbances.foot_slip = a.slip && !a.ideal;
  wo.disturbances.slip_rate = a.slip_rate;
  wo.model.hfield_resolution = a.physics_resolution;
  TRAJLIB_ASSIGN_OR_RETURN(sim::DogWorld world, sim::DogWorld::Create(terrain, wo));
  world.Reset(start.x(), start.y(), start.z());
  return world;
}

DogRunOptions RunOptionsFor(const RunCommandArgs& a, RunMode mode) {
  DogRunOptions o;
  o.mode = mode;
  o.library = a.library;
  o.terrain = a.terrain;
  o.goal = {a.goal[0], a.goal[1]};
  o.goal_radius = a.goal_radius;
  o.plan_time_s = a.plan_time_s;
  o.max_slope = a.max_slope;
  o.time_limit_s = a.time_limit_s;
  o.max_backups = a.max_backups;
  o.bumpers = !a.no_bumpers;
  o.step.reach_drop_rate = 0.1;  // exp-dog-rocks: a bounded drop keeps the stance feet loaded
  o.record_trace = !a.trace_file.empty();
  return o;
}

void PrintRun(const RunCommandArgs& a, RunMode mode, const DogRunResult& r) {
  if (a.json) {
    json j = DogRunResultJson(r);
    j["mode"] = RunModeName(mode);
    j["library"] = a.library;
    j["seed"] = client::IdJson(a.seed);
    client::PrintJson(j);
  } else {
    std::printf(
        "%s after %.1f s: %s (%d skipped, %d slowed, %d penalised, %d undone), %s (%.2f s "
        "planning), %s rejected by the monitor\n",
        r.reached ? "reached the goal" : r.end.c_str(), r.execution_time_s,
        Plural(r.steps, "step").c_str(), r.steps_skipped, r.slowed, r.penalties, r.backups,
        Plural(r.planner_invocations, "planner invocation").c_str(), r.planning_time_s,
        Plural(r.unsafe, "step").c_str());
  }
}

}  // namespace

CLI::App* AddRunCommand(CLI::App& app, RunCommandArgs* a) {
  CLI::App* run = app.add_subcommand(
      "run",
      "cross a stored terrain through the server: after each step ask for the next (library "
      "mode) or follow one plan (sequential), check it with the safety monitor, replan when it "
      "objects, execute it in the MuJoCo world (a demonstrated step: play it back)");
  run->add_option("--domain", a->domain, "DDS domain id of the server")->capture_default_str();
  run->add_option("--config", a->config,
                  "Cyclone DDS XML configuration (default: $CYCLONEDDS_URI)");
  run->add_option("--security", a->security,
                  "this robot's security folder (deploy/security/make-certs DIR/robot): DDS "
                  "Security on");
  run->add_option("--terrain", a->terrain, "terrain name in the store")->required();
  run->add_option("--terrain-file", a->terrain_file,
                  "the terrain as PCD/PLY: checked against the stored one, imported when the "
                  "store has none of that name");
  run->add_option("--start", a->start, "trunk start x,y,yaw (default: 0.15 m into the terrain)")
      ->delimiter(',')
      ->expected(3)
      ->check(client::FiniteNumber());
  run->add_option("--goal", a->goal, "goal x,y of the feet's centroid")
      ->delimiter(',')
      ->expected(2)
      ->required()
      ->check(client::FiniteNumber());
  run->add_option("--goal-radius", a->goal_radius, "m")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.001, 10.0));
  run->add_option("--timeout", a->timeout_s,
                  "seconds to wait for the server, and for each reply beyond the work asked of "
                  "it (a plan's time)")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.1, 3600.0));
  run->add_option("--mode", a->mode, "sequential | library")->capture_default_str();
  run->add_option(
         "--library", a->library,
         "step or behaviour library (a step library is created on the terrain when missing)")
      ->required();
  run->add_option("--seed", a->seed, "seed of the disturbances")->capture_default_str();
  run->add_flag("--slip", a->slip, "also seeded foot slips");
  run->add_option("--physics-resolution", a->physics_resolution,
                  "spacing of MuJoCo's heightfield, m (0: the terrain's own; at most 1)")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.0, 1.0));
  run->add_option("--slip-rate", a->slip_rate, "with --slip: slips per second")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.0, 100.0));
  run->add_flag("--ideal", a->ideal, "no disturbances at all");
  run->add_flag("--no-bumpers", a->no_bumpers, "without the appendix E virtual bumpers");
  run->add_option("--plan-time", a->plan_time_s, "s per planner invocation (0: the server's)")
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.0, 600.0));
  run->add_option("--max-slope", a->max_slope, "steepest foothold, rad (0: the server's)")
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.0, 1.5));
  run->add_option("--time-limit", a->time_limit_s, "simulated seconds before giving up")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.1, 86400.0));
  run->add_option("--max-backups", a->max_backups,
                  "steps undone in a row when no plan is found from where the robot stands "
                  "(0: the run ends there)")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  run->add_option("--trace", a->trace_file, "write the run (body path, steps) as JSON");
  run->add_flag("--json", a->json, "print the result as one JSON object");
  return run;
}

int RunRunCommand(const RunCommandArgs& a) {
  auto fail = [&a](const Status& s) { return client::ReportError("trajlib-dog", s, a.json); };
  StatusOr<RunMode> mode = ParseRunMode(a.mode);
  if (!mode.ok()) return fail(mode.status());
  if (!a.config.empty()) {
    const Status st = dds::UseConfigFile(a.config);
    if (!st.ok()) return fail(st);
  }
  if (!a.security.empty()) {
    const Status st = dds::UseSecurity(a.security, false);
    if (!st.ok()) return fail(st);
  }
  if (!a.trace_file.empty()) {
    const std::string why = client::UnwritableOutput(a.trace_file, "--trace");
    if (!why.empty()) return fail(Status::InvalidArgument(why));
  }
  client::ClientOptions co;
  co.domain = a.domain;
  co.connect_timeout = std::chrono::milliseconds(static_cast<int64_t>(a.timeout_s * 1000));
  co.call_timeout = co.connect_timeout * 2;
  client::Progress& progress = client::Progress::OnStderr();
  co.on_server_wait = client::ServerWaitProgress(progress, co.domain, co.connect_timeout);
  StatusOr<std::unique_ptr<client::Client>> client = client::Client::Connect(co);
  if (!client.ok()) return fail(client.status());
  StatusOr<Heightmap> terrain = TerrainFor(**client, a);
  if (!terrain.ok()) return fail(terrain.status());
  // The world (and the run's ends) before the library: a refused run creates no library.
  StatusOr<sim::DogWorld> world = WorldFor(a, *terrain);
  if (!world.ok()) return fail(world.status());
  const Status lib = EnsureLibrary(**client, a);
  if (!lib.ok()) return fail(lib);
  std::fprintf(stderr, "trajlib-dog: seed %llu, %s mode on '%s'\n",
               static_cast<unsigned long long>(a.seed), RunModeName(*mode), a.library.c_str());
  DogRunOptions options = RunOptionsFor(a, *mode);
  options.progress = &progress;
  StatusOr<DogRunResult> r = DogRun(**client, *world, options).Run();
  progress.Clear();
  if (!r.ok()) return fail(r.status());
  if (!a.trace_file.empty()) {
    const Status st = WriteDogRunTrace(r->trace, a.trace_file);
    if (!st.ok()) return fail(st);
  }
  PrintRun(a, *mode, *r);
  return 0;
}

}  // namespace trajlib::dog
