// Per-client reply writers: a reply crosses the network to its requester only.
#pragma once

#include <dds/dds.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/status.h"

namespace trajlib::dds {

/// The partition a trajlib client's reply reader joins besides the default one:
/// "trajlib.client." and the client id in 16 hex digits.
std::string ReplyPartition(uint64_t client_id);

/// The client id in a ReplyPartition() name; 0 if `partition` is not one.
uint64_t ClientIdOfReplyPartition(std::string_view partition);

/// True when `reply_reader` (of client `client_id`) has matched a writer in its own
/// ReplyPartition, i.e. a trajlib server has made it a route.
bool HasOwnReplyRoute(dds_entity_t reply_reader, uint64_t client_id);

/// Readers of one reply topic in no ReplyPartition (a client written from the wire contract
/// alone, on any DDS stack, that has not joined its reply partition) receive every reply sent
/// through the shared writer: all replies to every client without a route, theirs and the
/// others'. Above this many such readers on one topic a server says so (UnroutedReadersHook).
inline constexpr size_t kFewUnroutedReaders = 4;

/// Told, from a ReplyRoutes thread, when the readers of `topic` in no ReplyPartition pass
/// kFewUnroutedReaders and each time their number doubles after that (`readers`: how many now).
/// Empty: nobody is told.
using UnroutedReadersHook = std::function<void(const std::string& topic, size_t readers)>;

/// Sets the hook of every ReplyRoutes created afterwards in this process (a server sets it once
/// before it serves: trajlib-server logs a warning).
void SetUnroutedReadersHook(UnroutedReadersHook hook);

/// Routes the replies of one service to their requesters.
///
/// Why: every client reads the same reply topic (the wire contract fixes it, idl/README.md) and
/// Cyclone filters content on the reader side, so one shared reply writer sends every reply to
/// every client process — with 16 robots in 16 processes, 16 packets and 16 process wake-ups per
/// reply, 15 of them discarded (bench-policy-query, "16 procs" cases). A trajlib client's reply
/// reader is in the default partition and in ReplyPartition(its id) (see RpcClient); this class
/// watches the DCPSSubscription built-in topic from a thread of its own, gives each client with
/// such a reader a writer of its own in that partition, and hands the writer to the serving
/// thread once it has matched one of the client's readers. Replies to other clients — not matched
/// yet, other DDS stacks, beyond `max_routes` clients — go through the shared writer in the
/// default partition. One writer serves every reader of one client id (a client restarted with
/// its id, or two processes of one id: the writer's partition is the client's, so it matches them
/// all); the client loses its writer when the last of its readers disappears. A client beyond
/// `max_routes`, or whose writer cannot be made, is tried again on each pass of the route thread
/// and told once to the RpcFaultHook (rpc_faults.h), as is a route thread whose wait fails.
///
/// Thread-safety: Writer() is called by one thread at a time (the RpcServer's listener, or its
/// worker threads under the server's mutex). It takes no lock and allocates only when it takes in
/// routes the route thread made (one atomic load tells it whether there are any).
class ReplyRoutes {
 public:
  ReplyRoutes(const ReplyRoutes&) = delete;
  ReplyRoutes& operator=(const ReplyRoutes&) = delete;
  ~ReplyRoutes();

  /// Routes for replies on `reply_topic` (a topic entity of `participant` named `topic_name`);
  /// `shared_writer` answers the clients without a route.
  static StatusOr<std::unique_ptr<ReplyRoutes>> Create(dds_entity_t participant,
                                                       dds_entity_t reply_topic,
                                                       std::string topic_name,
                                                       dds_entity_t shared_writer,
                                                       size_t max_routes = 1024);

  /// The writer for a reply to `client_id`.
  dds_entity_t Writer(uint64_t client_id) {
    if (pending_.load(std::memory_order_acquire)) TakeUpdates();
    const auto it = routes_.find(client_id);
    return it != routes_.end() ? it->second : shared_writer_;
  }

  /// Routes the serving thread uses (as of its last Writer() call).
  size_t routes() const { return routes_size_.load(std::memory_order_relaxed); }

  /// Readers of the topic in no ReplyPartition now (as the route thread last saw them).
  size_t unrouted_readers() const { return unrouted_size_.load(std::memory_order_relaxed); }

  /// Readers of the topic in a ReplyPartition now (as the route thread last saw them), whether
  /// or not their client has a writer yet.
  size_t client_readers() const { return client_readers_size_.load(std::memory_order_relaxed); }

 private:
  /// One change of the route table, from the route thread to the serving thread.
  struct Update {
    uint64_t client = 0;
    dds_entity_t writer = 0;  // 0: remove the client's route
  };
  /// A client's writer (0 until made), and how many of the client's readers are on the
  /// built-in topic.
  struct Route {
    Entity publisher;  // owns the writer
    dds_entity_t writer = 0;
    size_t readers = 0;
    bool published = false;  // handed to the serving thread
    bool told = false;       // a failure to make its writer was told to the fault hook
    int64_t created_ns = 0;
  };

  ReplyRoutes() = default;
  void TakeUpdates();
  void Loop();
  void OnSubscriptions();
  /// A reader of `client`'s ReplyPartition (instance `reader`) appeared: it joins the client's
  /// route, made now if the client has none.
  void AddReader(dds_instance_handle_t reader, uint64_t client);
  /// A routed reader disappeared: the client's route goes with its last reader.
  void RemoveReader(dds_instance_handle_t reader);
  /// Makes `route`'s writer unless `max_routes` clients have one; a failure is told once.
  void MakeWriter(uint64_t client, Route* route);
  void Publish(Update update);
  void CheckMatches();
  /// A reader of the topic in no ReplyPartition: counted, and the hook told as it documents.
  void NoteUnrouted(dds_instance_handle_t reader);

  dds_entity_t participant_ = 0;
  dds_entity_t reply_topic_ = 0;
  dds_entity_t shared_writer_ = 0;
  std::string topic_name_;
  size_t max_routes_ = 0;
  Entity builtin_reader_;
  Entity read_condition_;
  Entity stop_condition_;
  Entity waitset_;
  std::thread thread_;

  // Serving thread only.
  std::unordered_map<uint64_t, dds_entity_t> routes_;
  std::vector<Update> taken_;
  std::atomic<size_t> routes_size_{0};

  // Between the threads.
  std::atomic<bool> pending_{false};
  std::mutex mu_;
  std::vector<Update> updates_;  // guarded by mu_
  uint64_t published_ = 0;       // updates handed over, guarded by mu_
  uint64_t applied_ = 0;         // updates the serving thread has taken in, guarded by mu_

  // Route thread only.
  std::unordered_map<uint64_t, Route> by_client_;
  std::unordered_map<dds_instance_handle_t, uint64_t> client_of_;  // client readers' clients
  size_t writers_ = 0;        // routes with a writer (at most max_routes_)
  bool wait_failed_ = false;  // told, until a wait succeeds again
  std::atomic<size_t> client_readers_size_{0};
  std::unordered_set<dds_instance_handle_t> unrouted_;  // readers in no ReplyPartition
  size_t unrouted_told_ = kFewUnroutedReaders;          // the hook is told above this
  UnroutedReadersHook unrouted_hook_;
  std::atomic<size_t> unrouted_size_{0};
  /// Writers whose removal was published as update number `first`: deleted once applied_ passes it.
  std::vector<std::pair<uint64_t, Entity>> retired_;
};

}  // namespace trajlib::dds
