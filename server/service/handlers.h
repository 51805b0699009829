// The server's request handlers: wire messages in, store and in-memory libraries, wire out.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/maze/astar_planner.h"
#include "server/maze/updated_model.h"
#include "server/service/library_registry.h"
#include "server/service/lru_cache.h"
#include "storage/store.h"

namespace trajlib::maze {
class MazeGrower;
}
namespace trajlib::dog {
class FootstepPlanner;
}

namespace trajlib::service {

struct HandlerOptions {
  /// Discount added to each segment a failed or stalled trial used, when the request gives 0.
  /// The distance of a segment is multiplied by (1 + discount), so 0.5 makes a segment that led
  /// to one failure count as 1.5 times as far.
  double default_discount_step = 0.5;
  /// Time limit of one plan in a growth request, when the request gives 0 (s).
  double default_plan_time_s = 10.0;
  /// Time limit of a whole growth request (s): a request may ask for 1,001 trajectories of up to
  /// an hour each, which would hold a planner thread for weeks. Past it the plan in progress
  /// ends as at its own limit and what was planned is added.
  double max_growth_request_s = 600.0;
  /// The A* planner's parameters for maze growth (thesis 3.3.1 defaults).
  maze::AStarParams astar;
  /// The look-up of model update (thesis 3.3.2 defaults), for growth with model_update.
  maze::ModelUpdateParams model_update;
  /// Observed transitions kept per library at most (10 doubles each for the maze: 80 MB at the
  /// default); feedback that would exceed it is refused with kResourceExhausted.
  uint64_t max_observations = 1000000;
  /// Time limit of one footstep plan when the request gives 0 (s): the ARA* footstep planner
  /// returns its best plan when it runs out (thesis 3.4.1).
  double default_footstep_time_s = 1.0;
  /// Largest foothold slope the footstep planner accepts when the request gives 0 (rad): 20°
  /// (chosen by exp-dog-rocks, where steeper footholds slipped; see
  /// tests/experiments/notes-from-code.md).
  double default_max_slope = 0.35;
  /// A repeated step's penalty is raised to this much (m of summed foot distance) beyond what
  /// makes the second-best step win from the same stance (thesis 3.4.2).
  double repeat_penalty_margin = 0.001;
  /// Footstep planners kept (one per terrain and slope limit a request named; each holds a copy
  /// of its terrain's heightmap and its foothold costs, hundreds of MB for the largest terrain
  /// the store takes). The least recently used is dropped beyond this.
  size_t max_footstep_planners = 4;
  /// Maze planning contexts kept (one per layout a growing library has), as above.
  size_t max_maze_growers = 8;
};

/// Turns requests into store mutations, in-memory library updates and replies.
///
/// Every request is validated (known op and library, dimensions against the library's robot,
/// finite numbers, sizes, well-formed payloads) and answered with a status code and message;
/// nothing a request carries can crash the server or change the store when it is rejected.
/// Mutations are applied to the store first (durable, one transaction) and then to the
/// in-memory library, under one mutex so that both see mutations in the same order. Each
/// mutation's transaction also records its answer in the store's request journal
/// (Store::Journaled), and a mutation request whose answer is recorded is answered with it and
/// not applied again: a client's retry of a request that reached the server before it restarted
/// (the RpcServer's reply cache answers retries within one server's life).
///
/// Observed transitions (model update, thesis 3.3.2) arrive with feedback, are stored with the
/// discounts in one transaction, and kept in memory per library; a growth request with
/// model_update plans on an UpdatedModel over them (built for the request: a k-d tree over at
/// most max_observations points takes well under the seconds a plan takes).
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
  /// Plans new trajectories (thesis 3.3.1) outside the mutation lock, so that other mutations
  /// and queries go on while it plans; then adds them like HandleAddTrajectories.
  void HandleGrow(const trajlib_GrowRequest& req, trajlib_GrowReply* rep);
  /// Terrains in the store (dog_handlers.cc).
  void HandleTerrain(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep);
  /// Plans footsteps on a step library's terrain (thesis 3.4.1) outside the mutation lock and,
  /// when asked, adds the plan to the library (3.4.2) (dog_handlers.cc).
  void HandleFootstep(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep);

  /// Makes every plan in progress, and every one started later, end as if its time had run
  /// out: a growth or footstep request in hand finishes at once with what it has. Called when
  /// the server stops, so that SIGTERM does not wait out an hour-long plan.
  void StopPlanning() { stop_planning_.store(true, std::memory_order_relaxed); }

  uint64_t policy_queries() const { return policy_queries_.load(std::memory_order_relaxed); }
  /// Planning contexts held now (bounded by the options' max_footstep_planners and
  /// max_maze_growers).
  size_t footstep_planners() const;
  size_t maze_growers() const;

 private:
  Status Create(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status List(trajlib_LibraryReply* rep);
  Status Get(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Delete(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Import(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Export(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Trajectories(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status AddTrajectories(const trajlib_AddTrajectoriesRequest& req,
                         trajlib_AddTrajectoriesReply* rep);
  Status Feedback(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep);
  Status Grow(const trajlib_GrowRequest& req, trajlib_GrowReply* rep);
  Status Terrain(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep);
  Status Footstep(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep);
  /// Feedback with OutcomeRepeated: the penalty that makes the second-best segment win.
  Status PenalizeRepeated(core::PolicyLibrary* lib, const trajlib_FeedbackRequest& req,
                          trajlib_FeedbackReply* rep);
  /// The footstep planner of a terrain, built from the store once per terrain and maximum slope
  /// and kept (among the max_footstep_planners most recently used) until the terrain is
  /// replaced or deleted. Built outside the cache's lock.
  StatusOr<std::shared_ptr<const dog::FootstepPlanner>> FootstepPlannerFor(
      const std::string& terrain, double max_slope);
  void ForgetPlanners(const std::string& terrain);
  /// The planning context of a maze library, built from its environment once and kept among
  /// the max_maze_growers most recently used.
  StatusOr<std::shared_ptr<const maze::MazeGrower>> Grower(const core::PolicyLibrary& lib);
  /// Stores trajectories and appends them to the library in memory; their ids are set. The
  /// store's change is journaled as request `key`'s (Store::Journaled), with the answer that
  /// `answer` makes from the library's new version once the ids are set.
  StatusOr<uint64_t> Append(core::PolicyLibrary* lib, std::vector<records::Trajectory>* ts,
                            storage::RequestKey key,
                            const std::function<records::MutationAnswer(uint64_t)>& answer);
  /// The loaded library of that name; kInvalidArgument for a name no library can have, else
  /// kNotFound (with the load error, if it failed to load).
  StatusOr<std::shared_ptr<core::PolicyLibrary>> Loaded(std::string_view name) const;
  /// Sets the summary's error to why the library is not in memory, when it failed to load (its
  /// trajectories are damaged, say: the store's summary reads only the library record).
  void NoteLoadError(records::LibrarySummary* s) const;
  /// (Re)loads one library, and its observations, from the store into memory; a library that
  /// fails to load is remembered with the reason (LibraryRegistry::PutLoadError).
  Status Reload(const std::string& name);
  /// One library as the store holds it, built for memory (may run inside a store transaction).
  StatusOr<std::unique_ptr<core::PolicyLibrary>> BuildFromStore(const std::string& name);
  /// Puts a built library, with its observations from the store, into memory.
  void Install(std::unique_ptr<core::PolicyLibrary> lib);
  /// The observations of a library in memory (empty when it has none).
  std::shared_ptr<const std::vector<double>> Observations(const std::string& name) const;
  void SetObservations(const std::string& name, std::shared_ptr<const std::vector<double>> o);

  storage::Store* store_;
  LibraryRegistry* registry_;
  HandlerOptions options_;
  std::mutex mutations_;
  mutable std::mutex growers_mutex_;
  LruCache<std::string, maze::MazeGrower> growers_;  // by environment (the layout's JSON)
  mutable std::mutex planners_mutex_;
  LruCache<std::pair<std::string, double>, dog::FootstepPlanner> planners_;  // terrain, slope
  uint64_t planners_generation_ = 0;  // counts ForgetPlanners calls; under planners_mutex_
  std::atomic<bool> stop_planning_{false};
  mutable std::mutex observations_mutex_;
  // By library name; written under mutations_ after the store (copy on write).
  std::map<std::string, std::shared_ptr<const std::vector<double>>> observations_;
  std::atomic<uint64_t> policy_queries_{0};
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace trajlib::service
