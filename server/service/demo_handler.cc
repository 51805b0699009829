// LibraryAddDemonstration (see demo_handler.h).
#include "server/service/demo_handler.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/recording_check.h"
#include "drivers/dog/segmentation.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/plural.h"
#include "idl/segment_id.h"
#include "server/core/metric.h"
#include "server/service/answers.h"

namespace trajlib::service {
namespace {

using dds::ParsePayload;
using dds::SetPayload;
using dds::ViewString;

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// The library a demonstration on `terrain` creates.
records::Library NewBehaviourLibrary(const std::string& name, const std::string& terrain) {
  records::Library lib;
  lib.set_name(name);
  lib.set_robot(records::ROBOT_DOG);
  lib.set_kind(std::string(dog::kBehaviourKind));
  lib.set_environment_id(terrain);
  lib.set_description("demonstrated steps on terrain " + terrain);
  lib.set_state_dim(core::StateDim(records::ROBOT_DOG));
  lib.set_action_dim(core::ActionDim(records::ROBOT_DOG));
  *lib.mutable_metric() = core::DefaultMetric(records::ROBOT_DOG);
  lib.set_created_unix_ms(NowUnixMs());
  return lib;
}

/// A library that exists takes demonstrations when it is a dog behaviour library of `terrain`.
Status CheckTakesDemonstrations(const records::Library& lib, const std::string& terrain) {
  if (lib.robot() != records::ROBOT_DOG || lib.kind() != dog::kBehaviourKind) {
    return Status::FailedPrecondition(
        "library '" + lib.name() + "' is a " +
        (lib.robot() == records::ROBOT_DOG ? "dog" : "maze") + " '" + lib.kind() +
        "' library; demonstrations go into a dog 'behaviour' library");
  }
  if (lib.environment_id() != terrain) {
    return Status::FailedPrecondition("library '" + lib.name() + "' holds behaviours on terrain '" +
                                      lib.environment_id() + "', not '" + terrain + "'");
  }
  return Status::Ok();
}

}  // namespace

Status AddDemonstration(LibraryState* libraries, const trajlib_LibraryRequest& req,
                        trajlib_LibraryReply* rep) {
  const std::string name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
  const std::string terrain_name(ViewString(req.environment_id));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateTerrainName(terrain_name));
  records::Recording record;
  if (!ParsePayload(req.payload, &record)) {
    return Status::InvalidArgument("the payload is not a demonstration (records.Recording)");
  }
  if (record.note().size() > storage::kMaxNoteBytes) {
    return Status::InvalidArgument("the recording's note has " +
                                   std::to_string(record.note().size()) + " bytes; at most " +
                                   std::to_string(storage::kMaxNoteBytes));
  }
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Recording recording, dog::RecordingFromRecord(record));
  const std::string who = "recording '" + record.name() + "'";

  // The feet against the terrain the library is for (as the store holds it now).
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap map,
                           LoadStoredHeightmap(libraries->store(), terrain_name));
  TRAJLIB_RETURN_IF_ERROR(
      dog::CheckOnTerrain(recording, map).WithContext(who + " on terrain '" + terrain_name + "'"));

  dog::SegmentOptions options;
  options.whole = req.whole;
  StatusOr<dog::Segmentation> cut = dog::Segment(recording, record.name(), options);
  if (!cut.ok()) return cut.status().WithContext(who);
  for (dog::BehaviourStep& step : cut->steps) step.terrain = terrain_name;
  std::vector<records::Trajectory> trajectories;
  trajectories.push_back(dog::BehaviourTrajectory(
      cut->steps, record.note(), record.name().substr(0, storage::kMaxLabelBytes)));

  records::DemonstrationAdded added;
  added.set_touchdowns(static_cast<uint32_t>(cut->touchdowns));
  added.set_rows(recording.rows.size());
  added.set_lead_in_rows(cut->lead_in_rows);
  added.set_tail_rows(cut->tail_rows);
  std::lock_guard<std::mutex> lock(libraries->mutations());
  storage::Store& store = libraries->store();
  std::unique_ptr<core::PolicyLibrary> built;
  TRAJLIB_RETURN_IF_ERROR(
      store.Journaled({req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        StatusOr<records::LibrarySummary> existing = store.GetLibrary(name);
        if (existing.ok()) {
          TRAJLIB_RETURN_IF_ERROR(CheckTakesDemonstrations(existing->library(), terrain_name));
        } else if (existing.status().code() == StatusCode::kNotFound) {
          TRAJLIB_RETURN_IF_ERROR(
              store.CreateLibrary(NewBehaviourLibrary(name, terrain_name)).status());
          added.set_created(true);
        } else {
          return existing.status();
        }
        TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version,
                                 store.AddTrajectories(name, &trajectories));
        auto loaded = libraries->BuildFromStore(name);
        if (!loaded.ok()) return loaded.status().WithContext("the library would not load");
        built = std::move(loaded).value();
        const uint64_t id = trajectories.front().id();
        added.set_trajectory(id);
        for (std::size_t i = 0; i < cut->steps.size(); ++i) {
          added.add_segments(SegmentId(id, static_cast<uint32_t>(i)));
        }
        rep->version = version;
        TRAJLIB_RETURN_IF_ERROR(SetPayload(added, &rep->payload));
        return ToAnswer(*rep);
      }));
  libraries->Install(std::move(built));
  spdlog::info("added demonstration '{}' to '{}' (terrain '{}'): {} from {} rows{}, version {}",
               record.name(), name, terrain_name, Plural(cut->steps.size(), "step"),
               recording.rows.size(), added.created() ? ", library created" : "", rep->version);
  return Status::Ok();
}

}  // namespace trajlib::service
