// exp-transfer's MuJoCo runs (see transfer_run.h).
#include "tests/experiments/dog/transfer_run.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include "clients/common/client.h"
#include "clients/dog/dog_run.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_record.h"
#include "server/core/metric.h"
#include "tests/experiments/common/own_server.h"

namespace trajlib::experiments {
namespace {

using json = nlohmann::json;

constexpr const char* kCourse = "exp-transfer-course";
constexpr const char* kPath = "exp-transfer-path";

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A dog library of `kind` on the course, no trajectories.
records::Library CourseLibrary(const std::string& name, const std::string& kind) {
  records::Library lib;
  lib.set_name(name);
  lib.set_robot(records::ROBOT_DOG);
  lib.set_kind(kind);
  lib.set_environment_id(kCourse);
  lib.set_description("exp-transfer");
  lib.set_state_dim(core::StateDim(records::ROBOT_DOG));
  lib.set_action_dim(core::ActionDim(records::ROBOT_DOG));
  *lib.mutable_metric() = core::DefaultMetric(records::ROBOT_DOG);
  return lib;
}

StatusOr<dog::DogRunResult> RunOnce(client::Client& client, const dog::Heightmap& terrain,
                                    const CourseRunOptions& o, dog::RunMode mode,
                                    const std::string& library, uint64_t seed) {
  dog::sim::WorldOptions wo;
  wo.seed = seed;
  wo.disturbances.servo_noise = true;
  wo.disturbances.mocap_noise = true;
  TRAJLIB_ASSIGN_OR_RETURN(dog::sim::DogWorld world, dog::sim::DogWorld::Create(terrain, wo));
  world.Reset(o.start_x, o.start_y, o.start_yaw);
  dog::DogRunOptions ro;
  ro.mode = mode;
  ro.library = library;
  ro.terrain = kCourse;
  ro.goal = Eigen::Vector2d(o.goal_x, o.goal_y);
  ro.plan_time_s = o.plan_time_s;
  ro.time_limit_s = o.time_limit_s;
  ro.step.reach_drop_rate = 0.1;  // as trajlib-dog run and exp-demos
  return dog::DogRun(client, world, ro).Run();
}

json RunJson(uint64_t seed, const dog::DogRunResult& r) {
  return json{{"seed", seed},
              {"reached", r.reached},
              {"fell", r.fell},
              {"time_s", r.execution_time_s},
              {"end", r.end},
              {"steps", r.steps},
              {"behaviours", r.behaviours},
              {"planner_invocations", r.planner_invocations},
              {"planning_s", r.planning_time_s}};
}

// The runs' tally: reached, fell, and the medians of planner invocations and execution time.
json Tally(const json& runs) {
  int reached = 0, fell = 0;
  std::vector<double> invocations, times;
  for (const json& r : runs) {
    reached += r["reached"].get<bool>() ? 1 : 0;
    fell += r["fell"].get<bool>() ? 1 : 0;
    invocations.push_back(r["planner_invocations"].get<double>());
    times.push_back(r["time_s"].get<double>());
  }
  return json{{"runs", runs},
              {"seeds", runs.size()},
              {"reached", reached},
              {"fell", fell},
              {"planner_invocations_median", Median(invocations)},
              {"time_s_median", Median(times)}};
}

}  // namespace

StatusOr<json> RunOnCourse(const dog::Heightmap& terrain,
                           const std::vector<records::Trajectory>& path,
                           const CourseRunOptions& o) {
  client::OwnServer own;
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> c,
                           client::ConnectOrStart(o.domain, "exp-transfer", &own));
  TRAJLIB_RETURN_IF_ERROR(
      c->ImportTerrain(dog::TerrainToRecord(terrain, kCourse, "exp-transfer"), /*replace=*/true));
  const std::string tag = std::to_string(getpid());
  json out;
  if (!path.empty()) {
    records::LibraryFile file;
    *file.mutable_library() =
        CourseLibrary(std::string(kPath) + "-" + tag, std::string(dog::kBehaviourKind));
    for (const records::Trajectory& t : path) {
      records::Trajectory* added = file.add_trajectories();
      *added = t;
      added->set_id(static_cast<uint64_t>(file.trajectories_size()));
    }
    TRAJLIB_RETURN_IF_ERROR(c->ImportLibrary(file, /*replace=*/true).status());
    json runs = json::array();
    for (int k = 1; k <= o.seeds; ++k) {
      TRAJLIB_ASSIGN_OR_RETURN(const dog::DogRunResult r,
                               RunOnce(*c, terrain, o, dog::RunMode::kLibrary,
                                       file.library().name(), static_cast<uint64_t>(k)));
      std::fprintf(stderr, "  path seed %d: %s after %d steps (%d behaviours, %d plans)\n", k,
                   r.end.c_str(), r.steps, r.behaviours, r.planner_invocations);
      for (const std::string& why : r.rejections) std::fprintf(stderr, "    %s\n", why.c_str());
      runs.push_back(RunJson(static_cast<uint64_t>(k), r));
    }
    out["library"] = Tally(runs);
    out["runs"] = runs;
  }
  if (o.sequential) {
    json runs = json::array();
    for (int k = 1; k <= o.seeds; ++k) {
      // A fresh empty step library each run: sequential mode plans on its terrain only.
      const std::string name = "exp-transfer-plan-" + tag + "-" + std::to_string(k);
      (void)c->DeleteLibrary(name);
      TRAJLIB_RETURN_IF_ERROR(c->CreateLibrary(CourseLibrary(name, "step")).status());
      TRAJLIB_ASSIGN_OR_RETURN(
          const dog::DogRunResult r,
          RunOnce(*c, terrain, o, dog::RunMode::kSequential, name, static_cast<uint64_t>(k)));
      std::fprintf(stderr, "  sequential seed %d: %s after %d steps (%d plans)\n", k, r.end.c_str(),
                   r.steps, r.planner_invocations);
      runs.push_back(RunJson(static_cast<uint64_t>(k), r));
      (void)c->DeleteLibrary(name);
    }
    out["sequential"] = Tally(runs);
  }
  return out;
}

}  // namespace trajlib::experiments
