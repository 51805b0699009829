// exp-transfer's MuJoCo runs: a searched path library played on a real server's store by the
// library-mode client loop (DogRun) for seeds 1..N, and the sequential planner (DogRun in
// sequential mode on an empty step library) from the same starts, side by side.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::experiments {

struct CourseRunOptions {
  double start_x = 0.15, start_y = 0, start_yaw = 0;  ///< the trunk's start (m, m, rad)
  double goal_x = 2.3, goal_y = 0;                    ///< the feet's centroid goal (m)
  int seeds = 10;                                     ///< world seeds 1..seeds
  double plan_time_s = 1.0;   ///< s per planner invocation (sequential, library fill-ins)
  double time_limit_s = 300;  ///< simulated s per run
  bool sequential = true;     ///< also the sequential planner from the same starts
  int64_t domain = -1;        ///< DDS domain of a running server; -1 starts our own
};

/// Starts a trajlib-server of its own on a temporary store (or connects to `domain`), imports
/// `terrain` as "exp-transfer-course" and the path's trajectories (PathTrajectories' order) as
/// the behaviour library "exp-transfer-path" on it, then for each seed k in 1..seeds places the
/// robot at the start in a world of seed k (servo and motion-capture noise) and runs DogRun in
/// library mode to the goal; with `sequential`, DogRun in sequential mode on an empty step
/// library of the terrain from the same start. An empty `path` runs the sequential planner only.
/// Returns {"runs": [{"seed","reached","fell","time_s","end","steps","behaviours",
/// "planner_invocations","planning_s"}] (the path's), "library": {"runs", "seeds", "reached",
/// "fell", "planner_invocations_median", "time_s_median"} (the same runs tallied) and
/// "sequential": {the same for the sequential planner's runs}; one line per run on stderr.
/// Errors: the server's (unreachable, a refused import) and DogRun's.
StatusOr<nlohmann::json> RunOnCourse(const dog::Heightmap& terrain,
                                     const std::vector<records::Trajectory>& path,
                                     const CourseRunOptions& options);

}  // namespace trajlib::experiments
