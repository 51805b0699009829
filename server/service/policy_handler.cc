// The policy service.
#include "server/service/policy_handler.h"

#include <memory>
#include <span>
#include <string_view>

#include "idl/dds/entity.h"
#include "idl/dds/rpc_server.h"

namespace trajlib::service {

void PolicyHandler::Handle(const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep) {
  policy_queries_.fetch_add(1, std::memory_order_relaxed);
  rep->action._length = 0;
  rep->segment = 0;
  rep->distance = 0;
  const std::string_view name = dds::ViewString(req.library);
  const std::shared_ptr<core::PolicyLibrary> lib = libraries_->registry().Find(name);
  if (lib == nullptr) {
    dds::SetReplyStatus(rep, libraries_->Loaded(name).status());
    return;
  }
  core::PolicyAnswer answer;
  const Status st =
      lib->Query(std::span<const double>(req.state._buffer, req.state._length), &answer);
  if (!st.ok()) {
    dds::SetReplyStatus(rep, st);
    return;
  }
  dds::AssignSequence(rep->action, answer.action.data(), answer.action_dim);
  rep->segment = answer.segment;
  rep->distance = answer.distance;
  rep->status = trajlib_StatusOk;
  rep->error[0] = '\0';
}

}  // namespace trajlib::service
