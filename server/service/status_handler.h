// The status service (trajlib/status): the server's id, version, libraries, uptime and queries,
// and its metrics (records::ServerMetrics).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>

#include "idl/dds/services.h"
#include "records.pb.h"  // generated from idl/records.proto
#include "server/service/dispatch.h"
#include "server/service/libraries.h"
#include "server/service/metrics.h"
#include "server/service/policy_handler.h"

namespace trajlib::service {

/// What trajlib-server answers as its version (StatusReply.server_version, ServerAnnounce.version).
inline constexpr const char* kServerVersion = "trajlib 0.1.0";

struct StatusOptions {
  /// The id the server announces itself with (ServerAnnounce.server_id), repeated in every
  /// status reply; 0 for handlers that serve without an announcement (tests).
  uint64_t server_id = 0;
};

/// Answers status requests; uptime counts from construction.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class StatusHandler {
 public:
  using Service = dds::StatusService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  /// Libraries listed by name in ServerMetrics.not_served (the count has them all).
  static constexpr size_t kMaxNotServedListed = 20;

  /// `policy` counts the policy queries reported, `metrics` the requests; all must outlive
  /// this handler.
  StatusHandler(const LibraryState* libraries, const PolicyHandler* policy, const Metrics* metrics,
                const StatusOptions& options = {})
      : libraries_(libraries), policy_(policy), metrics_(metrics), options_(options) {}
  StatusHandler(const StatusHandler&) = delete;
  StatusHandler& operator=(const StatusHandler&) = delete;

  /// Its reply carries Snapshot() as StatusReply.metrics.
  void Handle(const trajlib_StatusRequest& req, trajlib_StatusReply* rep);

  /// The metrics now: Metrics::Snapshot, the store's size (Store::SizeBytes) and the
  /// libraries stored, loaded and not served (in memory or not: the registry against the
  /// store's list; the first kMaxNotServedListed by name, each with its load error or "not
  /// loaded"). Reads the store's library list; when the store cannot tell its size or list
  /// its libraries, store_error says why and those fields stay 0. Thread-safe (the HTTP
  /// exporter calls it too).
  records::ServerMetrics Snapshot() const;

 private:
  const LibraryState* libraries_;
  const PolicyHandler* policy_;
  const Metrics* metrics_;
  StatusOptions options_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace trajlib::service
