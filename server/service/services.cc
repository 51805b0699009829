// Every service the server answers.
#include "server/service/services.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <exception>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "idl/dds/rpc_server.h"
#include "idl/dds/security.h"
#include "server/service/roles.h"

namespace trajlib::service {
namespace {

// The role check of service S's requests on a secured server: none, but for the services
// whose operations belong to different roles (S::kByRole, roles.h).
template <typename S>
dds::Admission<typename S::Request> RoleAdmission() {
  return {};
}
template <>
dds::Admission<trajlib_LibraryRequest> RoleAdmission<dds::LibraryService>() {
  return {dds::ClientRolePartitions(), &AdmitLibraryRequest};
}
template <>
dds::Admission<trajlib_TerrainRequest> RoleAdmission<dds::TerrainService>() {
  return {dds::ClientRolePartitions(), &AdmitTerrainRequest};
}

}  // namespace

Services::Services(storage::Store* store, LibraryRegistry* registry, const HandlerOptions& options)
    : metrics_(options.metrics), libraries_(store, registry) {
  // One line per service. The policy service first: the server stops services in the reverse
  // order, and policy queries go on until the end.
  policy_ = Register<PolicyHandler>(&libraries_);
  policy_index_ = 0;  // the first service added to metrics_
  status_ = Register<StatusHandler>(&libraries_, policy_, &metrics_, options.status);
  library_ = Register<LibraryHandler>(&libraries_);
  trajectories_ = Register<TrajectoriesHandler>(&libraries_);
  feedback_ = Register<FeedbackHandler>(&libraries_, options.feedback);
  grow_ = Register<GrowHandler>(&libraries_, options.grow, options.work);
  footstep_ = Register<FootstepHandler>(&libraries_, options.footstep);
  transfer_ = Register<TransferHandler>(&libraries_, footstep_, &transfer_jobs_, options.transfer,
                                        options.work);
  transfer_control_ = Register<TransferControlHandler>(&transfer_jobs_, store);
  // A terrain replaced or deleted drops the footstep planners and the gap plans built on it.
  terrain_observers_.Add(footstep_);
  terrain_observers_.Add(transfer_);
  terrain_ = Register<TerrainHandler>(&libraries_, &terrain_observers_);
  store_ = Register<StoreHandler>(&libraries_);
}

Services::~Services() {
  // The workers first: they call the other handlers (the footstep service's planners).
  StopWork();
}

void Services::ApplyStoreChange(const storage::StoreChange& change) {
  using Kind = storage::StoreChange::Kind;
  storage::Store& store = libraries_.store();
  std::lock_guard<std::mutex> lock(libraries_.mutations());
  const auto library = [&](const std::string& name) {
    StatusOr<records::LibrarySummary> there = store.GetLibrary(name);
    if (!there.ok() && there.status().code() == StatusCode::kNotFound) {
      libraries_.registry().Erase(name);
      libraries_.SetObservations(name, nullptr);
      spdlog::info("library '{}' deleted on another server: dropped", name);
      return;
    }
    if (const Status st = libraries_.Reload(name); !st.ok()) {
      spdlog::error(
          "library '{}' changed on another server, not reloaded (the old copy serves "
          "on): {}",
          name, st.ToString());
      return;
    }
    spdlog::debug("library '{}' changed on another server: reloaded, version {}", name,
                  there.ok() ? there->library().version() : 0);
  };
  switch (change.kind) {
    case Kind::kLibrary:
      library(change.name);
      return;
    case Kind::kTerrain:
      terrain_observers_.TerrainChanged(change.name);
      return;
    case Kind::kTransferBasis:
      transfer_->BasisChanged();
      return;
    case Kind::kWork:
      // Another server opened work or handed an item on: idle workers claim it now rather than
      // at their next look (after LoadAll: this runs under the lock LoadAll holds).
      if (change.name == kGrowWorkKind) grow_->WakeWork();
      if (change.name == kBatchWorkKind) transfer_->WakeBatchWork();
      return;
    case Kind::kAll: {
      spdlog::warn("changes of other servers may have been missed: reloading every library");
      transfer_->BasisChanged();
      WakeWork();
      StatusOr<std::vector<records::LibrarySummary>> list = store.ListLibraries();
      if (!list.ok()) {
        spdlog::error("listing the libraries of {} failed: {}", store.Describe(),
                      list.status().ToString());
        return;
      }
      std::set<std::string> names;
      for (const records::LibrarySummary& s : *list) names.insert(s.library().name());
      for (const auto& loaded : libraries_.registry().All()) {
        if (names.count(loaded->name()) == 0) library(loaded->name());
      }
      for (const std::string& name : names) library(name);
      if (StatusOr<std::vector<records::TerrainSummary>> terrains = store.ListTerrains();
          terrains.ok()) {
        for (const records::TerrainSummary& t : *terrains)
          terrain_observers_.TerrainChanged(t.name());
      }
      return;
    }
  }
}

template <typename H>
void Services::Counted(H* h, Metrics* metrics, size_t index,
                       const typename H::Service::Request& req, typename H::Service::Reply* rep) {
  if (!metrics->enabled()) {
    h->Handle(req, rep);
    return;
  }
  try {
    if constexpr (std::is_same_v<H, PolicyHandler>) {
      const int64_t begin = Metrics::NowNs();
      h->Handle(req, rep);
      const int64_t end = Metrics::NowNs();
      metrics->RecordPolicy(static_cast<uint64_t>(end - begin), end);
    } else {
      h->Handle(req, rep);
    }
  } catch (...) {
    metrics->Count(index, static_cast<int32_t>(StatusCode::kInternal));
    throw;
  }
  metrics->Count(index, rep->status);
}

void Services::HandlePolicy(const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep) {
  Counted(policy_, &metrics_, policy_index_, req, rep);
}

namespace {

// "policy" of "trajlib/policy/request": a service's name in the metrics.
std::string_view ServiceName(std::string_view request_topic) {
  std::string_view name = request_topic;
  name.remove_prefix(std::string_view("trajlib/").size());
  name.remove_suffix(std::string_view("/request").size());
  return name;
}

}  // namespace

template <typename H, typename... Args>
H* Services::Register(Args&&... args) {
  auto handler = std::make_shared<H>(std::forward<Args>(args)...);
  H* h = handler.get();
  handlers_.push_back(std::move(handler));
  const size_t index = metrics_.AddService(ServiceName(H::Service::kRequestTopic));
  servers_.push_back([h, index, metrics = &metrics_](
                         dds_entity_t participant, size_t planner_threads, bool by_role,
                         dds::RequestBudget* budget, dds::ThreadPriority worker_priority,
                         const dds::RequestRouter* router) -> StatusOr<Endpoint> {
    using S = typename H::Service;
    using RpcServer = dds::RpcServer<S>;
    static_assert(!S::kByRole || H::kDispatch != Dispatch::kInline,
                  "requests checked by role are answered on a worker");
    const auto mode =
        H::kDispatch == Dispatch::kInline ? RpcServer::Mode::kInline : RpcServer::Mode::kWorker;
    const size_t threads = H::kDispatch == Dispatch::kPlanner ? planner_threads : 1;
    // The status and the progress and cancelling of transfers stay at the process's
    // priority: an operator's look at a busy server, or its cancel, must not wait.
    constexpr bool kControl =
        std::is_same_v<H, StatusHandler> || std::is_same_v<H, TransferControlHandler>;
    dds::Admission<typename S::Request> admission =
        by_role ? RoleAdmission<S>() : dds::Admission<typename S::Request>{};
    if (admission.admit) {
      // A refused request is a request of this service answered with its refusal's code.
      admission.refused = [metrics, index](const Status& s) {
        metrics->Count(index, static_cast<int32_t>(s.code()));
      };
    }
    TRAJLIB_ASSIGN_OR_RETURN(
        std::unique_ptr<RpcServer> server,
        RpcServer::Create(
            participant, mode,
            [h, index, metrics](const auto& req, auto* rep) {
              Counted(h, metrics, index, req, rep);
            },
            threads, std::move(admission), mode == RpcServer::Mode::kWorker ? budget : nullptr,
            mode == RpcServer::Mode::kWorker && !kControl ? worker_priority : dds::ThreadPriority{},
            router));
    if constexpr (H::kDispatch != Dispatch::kPlanner) {
      return Endpoint(std::move(server));
    } else {
      // Its queue is reported until the endpoint goes: cleared before the server is.
      RpcServer* raw = server.release();
      metrics->SetQueue(index, [raw] {
        const typename RpcServer::Queue q = raw->Queued();
        return QueueDepth{q.length, q.max_last_minute};
      });
      return Endpoint(raw, [metrics, index](void* p) {
        metrics->ClearQueue(index);
        delete static_cast<RpcServer*>(p);
      });
    }
  });
  return h;
}

StatusOr<std::vector<Services::Endpoint>> Services::Serve(dds_entity_t participant,
                                                          size_t planner_threads, bool by_role,
                                                          dds::RequestBudget* budget,
                                                          dds::ThreadPriority worker_priority,
                                                          const dds::RequestRouter* router) {
  std::vector<Endpoint> endpoints;
  endpoints.reserve(servers_.size());
  for (const auto& serve : servers_) {
    auto endpoint = serve(participant, planner_threads, by_role, budget, worker_priority, router);
    if (!endpoint.ok()) {
      while (!endpoints.empty()) endpoints.pop_back();  // the latest first, as Server::Stop
      return endpoint.status();
    }
    endpoints.push_back(std::move(endpoint).value());
  }
  return endpoints;
}

}  // namespace trajlib::service
