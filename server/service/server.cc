// A running trajlib library server.
#include "server/service/server.h"

#include <fcntl.h>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "idl/dds/participant.h"
#include "idl/dds/reply_routes.h"
#include "idl/dds/request_router.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/rpc_faults.h"
#include "idl/dds/security.h"
#include "idl/dds/server_announce.h"
#include "idl/plural.h"
#include "server/service/metrics_http.h"
#include "server/service/metrics_text.h"
#include "storage/postgres_store.h"
#include "storage/sqlite_store.h"

namespace trajlib::service {

// How often the idle workers of a server on a shared store look for other servers' work besides
// being woken by the store's watch (StoreChange::kWork: work opened or handed on elsewhere): for
// an item whose server died, claimable once its lease has run out.
constexpr std::chrono::milliseconds kSharedWorkPoll{1000};

// Keeps a router's servers those of the domain's shared servers that serve now (announced, not
// listening, their process alive): refreshed on every announcement and every 50 ms, so that a
// server killed on this host drops out within that (MayBeAlive) and one on another host when
// DDS's lease of its participant ends.
class RouterRefresh {
 public:
  RouterRefresh(const dds::ServerDirectory* directory, dds::RequestRouter* router)
      : directory_(directory), router_(router) {
    Refresh();
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        (void)directory_->WaitForNews(dds_time() + DDS_MSECS(50));
        Refresh();
      }
    });
  }
  ~RouterRefresh() {
    stop_.store(true);
    thread_.join();
  }

 private:
  void Refresh() {
    StatusOr<std::vector<dds::ServerInfo>> servers = directory_->Servers();
    if (!servers.ok()) return;
    std::vector<uint64_t> ids;
    for (const dds::ServerInfo& s : *servers) {
      if (s.shared_store && !s.listening) ids.push_back(s.id);
    }
    router_->SetServers(ids);
    const std::vector<uint64_t> now = router_->Servers();
    if (now != last_) {
      std::string list;
      for (uint64_t id : now) list += (list.empty() ? "" : ", ") + std::to_string(id);
      spdlog::info("the domain's shared servers are now {}: {}", now.size(), list);
      last_ = now;
    }
  }

  const dds::ServerDirectory* directory_;
  dds::RequestRouter* router_;
  std::vector<uint64_t> last_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Server::Impl {
  std::unique_ptr<storage::Store> store;
  LibraryRegistry registry;
  std::unique_ptr<dds::RequestBudget> budget;  // outlives the services' metrics and endpoints
  std::unique_ptr<dds::RequestRouter> router;  // shared store: outlives the endpoints
  std::unique_ptr<Services> services;
  dds::Entity participant;
  std::unique_ptr<dds::ServerDirectory> directory;  // the other servers on the domain
  std::unique_ptr<dds::ServerAnnouncer> announcer;  // this one, disposed when it is deleted
  std::unique_ptr<RouterRefresh> router_refresh;    // goes before the directory it reads
  std::vector<Services::Endpoint> endpoints;        // as Services::Serve returns them
  std::unique_ptr<MetricsHttpServer> metrics_http;  // --metrics-port; reads services
  bool stopped = false;
  int store_lock = -1;  // an exclusive flock(2) on the store file, held while the server lives
  std::unique_ptr<storage::ExclusiveHold> store_hold;  // the same for a PostgreSQL store
  std::unique_ptr<storage::StoreWatch> store_watch;    // a shared PostgreSQL store: others' changes
  uint64_t server_id = 0;
  ~Impl() {
    if (store_lock >= 0) ::close(store_lock);
  }
};

namespace {

// One server per store: each holds its libraries in memory and would not see the other's
// changes (a second server would answer from stale libraries and write discounts computed from
// them). SQLite's own locks are per transaction, so the server takes an flock(2) on the file for
// its life; the kernel drops it when the process ends, however it ends.
StatusOr<int> LockStore(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::Io("cannot open '" + path + "' to lock it: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK) {
      return Status::FailedPrecondition("the store '" + path +
                                        "' is in use by another trajlib-server (one server per "
                                        "store)");
    }
    return Status::Io("cannot lock '" + path + "': " + std::strerror(err));
  }
  return fd;
}

/// The refusal when `other` is heard by a server with `self`'s announcement on `domain`.
Status Refusal(const dds::ServerInfo& self, const dds::ServerInfo& other, uint32_t domain) {
  std::string why = std::string("another trajlib-server ") +
                    (other.listening ? "is starting" : "serves") + " on DDS domain " +
                    std::to_string(domain) + ": " + dds::DescribeServer(other) + ", " +
                    other.version;
  if (other.shared_store && !self.shared_store) {
    why +=
        ", for a shared store; give this one another --domain, or --shared-store if it "
        "serves that store too";
  } else if (self.shared_store) {
    why +=
        ", not for a shared store; give this one another --domain, or restart both with "
        "--shared-store";
  } else {
    why +=
        "; give this one another --domain, or start both with --shared-store to serve one "
        "shared store";
  }
  return Status::FailedPrecondition(std::move(why));
}

/// One server per domain (see Server): announces `*self` as listening, listens `listen_for`
/// for other servers, and then announces it as going on. kFailedPrecondition (Refusal) when
/// another server holds the domain.
/// The directory and the announcer stay with the caller (in `*directory`, `*announcer`).
Status ClaimDomain(dds_entity_t participant, const ServerOptions& options, dds::ServerInfo* self,
                   std::unique_ptr<dds::ServerDirectory>* directory,
                   std::unique_ptr<dds::ServerAnnouncer>* announcer) {
  TRAJLIB_ASSIGN_OR_RETURN(*directory, dds::ServerDirectory::Create(participant));
  self->listening = true;
  TRAJLIB_ASSIGN_OR_RETURN(*announcer, dds::ServerAnnouncer::Create(participant, *self));
  const dds_time_t start = dds_time();
  const dds_time_t deadline =
      start + std::chrono::duration_cast<std::chrono::nanoseconds>(options.listen_for).count();
  std::vector<uint64_t> heard;
  for (;;) {
    TRAJLIB_ASSIGN_OR_RETURN(const std::vector<dds::ServerInfo> servers, (*directory)->Servers());
    for (const dds::ServerInfo& other : servers) {
      if (other.id == self->id) continue;
      if (std::find(heard.begin(), heard.end(), other.id) == heard.end()) {
        heard.push_back(other.id);
        spdlog::debug("heard server {} ({}) {:.1f} ms after announcing", other.id,
                      dds::DescribeServer(other), static_cast<double>(dds_time() - start) * 1e-6);
      }
      if (other.shared_store && self->shared_store) continue;
      // Of two servers listening at once, the one with the smaller id goes on.
      if (!other.listening || other.id < self->id) return Refusal(*self, other, options.domain);
    }
    if (dds_time() >= deadline) break;
    TRAJLIB_RETURN_IF_ERROR((*directory)->WaitForNews(deadline));
  }
  self->listening = false;
  return (*announcer)->Update(*self);
}

// The request/reply layer's faults (dds::RpcFaultHook: a reply not written, a worker thread
// stopped, a reply route not made), each logged; reply-write faults at most once a second, with
// the number left out since the last such line: a client that vanished in the middle of a flood
// would otherwise cost a line per reply. (ReportRpcFault calls the hook under its own mutex.)
dds::RpcFaultHook FaultLog() {
  struct State {
    std::chrono::steady_clock::time_point last{};
    uint64_t left_out = 0;
  };
  auto state = std::make_shared<State>();
  return [state](dds::RpcFaultKind kind, std::string_view topic, uint64_t client,
                 const Status& fault) {
    std::string left_out;
    if (kind == dds::RpcFaultKind::kReplyWrite) {
      const auto now = std::chrono::steady_clock::now();
      if (state->last != std::chrono::steady_clock::time_point{} &&
          now - state->last < std::chrono::seconds(1)) {
        ++state->left_out;
        return;
      }
      state->last = now;
      if (state->left_out > 0) {
        left_out = fmt::format(" ({} more replies not written since the last such line)",
                               std::exchange(state->left_out, 0));
      }
    }
    spdlog::warn("{}{}: {}{}", topic,
                 client != 0 ? fmt::format(" (client {:016x})", client) : std::string(),
                 fault.ToString(), left_out);
  };
}

/// Removes the store file at `path` and SQLite's files beside it (a store this server created
/// and then did not serve).
void RemoveStoreFiles(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    std::filesystem::remove(path + suffix, ec);
  }
}

}  // namespace

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
size_t ServerOptions::DefaultPlannerThreads() {
  const unsigned cores = std::thread::hardware_concurrency();
  return cores > 2 ? cores - 1 : 1;
}

Server::~Server() { Stop(); }

StatusOr<std::unique_ptr<Server>> Server::Start(const ServerOptions& options) {
  if (!options.security.empty()) TRAJLIB_RETURN_IF_ERROR(dds::UseSecurity(options.security, true));
  auto impl = std::make_unique<Impl>();
  if (options.metrics_port != 0) {
    TRAJLIB_ASSIGN_OR_RETURN(impl->metrics_http, MetricsHttpServer::Bind(options.metrics_port));
  }
  std::error_code ec;
  const bool postgres = storage::IsPostgresUrl(options.store_path);
  const bool existed = postgres || std::filesystem::exists(options.store_path, ec);
  const bool fresh =
      !postgres && (!existed || std::filesystem::file_size(options.store_path, ec) == 0);
  // The store first: a second server on the same store is refused at once, before it listens.
  if (postgres) {
    TRAJLIB_ASSIGN_OR_RETURN(impl->store, storage::OpenPostgresStore(options.store_path));
    // Servers of one shared store hear of each other's changes (below); otherwise one server
    // holds the store.
    if (!options.shared_store) {
      TRAJLIB_ASSIGN_OR_RETURN(impl->store_hold, storage::HoldPostgresStore(options.store_path));
    }
  } else {
    TRAJLIB_ASSIGN_OR_RETURN(impl->store, storage::OpenSqliteStore(options.store_path));
    TRAJLIB_ASSIGN_OR_RETURN(impl->store_lock, LockStore(options.store_path));
  }
  TRAJLIB_ASSIGN_OR_RETURN(impl->participant, dds::CreateParticipant(options.domain));
  dds::ServerInfo self = dds::ThisProcess();
  self.id = dds::RandomClientId();
  self.store = postgres
                   ? impl->store->Describe()
                   : std::filesystem::absolute(options.store_path, ec).lexically_normal().string();
  self.version = kServerVersion;
  self.shared_store = options.shared_store;
  if (const Status claimed =
          ClaimDomain(impl->participant.get(), options, &self, &impl->directory, &impl->announcer);
      !claimed.ok()) {
    impl->announcer.reset();
    impl->participant.Reset();
    impl->store.reset();
    if (!existed) RemoveStoreFiles(options.store_path);
    return claimed;
  }
  if (fresh) {
    // A mistyped path or an unmounted volume would otherwise serve an empty store unremarked.
    spdlog::warn("no store at '{}': created a new, empty one", options.store_path);
  }
  // A client that reads replies in the default partition only receives every reply the shared
  // writers send; a few such clients are fine, many cost each of them every other's replies.
  dds::SetUnroutedReadersHook([](const std::string& topic, size_t readers) {
    spdlog::warn(
        "{} readers of {} read replies in the default partition only (clients that have not "
        "joined their reply partition, idl/README.md): each of them receives and discards the "
        "replies to all the others without a route of their own",
        readers, topic);
  });
  dds::SetRpcFaultHook(FaultLog());
  HandlerOptions handlers = options.handlers;
  handlers.status.server_id = self.id;
  // Shared work (growth requests, batch transfers' terrains) is claimed under the server's id; on
  // a shared store the idle workers look for every server's work (batch_workers.h).
  handlers.work.owner = fmt::format("{:016x}", self.id);
  // Alone on its store, they look once a lease: for an item whose finish failed (the store
  // away for a moment), done again once its lease has run out.
  handlers.work.poll = options.shared_store ? kSharedWorkPoll : handlers.work.lease;
  // Growth requests planned at once: as many as the planning services' threads.
  if (handlers.grow.workers <= 0) handlers.grow.workers = static_cast<int>(options.planner_threads);
  impl->server_id = self.id;
  if (!options.shared_store) {
    // This server holds the store alone: batch work left running was its predecessor's (a
    // crash, a kill), to be done again now rather than after its lease.
    TRAJLIB_RETURN_IF_ERROR(impl->store->ExpireWorkLeases());
  }
  impl->services = std::make_unique<Services>(impl->store.get(), &impl->registry, handlers);
  impl->budget = std::make_unique<dds::RequestBudget>(options.max_request_bytes_in_flight);
  impl->services->SetRequestBudget(impl->budget.get());
  size_t loaded = 0;
  if (postgres && options.shared_store) {
    // Watching before loading, so that no change committed meanwhile is missed: one that comes
    // during the load waits for it (ApplyStoreChange takes the mutations lock) and is applied
    // after.
    Services* services = impl->services.get();
    std::lock_guard<std::mutex> lock(services->libraries().mutations());
    TRAJLIB_ASSIGN_OR_RETURN(impl->store_watch,
                             impl->store->Watch([services](const storage::StoreChange& c) {
                               services->ApplyStoreChange(c);
                             }));
    loaded = impl->services->LoadAll();
  } else {
    loaded = impl->services->LoadAll();
  }
  if (options.shared_store) {
    // Servers of one store on one domain: each request is answered by the server its client
    // belongs to (dds::RequestRouter), the others drop it.
    impl->router = std::make_unique<dds::RequestRouter>(self.id);
    impl->router_refresh =
        std::make_unique<RouterRefresh>(impl->directory.get(), impl->router.get());
  }
  TRAJLIB_ASSIGN_OR_RETURN(impl->endpoints,
                           impl->services->Serve(impl->participant.get(), options.planner_threads,
                                                 !options.security.empty(), impl->budget.get(),
                                                 options.worker_priority, impl->router.get()));
  // Shared work opened before (by a predecessor of this server, or by another server of the
  // store) is taken up now, whether or not its request is sent again.
  impl->services->WakeWork();
  if (impl->metrics_http != nullptr) {
    const StatusHandler* status = &impl->services->status();
    impl->metrics_http->Serve([status] { return PrometheusText(status->Snapshot()); });
    spdlog::info("metrics on http://127.0.0.1:{}/metrics", options.metrics_port);
  }
  spdlog::info(
      "serving {} on DDS domain {}{}{}: {} loaded, {} per service, server id {}",
      impl->store->Describe(), options.domain, options.shared_store ? " (shared store)" : "",
      options.security.empty() ? "" : " with DDS Security", Plural(loaded, "library", "libraries"),
      Plural(options.planner_threads, "planner thread"), self.id);
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

void Server::Stop() {
  if (impl_ == nullptr || impl_->stopped) return;
  impl_->stopped = true;
  impl_->metrics_http.reset();  // it reads the services: gone first
  impl_->services->StopPlanning();
  // The latest registered first, so the mutating services first: each finishes the request in
  // hand, so nothing acknowledged is lost and nothing half-applied remains. Policy queries go
  // on until the end.
  while (!impl_->endpoints.empty()) impl_->endpoints.pop_back();
  // The workers hand their unfinished items on (their leases end now): another server of the
  // store, or this one restarted, takes them over.
  impl_->services->StopWork();
  impl_->announcer.reset();  // disposes the announcement: clients and servers see it go
  impl_->router_refresh.reset();
  impl_->directory.reset();
  impl_->participant.Reset();
  impl_->store_watch.reset();  // before the services it calls and the store
  impl_->store.reset();
  impl_->store_hold.reset();
  if (impl_->store_lock >= 0) {
    ::close(impl_->store_lock);
    impl_->store_lock = -1;
  }
  spdlog::info("stopped");
}

size_t Server::libraries() const { return impl_->registry.size(); }
uint64_t Server::policy_queries() const { return impl_->services->policy().policy_queries(); }
uint64_t Server::id() const { return impl_->server_id; }

}  // namespace trajlib::service
