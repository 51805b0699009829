// What each trajlib service declares besides its types and topics (services.h): how a client
// retries its calls, and the bounds of its requests that the wire (../trajlib.idl) and the
// server impose. Client and server both read these, so that a request the client lets through
// is one the server does not refuse for its size.
#pragma once

#include <cstddef>
#include <cstdint>

namespace trajlib::dds {

/// How a client times and re-sends the calls of a service (clients/common/client.cc reads it;
/// ClientOptions holds the durations).
enum class RetryKind {
  /// Deadline call_timeout; the request is sent again after first_attempt, then at doubling
  /// intervals.
  kStandard,
  /// The policy query, a robot's control loop: its own deadline and first attempt
  /// (policy_timeout, policy_first_attempt; call_timeout and first_attempt when 0), and it
  /// polls policy_spin for the reply before blocking.
  kHotPath,
  /// Bulk payloads (up to 64 MiB) that take the server seconds: as kStandard, but the first
  /// re-send waits at least half the deadline, since a copy sent while the server works is
  /// dropped there yet still copied across and held.
  kBulk,
  /// Planning on the server: the deadline is the work asked for (a footstep plan's time limit)
  /// plus call_timeout, or grow_timeout when the work is not known; the first re-send waits
  /// half the deadline.
  kPlanning,
};

/// Bytes of a library or terrain name at most (string<64> on the wire; storage's name rules
/// agree).
inline constexpr size_t kMaxNameBytes = 64;

/// Numbers of a state at most (sequence<double, 64>: PolicyRequest.state,
/// FeedbackRequest.state).
inline constexpr uint32_t kMaxStateNumbers = 64;

// Bounds of each service's requests, one struct per service; the service (services.h) inherits
// them, so that they read as dds::GrowService::kMaxExtra.

struct PolicyBounds {};

struct StatusBounds {};

struct LibraryBounds {
  /// Metric weights of a created library at most (LibraryRequest.weights).
  static constexpr uint32_t kMaxWeights = 64;
};

struct TrajectoriesBounds {
  /// Trajectories one request adds at most (AddTrajectoriesReply.ids answers one id each).
  static constexpr uint32_t kMaxTrajectories = 65536;
};

struct FeedbackBounds {
  /// Segments one feedback request names at most (FeedbackRequest.segments).
  static constexpr uint32_t kMaxSegments = 65536;
  /// Numbers of observed transitions one feedback request carries at most
  /// (FeedbackRequest.observations).
  static constexpr uint32_t kMaxObservationNumbers = 65536;
};

struct GrowBounds {
  /// Maze states a growth request plans from at most, and their numbers (GrowRequest.states:
  /// 4 numbers a state).
  static constexpr uint32_t kMaxStates = 1024;
  static constexpr uint32_t kMaxStateNumbers = 4 * kMaxStates;
  /// GrowRequest.extra at most.
  static constexpr uint32_t kMaxExtra = 1000;
  /// GrowRequest.time_limit_s at most (s, per plan).
  static constexpr double kMaxTimeLimitS = 3600;
};

struct TerrainBounds {};

struct FootstepBounds {
  /// Numbers of a start stance (FootstepRequest.start: the four feet, x y z each).
  static constexpr uint32_t kStartNumbers = 12;
  /// FootstepRequest.time_limit_s at most (s).
  static constexpr double kMaxTimeLimitS = 600;
  /// The server's time limit of a plan whose request gives 0 (s), unless the server is
  /// configured otherwise; a client times such a call with it.
  static constexpr double kDefaultTimeLimitS = 1.0;
  /// FootstepRequest.goal_radius at most (m).
  static constexpr double kMaxGoalRadius = 10;
  /// FootstepRequest.max_slope at most (rad).
  static constexpr double kMaxSlope = 1.5;
  /// Numbers of the steps one reply carries at most (FootstepReply.steps: 4096 steps of 4).
  static constexpr uint32_t kMaxStepNumbers = 16384;
};

struct TransferBounds {
  /// Names one request lists at most (TransferRequest.names: source libraries or terrains).
  static constexpr uint32_t kMaxNames = 64;
  /// Bytes of that comma-separated list at most (string<4160>: 64 names of 64 bytes and the
  /// commas between them).
  static constexpr uint32_t kMaxNamesBytes = 4160;
};

struct TransferControlBounds {};

struct StoreBounds {
  /// Bytes of a backup's path at most (StoreRequest.path: string<4096>, PATH_MAX).
  static constexpr uint32_t kMaxPathBytes = 4096;
};

}  // namespace trajlib::dds
