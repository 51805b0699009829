// The terrain service (trajlib/terrain): the heightmaps in the store that the dog walks on and
// footsteps are planned on (thesis 3.4).
#pragma once

#include <string>
#include <vector>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"

namespace trajlib::service {

/// Told when a terrain in the store changes, so that what was built from it is dropped.
class TerrainObserver {
 public:
  virtual ~TerrainObserver() = default;
  /// The terrain of that name was stored (imported, new or replacing one) or deleted. Called under
  /// LibraryState::mutations(), after the store's transaction; must not take that mutex.
  virtual void TerrainChanged(const std::string& name) = 0;
};

/// Tells each of several observers, in order (each must outlive this list).
class TerrainObservers : public TerrainObserver {
 public:
  void Add(TerrainObserver* observer) { observers_.push_back(observer); }
  void TerrainChanged(const std::string& name) override {
    for (TerrainObserver* o : observers_) o->TerrainChanged(name);
  }

 private:
  std::vector<TerrainObserver*> observers_;
};

/// Lists, gets, imports and deletes terrains; import and delete are mutations (journaled, see
/// LibraryState) and are told to the observer.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class TerrainHandler {
 public:
  using Service = dds::TerrainService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  /// `observer` (may be null) is told of every terrain imported or deleted; it must outlive
  /// this handler.
  TerrainHandler(LibraryState* libraries, TerrainObserver* observer)
      : libraries_(libraries), observer_(observer) {}
  TerrainHandler(const TerrainHandler&) = delete;
  TerrainHandler& operator=(const TerrainHandler&) = delete;

  void Handle(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep);

 private:
  Status Terrain(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep);
  void Changed(const std::string& name) {
    if (observer_ != nullptr) observer_->TerrainChanged(name);
  }
  storage::Store& store() const { return libraries_->store(); }

  LibraryState* libraries_;
  TerrainObserver* observer_;
};

}  // namespace trajlib::service
