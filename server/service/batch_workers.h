// The server's batch workers: threads that claim the items of shared work batches from the
// store (storage::Store::ClaimWork) and do them, renewing each held item's lease while it runs.
// On a store several servers share, they take every server's items, so a batch opened on one
// server is worked on by all, and an item whose server died is taken over once its lease has
// run out.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "storage/store.h"

namespace trajlib::service {

/// How a server claims shared work: the same for each of its pools of workers.
struct WorkClaims {
  /// The name this server claims under (WorkItem::owner): unique among the store's servers.
  std::string owner = "local";
  /// How long a claim holds an item without renewal; renewed every lease / 4. A server that
  /// dies leaves its items to the others this long after its last renewal.
  std::chrono::milliseconds lease{10'000};
  /// How often idle workers look for work in the store (0: only when woken, Wake).
  std::chrono::milliseconds poll{0};
};

struct BatchWorkerOptions {
  /// The kind of work the pool claims (WorkBatch::kind; empty: any).
  std::string kind;
  /// Worker threads: items worked on at once by this server.
  int threads = 1;
  WorkClaims claims;
  /// When set (the server stops), workers claim nothing more (may be null).
  const std::atomic<bool>* stopping = nullptr;
};

/// Whether a claim at `now_unix_ms` could take `item` (Store::ClaimWork's rule, its batch not
/// cancelled): pending, or running with its lease run out (its server died). A request waiting
/// for its work wakes the idle workers when one is.
inline bool Claimable(const storage::WorkItem& item, int64_t now_unix_ms) {
  return item.state == storage::WorkItem::State::kPending ||
         (item.state == storage::WorkItem::State::kRunning &&
          item.lease_until_unix_ms < now_unix_ms);
}

/// Whether `open`, the work batch a request's key (client id, request id) already names, is that
/// request's own: of `kind`, with `spec` as its spec and `items` items. A copy of a request
/// (its server stopped or died before it answered) joins its work only then; a request id reused
/// for another request would otherwise wait for, and answer from, work it did not ask for.
/// kFailedPrecondition "WHAT C:R names ..." otherwise.
Status CheckJoinedWork(const storage::WorkBatch& open, std::string_view kind, std::string_view spec,
                       uint32_t items, std::string_view what);

/// One claimed item while its worker does it.
struct HeldWork {
  storage::WorkItem item;  ///< the claim (Store::RenewWork, FinishWork take it)
  /// Set when the item must stop: its batch was cancelled (`cancelled`), its lease was lost to
  /// another claim (`lost`), or the workers are stopping (neither). The work polls it.
  std::atomic<bool> stop{false};
  /// Set with stop when the batch was cancelled: the item is finished as cancelled.
  std::atomic<bool> cancelled{false};
  /// Set with stop when the lease was lost: the item is another claim's now, and this one must
  /// not finish it.
  std::atomic<bool> lost{false};
};

/// Does one claimed item and finishes it (Store::FinishWork: done, failed, or cancelled when
/// held.cancelled), unless it was lost; an item stopped for neither reason (the workers or the
/// server stop) is handed on unfinished (BatchWorkers::HandOn), or finished with what it made
/// when its kind says so (a growth adds what it planned). Called on a worker thread; may run on
/// all of them at once.
using WorkRunner = std::function<void(HeldWork& held)>;

/// The worker threads and the lease keeper. Thread-safe.
class BatchWorkers {
 public:
  /// The threads start at the first Wake. `store` must outlive this object (Stop before it
  /// goes).
  BatchWorkers(storage::Store* store, const BatchWorkerOptions& options, WorkRunner run);
  BatchWorkers(const BatchWorkers&) = delete;
  BatchWorkers& operator=(const BatchWorkers&) = delete;
  ~BatchWorkers() { Stop(); }

  /// Work was opened (or may have become claimable): idle workers look for it now. The first
  /// call starts the threads (after the server has loaded its libraries).
  void Wake();
  /// Ends the lease of `held`'s item now, unfinished, so that the next claim (another server's,
  /// or this one's after a restart) takes it over at once.
  void HandOn(const HeldWork& held);
  /// Stops the held items of `batch` as cancelled now (a cancel received here) rather than at
  /// their next renewal.
  void StopBatch(storage::RequestKey batch);
  /// Stops every item held now and every one a claim in flight brings (HeldWork::stop, neither
  /// cancelled nor lost), and claims nothing more; the threads stay until Stop. What a server
  /// does as it begins to stop, before its endpoints finish the requests in hand: a runner that
  /// ends its work with what it has (a growth adds what it planned) lets the request waiting
  /// for it be answered.
  void Halt();
  /// Stops every held item and joins the threads; the runner hands the unfinished ones on
  /// (HandOn). No thread starts after it. Idempotent; not to be called from two threads at once
  /// (the second might return before the first has joined).
  void Stop();

  const BatchWorkerOptions& options() const { return options_; }
  /// Items held now.
  std::size_t held() const;
  /// Whether this server holds `batch`'s item `index` now, or may (a claim is in flight).
  bool Holds(storage::RequestKey batch, uint32_t index) const;
  /// Items this server's workers have ended (finished, handed on or lost) since it began: with
  /// WaitEnded, how a request waiting for its work hears of a local end at once.
  uint64_t ended() const;
  /// Returns when ended() is no longer `seen`, or after `timeout`.
  void WaitEnded(uint64_t seen, std::chrono::milliseconds timeout) const;

 private:
  void Work();
  void KeepLeases();

  storage::Store* store_;
  const BatchWorkerOptions options_;
  const WorkRunner run_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  mutable std::condition_variable ended_cv_;
  bool stopping_ = false;                        // under mutex_
  bool halted_ = false;                          // under mutex_
  int claiming_ = 0;                             // claims in flight, under mutex_
  uint64_t ended_ = 0;                           // under mutex_
  bool started_ = false;                         // under mutex_
  uint64_t generation_ = 0;                      // Wake calls, under mutex_
  std::vector<std::shared_ptr<HeldWork>> held_;  // under mutex_
  std::vector<std::thread> threads_;             // under mutex_
};

}  // namespace trajlib::service
