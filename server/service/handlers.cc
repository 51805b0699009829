// The server's request handlers.
#include "server/service/handlers.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include "drivers/maze/layout.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "idl/segment_id.h"
#include "server/core/metric.h"
#include "server/core/tracking.h"
#include "server/maze/library_growth.h"
#include "server/service/answers.h"

namespace trajlib::service {
namespace {

using dds::AssignSequence;
using dds::ParsePayload;
using dds::SetPayload;
using dds::SetReplyStatus;
using dds::ViewString;

constexpr const char* kServerVersion = "trajlib 0.1.0";

records::Robot RobotFromWire(int32_t robot) {
  switch (robot) {
    case trajlib_RobotMaze:
      return records::ROBOT_MAZE;
    case trajlib_RobotDog:
      return records::ROBOT_DOG;
    default:
      return records::ROBOT_UNSPECIFIED;
  }
}

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Whether trajectories made for library `a` (planned in its maze or on its terrain, of its
// robot's dimensions) belong equally in library `b`.
bool SamePlanningContext(const records::Library& a, const records::Library& b) {
  return a.robot() == b.robot() && a.state_dim() == b.state_dim() &&
         a.action_dim() == b.action_dim() && a.kind() == b.kind() &&
         a.environment_id() == b.environment_id() && a.environment() == b.environment();
}

}  // namespace

Handlers::Handlers(storage::Store* store, LibraryRegistry* registry, HandlerOptions options)
    : store_(store),
      registry_(registry),
      options_(options),
      growers_(options.max_maze_growers),
      planners_(options.max_footstep_planners) {}

size_t Handlers::maze_growers() const {
  std::lock_guard<std::mutex> lock(growers_mutex_);
  return growers_.size();
}

size_t Handlers::footstep_planners() const {
  std::lock_guard<std::mutex> lock(planners_mutex_);
  return planners_.size();
}

size_t Handlers::LoadAll() {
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
      spdlog::info("loaded library '{}' ({} trajectories, {} pairs, version {})",
                   s.library().name(), s.trajectories(), s.pairs(), s.library().version());
    } else {
      spdlog::error("library '{}' not loaded: {}", s.library().name(), st.ToString());
    }
  }
  return loaded;
}

StatusOr<std::unique_ptr<core::PolicyLibrary>> Handlers::BuildFromStore(const std::string& name) {
  TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile file, store_->LoadLibrary(name));
  return core::PolicyLibrary::Build(file);
}

Status Handlers::Reload(const std::string& name) {
  auto lib = BuildFromStore(name);
  if (!lib.ok()) {
    registry_->PutLoadError(name, lib.status());
    return lib.status();
  }
  Install(std::move(lib).value());
  return Status::Ok();
}

void Handlers::Install(std::unique_ptr<core::PolicyLibrary> lib) {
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

std::shared_ptr<const std::vector<double>> Handlers::Observations(const std::string& name) const {
  std::lock_guard<std::mutex> lock(observations_mutex_);
  auto it = observations_.find(name);
  if (it != observations_.end()) return it->second;
  return std::make_shared<const std::vector<double>>();
}

void Handlers::SetObservations(const std::string& name,
                               std::shared_ptr<const std::vector<double>> observations) {
  std::lock_guard<std::mutex> lock(observations_mutex_);
  if (observations == nullptr || observations->empty()) {
    observations_.erase(name);
  } else {
    observations_[name] = std::move(observations);
  }
}

StatusOr<std::shared_ptr<core::PolicyLibrary>> Handlers::Loaded(std::string_view name) const {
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

// ---- policy (hot path) ------------------------------------------------------------------------

void Handlers::HandlePolicy(const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep) {
  policy_queries_.fetch_add(1, std::memory_order_relaxed);
  rep->action._length = 0;
  rep->segment = 0;
  rep->distance = 0;
  const std::string_view name = ViewString(req.library);
  const std::shared_ptr<core::PolicyLibrary> lib = registry_->Find(name);
  if (lib == nullptr) {
    SetReplyStatus(rep, Loaded(name).status());
    return;
  }
  core::PolicyAnswer answer;
  const Status st =
      lib->Query(std::span<const double>(req.state._buffer, req.state._length), &answer);
  if (!st.ok()) {
    SetReplyStatus(rep, st);
    return;
  }
  AssignSequence(rep->action, answer.action.data(), answer.action_dim);
  rep->segment = answer.segment;
  rep->distance = answer.distance;
  rep->status = trajlib_StatusOk;
  rep->error[0] = '\0';
}

// ---- status -----------------------------------------------------------------------------------

void Handlers::HandleStatus(const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
  SetReplyStatus(rep, Status::Ok());
  dds::CopyString(rep->server_version, kServerVersion);
  rep->libraries = static_cast<uint32_t>(registry_->size());
  rep->uptime_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  rep->policy_queries = policy_queries();
  dds::CopyString(rep->store, store_->Describe());
}

// ---- libraries --------------------------------------------------------------------------------

void Handlers::HandleLibrary(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<dds::LibraryService>(*store_, req, rep)) return;
  Status st;
  switch (req.op) {
    case trajlib_LibraryCreate:
      st = Create(req, rep);
      break;
    case trajlib_LibraryList:
      st = List(rep);
      break;
    case trajlib_LibraryGet:
      st = Get(req, rep);
      break;
    case trajlib_LibraryDelete:
      st = Delete(req, rep);
      break;
    case trajlib_LibraryImport:
      st = Import(req, rep);
      break;
    case trajlib_LibraryExport:
      st = Export(req, rep);
      break;
    case trajlib_LibraryTrajectories:
      st = Trajectories(req, rep);
      break;
    default:
      st = Status::InvalidArgument("unknown library op " + std::to_string(req.op));
      break;
  }
  if (!st.ok()) {
    ClearReply(rep);
    spdlog::warn("library op {} on '{}' from client {:016x}: {}", req.op, ViewString(req.name),
                 req.client_id, st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status Handlers::Create(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  records::Library lib;
  lib.set_name(std::string(ViewString(req.name)));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(lib.name()));
  const records::Robot robot = RobotFromWire(req.robot);
  if (robot == records::ROBOT_UNSPECIFIED) {
    return Status::InvalidArgument("robot " + std::to_string(req.robot) +
                                   " is neither maze (1) nor dog (2)");
  }
  lib.set_robot(robot);
  lib.set_kind(req.kind[0] == '\0' ? "trajectory" : std::string(ViewString(req.kind)));
  lib.set_environment_id(std::string(ViewString(req.environment_id)));
  lib.set_description(std::string(ViewString(req.description)));
  lib.set_state_dim(core::StateDim(robot));
  lib.set_action_dim(core::ActionDim(robot));
  if (req.weights._length == 0) {
    *lib.mutable_metric() = core::DefaultMetric(robot);
  } else {
    for (uint32_t i = 0; i < req.weights._length; ++i)
      lib.mutable_metric()->add_weights(req.weights._buffer[i]);
    lib.mutable_metric()->set_group_size(req.group_size);
  }
  TRAJLIB_RETURN_IF_ERROR(core::Metric::Make(lib.metric(), lib.state_dim()).status());
  if (req.payload._length > 0) {
    records::Library extra;
    if (!ParsePayload(req.payload, &extra)) {
      return Status::InvalidArgument("the payload is not a records.Library");
    }
    lib.set_environment(extra.environment());
    if (extra.has_tracking()) *lib.mutable_tracking() = extra.tracking();
  }
  TRAJLIB_RETURN_IF_ERROR(
      core::ValidateTracking(lib.tracking(), lib.state_dim(), lib.action_dim()));
  if (robot == records::ROBOT_MAZE && !lib.environment().empty()) {
    // Reject a layout the server could not plan for now, not at the first growth request.
    TRAJLIB_RETURN_IF_ERROR(maze::MazeGrower::Create(lib.environment()).status());
  }
  lib.set_created_unix_ms(NowUnixMs());
  std::lock_guard<std::mutex> lock(mutations_);
  records::Library stored;
  TRAJLIB_RETURN_IF_ERROR(store_->Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(stored, store_->CreateLibrary(lib));
        rep->version = stored.version();
        return ToAnswer(*rep);
      }));
  records::LibraryFile file;
  *file.mutable_library() = stored;
  TRAJLIB_ASSIGN_OR_RETURN(auto policy, core::PolicyLibrary::Build(file));
  SetObservations(stored.name(), nullptr);
  registry_->Put(std::shared_ptr<core::PolicyLibrary>(std::move(policy)));
  spdlog::info("created library '{}' ({})", stored.name(),
               robot == records::ROBOT_MAZE ? "maze" : "dog");
  return Status::Ok();
}

void Handlers::NoteLoadError(records::LibrarySummary* s) const {
  if (!s->error().empty()) return;  // the store's own finding (a damaged record) comes first
  const Status load = registry_->LoadError(s->library().name());
  if (!load.ok()) s->set_error("not served: " + load.ToString());
}

Status Handlers::List(trajlib_LibraryReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(std::vector<records::LibrarySummary> all, store_->ListLibraries());
  records::LibraryList list;
  for (records::LibrarySummary& s : all) {
    // Layouts of up to 1 MiB each would make the list of many libraries outgrow a message.
    s.mutable_library()->clear_environment();
    NoteLoadError(&s);
    *list.add_libraries() = std::move(s);
  }
  return SetPayload(list, &rep->payload);
}

Status Handlers::Get(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary s, store_->GetLibrary(name));
  NoteLoadError(&s);
  rep->version = s.library().version();
  return SetPayload(s, &rep->payload);
}

Status Handlers::Delete(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  std::lock_guard<std::mutex> lock(mutations_);
  TRAJLIB_RETURN_IF_ERROR(store_->Journaled({req.client_id, req.request_id},
                                            [&]() -> StatusOr<records::MutationAnswer> {
                                              TRAJLIB_RETURN_IF_ERROR(store_->DeleteLibrary(name));
                                              return ToAnswer(*rep);
                                            }));
  registry_->Erase(name);
  SetObservations(name, nullptr);
  spdlog::info("deleted library '{}'", name);
  return Status::Ok();
}

Status Handlers::Import(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  records::LibraryFile file;
  if (!ParsePayload(req.payload, &file)) {
    return Status::InvalidArgument(
        "the payload is not a trajlib library file (records.LibraryFile)");
  }
  if (!file.has_library()) {
    return Status::InvalidArgument("the library file holds no library record (an empty file?)");
  }
  if (file.library().has_file_trajectories()) {
    if (file.library().file_trajectories() != static_cast<uint64_t>(file.trajectories_size())) {
      return Status::InvalidArgument(
          "the library file was cut short: it holds " + std::to_string(file.trajectories_size()) +
          " of its " + std::to_string(file.library().file_trajectories()) + " trajectories");
    }
    file.mutable_library()->clear_file_trajectories();
  }
  if (req.name[0] != '\0') file.mutable_library()->set_name(std::string(ViewString(req.name)));
  if (req.robot != 0) {
    const records::Robot robot = RobotFromWire(req.robot);
    if (robot == records::ROBOT_UNSPECIFIED) {
      return Status::InvalidArgument("robot " + std::to_string(req.robot) +
                                     " is neither maze (1) nor dog (2)");
    }
    if (file.library().robot() != records::ROBOT_UNSPECIFIED && file.library().robot() != robot) {
      return Status::InvalidArgument("the file holds a library of another robot");
    }
    file.mutable_library()->set_robot(robot);
  }
  records::Library* lib = file.mutable_library();
  if (lib->state_dim() == 0) lib->set_state_dim(core::StateDim(lib->robot()));
  if (lib->action_dim() == 0) lib->set_action_dim(core::ActionDim(lib->robot()));
  if (lib->metric().weights_size() == 0) *lib->mutable_metric() = core::DefaultMetric(lib->robot());
  if (lib->kind().empty()) lib->set_kind("trajectory");
  if (lib->created_unix_ms() == 0) lib->set_created_unix_ms(NowUnixMs());
  // Dimensions must be the robot's: the policy query checks states against them.
  if (lib->state_dim() != core::StateDim(lib->robot()) ||
      lib->action_dim() != core::ActionDim(lib->robot())) {
    return Status::InvalidArgument(
        "a library of this robot has states of " + std::to_string(core::StateDim(lib->robot())) +
        " and actions of " + std::to_string(core::ActionDim(lib->robot())) + " numbers");
  }
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibrary(*lib));
  TRAJLIB_RETURN_IF_ERROR(core::Metric::Make(lib->metric(), lib->state_dim()).status());
  if (lib->robot() == records::ROBOT_MAZE && !lib->environment().empty()) {
    // As for Create: a layout the server could not plan for is refused now.
    TRAJLIB_RETURN_IF_ERROR(maze::ParseLayout(lib->environment(), "the library's layout").status());
  }
  TRAJLIB_RETURN_IF_ERROR(
      core::ValidateTracking(lib->tracking(), lib->state_dim(), lib->action_dim()));
  std::lock_guard<std::mutex> lock(mutations_);
  uint64_t version = 0;
  std::unique_ptr<core::PolicyLibrary> built;
  TRAJLIB_RETURN_IF_ERROR(store_->Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(version, store_->ImportLibrary(file, req.replace));
        // Built from what the store now holds, inside the import's transaction: a library the
        // server could not serve (states that overflow its metric, say) is not stored at all.
        auto loaded = BuildFromStore(lib->name());
        if (!loaded.ok()) return loaded.status().WithContext("the library would not load");
        built = std::move(loaded).value();
        rep->version = version;
        return ToAnswer(*rep);
      }));
  Install(std::move(built));
  spdlog::info("imported library '{}' ({} trajectories, version {})", lib->name(),
               file.trajectories_size(), version);
  return Status::Ok();
}

Status Handlers::Export(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile file, store_->LoadLibrary(name));
  rep->version = file.library().version();
  file.mutable_library()->set_file_trajectories(static_cast<uint64_t>(file.trajectories_size()));
  return SetPayload(file, &rep->payload);
}

Status Handlers::Trajectories(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  // The summary and the trajectories are two reads of the store; a mutation between them is
  // seen as a version that differs, and both are read again.
  for (int attempt = 0;; ++attempt) {
    TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary summary, store_->GetLibrary(name));
    TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile file, store_->LoadLibrary(name));
    if (file.library().version() != summary.library().version() && attempt < 4) continue;
    records::TrajectoryCatalog catalog;
    NoteLoadError(&summary);
    *catalog.mutable_summary() = std::move(summary);
    // What the catalog lists, at the file's version.
    *catalog.mutable_summary()->mutable_library() = file.library();
    catalog.mutable_summary()->set_trajectories(static_cast<uint64_t>(file.trajectories_size()));
    uint64_t pairs = 0;
    for (const records::Trajectory& t : file.trajectories()) {
      records::TrajectoryInfo* info = catalog.add_trajectories();
      info->set_id(t.id());
      info->set_origin(t.origin());
      info->set_pairs(t.state_dim() == 0 ? 0
                                         : static_cast<uint64_t>(t.states_size()) / t.state_dim());
      info->set_created_unix_ms(t.created_unix_ms());
      info->set_note(t.note());
      pairs += info->pairs();
    }
    catalog.mutable_summary()->set_pairs(pairs);
    rep->version = file.library().version();
    return SetPayload(catalog, &rep->payload);
  }
}

// ---- trajectories -----------------------------------------------------------------------------

void Handlers::HandleAddTrajectories(const trajlib_AddTrajectoriesRequest& req,
                                     trajlib_AddTrajectoriesReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<dds::TrajectoriesService>(*store_, req, rep)) return;
  const Status st = AddTrajectories(req, rep);
  if (!st.ok()) {
    ClearReply(rep);
    spdlog::warn("add trajectories to '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status Handlers::AddTrajectories(const trajlib_AddTrajectoriesRequest& req,
                                 trajlib_AddTrajectoriesReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, Loaded(ViewString(req.library)));
  records::TrajectoryList list;
  if (!ParsePayload(req.trajectories, &list)) {
    return Status::InvalidArgument("the payload is not a records.TrajectoryList");
  }
  if (list.trajectories_size() == 0) return Status::InvalidArgument("no trajectories to add");
  if (list.trajectories_size() > 65536) {
    return Status::InvalidArgument("at most 65536 trajectories per request");
  }
  std::vector<records::Trajectory> trajectories(list.trajectories().begin(),
                                                list.trajectories().end());
  for (records::Trajectory& t : trajectories) {
    if (t.origin() == records::ORIGIN_UNSPECIFIED) t.set_origin(records::ORIGIN_DEMONSTRATION);
  }
  TRAJLIB_RETURN_IF_ERROR(
      Append(lib.get(), &trajectories, {req.client_id, req.request_id}, [&](uint64_t version) {
        std::vector<uint64_t> ids;
        ids.reserve(trajectories.size());
        for (const records::Trajectory& t : trajectories) ids.push_back(t.id());
        AssignSequence(rep->ids, ids.data(), static_cast<uint32_t>(ids.size()));
        rep->version = version;
        return ToAnswer(*rep);
      }).status());
  return Status::Ok();
}

StatusOr<uint64_t> Handlers::Append(
    core::PolicyLibrary* lib, std::vector<records::Trajectory>* trajectories,
    storage::RequestKey key, const std::function<records::MutationAnswer(uint64_t)>& answer) {
  std::lock_guard<std::mutex> lock(mutations_);
  const std::shared_ptr<core::PolicyLibrary> current = registry_->Find(lib->name());
  // What memory would refuse after the store took it is refused before.
  // Named by their place in the request: the store has not given them ids yet.
  for (size_t i = 0; i < trajectories->size(); ++i) {
    std::string label = "trajectory ";
    label.append(std::to_string(i + 1))
        .append(" of ")
        .append(std::to_string(trajectories->size()))
        .append(" added");
    TRAJLIB_RETURN_IF_ERROR(
        (current != nullptr ? current.get() : lib)->CheckTrajectory((*trajectories)[i], label));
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
    return answer(version);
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

// ---- library growth ---------------------------------------------------------------------------

StatusOr<std::shared_ptr<const maze::MazeGrower>> Handlers::Grower(const core::PolicyLibrary& lib) {
  const records::Library info = lib.info();
  if (info.robot() != records::ROBOT_MAZE) {
    return Status::FailedPrecondition("library '" + lib.name() +
                                      "' is not a maze library: growth plans maze trajectories");
  }
  if (info.environment().empty()) {
    return Status::FailedPrecondition("library '" + lib.name() +
                                      "' has no maze layout to plan in (create it with one)");
  }
  if (info.kind() == "value-policy") {
    return Status::FailedPrecondition("library '" + lib.name() +
                                      "' is a value-function policy (exp-dp-library): growth "
                                      "would mix planned trajectories into it");
  }
  {
    std::lock_guard<std::mutex> lock(growers_mutex_);
    if (auto kept = growers_.Find(info.environment())) return kept;
  }
  // Built outside the lock: other growth requests go on meanwhile.
  TRAJLIB_ASSIGN_OR_RETURN(auto grower,
                           maze::MazeGrower::Create(info.environment(), options_.astar));
  std::lock_guard<std::mutex> lock(growers_mutex_);
  return growers_.Insert(info.environment(),
                         std::shared_ptr<const maze::MazeGrower>(std::move(grower)));
}

void Handlers::HandleGrow(const trajlib_GrowRequest& req, trajlib_GrowReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<dds::GrowService>(*store_, req, rep)) return;
  const Status st = Grow(req, rep);
  if (!st.ok()) {
    // What the planner tried stays: it says why nothing was added.
    const uint32_t tried = rep->tried;
    const double planning_s = rep->planning_s;
    std::string planner_status(ViewString(rep->planner_status));
    ClearReply(rep);
    rep->tried = tried;
    rep->planning_s = planning_s;
    dds::CopyString(rep->planner_status, planner_status);
    spdlog::warn("grow '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status Handlers::Grow(const trajlib_GrowRequest& req, trajlib_GrowReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, Loaded(ViewString(req.library)));
  if (!std::isfinite(req.time_limit_s) || req.time_limit_s < 0 || req.time_limit_s > 3600) {
    return Status::InvalidArgument("time_limit_s must be in 0..3600");
  }
  if (req.extra > 1000) return Status::InvalidArgument("extra is at most 1000");
  for (uint32_t i = 0; i < req.states._length; ++i) {
    if (!std::isfinite(req.states._buffer[i])) {
      return Status::InvalidArgument("states[" + std::to_string(i) + "] is not finite");
    }
  }
  TRAJLIB_ASSIGN_OR_RETURN(auto grower, Grower(*lib));
  maze::PlannerLimits limits;
  limits.time = std::chrono::duration<double>(req.time_limit_s > 0 ? req.time_limit_s
                                                                   : options_.default_plan_time_s);
  limits.stop = &stop_planning_;
  limits.deadline = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(options_.max_growth_request_s));
  std::unique_ptr<maze::UpdatedModel> updated;
  if (req.model_update) {
    const std::shared_ptr<const std::vector<double>> observed = Observations(lib->name());
    if (!observed->empty()) {
      TRAJLIB_ASSIGN_OR_RETURN(
          updated, maze::UpdatedModel::Create(&grower->model(), *observed, options_.model_update));
    }
  }
  StatusOr<maze::GrowthReport> report = Status::InvalidArgument("unknown growth mode");
  switch (req.mode) {
    case trajlib_GrowInitial:
      report = grower->Initial(req.extra, req.seed, limits, updated.get());
      break;
    case trajlib_GrowFrom:
      if (req.states._length == 0) return Status::InvalidArgument("no states to plan from");
      report = grower->From(std::span<const double>(req.states._buffer, req.states._length), limits,
                            req.extra, updated.get());
      break;
    default:
      return Status::InvalidArgument("mode " + std::to_string(req.mode) +
                                     " is neither initial (1) nor from (2)");
  }
  if (!report.ok()) return report.status();
  rep->tried = report->tried;
  rep->planning_s = report->planning_s;
  dds::CopyString(rep->planner_status, maze::PlannerStatusName(report->last_status));
  rep->version = lib->version();
  rep->added = static_cast<uint32_t>(report->trajectories.size());
  if (updated != nullptr) {
    rep->model_observations = updated->size();
    rep->model_steps = updated->observed_steps();
  }
  if (!report->trajectories.empty()) {
    uint64_t new_pairs = 0;
    for (const records::Trajectory& t : report->trajectories) {
      new_pairs += static_cast<uint64_t>(t.states_size()) / lib->state_dim();
    }
    TRAJLIB_ASSIGN_OR_RETURN(
        rep->version, Append(lib.get(), &report->trajectories, {req.client_id, req.request_id},
                             [&](uint64_t version) {
                               // The library the trajectories join: `lib`, or the one that
                               // replaced it (Append, under the mutation lock).
                               const auto joined = registry_->Find(lib->name());
                               rep->version = version;
                               rep->pairs = (joined != nullptr ? joined : lib)->pairs() + new_pairs;
                               return ToAnswer(*rep);
                             }));
  }
  const std::shared_ptr<core::PolicyLibrary> now = registry_->Find(lib->name());
  rep->pairs = (now != nullptr ? now : lib)->pairs();
  spdlog::info("grew '{}': {} trajectories from {} plans in {:.2f} s ({} pairs){}{}", lib->name(),
               rep->added, rep->tried, rep->planning_s, rep->pairs,
               limits.Stopped()        ? "; cut short: the server is stopping"
               : limits.PastDeadline() ? fmt::format("; cut short at the request's {:.0f} s limit",
                                                     options_.max_growth_request_s)
                                       : std::string(),
               updated == nullptr
                   ? std::string()
                   : fmt::format("; model update over {} observations, {} of {} steps observed",
                                 updated->size(), updated->observed_steps(),
                                 updated->observed_steps() + updated->simulated_steps()));
  return Status::Ok();
}

// ---- trial feedback ---------------------------------------------------------------------------

void Handlers::HandleFeedback(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<dds::FeedbackService>(*store_, req, rep)) return;
  const Status st = Feedback(req, rep);
  if (!st.ok()) {
    ClearReply(rep);
    spdlog::warn("feedback on '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status Handlers::Feedback(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, Loaded(ViewString(req.library)));
  if (req.outcome == trajlib_OutcomeRepeated) return PenalizeRepeated(lib.get(), req, rep);
  if (req.outcome != trajlib_OutcomeSuccess && req.outcome != trajlib_OutcomeFailure &&
      req.outcome != trajlib_OutcomeStall) {
    return Status::InvalidArgument("outcome " + std::to_string(req.outcome) +
                                   " is not success (0), failure (1), stall (2) or repeated (3)");
  }
  if (!std::isfinite(req.discount_step) || req.discount_step < 0 || req.discount_step > 1e6) {
    return Status::InvalidArgument("discount_step must be finite and in 0..1e6");
  }
  const std::span<const double> observed(req.observations._buffer, req.observations._length);
  const uint32_t width = storage::ObservationWidth(lib->info());
  if (width == 0 || observed.size() % width != 0) {
    return Status::InvalidArgument("observations hold " + std::to_string(observed.size()) +
                                   " numbers; a transition of this library has " +
                                   std::to_string(width) + " (state, action, next state)");
  }
  for (size_t i = 0; i < observed.size(); ++i) {
    if (!std::isfinite(observed[i])) {
      return Status::InvalidArgument("observations[" + std::to_string(i) + "] (transition " +
                                     std::to_string(i / width) + ") is " +
                                     storage::FormatDouble(observed[i]) + "; must be finite");
    }
  }
  rep->version = lib->version();
  rep->observations = Observations(lib->name())->size() / width;
  const bool discount = req.outcome != trajlib_OutcomeSuccess && req.segments._length > 0;
  if (!discount && observed.empty()) return Status::Ok();
  const double step = req.discount_step > 0 ? req.discount_step : options_.default_discount_step;
  std::lock_guard<std::mutex> lock(mutations_);
  // The library as it is now: another mutation may have replaced it since it was looked up.
  TRAJLIB_ASSIGN_OR_RETURN(lib, Loaded(lib->name()));
  const std::shared_ptr<const std::vector<double>> before = Observations(lib->name());
  const uint64_t total = (before->size() + observed.size()) / width;
  if (total > options_.max_observations) {
    return Status::ResourceExhausted("library '" + lib->name() + "' would hold " +
                                     std::to_string(total) + " observations; at most " +
                                     std::to_string(options_.max_observations));
  }
  std::unordered_set<uint64_t> seen;
  std::vector<core::SegmentFactors> changes;
  std::vector<storage::SegmentChange> stored;
  for (uint32_t i = 0; discount && i < req.segments._length; ++i) {
    const uint64_t id = req.segments._buffer[i];
    if (!seen.insert(id).second) continue;
    TRAJLIB_ASSIGN_OR_RETURN(core::SegmentFactors f, lib->GetSegment(id));
    f.discount += step;
    changes.push_back(f);
    stored.push_back({SegmentTrajectory(id), SegmentIndex(id), f.discount, f.penalty});
  }
  uint64_t version = 0;
  TRAJLIB_RETURN_IF_ERROR(store_->Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(version, store_->RecordFeedback(lib->name(), stored, observed));
        rep->version = version;
        rep->updated = static_cast<uint32_t>(changes.size());
        rep->observed = static_cast<uint32_t>(observed.size() / width);
        rep->observations = total;
        return ToAnswer(*rep);
      }));
  TRAJLIB_RETURN_IF_ERROR(lib->SetSegments(changes, version));
  if (!observed.empty()) {
    auto after = std::make_shared<std::vector<double>>();
    after->reserve(before->size() + observed.size());
    after->insert(after->end(), before->begin(), before->end());
    after->insert(after->end(), observed.begin(), observed.end());
    SetObservations(lib->name(), std::move(after));
  }
  return Status::Ok();
}

}  // namespace trajlib::service
