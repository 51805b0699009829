// The status service (trajlib/status): the server's id, version, libraries, uptime and queries.
#pragma once

#include <chrono>
#include <cstdint>

#include "idl/dds/services.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"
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

  /// `policy` counts the policy queries reported; both must outlive this handler.
  StatusHandler(const LibraryState* libraries, const PolicyHandler* policy,
                const StatusOptions& options = {})
      : libraries_(libraries), policy_(policy), options_(options) {}
  StatusHandler(const StatusHandler&) = delete;
  StatusHandler& operator=(const StatusHandler&) = delete;

  void Handle(const trajlib_StatusRequest& req, trajlib_StatusReply* rep);

 private:
  const LibraryState* libraries_;
  const PolicyHandler* policy_;
  StatusOptions options_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace trajlib::service
