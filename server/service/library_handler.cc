// The library service.
#include "server/service/library_handler.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "drivers/maze/layout.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "idl/plural.h"
#include "server/core/metric.h"
#include "server/core/tracking.h"
#include "server/maze/library_growth.h"
#include "server/service/answers.h"
#include "server/service/demo_handler.h"

namespace trajlib::service {
namespace {

using dds::ParsePayload;
using dds::SetPayload;
using dds::SetReplyStatus;
using dds::ViewString;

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

}  // namespace

void LibraryHandler::Handle(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<Service>(store(), req, rep)) return;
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
    case trajlib_LibraryAddDemonstration:
      st = AddDemonstration(libraries_, req, rep);
      break;
    default:
      st = Status::InvalidArgument("unknown library op " + std::to_string(req.op));
      break;
  }
  if (!st.ok()) {
    ClearReply(rep);
    // Asking whether a library exists is how clients get or create one: "no" is an answer, not
    // a problem of the server's. Every other error is worth a warning.
    const bool asked = req.op == trajlib_LibraryGet && st.code() == StatusCode::kNotFound;
    spdlog::log(asked ? spdlog::level::debug : spdlog::level::warn,
                "library op {} on '{}' from client {:016x}: {}", req.op, ViewString(req.name),
                req.client_id, st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status LibraryHandler::Create(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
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
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  records::Library stored;
  std::unique_ptr<core::PolicyLibrary> built;
  TRAJLIB_RETURN_IF_ERROR(store().Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(stored, store().CreateLibrary(lib));
        // Built inside the creation's transaction, as an import is: a library the server could
        // not serve (a tracking gain over a tiny weight overflows, say) is not stored at all.
        records::LibraryFile file;
        *file.mutable_library() = stored;
        auto policy = core::PolicyLibrary::Build(file);
        if (!policy.ok()) return policy.status().WithContext("the library would not load");
        built = std::move(policy).value();
        rep->version = stored.version();
        return ToAnswer(*rep);
      }));
  libraries_->SetObservations(stored.name(), nullptr);
  libraries_->registry().Put(std::shared_ptr<core::PolicyLibrary>(std::move(built)));
  spdlog::info("created library '{}' ({})", stored.name(),
               robot == records::ROBOT_MAZE ? "maze" : "dog");
  return Status::Ok();
}

Status LibraryHandler::List(trajlib_LibraryReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(std::vector<records::LibrarySummary> all, store().ListLibraries());
  records::LibraryList list;
  for (records::LibrarySummary& s : all) {
    // Layouts of up to 1 MiB each would make the list of many libraries outgrow a message.
    s.mutable_library()->clear_environment();
    libraries_->NoteLoadError(&s);
    *list.add_libraries() = std::move(s);
  }
  return SetPayload(list, &rep->payload);
}

Status LibraryHandler::Get(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary s, store().GetLibrary(name));
  libraries_->NoteLoadError(&s);
  rep->version = s.library().version();
  return SetPayload(s, &rep->payload);
}

Status LibraryHandler::Delete(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  TRAJLIB_RETURN_IF_ERROR(store().Journaled({req.client_id, req.request_id},
                                            [&]() -> StatusOr<records::MutationAnswer> {
                                              TRAJLIB_RETURN_IF_ERROR(store().DeleteLibrary(name));
                                              return ToAnswer(*rep);
                                            }));
  libraries_->registry().Erase(name);
  libraries_->SetObservations(name, nullptr);
  spdlog::info("deleted library '{}'", name);
  return Status::Ok();
}

Status LibraryHandler::Import(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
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
  // Demonstrated steps are checked as an upload's are (rows, stances, feet, their segments),
  // planner steps of a step or behaviour library as steps (a leg, a finite target).
  for (int i = 0; i < file.trajectories_size(); ++i) {
    TRAJLIB_RETURN_IF_ERROR(
        CheckDogRecords(*lib, file.trajectories(i), "trajectory " + std::to_string(i)));
  }
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  uint64_t version = 0;
  std::unique_ptr<core::PolicyLibrary> built;
  TRAJLIB_RETURN_IF_ERROR(store().Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(version, store().ImportLibrary(file, req.replace));
        // Built from what the store now holds, inside the import's transaction: a library the
        // server could not serve (states that overflow its metric, say) is not stored at all.
        auto loaded = libraries_->BuildFromStore(lib->name());
        if (!loaded.ok()) return loaded.status().WithContext("the library would not load");
        built = std::move(loaded).value();
        rep->version = version;
        return ToAnswer(*rep);
      }));
  libraries_->Install(std::move(built));
  spdlog::info("imported library '{}' ({}, version {})", lib->name(),
               Plural(file.trajectories_size(), "trajectory", "trajectories"), version);
  return Status::Ok();
}

Status LibraryHandler::Export(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile file, store().LoadLibrary(name));
  rep->version = file.library().version();
  file.mutable_library()->set_file_trajectories(static_cast<uint64_t>(file.trajectories_size()));
  return SetPayload(file, &rep->payload);
}

Status LibraryHandler::Trajectories(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  // The summary and the trajectories are two reads of the store; a mutation between them is
  // seen as a version that differs, and both are read again.
  for (int attempt = 0;; ++attempt) {
    TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary summary, store().GetLibrary(name));
    TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile file, store().LoadLibrary(name));
    if (file.library().version() != summary.library().version() && attempt < 4) continue;
    records::TrajectoryCatalog catalog;
    libraries_->NoteLoadError(&summary);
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
      for (const records::BehaviourStep& step : t.behaviours()) {
        records::BehaviourStep* listed = info->add_behaviours();
        *listed = step;
        listed->clear_rows();
      }
      pairs += info->pairs();
    }
    catalog.mutable_summary()->set_pairs(pairs);
    rep->version = file.library().version();
    return SetPayload(catalog, &rep->payload);
  }
}

}  // namespace trajlib::service
