// A bound on the request bytes a server holds at once (RpcServer counts every request it has
// taken and not yet answered), shared by all the services of one server.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace trajlib::dds {

/// Thread-safe. A request of `bytes` is admitted when what is held plus it fits `max_bytes`, or
/// when nothing is held at all (so that one request of any size the wire carries can always be
/// served, whatever the bound); otherwise it is refused and counted. `max_bytes` 0: no bound.
class RequestBudget {
 public:
  explicit RequestBudget(size_t max_bytes) : max_bytes_(max_bytes) {}
  RequestBudget(const RequestBudget&) = delete;
  RequestBudget& operator=(const RequestBudget&) = delete;

  /// Holds `bytes` and returns true, or returns false (nothing held) when they do not fit.
  bool TryAcquire(size_t bytes) {
    size_t held = held_.load(std::memory_order_relaxed);
    for (;;) {
      if (max_bytes_ != 0 && held != 0 && held + bytes > max_bytes_) {
        refused_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
      if (held_.compare_exchange_weak(held, held + bytes, std::memory_order_relaxed)) return true;
    }
  }
  /// Gives back what one TryAcquire that returned true took.
  void Release(size_t bytes) { held_.fetch_sub(bytes, std::memory_order_relaxed); }

  size_t max_bytes() const { return max_bytes_; }
  size_t held() const { return held_.load(std::memory_order_relaxed); }
  /// Requests refused so far.
  uint64_t refused() const { return refused_.load(std::memory_order_relaxed); }

 private:
  const size_t max_bytes_;
  std::atomic<size_t> held_{0};
  std::atomic<uint64_t> refused_{0};
};

}  // namespace trajlib::dds
