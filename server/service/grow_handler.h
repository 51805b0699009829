// The grow service (trajlib/grow): maze library growth, trajectories planned on the server
// (thesis 3.3.1) and added to the library.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "records.pb.h"
#include "server/core/policy_library.h"
#include "server/maze/astar_planner.h"
#include "server/maze/planner_presets.h"
#include "server/maze/updated_model.h"
#include "server/service/batch_workers.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"
#include "server/service/lru_cache.h"

namespace trajlib::maze {
class MazeGrower;
}

namespace trajlib::service {

/// WorkBatch::kind of a growth request's work.
inline constexpr const char* kGrowWorkKind = "grow";
/// How often a growth request reads its work's state from the store (sooner when this server's
/// own worker ends it: BatchWorkers::WaitEnded).
inline constexpr std::chrono::milliseconds kGrowPoll{100};
/// How long a growth request planned on another server of the store waits for the store's watch
/// to bring the trajectories here before it reloads the library itself.
inline constexpr std::chrono::milliseconds kCatchUpWait{1000};
/// Claims of a growth request that end in a store error (kUnavailable, kIo) before it fails:
/// each hands it on to be planned again.
inline constexpr uint32_t kMaxGrowClaims = 3;

struct GrowOptions {
  /// Time limit of one plan in a growth request, when the request gives 0 (s): the default
  /// preset's.
  double default_plan_time_s = maze::DefaultPlannerPreset().plan_time_s;
  /// Time limit of a whole growth request (s): a request may ask for 1,001 trajectories of up to
  /// an hour each, which would hold a planner thread for weeks. Past it the plan in progress
  /// ends as at its own limit and what was planned is added.
  double max_growth_request_s = 600.0;
  /// The A* planner's parameters for maze growth: the default preset's (the thesis's are
  /// maze::FindPlannerPreset("thesis")).
  maze::AStarParams astar = maze::DefaultPlannerPreset().astar;
  /// The look-up of model update (thesis 3.3.2 defaults), for growth with model_update.
  maze::ModelUpdateParams model_update;
  /// Maze planning contexts kept (one per layout a growing library has, built at its first
  /// growth request). The least recently used is dropped beyond this.
  size_t max_maze_growers = 8;
  /// Growth requests this server plans at once, its grow workers (0: the machine's cores;
  /// trajlib-server gives its planner threads). On a shared store they plan every server's.
  int workers = 0;
};

/// Plans new trajectories for a maze library with a layout (from its start, or from given
/// states) outside the mutation lock, so that other mutations and queries go on while it
/// plans; then adds them like the trajectories service (LibraryState::Append). With
/// model_update it plans on an UpdatedModel over the library's observed transitions (built for
/// the request: a k-d tree over at most max_observations points takes well under the seconds a
/// plan takes). Plans end at their time limit, the request's max_growth_request_s, the server's
/// stop (HaltWork) or its work's cancel, and what was planned is added; a worker whose claim
/// was lost adds nothing.
///
/// A growth request is shared work (batch_workers.h, kind kGrowWorkKind): checked where it
/// arrives, it is opened in the store as a batch of one item named by the request, which a
/// grow worker claims, this server's at once or (shared store) any server's, and plans. The
/// trajectories, the request's journaled answer and the item's end commit in one transaction;
/// the request waits for the item and is answered from its outcome (records::GrowOutcome). A
/// server that dies while planning leaves the item to another after its lease, and the
/// client's next copy of the request, wherever it lands, joins the open item. A server that
/// stops adds what its workers planned and answers those requests; an item of which nothing
/// was planned is handed on, and a request whose item this server does not hold is left
/// unanswered (dds::LeaveUnanswered) for the next copy. Every growth costs a few small store
/// transactions (open, claim, renewals, finish) besides what it adds.
///
/// Thread-safety: Handle may run concurrently with itself and every other handler.
class GrowHandler {
 public:
  using Service = dds::GrowService;
  static constexpr Dispatch kDispatch = Dispatch::kPlanner;

  /// The grow workers claim under `claims`.
  GrowHandler(LibraryState* libraries, const GrowOptions& options, const WorkClaims& claims);
  GrowHandler(const GrowHandler&) = delete;
  GrowHandler& operator=(const GrowHandler&) = delete;
  ~GrowHandler();

  void Handle(const trajlib_GrowRequest& req, trajlib_GrowReply* rep);

  /// Planning contexts held now (at most max_maze_growers).
  size_t maze_growers() const;

  /// Idle grow workers look for work now (BatchWorkers::Wake; the first call starts them).
  void WakeWork() { workers_->Wake(); }
  /// The server begins to stop: plans in progress end, what they planned is added and their
  /// requests answered (BatchWorkers::Halt). Before the endpoints stop.
  void HaltWork() { workers_->Halt(); }
  /// Joins the grow workers (BatchWorkers::Stop): before the store goes.
  void StopWork() { workers_->Stop(); }
  const BatchWorkers& workers() const { return *workers_; }

 private:
  /// What can be refused where the request arrives, before any work is opened: the library
  /// unknown or not growable (its planning context is built here), numbers out of range, an
  /// unknown mode, states that are not whole.
  Status Check(const trajlib_GrowRequest& req);
  /// The request's work opened (or joined: a copy of a request whose item is open), waited
  /// for and its outcome set in `rep`. Left unanswered (dds::LeaveUnanswered) with kCancelled
  /// when the server stops and this server does not hold the item (another does, or nobody
  /// began it), and with kDeadlineExceeded past max_growth_request_s and two leases.
  Status Request(const trajlib_GrowRequest& req, trajlib_GrowReply* rep);
  /// Memory here at least at `version` of `library` (grown on another server): waits up to
  /// kCatchUpWait for the store's watch, then reloads it.
  void CatchUp(std::string_view library, uint64_t version);
  /// A grow worker's item (WorkRunner): planned and finished, however it ends, unless it was
  /// lost or handed on.
  void RunItem(HeldWork& held);
  /// The item's growth: planned and, when anything was, added with the item's end in one
  /// transaction (`*finished` set then). `rep` gets the reply's fields.
  Status Grow(HeldWork& held, const records::GrowSpec& spec, trajlib_GrowReply* rep,
              bool* finished);
  /// The planning context of a maze library, built from its environment once and kept among
  /// the max_maze_growers most recently used. Built outside the cache's lock.
  StatusOr<std::shared_ptr<const maze::MazeGrower>> Grower(const core::PolicyLibrary& lib);

  LibraryState* libraries_;
  GrowOptions options_;
  mutable std::mutex growers_mutex_;
  LruCache<std::string, maze::MazeGrower> growers_;  // by environment (the layout's JSON)
  // The key of requests of client 0 (GrowHandler::Request): a client id of this server's own.
  const uint64_t anonymous_client_;
  std::atomic<uint64_t> anonymous_requests_{0};
  std::unique_ptr<BatchWorkers> workers_;  // last: stopped before the members they use go
};

}  // namespace trajlib::service
