// The trajectories service.
#include "server/service/trajectories_handler.h"

#include <spdlog/spdlog.h>

#include <string>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "server/service/answers.h"

namespace trajlib::service {
namespace {

using dds::AssignSequence;
using dds::ParsePayload;
using dds::SetReplyStatus;
using dds::ViewString;

}  // namespace

void TrajectoriesHandler::Handle(const trajlib_AddTrajectoriesRequest& req,
                                 trajlib_AddTrajectoriesReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<Service>(libraries_->store(), req, rep)) return;
  const Status st = Add(req, rep);
  if (!st.ok()) {
    ClearReply(rep);
    spdlog::warn("add trajectories to '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status TrajectoriesHandler::Add(const trajlib_AddTrajectoriesRequest& req,
                                trajlib_AddTrajectoriesReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, libraries_->Loaded(ViewString(req.library)));
  records::TrajectoryList list;
  if (!ParsePayload(req.trajectories, &list)) {
    return Status::InvalidArgument("the payload is not a records.TrajectoryList");
  }
  if (list.trajectories_size() == 0) return Status::InvalidArgument("no trajectories to add");
  if (list.trajectories_size() > static_cast<int>(Service::kMaxTrajectories)) {
    return Status::InvalidArgument("at most " + std::to_string(Service::kMaxTrajectories) +
                                   " trajectories per request");
  }
  std::vector<records::Trajectory> trajectories(list.trajectories().begin(),
                                                list.trajectories().end());
  for (records::Trajectory& t : trajectories) {
    if (t.origin() == records::ORIGIN_UNSPECIFIED) t.set_origin(records::ORIGIN_DEMONSTRATION);
  }
  TRAJLIB_RETURN_IF_ERROR(libraries_
                              ->Append(lib.get(), &trajectories, {req.client_id, req.request_id},
                                       [&](uint64_t version) {
                                         std::vector<uint64_t> ids;
                                         ids.reserve(trajectories.size());
                                         for (const records::Trajectory& t : trajectories)
                                           ids.push_back(t.id());
                                         AssignSequence(rep->ids, ids.data(),
                                                        static_cast<uint32_t>(ids.size()));
                                         rep->version = version;
                                         return ToAnswer(*rep);
                                       })
                              .status());
  return Status::Ok();
}

}  // namespace trajlib::service
