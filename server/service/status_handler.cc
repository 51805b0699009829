// The status service.
#include "server/service/status_handler.h"

#include "idl/dds/entity.h"
#include "idl/dds/rpc_server.h"

namespace trajlib::service {

void StatusHandler::Handle(const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
  dds::SetReplyStatus(rep, Status::Ok());
  dds::CopyString(rep->server_version, kServerVersion);
  rep->libraries = static_cast<uint32_t>(libraries_->registry().size());
  rep->uptime_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  rep->policy_queries = policy_->policy_queries();
  dds::CopyString(rep->store, libraries_->store().Describe());
  rep->server_id = options_.server_id;
}

}  // namespace trajlib::service
