// A fleet's load for minutes: N robot processes (robot_process.h) query at their rate while an
// operator uploads (a trajectory a second, a library every 30 s) and growth requests run one
// after another; per minute the robots' lost replies and latency, and the server's RSS and open
// file descriptors over time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "idl/status.h"

namespace trajlib::faults {

struct LoadOptions {
  int robots = 64;
  double hz = 100;
  double minutes = 10;
  double policy_deadline_s = 0.05;       ///< a robot's deadline per query; later is lost
  double warmup_s = 20;                  ///< robots connect before the first minute counts
  std::vector<std::string> server_args;  ///< more trajlib-server options (--worker-nice=N)
};

struct LoadMinute {
  int minute = 0;
  uint64_t answered = 0;
  uint64_t lost = 0;
  double p50_ms = 0;        ///< median over robots of their p50
  double p99_ms = 0;        ///< median over robots of their p99
  double worst_p99_ms = 0;  ///< the worst robot's p99
  double max_ms = 0;
  double rss_mib = 0;  ///< the server's at the minute's end
  uint64_t fds = 0;    ///< its open file descriptors then
};

struct LoadResult {
  int robots = 0;
  int robots_reported = 0;
  std::vector<LoadMinute> minutes;
  uint64_t uploads = 0, upload_errors = 0;
  uint64_t growths = 0, growth_errors = 0;
  std::string first_error;
  double rss_growth = 0;  ///< (largest RSS after the first minute - RSS then) / RSS then
};

/// Runs the load on a server with a store in `dir` on `domain`.
StatusOr<LoadResult> RunLoad(const std::string& dir, uint32_t domain, const std::string& board_json,
                             const LoadOptions& options);

}  // namespace trajlib::faults
