// A flood of bulk imports: many clients of one process send library imports of tens of MiB at
// once, without pause, while robot processes query at 100 Hz. The server must bound the memory
// it holds for requests in flight (ServerOptions::max_request_bytes_in_flight), refuse the
// excess with RESOURCE_EXHAUSTED instead of growing, and keep the policy queries' latency.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tests/experiments/faults/loss_run.h"

namespace trajlib::faults {

struct FloodOptions {
  int senders = 16;     ///< clients (threads of this process, one client id each) importing at once
  double mib = 60;      ///< each import's payload (MiB of records.LibraryFile)
  double minutes = 1;   ///< how long the flood goes on
  double quiet_s = 60;  ///< the robots' time before it, without it (5..60 s)
  int robots = 4;       ///< robot processes at `hz` through both phases
  double hz = 100;
  double policy_deadline_s = 0.05;       ///< a robot's deadline per query; later is lost
  std::vector<std::string> server_args;  ///< more trajlib-server options (--max-request-mib N)
  /// The sending threads' nice value (0..19): at 19 they take what the server and the robots
  /// leave of the CPU, as a client on another host would.
  int sender_nice = 0;
};

/// The robots' queries in one phase: totals, the median over robots of their p50 and of their
/// worst minute's p99, and the slowest answer of all.
struct FloodPhase {
  uint64_t answered = 0;
  uint64_t lost = 0;
  double p50_ms = 0, p99_ms = 0, max_ms = 0;
};

struct FloodResult {
  int robots_reported = 0;
  FloodPhase quiet;  ///< the time before the flood
  FloodPhase flood;
  /// The imports: answered (applied), refused with kResourceExhausted, timed out, other errors.
  CallCounts imports;
  uint64_t refused = 0;
  std::string first_refusal;
  double payload_mib = 0;     ///< one import's serialised size
  double one_import_mib = 0;  ///< the server's peak (VmHWM) after one import, before the flood
  double rss_before_mib = 0;  ///< the server's at the flood's start
  double rss_peak_mib = 0;    ///< the most sampled (every 100 ms) during the flood and after
  double rss_after_mib = 0;   ///< when every sender has its answer
  double server_cpu_s = 0;    ///< the server's user + system CPU during the flood
};

/// Runs the flood on a server with a store in `dir` on `domain`.
StatusOr<FloodResult> RunFlood(const std::string& dir, uint32_t domain,
                               const FloodOptions& options);

}  // namespace trajlib::faults
