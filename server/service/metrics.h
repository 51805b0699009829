// The server's own figures for an operator: requests per service, errors per status code, the
// policy service time over the last minute, the planner queues (records::ServerMetrics).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>

#include "idl/dds/request_budget.h"
#include "records.pb.h"  // generated from idl/records.proto

namespace trajlib::service {

/// Durations over the last minute in a fixed histogram: one slot per second of the steady clock
/// (kSlots of them, reused round robin), each of kBuckets log-spaced buckets of nanoseconds
/// (exact below 16 ns, then 8 per octave: a bucket's upper bound is at most 12.5 % above any
/// duration in it, up to 2^40 ns = 18 min; longer ones fall in the last bucket) and the slot's
/// exact maximum.
///
/// Thread-safety: Record is lock-free and allocation-free (relaxed atomics) and may run
/// concurrently with Summarise and with itself; a duration recorded by one writer while another
/// turns its slot over to a new second may be lost (the policy service has one writer: its DDS
/// listener). Summarise may see a slot being turned over partly cleared.
class LatencyWindow {
 public:
  static constexpr int64_t kSlots = 60;
  static constexpr size_t kBuckets = 16 + (40 - 4) * 8;

  struct Summary {
    uint64_t count = 0;
    uint64_t p50_ns = 0, p90_ns = 0, p99_ns = 0;  // their buckets' upper bounds
    uint64_t max_ns = 0;
  };

  /// Records `ns` at steady-clock time `now_ns` (ns since the clock's epoch, >= 0).
  void Record(uint64_t ns, int64_t now_ns);
  /// The durations recorded in the kSlots seconds up to and including the one of `now_ns`.
  Summary Summarise(int64_t now_ns) const;

  /// The bucket of `ns` (0 .. kBuckets - 1).
  static size_t Bucket(uint64_t ns);
  /// The smallest duration above every duration of `bucket` (its exclusive upper bound), ns.
  static uint64_t UpperBound(size_t bucket);

 private:
  struct Slot {
    std::atomic<int64_t> second{-1};  // -1: empty or being turned over
    std::atomic<uint64_t> max_ns{0};
    std::array<std::atomic<uint32_t>, kBuckets> buckets{};
  };
  std::array<Slot, kSlots> slots_{};
};

/// A queue's depth now and its maximum over the last minute (dds::RpcServer::QueueDepth).
struct QueueDepth {
  uint64_t length = 0;
  uint64_t max_last_minute = 0;
};

/// The counters of one server, shared by its services. Services are added before any request
/// is counted (AddService, while Services is built); then Count and RecordPolicy take no lock
/// and allocate nothing: relaxed atomics in fixed arrays indexed by service and status code.
/// Constructed disabled, every call but AddService and Snapshot does nothing.
///
/// Thread-safety: AddService before the services serve; everything else from any thread.
class Metrics {
 public:
  static constexpr size_t kMaxServices = 16;
  /// Status codes 0 .. kCodes - 2 are counted as themselves, others as the last one (UNKNOWN).
  static constexpr size_t kCodes = 16;

  explicit Metrics(bool enabled = true) : enabled_(enabled) {}
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  bool enabled() const { return enabled_; }

  /// Adds a service named `name` ("policy", "grow", ...) and returns its index; at most
  /// kMaxServices (then it returns kMaxServices, which every call ignores).
  size_t AddService(std::string_view name);
  /// Counts one request of service `service` answered with status code `code` (a reply's
  /// `status` field: 0 ok, else idl/status.h's StatusCode).
  void Count(size_t service, int32_t code) {
    if (!enabled_ || service >= services_) return;
    requests_[service].fetch_add(1, std::memory_order_relaxed);
    const size_t c = code >= 0 && static_cast<size_t>(code) < kCodes - 1 ? static_cast<size_t>(code)
                                                                         : kCodes - 1;
    codes_[c].fetch_add(1, std::memory_order_relaxed);
  }
  /// Records one policy query's service time `ns` at steady-clock time `now_ns`.
  void RecordPolicy(uint64_t ns, int64_t now_ns) {
    if (enabled_) policy_latency_.Record(ns, now_ns);
  }

  /// Reports service `service`'s queue through `probe` from now on, until ClearQueue; `probe`
  /// must stay callable until then. Snapshot calls it under this object's queue mutex, so
  /// ClearQueue returns only when no call of it is in progress.
  void SetQueue(size_t service, std::function<QueueDepth()> probe);
  void ClearQueue(size_t service);
  /// Reports `budget` (the server's bound on requests in flight) from now on; it must outlive
  /// this object. Call before the services serve.
  void SetRequestBudget(const dds::RequestBudget* budget) { budget_ = budget; }

  /// Requests, errors, the policy latency over the minute up to steady-clock time `now_ns` and
  /// the queues set; the store and library fields stay unset (the status handler's).
  records::ServerMetrics Snapshot(int64_t now_ns) const;

  /// Now on the steady clock, ns since its epoch (what RecordPolicy and Snapshot take).
  static int64_t NowNs();

 private:
  const bool enabled_;
  size_t services_ = 0;
  std::array<std::string, kMaxServices> names_;
  std::array<std::atomic<uint64_t>, kMaxServices> requests_{};
  std::array<std::atomic<uint64_t>, kCodes> codes_{};
  LatencyWindow policy_latency_;
  mutable std::mutex queues_mutex_;
  std::array<std::function<QueueDepth()>, kMaxServices> queues_;  // guarded by queues_mutex_
  const dds::RequestBudget* budget_ = nullptr;
};

}  // namespace trajlib::service
