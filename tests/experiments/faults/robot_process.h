// One simulated robot as a process of its own (its own DDS participant): it queries library
// "policy" at its rate and reports, as one JSON line, what it saw. The fault and load
// experiments start many of them (`exp-faults robot ...`).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::faults {

/// One minute of a robot's queries (minutes counted from the run's epoch, RunRobot).
struct RobotMinute {
  uint64_t answered = 0;
  uint64_t failed = 0;                        ///< no reply within the deadline (or another error)
  double p50_ms = 0, p99_ms = 0, max_ms = 0;  ///< of the answered queries
};

/// What one robot process saw.
struct RobotReport {
  uint64_t answered = 0;
  uint64_t failed = 0;
  uint64_t changed = 0;  ///< queries of a state answered with another segment than before
  /// Replies to an earlier query than the one waited for: a query answered twice (two servers),
  /// or a late answer to a query sent again; and the queries sent again.
  uint64_t stale_replies = 0;
  uint64_t retries = 0;
  /// Outages: spans with no answer longer than 10 periods, as CLOCK_MONOTONIC seconds.
  std::vector<std::pair<double, double>> outages;
  std::vector<RobotMinute> minutes;
};

/// Queries library "policy" on `domain` at `hz` with a deadline of `deadline_s` per query until
/// `end` (CLOCK_MONOTONIC s). Minutes count from `epoch` (queries before it are in the totals
/// only); 0 means from the robot's first query. States cycle through a fixed seeded list, the
/// same for every robot.
StatusOr<RobotReport> RunRobot(uint32_t domain, double end, double hz, double deadline_s,
                               double epoch = 0);
std::string RobotReportJson(const RobotReport& report);
StatusOr<RobotReport> ParseRobotReport(const std::string& json_line);

/// Starts `count` robot processes (this executable's `robot` case) writing their reports to
/// dir/robot-K.json. kUnavailable when one cannot be started (those started are killed).
/// `end` and `epoch` as RunRobot's.
StatusOr<std::vector<pid_t>> SpawnRobots(const std::string& dir, int count, uint32_t domain,
                                         double end, double hz, double deadline_s,
                                         double epoch = 0);
/// Waits for the robots and reads their reports (a robot without one is left out).
std::vector<RobotReport> CollectRobots(const std::string& dir, const std::vector<pid_t>& robots);

/// The maze library every robot queries: 200 trajectories of 100 pairs, seeded.
records::LibraryFile PolicyLibrary();

/// CLOCK_MONOTONIC now, in seconds (the same clock in every process of the machine).
double MonotonicSeconds();

}  // namespace trajlib::faults
