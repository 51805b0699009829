// The policy service (trajlib/policy): a library's action for a state, the hot path.
#pragma once

#include <atomic>
#include <cstdint>

#include "idl/dds/services.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"

namespace trajlib::service {

/// Answers policy queries from the libraries in memory.
///
/// Thread-safety: Handle may run concurrently with every other handler; it takes no lock and
/// allocates nothing unless it answers an error.
class PolicyHandler {
 public:
  using Service = dds::PolicyService;
  static constexpr Dispatch kDispatch = Dispatch::kInline;

  explicit PolicyHandler(const LibraryState* libraries) : libraries_(libraries) {}
  PolicyHandler(const PolicyHandler&) = delete;
  PolicyHandler& operator=(const PolicyHandler&) = delete;

  void Handle(const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep);

  /// Queries answered since construction, errors included.
  uint64_t policy_queries() const { return policy_queries_.load(std::memory_order_relaxed); }

 private:
  const LibraryState* libraries_;
  std::atomic<uint64_t> policy_queries_{0};
};

}  // namespace trajlib::service
