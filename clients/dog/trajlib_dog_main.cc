// trajlib-dog: the robot-side LittleDog client. `walk` executes a footstep sequence on a terrain
// in the MuJoCo world (appendix A step execution); no server needed.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "clients/common/command_line.h"
#include "clients/dog/run_command.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/point_cloud_io.h"
#include "drivers/dog/sim/crawl_gait.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/sim/walk_run.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
namespace dog = trajlib::dog;
namespace sim = trajlib::dog::sim;

// One line on stderr, whatever the message holds: scripts read the first line as the reason.
int Fail(const std::string& message, int code = 1) {
  std::string line = message;
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::fprintf(stderr, "trajlib-dog: %s\n", line.c_str());
  return code;
}
int Fail(const Status& s) { return Fail(s.ToString()); }

// A flat terrain for `distance` m of walking from x = 0 (with room behind and ahead).
dog::Heightmap FlatFor(double distance) {
  const double res = 0.01;
  const int nx = static_cast<int>(std::ceil((std::max(distance, 0.0) + 0.8) / res)) + 1;
  return dog::Heightmap(-0.3, -0.3, res, nx, 61, 0.0);
}

StatusOr<dog::Leg> ParseLeg(const std::string& name) {
  for (dog::Leg leg : dog::kAllLegs) {
    if (name == dog::LegName(leg)) return leg;
  }
  std::string m("unknown leg '");
  m.append(name);
  m.append("' (FL, FR, HL, HR)");
  return Status::InvalidArgument(std::move(m));
}

// Steps file: JSON, either an array or {"steps": [...]}, of {"leg": "FL", "x": .., "y": ..} with
// an optional "z" (foot-centre height; by default the terrain height plus the foot radius).
StatusOr<std::vector<sim::Footstep>> LoadSteps(const std::string& path,
                                               const dog::Heightmap& terrain) {
  std::ifstream in(path);
  std::string prefix(path);
  prefix.append(": ");
  if (!in) {
    std::string m(prefix);
    m.append("cannot open");
    return Status::NotFound(std::move(m));
  }
  std::vector<sim::Footstep> steps;
  try {
    const json doc = json::parse(in);
    const json& list = doc.is_object() ? doc.at("steps") : doc;
    if (!list.is_array()) return Status::InvalidArgument(prefix + "expected an array of steps");
    for (const json& s : list) {
      StatusOr<dog::Leg> leg = ParseLeg(s.at("leg").get<std::string>());
      if (!leg.ok()) return leg.status().WithContext(path);
      const double x = s.at("x").get<double>(), y = s.at("y").get<double>();
      if (!std::isfinite(x) || !std::isfinite(y)) {
        return Status::InvalidArgument(prefix + "non-finite step");
      }
      sim::Footstep f{*leg, sim::FootholdOn(terrain, x, y)};
      if (s.contains("z")) f.target.z() = s.at("z").get<double>();
      steps.push_back(f);
    }
  } catch (const std::exception& e) {  // the JSON library's: parse errors, missing fields, types
    std::string m(prefix);
    m.append(e.what());
    return Status::InvalidArgument(std::move(m));
  }
  return steps;
}

// Record: CSV, one row per 10 ms command period (see clients/dog/README.md).
class Recorder {
 public:
  explicit Recorder(std::ostream& out) : out_(out) {
    out_ << "t,x,y,z,qw,qx,qy,qz";
    for (dog::Leg leg : dog::kAllLegs) {
      for (dog::Joint j : {dog::kHipRoll, dog::kHipPitch, dog::kKnee}) {
        out_ << ',' << dog::LegName(leg) << '_' << dog::JointName(j);
      }
    }
    for (dog::Leg leg : dog::kAllLegs) out_ << ',' << dog::LegName(leg) << "_stance";
    out_ << '\n';
    out_.precision(9);
  }
  void operator()(const sim::WalkSample& s) {
    const Eigen::Quaterniond& q = s.trunk_orientation;
    out_ << s.time << ',' << s.trunk_position.x() << ',' << s.trunk_position.y() << ','
         << s.trunk_position.z() << ',' << q.w() << ',' << q.x() << ',' << q.y() << ',' << q.z();
    for (int k = 0; k < dog::kNumJoints; ++k) out_ << ',' << s.joints[k];
    for (bool b : s.stance) out_ << ',' << (b ? 1 : 0);
    out_ << '\n';
  }

 private:
  std::ostream& out_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "trajlib-dog: the LittleDog client.\n"
      "`walk` executes footsteps on a terrain in the MuJoCo LittleDog world with the step "
      "execution of thesis appendix A (no server needed). `run` crosses a terrain stored on the "
      "server with a step library or a single replanned plan (thesis 3.4). Exit status 0 when "
      "the walk ran (whether or not it arrived: see \"reached\"); 1 and one line on stderr on "
      "an error."};
  app.require_subcommand(1);
  trajlib::dog::RunCommandArgs run_args;
  CLI::App* run = trajlib::dog::AddRunCommand(app, &run_args);
  CLI::App* walk = app.add_subcommand("walk", "execute a footstep sequence in the simulator");
  std::string terrain_arg, steps_file, record_file;
  double distance = 0;
  std::uint64_t seed = 1;
  bool as_json = false, slip = false, ideal = false, bumpers = false;
  double time_limit = 120;
  std::vector<double> start;
  walk->add_option("--terrain", terrain_arg, "terrain point cloud (.pcd/.ply), or 'flat'")
      ->required();
  auto* steps_opt = walk->add_option("--steps", steps_file,
                                     "footsteps, JSON [{\"leg\":\"FL\",\"x\":..,\"y\":..}, ...]");
  auto* dist_opt = walk->add_option("--distance", distance,
                                    "walk this far along +x with the crawl FL, HR, FR, HL (m)")
                       ->check(trajlib::client::FiniteNumber())
                       ->check(CLI::Range(0.01, 100.0));
  steps_opt->excludes(dist_opt);
  walk->add_option("--seed", seed, "seed of the disturbances (servo and motion-capture noise)");
  double physics_resolution = sim::MjcfOptions{}.hfield_resolution;
  walk->add_option("--physics-resolution", physics_resolution,
                   "spacing of MuJoCo's heightfield, m (0: the terrain's own)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  walk->add_flag("--slip", slip, "also seeded foot slips (friction loss, pushes on stance feet)");
  walk->add_flag("--ideal", ideal, "no disturbances at all");
  walk->add_flag("--bumpers", bumpers, "appendix E collision avoidance (virtual bumpers)");
  walk->add_option("--start", start, "trunk start x y (default: 0.15 m into the terrain)")
      ->expected(2)
      ->delimiter(',')
      ->check(trajlib::client::FiniteNumber());
  walk->add_option("--time-limit", time_limit, "simulated seconds before giving up")
      ->check(trajlib::client::FiniteNumber())
      ->check(CLI::Range(0.1, 86400.0));
  walk->add_option("--record", record_file, "write the run as a CSV time series");
  walk->add_flag("--json", as_json, "print the result as one JSON object");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "trajlib-dog")) {
    return *exit;
  }
  if (*run) return trajlib::dog::RunRunCommand(run_args);
  if (steps_file.empty() && !(distance > 0))
    return Fail("walk needs --steps FILE or --distance D > 0");

  dog::Heightmap terrain;
  if (terrain_arg == "flat") {
    terrain = FlatFor(distance > 0 ? distance : 1.0);
  } else {
    StatusOr<dog::PointCloudImport> imported = dog::ImportPointCloud(terrain_arg);
    if (!imported.ok()) return Fail(imported.status());
    terrain = std::move(imported->map);
  }
  double sx = terrain_arg == "flat" ? 0.0 : terrain.x0() + 0.15;
  double sy = terrain_arg == "flat" ? 0.0 : 0.5 * (terrain.y0() + terrain.y_max());
  if (start.size() == 2) {
    sx = start[0];
    sy = start[1];
  }

  sim::WorldOptions options;
  options.seed = seed;
  options.disturbances.servo_noise = !ideal;
  options.disturbances.mocap_noise = !ideal;
  options.disturbances.foot_slip = slip && !ideal;
  options.model.hfield_resolution = physics_resolution;
  StatusOr<sim::DogWorld> world = sim::DogWorld::Create(terrain, options);
  if (!world.ok()) return Fail(world.status());
  world->Reset(sx, sy, 0.0);

  std::vector<sim::Footstep> steps;
  if (!steps_file.empty()) {
    StatusOr<std::vector<sim::Footstep>> loaded = LoadSteps(steps_file, terrain);
    if (!loaded.ok()) return Fail(loaded.status());
    steps = std::move(loaded).value();
  } else {
    steps = sim::CrawlSteps(terrain, world->FootPositions(), distance);
  }

  sim::WalkOptions wo;
  wo.time_limit = time_limit;
  wo.bumpers = bumpers;
  std::ofstream record;
  std::unique_ptr<Recorder> recorder;
  if (!record_file.empty()) {
    record.open(record_file);
    if (!record) {
      std::string m(record_file);
      m.append(": cannot write");
      return Fail(m);
    }
    recorder = std::make_unique<Recorder>(record);
    wo.on_sample = [&](const sim::WalkSample& s) { (*recorder)(s); };
  }
  std::fprintf(stderr, "trajlib-dog: seed %llu\n", static_cast<unsigned long long>(seed));
  const sim::WalkResult r = sim::RunWalk(*world, steps, wo);
  if (record.is_open()) {
    record.close();
    if (!record) return Fail(record_file + std::string(": write failed"));
  }
  const double sim_s = r.time_s + wo.settle_time;
  const double speed = sim::RealtimeFactor(sim_s, r.cpu_s);
  const Eigen::Vector3d end = world->TrueTrunk().pose.translation();
  if (as_json) {
    json j{{"reached", r.reached},
           {"fell", r.fell},
           {"time_s", r.time_s},
           {"steps", r.steps},
           {"max_foot_error_m", r.max_foot_error_m},
           {"median_foot_error_m", r.median_foot_error_m},
           {"planned_steps", steps.size()},
           {"final_trunk", {end.x(), end.y(), end.z()}},
           {"seed", seed},
           {"cpu_s", r.cpu_s},
           {"realtime_factor", speed},
           {"stepping_realtime_factor", sim::RealtimeFactor(sim_s, r.cpu_s - r.setup_cpu_s)}};
    std::cout << j.dump() << std::endl;
  } else {
    std::printf(
        "%s after %.2f s: %d of %zu steps, max foot error %.4f m (median %.4f), trunk at "
        "(%.3f, %.3f, %.3f); %.1fx real time\n",
        r.reached ? "reached" : (r.fell ? "fell" : "stopped"), r.time_s, r.steps, steps.size(),
        r.max_foot_error_m, r.median_foot_error_m, end.x(), end.y(), end.z(), speed);
  }
  return 0;
}
