// Traces of one `trajlib-dog run`: the trunk's path, the steps taken and the planner's times
// (thesis fig 1.6 / 3.9), and their JSON file format.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/model.h"
#include "idl/status.h"

namespace trajlib::dog {

/// What one run of the LittleDog over a terrain did. World frame (m, rad, z up); times are
/// simulated seconds from the start of the run. A plain value type.
struct DogRunTrace {
  std::string terrain;  ///< the terrain's name
  std::string library;  ///< the step library queried (empty when none was)
  std::string mode;     ///< "sequential" or "library"
  uint64_t seed = 0;    ///< the run's random seed
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  ///< trunk x, y, yaw at the start
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();   ///< x, y of the goal
  double goal_radius = 0;                           ///< m, the run reaches the goal inside it

  /// The trunk at one instant.
  struct BodySample {
    double time = 0;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< trunk frame origin
    double yaw = 0;
  };
  std::vector<BodySample> body;  ///< every 0.1 s of simulated time

  /// One executed step.
  struct TakenStep {
    double time = 0;                                   ///< when the step began
    Leg leg = kFL;                                     ///< the moving leg
    Eigen::Vector3d target = Eigen::Vector3d::Zero();  ///< where its foot centre was sent
    Eigen::Vector3d landed = Eigen::Vector3d::Zero();  ///< where its foot centre came down
    uint64_t segment = 0;        ///< the library segment (trajectory << 32 | step), 0 for none
    bool slowed = false;         ///< run slowly: chosen again among the last few (3.4.2)
    bool planned = false;        ///< the planner was invoked from the stance before it
    bool skipped_ahead = false;  ///< the policy skipped ahead along its plan to this step
    /// A demonstrated step played back (thesis 4.3): `leg` is its first moving leg, `target`
    /// where that foot ended in the recording.
    bool behaviour = false;
  };
  std::vector<TakenStep> steps;  ///< in the order they were executed

  std::vector<double> plan_seconds;  ///< the server's planning time of each invocation (s)
  bool reached = false;              ///< the feet's centroid came within goal_radius of the goal
  bool fell = false;                 ///< the run ended with a fall
  double execution_time_s = 0;       ///< simulated seconds from start to end
  /// Why the run ended: "goal", "fell", "no-plan: <the planner's reason>", "step-timeout",
  /// "step-limit", "time-limit", ... (DogRunResult::end); empty when not known (traces written
  /// before it was recorded).
  std::string end;
  /// The trunk frame origin when the run ended (m); none when not known (older traces).
  std::optional<Eigen::Vector3d> end_position;
};

/// The trace as one JSON document:
///   {"terrain": s, "library": s, "mode": "sequential"|"library", "seed": n,
///    "start": [x, y, yaw], "goal": [x, y], "goal_radius": r,
///    "body": [{"t": time, "p": [x, y, z], "yaw": yaw}, ...],
///    "steps": [{"t": time, "leg": 0..3 (FL FR HL HR), "target": [x, y, z],
///               "landed": [x, y, z], "segment": n, "slowed": b, "planned": b,
///               "skipped_ahead": b, "behaviour": true (only for a behaviour)}, ...],
///    "plan_seconds": [s, ...], "reached": b, "fell": b, "execution_time_s": s,
///    "end": s, "end_position": [x, y, z] (only when known)}
/// Non-finite numbers are written as null, which ParseDogRunTrace refuses.
std::string DogRunTraceToJson(const DogRunTrace& trace);

/// Parses DogRunTraceToJson's format; `source` names the document in errors. Every field is
/// required but "end" and "end_position", which older traces lack (empty and none then), and a
/// step's "behaviour" (false when absent).
/// kInvalidArgument, "source: field what", naming the field (e.g. "steps[3].leg") for a document
/// that is not JSON, a missing or mistyped field, a non-finite number, a mode other than
/// "sequential" or "library", or a leg outside 0..3.
StatusOr<DogRunTrace> ParseDogRunTrace(std::string_view json, std::string_view source);

/// Reads and parses a trace file: kNotFound when it does not exist, kIo when it cannot be read,
/// ParseDogRunTrace's errors (with the path as source) otherwise.
StatusOr<DogRunTrace> ReadDogRunTrace(const std::string& path);

/// Writes DogRunTraceToJson(trace) to `path`, replacing it; kIo when it cannot be written.
Status WriteDogRunTrace(const DogRunTrace& trace, const std::string& path);

}  // namespace trajlib::dog
