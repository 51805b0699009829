// Packet loss between the robots, the operators and the server (Cyclone's
// Internal/Test/XmitLossiness in every participant of the run, server included): every call is
// answered within its deadline or ends with a clear timeout, and no acknowledged mutation is
// lost or applied twice.
#pragma once

#include <cstdint>
#include <string>

#include "idl/status.h"

namespace trajlib::faults {

struct LossOptions {
  int permille = 100;              ///< outgoing packets each participant drops, per thousand
  double seconds = 60;             ///< how long the robots and operators go on
  double policy_hz = 100;          ///< one robot's query rate
  int robots = 2;                  ///< robot threads (one client each)
  double policy_deadline_s = 0.1;  ///< a robot's deadline per query, retries included
  uint64_t seed = 1;
};

/// Calls of one kind: each was answered, timed out with kDeadlineExceeded, or ended otherwise.
struct CallCounts {
  uint64_t sent = 0;
  uint64_t answered = 0;
  uint64_t timed_out = 0;
  uint64_t other = 0;       ///< any other error: a silent failure unless explained
  std::string first_other;  ///< the first such error
  double p50_ms = 0, p99_ms = 0, max_ms = 0;  ///< of the answered calls
};

struct LossResult {
  CallCounts policy;
  CallCounts adds;          ///< AddTrajectories of one trajectory each
  CallCounts imports;       ///< ImportLibrary of a ~1 MB library each
  uint64_t lost = 0;        ///< acknowledged mutations missing afterwards
  uint64_t duplicated = 0;  ///< mutations found applied more often than sent
};

/// Runs a server (own store in `dir`, DDS domain `domain`) and the robots and operators, all
/// with `options.permille` loss. Sets CYCLONEDDS_URI for this process and the server.
StatusOr<LossResult> RunLoss(const std::string& dir, uint32_t domain, const LossOptions& options);

}  // namespace trajlib::faults
