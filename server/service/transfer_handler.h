// The transfer service (trajlib/transfer): dog libraries transferred to new terrain (thesis
// 4.4, Algorithm 1), the PCA basis it compares local features in, and the topological-graph
// search over a transferred library (4.4.1).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/dog/transfer/algorithm2_match.h"
#include "server/dog/transfer/behaviour_modification.h"
#include "server/dog/transfer/default_basis.h"
#include "server/dog/transfer/feature_match.h"
#include "server/dog/transfer/library_transfer.h"
#include "server/dog/transfer/pca_basis.h"
#include "server/dog/transfer/topological_search.h"
#include "server/service/batch_workers.h"
#include "server/service/dispatch.h"
#include "server/service/footstep_handler.h"
#include "server/service/libraries.h"
#include "server/service/terrain_handler.h"
#include "server/service/transfer_jobs.h"

namespace trajlib::service {

struct TransferServiceOptions {
  /// The energy the basis's kept components reach (the thesis: 95 %, 32 components).
  double basis_energy = dog::transfer::kBasisEnergy;
  /// Spacing (m) of the training features' origins on each training terrain (FeaturesOnGrid).
  double basis_spacing = dog::transfer::kBasisSampleSpacing;
  /// Algorithm 1's sampling and threshold (feature_match.h's defaults); the sampling is
  /// Algorithm 2's too.
  dog::transfer::MatchParams match;
  /// Algorithm 2's checks and search (algorithm2_match.h's defaults; `sampling` is replaced by
  /// `match`), modifying behaviours where the foot check asks for it, by at most
  /// `modification` (behaviour_modification.h's defaults).
  dog::transfer::Algorithm2Params algorithm2 = [] {
    dog::transfer::Algorithm2Params p;
    p.modify = true;
    return p;
  }();
  dog::transfer::ModificationParams modification;
  /// The graph and its costs (topological_search.h's defaults).
  dog::transfer::SearchParams search;
  /// Time limit of one gap plan of a search (s; trajlib-server --gap-time). A gap that fails
  /// takes all of it. 0.1 s found the same path as 1 s on the demonstrations' own rocks course,
  /// and 0.03 s the same paths as 0.1 s on that course, its modified version, the gap's own
  /// course, the six Algorithm 2 cases and 19 of the batch figure's 20 terrains, in 0.3–0.66 of
  /// the time (server/dog/transfer/README.md).
  double gap_time_s = 0.03;
  /// How long a gap plan goes on improving its first plan (s; PlannerGapFiller): a filler only
  /// needs to be feasible.
  double gap_improve_s = 0;
  /// Threads that plan a batch of a search's gaps at once (SearchParams::threads; 0: the
  /// machine's cores, as a transfer's matching). The path does not depend on it.
  int gap_threads = 0;
  /// Threads that match one transfer's steps (TransferOptions::threads; 0: the machine's
  /// cores). The result does not depend on it.
  int match_threads = 0;
  /// Batches (TransferOpBatch): terrains this server works on at once, each on a batch worker
  /// (0: the machine's cores), and the matching threads of each (0: the machine's cores divided
  /// by the workers, or by the batch's terrains when fewer, at least 1; a terrain's search plans
  /// its gaps on as many). What the default gave on 2 cores: server/service/README.md, "Batch".
  int batch_terrains = 0;
  int batch_match_threads = 0;
};

/// WorkBatch::kind of a batch transfer's work.
inline constexpr const char* kBatchWorkKind = "transfer-batch";
/// Most gap plans a terrain's cache keeps between searches (each search adds at most its
/// SearchParams::max_gap_plans).
inline constexpr std::size_t kMaxCachedGaps = 20'000;
/// How often a batch request reads its work's progress from the store, at the latest (an end by
/// this server's own workers wakes it at once).
inline constexpr std::chrono::milliseconds kBatchPoll{100};

/// The name of the basis the server keeps in the store and transfers with.
inline constexpr const char* kDefaultBasisName = "default";

/// Answers the transfer service's four ops (idl/trajlib.idl TransferOp*) on the planner threads,
/// outside the mutation lock but for the one journaled transaction that stores each op's record
/// (the basis; OUT, created or replacing one, built into memory within the transaction and
/// installed after it; PATH likewise; a batch's OUT-TERRAIN and its path per terrain, and the
/// batch's answer: transfer_batch.h). Each request is a TransferJobs job while it runs: it
/// reports its stage and progress there and ends early, storing nothing, when the job is
/// cancelled (StatusCancelled) or the server stops.
///
/// The basis: kept in memory once loaded or fitted; a transfer without one in the store fits the
/// server's own (DefaultBasisTerrains) and stores it in the transfer's transaction. Searches
/// plan their gaps with the footstep service's planner of the terrain (FootstepHandler::
/// DefaultPlanner) and keep them in a GapCache per terrain, dropped when the terrain changes;
/// searches on one terrain take turns (its cache's lock), each on a copy of the cache that
/// replaces it when the search was not cancelled.
///
/// Refusals, the store unchanged: kInvalidArgument for a bad name or list, numbers that are not
/// finite, an unknown op; kNotFound naming the library or terrain asked for; kFailedPrecondition
/// for a source of another robot or kind, a library whose terrain is gone; kAlreadyExists for an
/// OUT or PATH that exists without replace.
///
/// Thread-safety: Handle may run concurrently with itself and every other handler;
/// TerrainChanged with Handle.
class TransferHandler : public TerrainObserver {
 public:
  using Service = dds::TransferService;
  static constexpr Dispatch kDispatch = Dispatch::kPlanner;

  /// `footsteps` and `jobs` must outlive this handler. The batch workers (batch_terrains of
  /// them) claim under `claims`.
  TransferHandler(LibraryState* libraries, FootstepHandler* footsteps, TransferJobs* jobs,
                  const TransferServiceOptions& options, const WorkClaims& claims);
  TransferHandler(const TransferHandler&) = delete;
  TransferHandler& operator=(const TransferHandler&) = delete;
  ~TransferHandler() override;

  void Handle(const trajlib_TransferRequest& req, trajlib_TransferReply* rep);

  /// Drops the gap cache of that terrain.
  void TerrainChanged(const std::string& terrain) override;

  /// Gap plans cached for that terrain now.
  std::size_t cached_gaps(const std::string& terrain) const;

  /// Idle batch workers look for work now (BatchWorkers::Wake; the first call starts them).
  void WakeBatchWork() { workers_->Wake(); }
  /// The stored basis changed (another server stored one): the next transfer reads it again.
  void BasisChanged();
  /// Stops the batch workers (BatchWorkers::Stop): before the store goes.
  void StopBatchWork() { workers_->Stop(); }
  const BatchWorkers& batch_workers() const { return *workers_; }

 private:
  struct Basis {
    std::shared_ptr<const dog::transfer::PcaBasis> basis;
    uint64_t version = 0;
  };
  struct TerrainGaps {
    std::mutex mutex;
    dog::transfer::GapCache cache;
  };

  Status FitBasis(const trajlib_TransferRequest& req, trajlib_TransferReply* rep, TransferJob& job);
  Status Transfer(const trajlib_TransferRequest& req, trajlib_TransferReply* rep, TransferJob& job);
  Status Search(const trajlib_TransferRequest& req, trajlib_TransferReply* rep, TransferJob& job);
  /// TransferOpBatch (transfer_batch.cc): the batch checked, its basis stored, its terrains
  /// opened as shared work items (Store::OpenWorkBatch; a retry joins the open batch), and the
  /// answer made from the items' results once every one is finished.
  Status Batch(const trajlib_TransferRequest& req, trajlib_TransferReply* rep, TransferJob& job);
  /// A batch worker's item (WorkRunner): one terrain of a batch, however it ends, finished in
  /// the store unless it was lost or the server stops.
  void RunBatchItem(HeldWork& held);
  /// The terrain of `held`: matched, searched and stored (OUT-TERRAIN, its path and the item's
  /// end in one transaction: held.lost is set when another server took the item). kCancelled
  /// when `stopped` turned true; `job` is the item's own (the stage it reports is nobody's).
  Status BatchTerrain(HeldWork& held, const std::function<bool()>& stopped, TransferJob& job,
                      records::TransferBatchRow* row);

  /// The source libraries of a transfer, loaded and checked, with their terrains.
  struct Sources {
    std::vector<std::string> names;
    std::string joined;  ///< "a,b"
    std::vector<records::LibraryFile> files;
    std::vector<std::vector<records::Trajectory>> trajectories;
    std::map<std::string, dog::Heightmap> terrains;
    std::vector<dog::transfer::TransferSource> refs;  ///< into the members above
  };
  /// The sources of a comma-separated list: ParseNameList's errors; kInvalidArgument for none;
  /// kNotFound naming a library; kFailedPrecondition for one of another robot or kind or whose
  /// terrain is gone.
  StatusOr<std::unique_ptr<Sources>> LoadSources(std::string_view list);
  /// A target terrain: kInvalidArgument for a bad name, kNotFound naming it.
  StatusOr<dog::Heightmap> LoadTarget(const std::string& name);
  /// kAlreadyExists naming library `name` when the store has it.
  Status CheckAbsent(const std::string& name);
  /// Ok for algorithm 0, 1 or 2 (0 means 1; TransferAlgorithm); kInvalidArgument otherwise.
  static Status CheckAlgorithm(int32_t algorithm);
  /// kInvalidArgument naming the first number that is not finite.
  static Status CheckSearchNumbers(double start_x, double start_y, double start_yaw, double goal_x,
                                   double goal_y);

  /// A library matched onto a target, not stored: OUT's file and its report (no version,
  /// basis version or seconds); cancelled (nothing else set) when `progress` returned false.
  struct Matched {
    records::LibraryFile file;
    records::TransferReport report;
    int algorithm = 1;          ///< the algorithm that matched
    std::size_t modified = 0;   ///< Algorithm 2: matches whose behaviour was modified
    std::size_t fallbacks = 0;  ///< Algorithm 2: matches found by clearance alone
    bool cancelled = false;
  };
  /// Every step of `src` matched onto `target` as library `out` with `algorithm` on `threads`
  /// matching threads (0: the cores); `progress` as TransferOptions::progress.
  StatusOr<Matched> MatchOnto(const Sources& src, const dog::Heightmap& target,
                              const std::string& target_name, const std::string& out,
                              const Basis& basis, int32_t algorithm, int threads,
                              std::function<bool(std::size_t, std::size_t)> progress);
  /// A path searched, not stored: PATH's file (a library only when found) and its report (no
  /// version or seconds); cancelled (nothing else set) when the job was.
  struct Searched {
    records::LibraryFile path;
    records::SearchReport report;
    bool cancelled = false;
  };
  /// The search over `file` (a dog behaviour library on a stored terrain, stored or not) from
  /// `start` to the goal, its path to be stored as `path_name`; its gaps planned on `gap_threads`
  /// threads (SearchParams::threads); `on_gap(planned, limit)` hears (0, limit) first and then each
  /// gap plan as it begins (on the thread planning it). Searches on one terrain take turns (its gap
  /// cache).
  StatusOr<Searched> SearchOver(const records::LibraryFile& file, const std::string& path_name,
                                const dog::Stance& start, double goal_x, double goal_y,
                                int gap_threads, TransferJob& job,
                                const std::function<void(std::size_t, std::size_t)>& on_gap);
  /// Within a Journaled body under the mutation lock: stores `file` and builds it into
  /// `*built` (to be installed after the transaction). Returns its version.
  StatusOr<uint64_t> ImportBuilt(const records::LibraryFile& file, bool replace,
                                 std::unique_ptr<core::PolicyLibrary>* built);
  /// Keeps a basis fitted by CurrentBasis in memory once stored as `version`.
  void KeepBasis(const Basis& basis, uint64_t version);
  /// The basis in memory, else the stored one, else (with `*fitted` set to its record, to be
  /// stored by the caller) the server's own, fitted now.
  StatusOr<Basis> CurrentBasis(TransferJob& job, records::TransferBasis* fitted);
  std::shared_ptr<TerrainGaps> GapsOf(const std::string& terrain);
  /// Stops work when the job is cancelled or the server stops.
  bool Stopped(const TransferJob& job) const;

  LibraryState* libraries_;
  FootstepHandler* footsteps_;
  TransferJobs* jobs_;
  TransferServiceOptions options_;
  mutable std::mutex mutex_;
  Basis basis_;                                               // under mutex_
  std::map<std::string, std::shared_ptr<TerrainGaps>> gaps_;  // by terrain, under mutex_
  std::unique_ptr<BatchWorkers> workers_;  // last: stopped before the members they use go
};

}  // namespace trajlib::service
