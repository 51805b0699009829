// The store service.
#include "server/service/store_handler.h"

#include <spdlog/spdlog.h>

#include <string>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"

namespace trajlib::service {

void StoreHandler::Handle(const trajlib_StoreRequest& req, trajlib_StoreReply* rep) {
  rep->payload._length = 0;
  const Status st = Run(req, rep);
  if (!st.ok()) {
    rep->payload._length = 0;
    spdlog::warn("store op {} from client {:016x}: {}", req.op, req.client_id, st.ToString());
  }
  dds::SetReplyStatus(rep, st);
}

Status StoreHandler::Run(const trajlib_StoreRequest& req, trajlib_StoreReply* rep) {
  switch (req.op) {
    case trajlib_StoreBackup: {
      const std::string path(dds::ViewString(req.path));
      TRAJLIB_ASSIGN_OR_RETURN(const records::BackupReport report,
                               libraries_->store().Backup(path, req.replace));
      spdlog::info("backup of {} written to '{}': {} bytes, {} libraries, {:.2f} s",
                   libraries_->store().Describe(), report.path(), report.bytes(),
                   report.libraries_size(), report.seconds());
      return dds::SetPayload(report, &rep->payload);
    }
    case trajlib_StoreVerify: {
      TRAJLIB_ASSIGN_OR_RETURN(const records::VerifyReport report, libraries_->store().Verify());
      if (report.damage_size() > 0) {
        spdlog::warn("verify of {}: {} damaged records", report.store(), report.damage_size());
      }
      return dds::SetPayload(report, &rep->payload);
    }
    default:
      return Status::InvalidArgument("unknown store op " + std::to_string(req.op));
  }
}

}  // namespace trajlib::service
