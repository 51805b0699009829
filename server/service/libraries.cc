// What the server's handlers share.
#include "server/service/libraries.h"

#include <spdlog/spdlog.h>

#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/step_record.h"
#include "drivers/dog/terrain_record.h"
#include "idl/plural.h"

namespace trajlib::service {
namespace {

// Whether trajectories made for library `a` (planned in its maze or on its terrain, of its
// robot's dimensions) belong equally in library `b`.
bool SamePlanningContext(const records::Library& a, const records::Library& b) {
  return a.robot() == b.robot() && a.state_dim() == b.state_dim() &&
         a.action_dim() == b.action_dim() && a.kind() == b.kind() &&
         a.environment_id() == b.environment_id() && a.environment() == b.environment();
}

}  // namespace

LibraryState::LibraryState(storage::Store* store, LibraryRegistry* registry)
    : store_(store), registry_(registry) {}

size_t LibraryState::LoadAll() {
  auto list = store_->ListLibraries();
  if (!list.ok()) {
    spdlog::error("listing the libraries of {} failed: {}", store_->Describe(),
                  list.status().ToString());
    return 0;
  }
  size_t loaded = 0;
  for (const records::LibrarySummary& s : *list) {
    if (!s.error().empty()) {
      registry_->PutLoadError(s.library().name(), Status::DataLoss(s.error()));
      spdlog::error("library '{}' not loaded: {}", s.library().name(), s.error());
      continue;
    }
    const Status st = Reload(s.library().name());
    if (st.ok()) {
      ++loaded;
      spdlog::info("loaded library '{}' ({}, {}, version {})", s.library().name(),
                   Plural(s.trajectories(), "trajectory", "trajectories"),
                   Plural(s.pairs(), "pair"), s.library().version());
    } else {
      spdlog::error("library '{}' not loaded: {}", s.library().name(), st.ToString());
    }
  }
  return loaded;
}

StatusOr<std::unique_ptr<core::PolicyLibrary>> LibraryState::BuildFromStore(
    const std::string& name) {
  TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile file, store_->LoadLibrary(name));
  return core::PolicyLibrary::Build(file);
}

Status LibraryState::Reload(const std::string& name) {
  auto lib = BuildFromStore(name);
  if (!lib.ok()) {
    registry_->PutLoadError(name, lib.status());
    return lib.status();
  }
  Install(std::move(lib).value());
  return Status::Ok();
}

void LibraryState::Install(std::unique_ptr<core::PolicyLibrary> lib) {
  const std::string name = lib->name();
  auto observations = store_->LoadObservations(name);
  if (!observations.ok()) {
    // The library itself serves; growth with model update plans on the simulator alone.
    spdlog::error("observations of library '{}' not loaded: {}", name,
                  observations.status().ToString());
    observations = std::vector<double>();
  }
  SetObservations(name, std::make_shared<const std::vector<double>>(std::move(*observations)));
  registry_->Put(std::shared_ptr<core::PolicyLibrary>(std::move(lib)));
}

std::shared_ptr<const std::vector<double>> LibraryState::Observations(
    const std::string& name) const {
  std::lock_guard<std::mutex> lock(observations_mutex_);
  auto it = observations_.find(name);
  if (it != observations_.end()) return it->second;
  return std::make_shared<const std::vector<double>>();
}

void LibraryState::SetObservations(const std::string& name,
                                   std::shared_ptr<const std::vector<double>> observations) {
  std::lock_guard<std::mutex> lock(observations_mutex_);
  if (observations == nullptr || observations->empty()) {
    observations_.erase(name);
  } else {
    observations_[name] = std::move(observations);
  }
}

StatusOr<std::shared_ptr<core::PolicyLibrary>> LibraryState::Loaded(std::string_view name) const {
  if (auto lib = registry_->Find(name)) return lib;
  // A name no library can have is the request's error, as for the library service.
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  const Status why = registry_->LoadError(name);
  if (!why.ok()) {
    return Status::NotFound("library '" + std::string(name) +
                            "' could not be loaded: " + why.ToString());
  }
  return Status::NotFound("no library '" + std::string(name) + "'");
}

void LibraryState::NoteLoadError(records::LibrarySummary* s) const {
  if (!s->error().empty()) return;  // the store's own finding (a damaged record) comes first
  const Status load = registry_->LoadError(s->library().name());
  if (!load.ok()) s->set_error("not served: " + load.ToString());
}

StatusOr<dog::Heightmap> LoadStoredHeightmap(storage::Store& store, const std::string& name) {
  StatusOr<records::Terrain> record = store.LoadTerrain(name);
  if (!record.ok()) {
    if (record.status().code() == StatusCode::kNotFound) {
      return Status::FailedPrecondition("terrain '" + name +
                                        "' is not in the store (trajlib terrain import)");
    }
    return record.status();
  }
  return dog::TerrainFromRecord(*record);
}

Status CheckDogRecords(const records::Library& library, const records::Trajectory& trajectory,
                       std::string_view label) {
  const std::string where(label);
  if (trajectory.behaviours_size() > 0) {
    if (library.robot() != records::ROBOT_DOG) {
      return Status::InvalidArgument(where +
                                     " holds demonstrated steps, which only dog libraries take");
    }
    return dog::TrajectoryBehaviours(trajectory).status().WithContext(where);
  }
  if (library.robot() == records::ROBOT_DOG &&
      (library.kind() == "step" || library.kind() == dog::kBehaviourKind)) {
    return dog::TrajectorySteps(trajectory).status().WithContext(where);
  }
  return Status::Ok();
}

StatusOr<uint64_t> LibraryState::Append(
    core::PolicyLibrary* lib, std::vector<records::Trajectory>* trajectories,
    storage::RequestKey key, const std::function<records::MutationAnswer(uint64_t)>& answer,
    const std::function<Status(const records::MutationAnswer&)>& within) {
  std::lock_guard<std::mutex> lock(mutations_);
  const std::shared_ptr<core::PolicyLibrary> current = registry_->Find(lib->name());
  // What memory would refuse after the store took it is refused before, and so is what an
  // import of the library would refuse.
  const core::PolicyLibrary* target = current != nullptr ? current.get() : lib;
  const records::Library info = target->info();
  // Named by their place in the request: the store has not given them ids yet.
  for (size_t i = 0; i < trajectories->size(); ++i) {
    std::string label = "trajectory ";
    label.append(std::to_string(i + 1))
        .append(" of ")
        .append(std::to_string(trajectories->size()))
        .append(" added");
    TRAJLIB_RETURN_IF_ERROR(target->CheckTrajectory((*trajectories)[i], label));
    TRAJLIB_RETURN_IF_ERROR(CheckDogRecords(info, (*trajectories)[i], label));
  }
  if (current != nullptr && current.get() != lib &&
      !SamePlanningContext(lib->info(), current->info())) {
    // Imported again, for another maze or terrain (or robot, or kind), while this request was
    // handled outside the lock: what it brings was made for the library as it was.
    return Status::FailedPrecondition(
        "library '" + lib->name() +
        "' was replaced by one for another environment while this request was handled; "
        "nothing was added");
  }
  uint64_t version = 0;
  TRAJLIB_RETURN_IF_ERROR(store_->Journaled(key, [&]() -> StatusOr<records::MutationAnswer> {
    TRAJLIB_ASSIGN_OR_RETURN(version, store_->AddTrajectories(lib->name(), trajectories));
    records::MutationAnswer made = answer(version);
    if (within) TRAJLIB_RETURN_IF_ERROR(within(made));
    return made;
  }));
  if (current.get() != lib) {
    // Replaced (imported again) while this request planned outside the lock: the store added
    // the trajectories to the library it holds now, so memory loads that one.
    TRAJLIB_RETURN_IF_ERROR(Reload(lib->name()));
    return version;
  }
  const Status appended = lib->Append(*trajectories, version);
  if (!appended.ok()) {
    // The store has them; rebuild memory from the store rather than serve a stale library.
    spdlog::error("appending to '{}' in memory failed ({}); reloading it", lib->name(),
                  appended.ToString());
    TRAJLIB_RETURN_IF_ERROR(Reload(lib->name()));
  }
  return version;
}

}  // namespace trajlib::service
