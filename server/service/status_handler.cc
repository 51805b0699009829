// The status service.
#include "server/service/status_handler.h"

#include <string>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"

namespace trajlib::service {

records::ServerMetrics StatusHandler::Snapshot() const {
  records::ServerMetrics m = metrics_->Snapshot(Metrics::NowNs());
  storage::Store& store = libraries_->store();
  const LibraryRegistry& registry = libraries_->registry();
  m.set_libraries_loaded(registry.size());
  const StatusOr<uint64_t> bytes = store.SizeBytes();
  if (bytes.ok()) {
    m.set_store_bytes(*bytes);
  } else {
    m.set_store_error(bytes.status().ToString());
  }
  const StatusOr<std::vector<records::LibrarySummary>> listed = store.ListLibraries();
  if (!listed.ok()) {
    if (m.store_error().empty()) m.set_store_error(listed.status().ToString());
    return m;
  }
  const std::vector<records::LibrarySummary>& stored = *listed;
  m.set_libraries_stored(stored.size());
  uint64_t not_served = 0;
  for (const records::LibrarySummary& s : stored) {  // by name, as the store lists them
    const std::string& name = s.library().name();
    if (registry.Find(name) != nullptr) continue;
    ++not_served;
    if (static_cast<size_t>(m.not_served_size()) >= kMaxNotServedListed) continue;
    records::LibraryNotServed* n = m.add_not_served();
    n->set_name(name);
    const Status error = registry.LoadError(name);
    n->set_reason(error.ok() ? std::string("not loaded") : error.ToString());
  }
  m.set_libraries_not_served(not_served);
  return m;
}

void StatusHandler::Handle(const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
  if (const Status st = dds::SetPayload(Snapshot(), &rep->metrics); !st.ok()) {
    dds::SetReplyStatus(rep, st);
    return;
  }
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
