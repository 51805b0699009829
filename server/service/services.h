// Every service the server answers: its handlers, built in one place over the state they share,
// and served over DDS from that one list.
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "idl/dds/request_budget.h"
#include "idl/dds/request_router.h"
#include "idl/dds/thread_priority.h"
#include "idl/status.h"
#include "server/service/feedback_handler.h"
#include "server/service/footstep_handler.h"
#include "server/service/grow_handler.h"
#include "server/service/libraries.h"
#include "server/service/library_handler.h"
#include "server/service/library_registry.h"
#include "server/service/metrics.h"
#include "server/service/policy_handler.h"
#include "server/service/status_handler.h"
#include "server/service/store_handler.h"
#include "server/service/terrain_handler.h"
#include "server/service/trajectories_handler.h"
#include "server/service/transfer_control_handler.h"
#include "server/service/transfer_handler.h"
#include "server/service/transfer_jobs.h"
#include "storage/store.h"

namespace trajlib::service {

/// The options of the handlers that have any.
struct HandlerOptions {
  StatusOptions status;
  FeedbackOptions feedback;
  GrowOptions grow;
  FootstepOptions footstep;
  TransferServiceOptions transfer;
  /// How the server claims shared work (growth requests, batch transfers' terrains): the name it
  /// claims under (unique among the store's servers: the server id), the lease of a claim, and
  /// how often idle workers look for other servers' work (0: only this server's, a store it
  /// serves alone).
  WorkClaims work;
  /// Count requests per service, errors per status code and the policy service time (Metrics).
  /// Off only to measure what the counting costs (bench-policy-query --metrics-ab); the status
  /// reply's metrics then say `enabled: false` and hold no counts.
  bool metrics = true;
};

/// Owns one handler per service and the LibraryState they share. Tests call the handlers
/// directly; the server serves them (Serve).
///
/// Thread-safety: as each handler says; LoadAll before any request.
class Services {
 public:
  /// A service served over DDS (its dds::RpcServer, type erased): destroying it stops the
  /// service, finishing the request in hand.
  using Endpoint = std::shared_ptr<void>;

  /// `store` and `registry` must outlive this object.
  Services(storage::Store* store, LibraryRegistry* registry, const HandlerOptions& options);
  Services(const Services&) = delete;
  Services& operator=(const Services&) = delete;
  ~Services();

  /// A policy query handled as the served policy endpoint handles it: PolicyHandler::Handle,
  /// counted in metrics() with its reply's status and its service time. Lock-free; allocates
  /// nothing unless the handler does (an error reply). What tests of the hot path call.
  void HandlePolicy(const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep);

  /// Loads every library of the store into memory (LibraryState::LoadAll); returns how many.
  size_t LoadAll() { return libraries_.LoadAll(); }

  /// Brings memory up to a change another server committed to the shared store
  /// (storage::Store::Watch's callback): a library reloaded, or dropped when it is gone; a
  /// terrain's planners and gap caches dropped; kWork: the idle workers of that kind woken;
  /// kAll: every library reloaded (and those gone dropped), every terrain's caches dropped and
  /// the idle workers woken. Takes LibraryState::mutations(), so it is
  /// ordered with this server's own mutations. Failures are logged; the old copy serves on.
  void ApplyStoreChange(const storage::StoreChange& change);
  /// Ends every plan in progress and every later one at once (LibraryState::StopPlanning;
  /// growth requests being planned add what they planned: GrowHandler::HaltWork).
  void StopPlanning() {
    libraries_.StopPlanning();
    grow_->HaltWork();
  }
  /// Idle workers of shared work (growth requests, batch transfers' terrains) look for it now;
  /// the first call starts them. After LoadAll.
  void WakeWork() {
    grow_->WakeWork();
    transfer_->WakeBatchWork();
  }
  /// Joins the workers of shared work; what they hold unfinished is handed on. After the
  /// endpoints stop, before the store goes.
  void StopWork() {
    transfer_->StopBatchWork();
    grow_->StopWork();
  }

  /// Serves every service on `participant`, each as its handler's kDispatch says (kPlanner on
  /// `planner_threads` threads). Returns the endpoints in the order the services were
  /// registered, the policy service first: stopping them in reverse order stops the mutating
  /// services first and keeps policy queries answered until the end. A DDS error naming the
  /// call when an endpoint cannot be created (those created are stopped). `by_role` (a
  /// secured server): the library and terrain services take requests from the client role
  /// partitions only and check each against its sender's role (roles.h). `budget` (null: no
  /// bound; else it must outlive the endpoints) bounds the request bytes every service but
  /// the policy queries holds at once (dds::RpcServer). `worker_priority`: every service but
  /// the policy queries, the status and the transfer control runs its threads at it
  /// (dds::RpcServer's worker_priority). `router` (null: none; else it must outlive the
  /// endpoints): on a domain several servers share, every service answers only the clients
  /// the router gives this server (dds::RpcServer's router).
  StatusOr<std::vector<Endpoint>> Serve(dds_entity_t participant, size_t planner_threads,
                                        bool by_role = false, dds::RequestBudget* budget = nullptr,
                                        dds::ThreadPriority worker_priority = {},
                                        const dds::RequestRouter* router = nullptr);

  /// The server's bound on requests in flight, reported in metrics(); it must outlive this
  /// object (Serve takes it too).
  void SetRequestBudget(const dds::RequestBudget* budget) { metrics_.SetRequestBudget(budget); }

  LibraryState& libraries() { return libraries_; }
  const Metrics& metrics() const { return metrics_; }
  PolicyHandler& policy() { return *policy_; }
  StatusHandler& status() { return *status_; }
  LibraryHandler& library() { return *library_; }
  TrajectoriesHandler& trajectories() { return *trajectories_; }
  FeedbackHandler& feedback() { return *feedback_; }
  GrowHandler& grow() { return *grow_; }
  FootstepHandler& footstep() { return *footstep_; }
  TerrainHandler& terrain() { return *terrain_; }
  TransferHandler& transfer() { return *transfer_; }
  TransferControlHandler& transfer_control() { return *transfer_control_; }
  TransferJobs& transfer_jobs() { return transfer_jobs_; }
  StoreHandler& store() { return *store_; }

 private:
  /// Builds handler H from `args`, keeps it and adds it to the services Serve serves.
  template <typename H, typename... Args>
  H* Register(Args&&... args);
  /// `h` handles `req`; then the request is counted as service `index`'s in `metrics` by its
  /// reply's status (an exception escaping `h` as kInternal, and rethrown), and a policy
  /// query's service time is recorded (steady clock). Only Handle when metrics are off.
  template <typename H>
  static void Counted(H* h, Metrics* metrics, size_t index, const typename H::Service::Request& req,
                      typename H::Service::Reply* rep);

  Metrics metrics_;  // before the handlers, which count in it
  size_t policy_index_ = Metrics::kMaxServices;
  LibraryState libraries_;
  TransferJobs transfer_jobs_;
  TerrainObservers terrain_observers_;
  std::vector<std::shared_ptr<void>> handlers_;  // in registration order
  std::vector<std::function<StatusOr<Endpoint>(dds_entity_t, size_t, bool, dds::RequestBudget*,
                                               dds::ThreadPriority, const dds::RequestRouter*)>>
      servers_;  // same
  PolicyHandler* policy_ = nullptr;
  StatusHandler* status_ = nullptr;
  LibraryHandler* library_ = nullptr;
  TrajectoriesHandler* trajectories_ = nullptr;
  FeedbackHandler* feedback_ = nullptr;
  GrowHandler* grow_ = nullptr;
  FootstepHandler* footstep_ = nullptr;
  TerrainHandler* terrain_ = nullptr;
  TransferHandler* transfer_ = nullptr;
  TransferControlHandler* transfer_control_ = nullptr;
  StoreHandler* store_ = nullptr;
};

}  // namespace trajlib::service
