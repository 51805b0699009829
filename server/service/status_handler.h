// The status service (trajlib/status): the server's version, libraries, uptime and queries.
#pragma once

#include <chrono>

#include "idl/dds/services.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"
#include "server/service/policy_handler.h"

namespace trajlib::service {

/// Answers status requests; uptime counts from construction.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class StatusHandler {
 public:
  using Service = dds::StatusService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  /// `policy` counts the policy queries reported; both must outlive this handler.
  StatusHandler(const LibraryState* libraries, const PolicyHandler* policy)
      : libraries_(libraries), policy_(policy) {}
  StatusHandler(const StatusHandler&) = delete;
  StatusHandler& operator=(const StatusHandler&) = delete;

  void Handle(const trajlib_StatusRequest& req, trajlib_StatusReply* rep);

 private:
  const LibraryState* libraries_;
  const PolicyHandler* policy_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace trajlib::service
