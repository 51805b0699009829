// A server restart under a fleet's load: N robot processes (robot_process.h) query at their
// rate while the server is SIGKILLed and started again on the same store. Each robot reports
// when its queries stopped and resumed being answered, and whether a query was ever answered
// differently before and after.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "idl/status.h"

namespace trajlib::faults {

struct RestartOptions {
  int robots = 64;
  double hz = 100;
  double warmup_s = 15;             ///< from the last robot's start to the kill
  double after_s = 10;              ///< how long the robots go on after the new server answers
  double down_s = 0;                ///< the server stays down this long before it is started again
  double policy_deadline_s = 0.05;  ///< a robot's deadline per query
};

struct RestartResult {
  int robots = 0;
  int robots_reported = 0;
  double killed_at = 0;   ///< CLOCK_MONOTONIC s
  double spawned_at = 0;  ///< the new server's spawn
  double serving_at = 0;  ///< its first status answer
  /// Per robot: from the new server's spawn to the robot's first answer after the kill (s);
  /// negative when the robot saw no outage around the kill.
  std::vector<double> resumed_after_spawn_s;
  uint64_t answered = 0, failed = 0, changed = 0;
};

/// The experiment: a server on a store in `dir`, the robots as `exp-faults robot` processes.
StatusOr<RestartResult> RunRestart(const std::string& dir, uint32_t domain,
                                   const RestartOptions& options);

}  // namespace trajlib::faults
