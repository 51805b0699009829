// A running trajlib library server.
#include "server/service/server.h"

#include <spdlog/spdlog.h>

#include <thread>

#include "idl/dds/participant.h"
#include "idl/dds/rpc_server.h"
#include "idl/dds/services.h"
#include "storage/sqlite_store.h"

namespace trajlib::service {

struct Server::Impl {
  std::unique_ptr<storage::Store> store;
  LibraryRegistry registry;
  std::unique_ptr<Handlers> handlers;
  dds::Entity participant;
  std::unique_ptr<dds::RpcServer<dds::PolicyService>> policy;
  std::unique_ptr<dds::RpcServer<dds::StatusService>> status;
  std::unique_ptr<dds::RpcServer<dds::LibraryService>> library;
  std::unique_ptr<dds::RpcServer<dds::TrajectoriesService>> trajectories;
  std::unique_ptr<dds::RpcServer<dds::FeedbackService>> feedback;
  std::unique_ptr<dds::RpcServer<dds::GrowService>> grow;
  std::unique_ptr<dds::RpcServer<dds::TerrainService>> terrain;
  std::unique_ptr<dds::RpcServer<dds::FootstepService>> footstep;
  bool stopped = false;
};

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
size_t ServerOptions::DefaultPlannerThreads() {
  const unsigned cores = std::thread::hardware_concurrency();
  return cores > 2 ? cores - 1 : 1;
}

Server::~Server() { Stop(); }

StatusOr<std::unique_ptr<Server>> Server::Start(const ServerOptions& options) {
  auto impl = std::make_unique<Impl>();
  TRAJLIB_ASSIGN_OR_RETURN(impl->store, storage::OpenSqliteStore(options.store_path));
  impl->handlers = std::make_unique<Handlers>(impl->store.get(), &impl->registry, options.handlers);
  const size_t loaded = impl->handlers->LoadAll();
  TRAJLIB_ASSIGN_OR_RETURN(impl->participant, dds::CreateParticipant(options.domain));
  const dds_entity_t p = impl->participant.get();
  Handlers* h = impl->handlers.get();
  using Inline = dds::RpcServer<dds::PolicyService>;
  TRAJLIB_ASSIGN_OR_RETURN(
      impl->policy, Inline::Create(p, Inline::Mode::kInline,
                                   [h](const auto& req, auto* rep) { h->HandlePolicy(req, rep); }));
  TRAJLIB_ASSIGN_OR_RETURN(impl->status,
                           dds::RpcServer<dds::StatusService>::Create(
                               p, dds::RpcServer<dds::StatusService>::Mode::kWorker,
                               [h](const auto& req, auto* rep) { h->HandleStatus(req, rep); }));
  TRAJLIB_ASSIGN_OR_RETURN(impl->library,
                           dds::RpcServer<dds::LibraryService>::Create(
                               p, dds::RpcServer<dds::LibraryService>::Mode::kWorker,
                               [h](const auto& req, auto* rep) { h->HandleLibrary(req, rep); }));
  TRAJLIB_ASSIGN_OR_RETURN(
      impl->trajectories,
      dds::RpcServer<dds::TrajectoriesService>::Create(
          p, dds::RpcServer<dds::TrajectoriesService>::Mode::kWorker,
          [h](const auto& req, auto* rep) { h->HandleAddTrajectories(req, rep); }));
  TRAJLIB_ASSIGN_OR_RETURN(impl->feedback,
                           dds::RpcServer<dds::FeedbackService>::Create(
                               p, dds::RpcServer<dds::FeedbackService>::Mode::kWorker,
                               [h](const auto& req, auto* rep) { h->HandleFeedback(req, rep); }));
  TRAJLIB_ASSIGN_OR_RETURN(
      impl->grow,
      dds::RpcServer<dds::GrowService>::Create(
          p, dds::RpcServer<dds::GrowService>::Mode::kWorker,
          [h](const auto& req, auto* rep) { h->HandleGrow(req, rep); }, options.planner_threads));
  TRAJLIB_ASSIGN_OR_RETURN(impl->terrain,
                           dds::RpcServer<dds::TerrainService>::Create(
                               p, dds::RpcServer<dds::TerrainService>::Mode::kWorker,
                               [h](const auto& req, auto* rep) { h->HandleTerrain(req, rep); }));
  TRAJLIB_ASSIGN_OR_RETURN(impl->footstep,
                           dds::RpcServer<dds::FootstepService>::Create(
                               p, dds::RpcServer<dds::FootstepService>::Mode::kWorker,
                               [h](const auto& req, auto* rep) { h->HandleFootstep(req, rep); },
                               options.planner_threads));
  spdlog::info("serving {} on DDS domain {}: {} libraries loaded, {} planner thread{} per service",
               impl->store->Describe(), options.domain, loaded, options.planner_threads,
               options.planner_threads == 1 ? "" : "s");
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

void Server::Stop() {
  if (impl_ == nullptr || impl_->stopped) return;
  impl_->stopped = true;
  impl_->handlers->StopPlanning();
  // Mutating services first: each finishes the request in hand, so nothing acknowledged is
  // lost and nothing half-applied remains. Policy queries go on until the end.
  impl_->library.reset();
  impl_->trajectories.reset();
  impl_->feedback.reset();
  impl_->grow.reset();
  impl_->terrain.reset();
  impl_->footstep.reset();
  impl_->status.reset();
  impl_->policy.reset();
  impl_->participant.Reset();
  impl_->store.reset();
  spdlog::info("stopped");
}

size_t Server::libraries() const { return impl_->registry.size(); }
uint64_t Server::policy_queries() const { return impl_->handlers->policy_queries(); }

}  // namespace trajlib::service
