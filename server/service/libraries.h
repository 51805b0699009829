// What the server's handlers share: the store, the libraries in memory, the order of mutations,
// the observed transitions and the stop-planning flag.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "server/core/policy_library.h"
#include "server/service/library_registry.h"
#include "storage/store.h"

namespace trajlib::service {

/// Checks the dog records a trajectory carries against the library it is to join (`library`:
/// its robot and kind): demonstrated steps (`behaviours`) only in a dog library, each well formed
/// and matching its segment's state and action (dog::TrajectoryBehaviours); in a dog library of
/// kind "step" or "behaviour", a trajectory without them holds planner steps, each segment's
/// action a leg 0..3 and a finite target (dog::TrajectorySteps). Other trajectories pass.
/// kInvalidArgument, its message beginning with `label`, otherwise. What an import and an add of
/// trajectories both check, so that a library that was added to can be exported and imported.
Status CheckDogRecords(const records::Library& library, const records::Trajectory& trajectory,
                       std::string_view label);

/// The heightmap of stored terrain `name` (dog::TerrainFromRecord of the store's record):
/// kFailedPrecondition "terrain 'NAME' is not in the store (trajlib terrain import)" when the
/// store has none; the store's and the decoder's other errors as they are.
StatusOr<dog::Heightmap> LoadStoredHeightmap(storage::Store& store, const std::string& name);

/// The store and the libraries in memory, as every handler sees them.
///
/// Mutations are applied to the store first (durable, one transaction, its answer recorded in
/// the store's request journal: Store::Journaled) and then to the in-memory library, under
/// mutations() so that both see mutations in the same order. A handler that mutates takes
/// mutations() around both steps (Append takes it itself).
///
/// Observed transitions (model update, thesis 3.3.2) are kept in memory per library, copied on
/// write under mutations().
///
/// Thread-safety: every member may be called from any thread; those that say they take or need
/// mutations() say so. The registry is lock-free for readers (LibraryRegistry).
class LibraryState {
 public:
  LibraryState(storage::Store* store, LibraryRegistry* registry);
  LibraryState(const LibraryState&) = delete;
  LibraryState& operator=(const LibraryState&) = delete;

  storage::Store& store() const { return *store_; }
  LibraryRegistry& registry() const { return *registry_; }
  /// Orders store and memory updates: held from a mutation's store transaction until memory
  /// has it.
  std::mutex& mutations() { return mutations_; }

  /// Loads every library of the store into memory. A library that fails to load is logged and
  /// remembered (queries on it are answered with the reason); the others still load.
  /// Returns the number loaded.
  size_t LoadAll();

  /// The loaded library of that name; kInvalidArgument for a name no library can have, else
  /// kNotFound (with the load error, if it failed to load). Allocates only when it fails.
  StatusOr<std::shared_ptr<core::PolicyLibrary>> Loaded(std::string_view name) const;
  /// Sets the summary's error to why the library is not in memory, when it failed to load (its
  /// trajectories are damaged, say: the store's summary reads only the library record).
  void NoteLoadError(records::LibrarySummary* s) const;

  /// Stores trajectories and appends them to the library in memory; their ids are set. Each is
  /// checked first as memory would (PolicyLibrary::CheckTrajectory) and by CheckDogRecords. The
  /// store's change is journaled as request `key`'s (Store::Journaled), with the answer that
  /// `answer` makes from the library's new version once the ids are set. Takes mutations().
  /// A library replaced meanwhile (imported again) gets them when it is for the same planning
  /// context (kFailedPrecondition otherwise, nothing added). `within` (when set) runs in the
  /// store's transaction with the answer made: its error rolls the whole change back and is
  /// returned (a growth item finished with what it added: Store::FinishWork). Returns the
  /// library's version.
  StatusOr<uint64_t> Append(
      core::PolicyLibrary* lib, std::vector<records::Trajectory>* ts, storage::RequestKey key,
      const std::function<records::MutationAnswer(uint64_t)>& answer,
      const std::function<Status(const records::MutationAnswer&)>& within = {});
  /// (Re)loads one library, and its observations, from the store into memory; a library that
  /// fails to load is remembered with the reason (LibraryRegistry::PutLoadError).
  /// Requires mutations() (or no other thread yet, as in LoadAll).
  Status Reload(const std::string& name);
  /// One library as the store holds it, built for memory (may run inside a store transaction).
  StatusOr<std::unique_ptr<core::PolicyLibrary>> BuildFromStore(const std::string& name);
  /// Puts a built library, with its observations from the store, into memory.
  /// Requires mutations() (as Reload).
  void Install(std::unique_ptr<core::PolicyLibrary> lib);

  /// The observations of a library in memory (empty when it has none); never null.
  std::shared_ptr<const std::vector<double>> Observations(const std::string& name) const;
  /// Replaces them (null or empty: none). Requires mutations().
  void SetObservations(const std::string& name, std::shared_ptr<const std::vector<double>> o);

  /// Makes every plan in progress, and every one started later, end as if its time had run
  /// out. Called when the server stops, so that SIGTERM does not wait out an hour-long plan.
  void StopPlanning() { stop_planning_.store(true, std::memory_order_relaxed); }
  /// The flag StopPlanning sets, for the planners' limits to watch.
  const std::atomic<bool>* stop_planning() const { return &stop_planning_; }

 private:
  storage::Store* store_;
  LibraryRegistry* registry_;
  std::mutex mutations_;
  std::atomic<bool> stop_planning_{false};
  mutable std::mutex observations_mutex_;
  // By library name; written under mutations_ after the store (copy on write).
  std::map<std::string, std::shared_ptr<const std::vector<double>>> observations_;
};

}  // namespace trajlib::service
