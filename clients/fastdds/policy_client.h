// A policy client on eProsima Fast DDS, written from the wire contract alone (idl/README.md, "The
// wire contract"; the types fastddsgen generates from idl/trajlib.idl): no trajlib DDS code. It
// is the example of how a client of any DDS stack opts in to its reply partition.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "clients/fastdds/transport.h"
#include "idl/status.h"

namespace trajlib::fastdds {

struct PolicyClientOptions {
  uint32_t domain = 0;  ///< the DDS domain id (as trajlib-server's --domain)
  /// Put the reply reader in the partitions "" and ReplyPartitionName(client_id) (the
  /// contract's opt-in). False: the default partition only, as a client that does not opt in,
  /// which receives every unrouted client's replies (and drops them).
  bool join_reply_partition = true;
  Transport transport = Transport::kLoopback;
  /// The client id (the key of its messages); 0: a random non-zero one.
  uint64_t client_id = 0;
};

/// One policy reply to this client's request.
struct PolicyAnswer {
  uint64_t request_id = 0;
  int32_t status = 0;  ///< 0 ok, otherwise a Status* code of trajlib.idl
  std::string error;   ///< empty when ok
  std::vector<double> action;
  uint64_t segment = 0;
  double distance = 0;
  double round_trip_ms = 0;  ///< from the request's first write to the reply's arrival
  bool via_route = false;    ///< delivered by the server's writer in this client's partition
};

/// What the reply reader has taken so far.
struct ReplyCounts {
  uint64_t own = 0;         ///< replies to this client's current requests
  uint64_t stale = 0;       ///< this client's replies to earlier request ids (retries), dropped
  uint64_t foreign = 0;     ///< replies carrying another client_id, dropped
  uint64_t via_route = 0;   ///< own replies through this client's routed writer
  uint64_t via_shared = 0;  ///< own replies through any other writer (the shared one)
};

/// "trajlib.client.<id as 16 lowercase hex digits>": the reply partition of `client_id`.
std::string ReplyPartitionName(uint64_t client_id);

/// A Fast DDS participant with a writer on trajlib/policy/request and a reader on
/// trajlib/policy/reply, both with the contract's QoS (reliable, max_blocking_time 100 ms,
/// volatile, keep-last 8, by reception timestamp, XCDR1: the types are @final).
/// Not thread-safe: one thread calls it; Fast DDS's discovery thread only records the server's
/// reply writers (under a lock of its own).
class PolicyClient {
 public:
  /// Errors: kInternal when Fast DDS refuses an entity (its log on stderr says why).
  static StatusOr<std::unique_ptr<PolicyClient>> Create(const PolicyClientOptions& options);
  ~PolicyClient();
  PolicyClient(const PolicyClient&) = delete;
  PolicyClient& operator=(const PolicyClient&) = delete;

  /// Waits until the request writer and the reply reader have matched a server and, when the
  /// client joined its reply partition, until the server's writer in that partition has
  /// matched too (at most 0.5 s after the first match, as trajlib's own clients wait), so
  /// that no reply of this client goes to every client. kDeadlineExceeded when no server
  /// matched within `timeout`.
  Status WaitForServer(std::chrono::milliseconds timeout);

  /// Sends one PolicyRequest for `library` (at most 64 bytes) at `state` (at most 64 numbers)
  /// and waits for its reply, re-sending it under the same request_id every `retry` until
  /// `timeout`. A reply with a non-zero status is an answer, not an error. Errors:
  /// kInvalidArgument for a too long name or state, kDeadlineExceeded without a reply,
  /// kInternal when Fast DDS refuses the write.
  StatusOr<PolicyAnswer> Query(const std::string& library, const std::vector<double>& state,
                               std::chrono::milliseconds timeout,
                               std::chrono::milliseconds retry = std::chrono::milliseconds(250));

  /// Takes (and counts) whatever replies arrive within `duration`, answering nothing.
  void Drain(std::chrono::milliseconds duration);

  uint64_t client_id() const;
  const ReplyCounts& counts() const;
  /// Whether the server's writer in this client's reply partition has matched the reader.
  bool routed() const;

  class Impl;

 private:
  explicit PolicyClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::fastdds
