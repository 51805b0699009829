// The transfer requests in flight and their progress and cancels: what the transfer service's
// work reports and watches, and what its control service (trajlib/transfer/control) reads and
// sets.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "records.pb.h"

namespace trajlib::service {

/// One transfer request being worked on. Its worker reports progress (Report) and polls
/// cancelled(); the control service reads it. Thread-safe.
class TransferJob {
 public:
  /// Sets the stage and its units done of `total` (a stage is at most 31 bytes on the wire).
  void Report(const std::string& stage, std::size_t done, std::size_t total);
  /// A batch's own progress: terrains finished (stored or failed) of `terrains_total`, and the
  /// steps matched on the finished terrains.
  void ReportBatch(std::size_t terrains_done, std::size_t terrains_total, uint64_t steps_matched);
  /// True once a cancel for the request was received.
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }
  void Cancel() { cancelled_.store(true, std::memory_order_relaxed); }

  struct Snapshot {
    std::string stage;
    std::size_t done = 0;
    std::size_t total = 0;
    bool cancelled = false;
    std::size_t terrains_done = 0;
    std::size_t terrains_total = 0;
    uint64_t steps_matched = 0;
  };
  Snapshot snapshot() const;

 private:
  mutable std::mutex mutex_;
  std::string stage_ = "loading";  ///< until the first Report: the request's inputs being read
  std::size_t done_ = 0;
  std::size_t total_ = 0;
  std::size_t terrains_done_ = 0;
  std::size_t terrains_total_ = 0;
  uint64_t steps_matched_ = 0;
  std::atomic<bool> cancelled_{false};
};

/// The transfer requests in flight, by (client_id, request_id), and the cancels received for
/// requests that have not begun (a cancel can overtake its request, which may wait for a
/// planner thread), and a bounded history of the requests finished lately (List). Thread-safe:
/// every member may be called from any thread.
class TransferJobs {
 public:
  using Key = std::pair<uint64_t, uint64_t>;  ///< client_id, request_id
  using Clock = std::chrono::steady_clock;

  /// Cancels of requests not (yet) in flight are kept this long and at most kMaxPending of
  /// them (the oldest go first), so that a cancel whose request never comes is forgotten.
  static constexpr std::chrono::seconds kPendingFor{600};
  static constexpr std::size_t kMaxPending = 1024;
  /// Finished requests List keeps: the latest kMaxFinished, none older than kFinishedFor.
  static constexpr std::size_t kMaxFinished = 64;
  static constexpr std::chrono::seconds kFinishedFor{3600};

  /// Registers request `key` (a TransferOp* `op`) as in flight and returns its job, cancelled
  /// already when a cancel for it came before (that cancel is used up). A key in flight already
  /// gets the same job.
  std::shared_ptr<TransferJob> Begin(Key key, Clock::time_point now = Clock::now(), int op = 0);
  /// The request is done (answered with `status`, e.g. "ok", "cancelled"): its job leaves the
  /// registry for the history of finished requests.
  void End(Key key, const std::string& status = "ok", Clock::time_point now = Clock::now());

  /// The requests in flight (status "running"), then the finished ones kept, newest first.
  records::TransferJobList List(Clock::time_point now = Clock::now()) const;
  /// One job as List lists it (finished_unix_ms 0, status "running").
  static records::TransferJobEntry Entry(Key key, const TransferJob& job);

  /// Cancels the request in flight, or remembers the cancel for when it begins. Returns the
  /// job when it is in flight.
  std::shared_ptr<TransferJob> Cancel(Key key, Clock::time_point now = Clock::now());
  /// The job of a request in flight, or null.
  std::shared_ptr<TransferJob> Find(Key key) const;

  std::size_t in_flight() const;
  std::size_t pending_cancels() const;

 private:
  /// Drops pending cancels older than kPendingFor. Requires mutex_.
  void PruneLocked(Clock::time_point now);

  struct Running {
    std::shared_ptr<TransferJob> job;
    int op = 0;
    int64_t started_unix_ms = 0;
  };
  mutable std::mutex mutex_;
  std::map<Key, Running> jobs_;
  std::deque<std::pair<Clock::time_point, records::TransferJobEntry>> finished_;  ///< newest first
  std::map<Key, Clock::time_point> pending_;
  std::deque<std::pair<Clock::time_point, Key>> pending_order_;  ///< oldest first
};

/// Reports progress to a job and ends it when destroyed (one per request in flight).
class TransferJobScope {
 public:
  TransferJobScope(TransferJobs* jobs, TransferJobs::Key key, int op = 0)
      : jobs_(jobs), key_(key), job_(jobs->Begin(key, TransferJobs::Clock::now(), op)) {}
  ~TransferJobScope() { jobs_->End(key_, status_); }
  TransferJobScope(const TransferJobScope&) = delete;
  TransferJobScope& operator=(const TransferJobScope&) = delete;
  TransferJob& job() { return *job_; }
  /// The status the history records when the scope ends (default "ok").
  void set_status(std::string status) { status_ = std::move(status); }

 private:
  TransferJobs* jobs_;
  TransferJobs::Key key_;
  std::string status_ = "ok";
  std::shared_ptr<TransferJob> job_;
};

}  // namespace trajlib::service
