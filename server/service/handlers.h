// The server's request handlers: wire messages in, store and in-memory libraries, wire out.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/service/library_registry.h"
#include "storage/store.h"

namespace trajlib::service {

struct HandlerOptions {
  /// Discount added to each segment a failed or stalled trial used, when the request gives 0.
  /// The distance of a segment is multiplied by (1 + discount), so 0.5 makes a segment that led
  /// to one failure count as 1.5 times as far.
  double default_discount_step = 0.5;
};

/// Turns requests into store mutations, in-memory library updates and replies.
///
/// Every request is validated (known op and library, dimensions against the library's robot,
/// finite numbers, sizes, well-formed payloads) and answered with a status code and message;
/// nothing a request carries can crash the server or change the store when it is rejected.
/// Mutations are applied to the store first (durable, one transaction) and then to the
/// in-memory library, under one mutex so that both see mutations in the same order.
///
/// Thread-safety: HandlePolicy may run concurrently with every other handler; it takes no lock
/// and allocates nothing unless it answers an error. The other handlers may run concurrently
/// with each other.
class Handlers {
 public:
  Handlers(storage::Store* store, LibraryRegistry* registry, HandlerOptions options);
  Handlers(const Handlers&) = delete;
  Handlers& operator=(const Handlers&) = delete;

  /// Loads every library of the store into memory. A library that fails to load is logged and
  /// remembered (queries on it are answered with the reason); the others still load.
  /// Returns the number loaded.
  size_t LoadAll();

  void HandlePolicy(const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep);
  void HandleStatus(const trajlib_StatusRequest& req, trajlib_StatusReply* rep);
  void HandleLibrary(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  void HandleAddTrajectories(const trajlib_AddTrajectoriesRequest& req,
                             trajlib_AddTrajectoriesReply* rep);
  void HandleFeedback(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep);

  uint64_t policy_queries() const { return policy_queries_.load(std::memory_order_relaxed); }

 private:
  Status Create(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status List(trajlib_LibraryReply* rep);
  Status Get(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Delete(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Import(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Export(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status AddTrajectories(const trajlib_AddTrajectoriesRequest& req,
                         trajlib_AddTrajectoriesReply* rep);
  Status Feedback(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep);
  /// The loaded library of that name; kNotFound (with the load error, if it failed to load).
  StatusOr<std::shared_ptr<core::PolicyLibrary>> Loaded(std::string_view name) const;
  /// (Re)loads one library from the store into memory.
  Status Reload(const std::string& name);

  storage::Store* store_;
  LibraryRegistry* registry_;
  HandlerOptions options_;
  std::mutex mutations_;
  std::atomic<uint64_t> policy_queries_{0};
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace trajlib::service
