// How the server runs a handler's requests: each handler declares it (kDispatch).
#pragma once

namespace trajlib::service {

/// The thread a service's requests are handled on (dds::RpcServer's modes).
enum class Dispatch {
  /// In the DDS listener that delivered the request (RpcServer kInline): the handler is quick,
  /// never blocks and allocates nothing on success. For the policy hot path.
  kInline,
  /// On one worker thread of the service's own (RpcServer kWorker).
  kWorker,
  /// On ServerOptions::planner_threads worker threads, so that several robots' plans run at
  /// once: the handler is thread-safe.
  kPlanner,
};

}  // namespace trajlib::service
