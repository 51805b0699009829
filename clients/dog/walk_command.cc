// `trajlib-dog walk` (see walk_command.h).
#include "clients/dog/walk_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/recording_csv.h"
#include "drivers/dog/sim/crawl_gait.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/sim/footsteps_file.h"
#include "drivers/dog/sim/step_execution.h"
#include "drivers/dog/sim/walk_run.h"
#include "idl/plural.h"

namespace trajlib::dog {
namespace {

using json = nlohmann::json;

// A flat terrain for `distance` m of walking from x = 0 (with room behind and ahead).
Heightmap FlatFor(double distance) {
  const double res = 0.01;
  const int nx = static_cast<int>(std::ceil((std::max(distance, 0.0) + 0.8) / res)) + 1;
  return Heightmap(-0.3, -0.3, res, nx, 61, 0.0);
}

// Record: CSV, one row per 10 ms command period (see clients/dog/README.md).
// --record: the run as a demonstration recording (drivers/dog/recording_csv.h), one row per
// command period from the first step on, so that `trajlib demo add` takes it. The trunk is the
// simulator's true pose, the contacts the world's (0.1 N).
class Recorder {
 public:
  void operator()(const sim::WalkSample& s) {
    RecordingRow row;
    // The world's clock sums command periods; rows are exactly one period apart.
    row.t = static_cast<double>(recording_.rows.size()) * kRecordingPeriod;
    row.trunk_position = s.trunk_position;
    row.trunk_orientation = s.trunk_orientation;
    row.q = s.joints;
    row.contact = s.stance;
    recording_.rows.push_back(row);
  }
  const Recording& recording() const { return recording_; }

 private:
  Recording recording_;
};

// The terrain of --terrain, and the trunk's start on it.
struct Ground {
  Heightmap terrain;
  double x = 0, y = 0;
};

StatusOr<Ground> GroundFor(const WalkCommandArgs& a) {
  Ground g;
  const bool flat = a.terrain == "flat";
  if (flat) {
    g.terrain = FlatFor(a.distance > 0 ? a.distance : 1.0);
  } else {
    TRAJLIB_ASSIGN_OR_RETURN(PointCloudImport imported, ImportPointCloud(a.terrain));
    g.terrain = std::move(imported.map);
  }
  g.x = flat ? 0.0 : g.terrain.x0() + 0.15;
  g.y = flat ? 0.0 : 0.5 * (g.terrain.y0() + g.terrain.y_max());
  if (a.start.size() == 2) {
    g.x = a.start[0];
    g.y = a.start[1];
  }
  return g;
}

StatusOr<sim::DogWorld> WorldFor(const WalkCommandArgs& a, const Ground& g) {
  sim::WorldOptions options;
  options.seed = a.seed;
  options.disturbances.servo_noise = !a.ideal;
  options.disturbances.mocap_noise = !a.ideal;
  options.disturbances.foot_slip = a.slip && !a.ideal;
  options.model.hfield_resolution = a.physics_resolution;
  TRAJLIB_ASSIGN_OR_RETURN(sim::DogWorld world, sim::DogWorld::Create(g.terrain, options));
  world.Reset(g.x, g.y, 0.0);
  return world;
}

void PrintWalk(const WalkCommandArgs& a, const sim::WalkResult& r, const sim::WalkOptions& wo,
               size_t planned_steps, const Eigen::Vector3d& end) {
  const double sim_s = r.time_s + wo.settle_time;
  const double speed = sim::RealtimeFactor(sim_s, r.cpu_s);
  // Why the walk ended: every step done, a fall, or the time limit with steps left.
  const char* ended = r.reached ? "reached" : (r.fell ? "fell" : "time-limit");
  if (a.json) {
    json j{{"reached", r.reached},
           {"fell", r.fell},
           {"end", ended},
           {"time_s", r.time_s},
           {"steps", r.steps},
           {"max_foot_error_m", r.max_foot_error_m},
           {"median_foot_error_m", r.median_foot_error_m},
           {"planned_steps", planned_steps},
           {"final_trunk", {end.x(), end.y(), end.z()}},
           {"seed", client::IdJson(a.seed)},
           {"cpu_s", r.cpu_s},
           {"realtime_factor", speed},
           {"stepping_realtime_factor", sim::RealtimeFactor(sim_s, r.cpu_s - r.setup_cpu_s)}};
    client::PrintJson(j);
  } else {
    std::printf(
        "%s after %.2f s: %d of %s, max foot error %.4f m (median %.4f), trunk at "
        "(%.3f, %.3f, %.3f); %.1fx real time\n",
        r.reached || r.fell ? ended : "stopped at the time limit", r.time_s, r.steps,
        Plural(planned_steps, "step").c_str(), r.max_foot_error_m, r.median_foot_error_m, end.x(),
        end.y(), end.z(), speed);
  }
}

}  // namespace

CLI::App* AddWalkCommand(CLI::App& app, WalkCommandArgs* a) {
  CLI::App* walk = app.add_subcommand("walk", "execute a footstep sequence in the simulator");
  walk->add_option("--terrain", a->terrain, "terrain point cloud (.pcd/.ply), or 'flat'")
      ->required();
  auto* steps_opt = walk->add_option("--steps", a->steps_file,
                                     "footsteps, JSON [{\"leg\":\"FL\",\"x\":..,\"y\":..}, ...]");
  auto* dist_opt = walk->add_option("--distance", a->distance,
                                    "walk this far along +x with the crawl FL, HR, FR, HL (m)")
                       ->check(client::FiniteNumber())
                       ->check(CLI::Range(0.01, 100.0));
  steps_opt->excludes(dist_opt);
  walk->add_option("--seed", a->seed, "seed of the disturbances (servo and motion-capture noise)");
  walk->add_option("--physics-resolution", a->physics_resolution,
                   "spacing of MuJoCo's heightfield, m (0: the terrain's own; at most 1)")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.0, 1.0));
  walk->add_flag("--slip", a->slip,
                 "also seeded foot slips (friction loss, pushes on stance feet)");
  walk->add_flag("--ideal", a->ideal, "no disturbances at all");
  walk->add_flag("--bumpers", a->bumpers, "appendix E collision avoidance (virtual bumpers)");
  walk->add_option("--start", a->start, "trunk start x y (default: 0.15 m into the terrain)")
      ->expected(2)
      ->delimiter(',')
      ->check(client::FiniteNumber());
  walk->add_option("--time-limit", a->time_limit_s, "simulated seconds before giving up")
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.1, 86400.0));
  walk->add_option(
      "--record", a->record_file,
      "write the run as a demonstration recording (100 Hz CSV, the format trajlib demo add reads)");
  walk->add_flag("--json", a->json, "print the result as one JSON object");
  return walk;
}

int RunWalkCommand(const WalkCommandArgs& a) {
  auto fail = [&a](const Status& s) { return client::ReportError("trajlib-dog", s, a.json); };
  if (a.steps_file.empty() && !(a.distance > 0)) {
    return fail(Status::InvalidArgument("walk needs --steps FILE or --distance D > 0"));
  }
  StatusOr<Ground> ground = GroundFor(a);
  if (!ground.ok()) return fail(ground.status());
  StatusOr<sim::DogWorld> world = WorldFor(a, *ground);
  if (!world.ok()) return fail(world.status());
  std::vector<sim::Footstep> steps;
  if (!a.steps_file.empty()) {
    std::ifstream in(a.steps_file);
    if (!in) return fail(Status::NotFound(a.steps_file + ": cannot open"));
    std::ostringstream text;
    text << in.rdbuf();
    StatusOr<std::vector<sim::Footstep>> loaded =
        sim::ParseFootsteps(text.str(), a.steps_file, ground->terrain);
    if (!loaded.ok()) return fail(loaded.status());
    steps = std::move(loaded).value();
    const Status reachable =
        sim::CheckFootstepsReachable(a.steps_file, ground->terrain, world->FootPositions(), steps);
    if (!reachable.ok()) return fail(reachable);
  } else {
    steps = sim::CrawlSteps(ground->terrain, world->FootPositions(), a.distance);
  }

  sim::WalkOptions wo;
  wo.time_limit = a.time_limit_s;
  wo.bumpers = a.bumpers;
  std::ofstream record;
  std::unique_ptr<Recorder> recorder;
  if (!a.record_file.empty()) {
    if (std::abs(world->command_period() - kRecordingPeriod) > 1e-9) {
      return fail(Status::FailedPrecondition("--record needs a 10 ms command period"));
    }
    if (const std::string why = client::UnwritableOutput(a.record_file, "--record"); !why.empty()) {
      return fail(Status::InvalidArgument(why));
    }
    record.open(a.record_file + ".part");
    if (!record) return fail(Status::Io(a.record_file + ".part: cannot write"));
    recorder = std::make_unique<Recorder>();
    wo.on_sample = [&](const sim::WalkSample& s) { (*recorder)(s); };
  }
  std::fprintf(stderr, "trajlib-dog: seed %llu\n", static_cast<unsigned long long>(a.seed));
  const sim::WalkResult r = sim::RunWalk(*world, steps, wo);
  if (record.is_open()) {
    // Written beside the file and renamed over it: a failed write leaves no half recording.
    const std::string part = a.record_file + ".part";
    const Status written = WriteRecordingCsv(recorder->recording(), record);
    record.close();
    std::error_code ec;
    if (!written.ok() || !record) {
      std::filesystem::remove(part, ec);
      return fail(written.ok() ? Status::Io(part + ": write failed") : written);
    }
    std::filesystem::rename(part, a.record_file, ec);
    if (ec) {
      std::filesystem::remove(part, ec);
      return fail(Status::Io(a.record_file + ": " + ec.message()));
    }
  }
  PrintWalk(a, r, wo, steps.size(), world->TrueTrunk().pose.translation());
  return 0;
}

}  // namespace trajlib::dog
