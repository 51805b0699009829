// A running trajlib library server.
#include "server/service/server.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include "idl/dds/participant.h"
#include "idl/plural.h"
#include "storage/sqlite_store.h"

namespace trajlib::service {

struct Server::Impl {
  std::unique_ptr<storage::Store> store;
  LibraryRegistry registry;
  std::unique_ptr<Services> services;
  dds::Entity participant;
  std::vector<Services::Endpoint> endpoints;  // as Services::Serve returns them
  bool stopped = false;
  int store_lock = -1;  // an exclusive flock(2) on the store file, held while the server lives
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

}  // namespace

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
size_t ServerOptions::DefaultPlannerThreads() {
  const unsigned cores = std::thread::hardware_concurrency();
  return cores > 2 ? cores - 1 : 1;
}

Server::~Server() { Stop(); }

StatusOr<std::unique_ptr<Server>> Server::Start(const ServerOptions& options) {
  auto impl = std::make_unique<Impl>();
  std::error_code ec;
  const bool fresh = !std::filesystem::exists(options.store_path, ec) ||
                     std::filesystem::file_size(options.store_path, ec) == 0;
  TRAJLIB_ASSIGN_OR_RETURN(impl->store, storage::OpenSqliteStore(options.store_path));
  TRAJLIB_ASSIGN_OR_RETURN(impl->store_lock, LockStore(options.store_path));
  if (fresh) {
    // A mistyped path or an unmounted volume would otherwise serve an empty store unremarked.
    spdlog::warn("no store at '{}': created a new, empty one", options.store_path);
  }
  impl->services = std::make_unique<Services>(impl->store.get(), &impl->registry, options.handlers);
  const size_t loaded = impl->services->LoadAll();
  TRAJLIB_ASSIGN_OR_RETURN(impl->participant, dds::CreateParticipant(options.domain));
  TRAJLIB_ASSIGN_OR_RETURN(impl->endpoints,
                           impl->services->Serve(impl->participant.get(), options.planner_threads));
  spdlog::info("serving {} on DDS domain {}: {} loaded, {} per service", impl->store->Describe(),
               options.domain, Plural(loaded, "library", "libraries"),
               Plural(options.planner_threads, "planner thread"));
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

void Server::Stop() {
  if (impl_ == nullptr || impl_->stopped) return;
  impl_->stopped = true;
  impl_->services->StopPlanning();
  // The latest registered first, so the mutating services first: each finishes the request in
  // hand, so nothing acknowledged is lost and nothing half-applied remains. Policy queries go
  // on until the end.
  while (!impl_->endpoints.empty()) impl_->endpoints.pop_back();
  impl_->participant.Reset();
  impl_->store.reset();
  if (impl_->store_lock >= 0) {
    ::close(impl_->store_lock);
    impl_->store_lock = -1;
  }
  spdlog::info("stopped");
}

size_t Server::libraries() const { return impl_->registry.size(); }
uint64_t Server::policy_queries() const { return impl_->services->policy().policy_queries(); }

}  // namespace trajlib::service
