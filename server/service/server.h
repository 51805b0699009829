// A running trajlib library server: the store, the loaded libraries and the DDS services.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "idl/status.h"
#include "server/service/services.h"

namespace trajlib::service {

struct ServerOptions {
  std::string store_path = "var/trajlib.db";
  uint32_t domain = 0;
  HandlerOptions handlers;
  /// Threads each of the planning services (maze growth, footstep plans) runs its requests on,
  /// so that several robots' plans run at once. Default: one per core but one, which is left to
  /// the DDS threads and the policy queries (1 on a 2-core machine).
  size_t planner_threads = DefaultPlannerThreads();

  static size_t DefaultPlannerThreads();
};

/// Opens the store, loads its libraries and serves every trajlib service on one DDS domain:
/// policy queries inline in the DDS listener (the hot path), the others each on a worker thread
/// of its own, the planning services on `planner_threads` threads each. Stop (or destruction)
/// finishes the requests in hand, then closes the store.
class Server {
 public:
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;
  ~Server();

  /// kIo / kDataLoss / kFailedPrecondition when the store cannot be opened, a DDS error
  /// naming the call when the participant or an endpoint cannot be created.
  static StatusOr<std::unique_ptr<Server>> Start(const ServerOptions& options);

  void Stop();
  size_t libraries() const;
  uint64_t policy_queries() const;

 private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::service
