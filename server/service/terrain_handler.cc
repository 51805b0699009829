// The terrain service.
#include "server/service/terrain_handler.h"

#include <spdlog/spdlog.h>

#include <string>
#include <utility>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "server/service/answers.h"

namespace trajlib::service {
namespace {

using dds::ParsePayload;
using dds::SetPayload;
using dds::SetReplyStatus;
using dds::ViewString;

}  // namespace

void TerrainHandler::Handle(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep) {
  rep->payload._length = 0;
  if (ReplayAnswer<Service>(store(), req, rep)) return;
  const Status st = Terrain(req, rep);
  if (!st.ok()) {
    rep->payload._length = 0;
    // As for libraries: "no such terrain" to a get is an answer (trajlib-dog run asks before
    // it imports); every other error is worth a warning.
    const bool asked = req.op == trajlib_TerrainGet && st.code() == StatusCode::kNotFound;
    spdlog::log(asked ? spdlog::level::debug : spdlog::level::warn,
                "terrain op {} on '{}' from client {:016x}: {}", req.op, ViewString(req.name),
                req.client_id, st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status TerrainHandler::Terrain(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep) {
  const std::string name(ViewString(req.name));
  switch (req.op) {
    case trajlib_TerrainList: {
      TRAJLIB_ASSIGN_OR_RETURN(std::vector<records::TerrainSummary> all, store().ListTerrains());
      records::TerrainList list;
      for (records::TerrainSummary& s : all) *list.add_terrains() = std::move(s);
      return SetPayload(list, &rep->payload);
    }
    case trajlib_TerrainGet: {
      TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
      TRAJLIB_ASSIGN_OR_RETURN(records::Terrain t, store().LoadTerrain(name));
      return SetPayload(t, &rep->payload);
    }
    case trajlib_TerrainImport: {
      records::Terrain t;
      if (!ParsePayload(req.payload, &t)) {
        return Status::InvalidArgument("payload is not a records.Terrain");
      }
      if (t.name().empty()) t.set_name(name);
      if (t.name() != name) {
        return Status::InvalidArgument("the terrain in the payload is named '" + t.name() +
                                       "', the request '" + name + "'");
      }
      std::lock_guard<std::mutex> lock(libraries_->mutations());
      records::TerrainSummary s;
      TRAJLIB_RETURN_IF_ERROR(store().Journaled(
          {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
            TRAJLIB_ASSIGN_OR_RETURN(s, store().PutTerrain(t, req.replace));
            return ToAnswer(*rep);
          }));
      Changed(name);
      spdlog::info("terrain '{}' stored ({} x {} at {} m{})", name, s.nx(), s.ny(), s.resolution(),
                   req.replace ? ", replacing" : "");
      return Status::Ok();
    }
    case trajlib_TerrainDelete: {
      TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
      std::lock_guard<std::mutex> lock(libraries_->mutations());
      TRAJLIB_RETURN_IF_ERROR(store().Journaled(
          {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
            TRAJLIB_RETURN_IF_ERROR(store().DeleteTerrain(name));
            return ToAnswer(*rep);
          }));
      Changed(name);
      spdlog::info("terrain '{}' deleted", name);
      return Status::Ok();
    }
    default:
      return Status::InvalidArgument("unknown terrain op " + std::to_string(req.op));
  }
}

}  // namespace trajlib::service
