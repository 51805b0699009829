// A running trajlib library server: the store, the loaded libraries and the DDS services.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "idl/dds/thread_priority.h"
#include "idl/status.h"
#include "server/service/services.h"

namespace trajlib::service {

struct ServerOptions {
  /// A SQLite store file, or a PostgreSQL connection URL (storage::IsPostgresUrl; the server
  /// holds it alone, storage::HoldPostgresStore).
  std::string store_path = "var/trajlib.db";
  uint32_t domain = 0;
  HandlerOptions handlers;
  /// Threads each of the planning services (maze growth, footstep plans) runs its requests on,
  /// so that several robots' plans run at once. Default: one per core but one, which is left to
  /// the DDS threads and the policy queries (1 on a 2-core machine).
  size_t planner_threads = DefaultPlannerThreads();
  /// Started for a store that other servers on the domain serve too (the only case in which
  /// several servers may share a domain; every one of them needs it). On a PostgreSQL store the
  /// server then does not hold the store alone (storage::HoldPostgresStore) and watches it
  /// (storage::Store::Watch): what another server of it commits, this one reloads
  /// (Services::ApplyStoreChange), whatever domain or host that server is on.
  bool shared_store = false;
  /// The server's security folder (deploy/security/make-certs DIR/server); empty: no DDS
  /// Security. Start turns it on for this process (dds::UseSecurity) before it creates its
  /// participant, and then checks the library and terrain requests by the role of their sender
  /// (roles.h).
  std::string security;
  /// 1..65535: serve the metrics as Prometheus text on 127.0.0.1:metrics_port/metrics
  /// (MetricsHttpServer: localhost only, no authentication); 0: no metrics endpoint.
  uint16_t metrics_port = 0;
  /// The request bytes the server holds at once, taken and not yet answered, over all services
  /// but the policy queries (dds::RequestBudget; 0: no bound). A request beyond it is refused
  /// at once with kResourceExhausted. Default: four requests of the wire's largest (64 MiB),
  /// one being handled and three waiting behind it.
  size_t max_request_bytes_in_flight = size_t{256} << 20;
  /// How the threads of every service but the policy queries, the status and the transfer
  /// control run against the DDS threads that answer the robots' queries inline
  /// (dds::RpcServer's worker_priority): nicer by `nice` (0..19), or in Linux's SCHED_IDLE
  /// class (`idle`: only when the CPU has nothing else to do). The default, the process's own
  /// priority, starves nothing. With a fleet on few cores `idle` keeps imports, growth, plans
  /// and transfer out of the robots' way (tests/experiments/RESULTS.md, "Load"); the plans,
  /// which stop at a time limit, then get less CPU within it and may come back shorter, and
  /// a busy machine can hold every lowered service up.
  dds::ThreadPriority worker_priority;
  /// How long Start listens for other servers on the domain before it goes on (kListenFor).
  std::chrono::milliseconds listen_for = kListenFor;

  /// Long enough for DDS discovery and the delivery of the other servers' announcements: on
  /// the loopback profile another server's announcement arrived 6-51 ms after this one's
  /// participant was created (median 23 ms, 40 starts on this 2-core machine while other builds
  /// ran); on a LAN discovery adds a few round trips of well under a millisecond each. 1 s
  /// leaves a margin of 20 times the slowest for a loaded host or network, at 1 s per start. A
  /// first discovery message that is lost is repeated only after Cyclone's SPDP interval (30 s):
  /// then the clients' check (dds::ServerMatch) still stops a client that hears two servers.
  static constexpr std::chrono::milliseconds kListenFor{1000};

  static size_t DefaultPlannerThreads();
};

/// Opens and locks the store, claims the DDS domain (below), loads the store's libraries and
/// serves every trajlib service on the domain:
/// policy queries inline in the DDS listener (the hot path), the others each on a worker thread
/// of its own, the planning services on `planner_threads` threads each. Stop (or destruction)
/// finishes the requests in hand, then closes the store.
///
/// One server per store: an flock(2) on the store file, so a second server on the same file
/// refuses at once (kFailedPrecondition). One server per domain: the server announces itself on
/// trajlib/servers (dds::ServerAnnouncer, first as listening), listens `listen_for`, and refuses
/// to start (kFailedPrecondition naming the other's store, host and pid) when it hears another
/// server that has gone on, or one still listening with a smaller id (of two started at once,
/// the smaller id goes on), unless both have `shared_store`. A refused server leaves no store
/// file behind that it created. Servers of a shared store on one domain share its clients:
/// each answers the requests of the clients dds::RequestRouter gives it among the serving
/// shared servers it hears (refreshed on every announcement and every 50 ms), so each request
/// is answered once.
class Server {
 public:
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;
  ~Server();

  /// kUnavailable when metrics_port cannot be bound (first, before the store is opened);
  /// kIo / kDataLoss / kFailedPrecondition when the store cannot be opened or is locked by
  /// another server, kFailedPrecondition when another server serves the domain, a DDS error
  /// naming the call when the participant or an endpoint cannot be created.
  static StatusOr<std::unique_ptr<Server>> Start(const ServerOptions& options);

  void Stop();
  size_t libraries() const;
  uint64_t policy_queries() const;
  /// The id this server announces itself with (ServerAnnounce.server_id).
  uint64_t id() const;

 private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::service
