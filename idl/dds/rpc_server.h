// The server half of trajlib's request/reply over DDS: one typed responder per service.
#pragma once

#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <exception>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "idl/dds/dds_status.h"
#include "idl/dds/entity.h"
#include "idl/dds/qos.h"
#include "idl/dds/reply_routes.h"
#include "idl/dds/request_budget.h"
#include "idl/dds/request_router.h"
#include "idl/dds/rpc_faults.h"
#include "idl/dds/security.h"
#include "idl/dds/thread_priority.h"
#include "idl/status.h"

namespace trajlib::dds {

/// Writes `status` into the status and error fields every reply type has.
template <typename Reply>
void SetReplyStatus(Reply* reply, const Status& status) {
  reply->status = static_cast<int32_t>(status.code());
  CopyString(reply->error, status.message());
}

/// Remembers the replies to recent mutations per client, so that a retried request is answered
/// with its first answer instead of being applied again. Bounded: `per_client` replies for each
/// of at most `clients` clients (the least recently active is forgotten first).
/// Not thread-safe; RpcServer guards it with its mutex.
template <typename Reply>
class ReplyCache {
 public:
  ReplyCache(size_t clients, size_t per_client) : max_clients_(clients), per_client_(per_client) {}

  /// The cached reply to (client, request), or nullptr.
  const Reply* Find(uint64_t client, uint64_t request) {
    auto it = index_.find(client);
    if (it == index_.end()) return nullptr;
    lru_.splice(lru_.begin(), lru_, it->second);
    for (auto& [id, sample] : it->second->replies) {
      if (id == request) return sample->get();
    }
    return nullptr;
  }

  void Insert(uint64_t client, uint64_t request, std::unique_ptr<Sample<Reply>> reply) {
    auto it = index_.find(client);
    if (it == index_.end()) {
      lru_.push_front(Entry{client, {}});
      it = index_.emplace(client, lru_.begin()).first;
      if (index_.size() > max_clients_) {
        index_.erase(lru_.back().client);
        lru_.pop_back();
      }
    } else {
      lru_.splice(lru_.begin(), lru_, it->second);
    }
    auto& replies = it->second->replies;
    replies.emplace_back(request, std::move(reply));
    if (replies.size() > per_client_) replies.pop_front();
  }

 private:
  struct Entry {
    uint64_t client;
    std::deque<std::pair<uint64_t, std::unique_ptr<Sample<Reply>>>> replies;
  };
  size_t max_clients_;
  size_t per_client_;
  std::list<Entry> lru_;
  std::unordered_map<uint64_t, typename std::list<Entry>::iterator> index_;
};

namespace rpc_internal {
inline thread_local bool leave_unanswered = false;
}  // namespace rpc_internal

/// Called by a handler in kWorker mode (Dispatch::kPlanner, kWorker), on the thread that
/// handles the request: no reply is written and none is cached, so a later copy of the request
/// is handled afresh (the request still counts as handled, and the service's metrics count the
/// status the handler set). For work that outlives its server (a batch transfer whose server
/// stops): the client's next copy reaches another server, or this one restarted, and is
/// answered there. Ignored in kListener mode (no handler there may leave a request so).
inline void LeaveUnanswered() { rpc_internal::leave_unanswered = true; }

/// A secured server's check of each request of a service against its writer's role
/// (security.h): the request reader listens in `partitions` instead of the default partition,
/// and a request that `admit` refuses, given the role of its writer (RequestRole; empty when
/// the writer has none), is answered with that Status and never handled nor cached. An empty
/// `admit`: no check, the default partition. `refused` (may be empty) is told of each refusal,
/// just before its answer is written, on the server's worker thread under its lock (so it must
/// be quick and must not call the server): the handler never sees these requests, so this is
/// where they can be counted.
template <typename Request>
struct Admission {
  std::vector<std::string> partitions;
  std::function<Status(const Request&, std::string_view role)> admit;
  std::function<void(const Status&)> refused;
};

/// Answers requests of service S (see services.h).
///
/// Two modes:
/// - kInline: the handler runs in Cyclone's data-available listener, on the thread that
///   delivered the request, and the reply is written from there: no thread hand-off, no
///   allocation by this class. For the policy hot path. The handler must be quick and must
///   not block; it is never called concurrently with itself.
/// - kWorker: a thread of this server takes requests from a waitset and runs the handler, so a
///   slow handler (store writes) never holds up DDS delivery. Mutations (S::IsMutation) are
///   de-duplicated: a retried (client_id, request_id) is answered with the cached first reply.
///   With `workers` > 1 (long jobs: planners), that thread hands each request to one of
///   `workers` handler threads, so that many clients' jobs run at once; the handler must then
///   be thread-safe. A request retried while its first copy is still being handled is dropped:
///   the first copy's reply answers it (unless the handler leaves it unanswered,
///   LeaveUnanswered: then a later copy is handled afresh). At Stop, requests still queued are
///   dropped unanswered (never applied), the ones being handled are finished.
///
/// With a RequestBudget (kWorker mode), the worker thread takes every request as it arrives,
/// even while the handler is busy, and holds sizeof(Request) + S::RequestBytes(r) of the budget
/// for it until it is answered; a request that does not fit is answered at once with
/// kResourceExhausted (not applied, not cached: the client may send it again later). So the
/// requests a slow handler has not reached wait in this server's queue, bounded, and not in
/// the DDS reader's history, which is bounded per client only.
///
/// Replies go to their requester only: through a writer of its own once ReplyRoutes has made
/// one, through the shared writer until then (see reply_routes.h). A reply that cannot be
/// written (a DDS error, or a write blocked past the reliability QoS's max_blocking_time) is
/// counted (write_failures) and told to the process's RpcFaultHook (rpc_faults.h), and so is a
/// worker thread that stops on a DDS error: the requester times out, the server's log says why.
///
/// The handler gets the request and a reply whose client_id and request_id are set by the
/// server; it sets every other field. In kInline mode the reply sample is reused between
/// calls (its sequence buffers keep their capacity). An exception escaping the handler becomes
/// a kInternal reply. Destruction stops taking requests and waits for the handler in progress.
template <typename S>
class RpcServer {
 public:
  using Request = typename S::Request;
  using Reply = typename S::Reply;
  using Handler = std::function<void(const Request&, Reply*)>;
  enum class Mode { kInline, kWorker };

  RpcServer(const RpcServer&) = delete;
  RpcServer& operator=(const RpcServer&) = delete;
  RpcServer(RpcServer&&) = delete;
  RpcServer& operator=(RpcServer&&) = delete;
  ~RpcServer() { Stop(); }

  /// `workers`: handler threads in kWorker mode (at least 1); ignored in kInline mode.
  /// `admission`: kWorker mode only (kInvalidArgument in kInline mode).
  /// `budget`: kWorker mode only (kInvalidArgument in kInline mode); null: no bound. It must
  /// outlive this server; several servers may share one.
  /// `worker_priority`: kWorker mode: the worker thread and the handler threads run at it
  /// (LowerThisThreadPriority; nice 0..19, else kInvalidArgument), and so do the threads a
  /// handler starts; kInline handlers run on DDS's threads, which keep theirs.
  /// `router`: on a domain several servers share, the requests of clients it does not give to
  /// this server (RequestRouter::Mine) are taken and dropped unanswered, in either mode, before
  /// anything else is done with them; null: every request is this server's. It must outlive
  /// this server.
  static StatusOr<std::unique_ptr<RpcServer>> Create(dds_entity_t participant, Mode mode,
                                                     Handler handler, size_t workers = 1,
                                                     Admission<Request> admission = {},
                                                     RequestBudget* budget = nullptr,
                                                     ThreadPriority worker_priority = {},
                                                     const RequestRouter* router = nullptr);

  /// Stops answering; returns when the requests in hand (if any) have been handled (answered,
  /// or left unanswered by their handler). Requests queued for the worker pool and not begun
  /// are dropped.
  void Stop();

  uint64_t handled() const { return handled_.load(std::memory_order_relaxed); }
  /// Retried requests answered from the cache or dropped because their first copy was in hand.
  uint64_t duplicates() const { return duplicates_.load(std::memory_order_relaxed); }
  /// Requests left to another server of the domain (the router gave their client to it).
  uint64_t routed_away() const { return routed_away_.load(std::memory_order_relaxed); }
  /// Requests refused because the budget was spent.
  uint64_t over_budget() const { return over_budget_.load(std::memory_order_relaxed); }
  /// Replies that could not be written (each told to the RpcFaultHook).
  uint64_t write_failures() const { return write_failures_.load(std::memory_order_relaxed); }
  /// Clients answered through a writer of their own.
  size_t routed_clients() const { return routes_->routes(); }
  /// Reply readers in a client's reply partition, as the route thread last saw them.
  size_t client_readers() const { return routes_->client_readers(); }

  /// The requests waiting for a handler thread (kWorker with workers > 1 or a budget; none
  /// otherwise).
  struct Queue {
    size_t length = 0;           ///< now
    size_t max_last_minute = 0;  ///< the most waiting at once in the last 60 s (steady clock)
  };
  Queue Queued() const;

 private:
  RpcServer() : request_(S::RequestDescriptor()), reply_(S::ReplyDescriptor()), cache_(4096, 16) {}
  static void OnDataAvailable(dds_entity_t reader, void* arg);
  void ServeInline(dds_entity_t reader);
  void WorkerLoop();
  void PoolLoop();
  void HandleOne(const Request& request, Reply* reply);
  /// Handles a request taken by the worker thread and writes its reply.
  void Serve(std::unique_ptr<Sample<Request>> request);
  /// In kWorker mode with an admission check: answers `request` with its refusal and returns
  /// true when its writer `publication` may not send it.
  bool Refused(const Request& request, dds_instance_handle_t publication);
  /// Answers `request` with `status` (a refusal: not handled, not cached). Requires mutex_.
  void RefuseLocked(const Request& request, const Status& status);
  /// What `request` holds of the budget.
  static size_t BytesOf(const Request& request) {
    return sizeof(Request) + S::RequestBytes(request);
  }
  /// Writes `reply` to its requester. Requires mutex_ in kWorker mode (routes_); in kInline
  /// mode the listener is the only caller.
  void WriteReply(const Reply* reply) {
    const dds_return_t rc = dds_write(routes_->Writer(reply->client_id), reply);
    if (rc < 0) WriteFailed(reply->client_id, rc);
  }
  /// Counts and reports a reply that `dds_write` refused with `rc`. Off the serving path.
  void WriteFailed(uint64_t client_id, dds_return_t rc) {
    write_failures_.fetch_add(1, std::memory_order_relaxed);
    ReportRpcFault(RpcFaultKind::kReplyWrite, S::kReplyTopic, client_id,
                   FromDds(rc, "dds_write(reply)"));
  }

  using Key = std::pair<uint64_t, uint64_t>;  // (client_id, request_id)
  struct KeyHash {
    size_t operator()(const Key& k) const { return std::hash<uint64_t>()(k.first * 31 + k.second); }
  };

  Mode mode_ = Mode::kInline;
  Handler handler_;
  Admission<Request> admission_;
  RequestBudget* budget_ = nullptr;
  const RequestRouter* router_ = nullptr;
  Entity request_topic_;
  Entity reply_topic_;
  Entity writer_;
  Entity subscriber_;  // with an admission check: the request reader's, in its partitions
  Entity reader_;
  Entity read_condition_;
  Entity stop_condition_;
  Entity waitset_;
  std::unique_ptr<ReplyRoutes> routes_;  // kWorker: guarded by mutex_
  std::thread worker_;
  std::vector<std::thread> pool_;  // kWorker with workers > 1
  std::once_flag stopped_;
  Sample<Request> request_;  // kInline only
  Sample<Reply> reply_;      // kInline only
  // kWorker: the reply cache, the requests being handled and the pool's queue.
  mutable std::mutex mutex_;
  std::condition_variable queued_;
  ReplyCache<Reply> cache_;                             // guarded by mutex_
  std::unordered_set<Key, KeyHash> in_hand_;            // guarded by mutex_ (pool only)
  std::deque<std::unique_ptr<Sample<Request>>> queue_;  // guarded by mutex_
  bool stopping_ = false;                               // guarded by mutex_
  // The queue's largest length in each second, round robin: (second of the steady clock, most
  // queued then); guarded by mutex_.
  std::array<std::pair<int64_t, size_t>, 60> queue_peaks_{};
  void NotePeakLocked(size_t length);
  std::atomic<uint64_t> handled_{0};
  std::atomic<uint64_t> duplicates_{0};
  std::atomic<uint64_t> over_budget_{0};
  std::atomic<uint64_t> routed_away_{0};
  std::atomic<uint64_t> write_failures_{0};
  /// True (and counted) when the router gives `client` to another server.
  bool RoutedAway(uint64_t client) {
    if (router_ == nullptr || router_->Mine(client)) return false;
    routed_away_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
};

// ---- implementation ---------------------------------------------------------------------------

template <typename S>
StatusOr<std::unique_ptr<RpcServer<S>>> RpcServer<S>::Create(dds_entity_t participant, Mode mode,
                                                             Handler handler, size_t workers,
                                                             Admission<Request> admission,
                                                             RequestBudget* budget,
                                                             ThreadPriority worker_priority,
                                                             const RequestRouter* router) {
  if (workers == 0) return Status::InvalidArgument("an RpcServer needs at least one worker");
  if (!worker_priority.valid()) {
    return Status::InvalidArgument("an RpcServer's worker nice value is 0..19");
  }
  if (admission.admit && mode == Mode::kInline) {
    return Status::InvalidArgument("an RpcServer checks requests by role in kWorker mode only");
  }
  if (budget != nullptr && mode == Mode::kInline) {
    return Status::InvalidArgument(
        "an RpcServer bounds its requests in flight in kWorker mode only");
  }
  std::unique_ptr<RpcServer> s(new RpcServer());
  s->mode_ = mode;
  s->handler_ = std::move(handler);
  s->admission_ = std::move(admission);
  s->budget_ = budget;
  s->router_ = router;
  QosPtr qos = RequestReplyQos();
  TRAJLIB_ASSIGN_OR_RETURN(s->request_topic_,
                           MakeEntity(dds_create_topic(participant, S::RequestDescriptor(),
                                                       S::kRequestTopic, qos.get(), nullptr),
                                      "dds_create_topic(request)"));
  TRAJLIB_ASSIGN_OR_RETURN(s->reply_topic_,
                           MakeEntity(dds_create_topic(participant, S::ReplyDescriptor(),
                                                       S::kReplyTopic, qos.get(), nullptr),
                                      "dds_create_topic(reply)"));
  TRAJLIB_ASSIGN_OR_RETURN(
      s->writer_,
      MakeEntity(dds_create_writer(participant, s->reply_topic_.get(), qos.get(), nullptr),
                 "dds_create_writer(reply)"));
  TRAJLIB_ASSIGN_OR_RETURN(s->routes_, ReplyRoutes::Create(participant, s->reply_topic_.get(),
                                                           S::kReplyTopic, s->writer_.get()));
  if (mode == Mode::kInline) {
    dds_listener_t* listener = dds_create_listener(s.get());
    dds_lset_data_available(listener, &RpcServer::OnDataAvailable);
    dds_entity_t reader =
        dds_create_reader(participant, s->request_topic_.get(), qos.get(), listener);
    dds_delete_listener(listener);
    // The listener is attached from the reader's creation on: no request can slip past it.
    TRAJLIB_ASSIGN_OR_RETURN(s->reader_, MakeEntity(reader, "dds_create_reader(request)"));
    return s;
  }
  dds_entity_t subscriber = participant;
  if (s->admission_.admit) {
    QosPtr sub_qos(dds_create_qos());
    std::vector<const char*> partitions;
    for (const std::string& p : s->admission_.partitions) partitions.push_back(p.c_str());
    dds_qset_partition(sub_qos.get(), static_cast<uint32_t>(partitions.size()), partitions.data());
    TRAJLIB_ASSIGN_OR_RETURN(s->subscriber_,
                             MakeEntity(dds_create_subscriber(participant, sub_qos.get(), nullptr),
                                        "dds_create_subscriber(request)"));
    subscriber = s->subscriber_.get();
  }
  TRAJLIB_ASSIGN_OR_RETURN(
      s->reader_,
      MakeEntity(dds_create_reader(subscriber, s->request_topic_.get(), qos.get(), nullptr),
                 "dds_create_reader(request)"));
  TRAJLIB_ASSIGN_OR_RETURN(s->read_condition_,
                           MakeEntity(dds_create_readcondition(s->reader_.get(), DDS_ANY_STATE),
                                      "dds_create_readcondition"));
  TRAJLIB_ASSIGN_OR_RETURN(s->stop_condition_, MakeEntity(dds_create_guardcondition(participant),
                                                          "dds_create_guardcondition"));
  TRAJLIB_ASSIGN_OR_RETURN(s->waitset_,
                           MakeEntity(dds_create_waitset(participant), "dds_create_waitset"));
  TRAJLIB_RETURN_IF_ERROR(FromDds(
      dds_waitset_attach(s->waitset_.get(), s->read_condition_.get(), 0), "dds_waitset_attach"));
  TRAJLIB_RETURN_IF_ERROR(FromDds(
      dds_waitset_attach(s->waitset_.get(), s->stop_condition_.get(), 1), "dds_waitset_attach"));
  // With a budget, the worker thread only takes requests; handler threads answer them.
  if (workers > 1 || budget != nullptr) {
    for (size_t k = 0; k < workers; ++k) {
      s->pool_.emplace_back([srv = s.get(), worker_priority] {
        LowerThisThreadPriority(worker_priority);
        srv->PoolLoop();
      });
    }
  }
  s->worker_ = std::thread([srv = s.get(), worker_priority] {
    LowerThisThreadPriority(worker_priority);
    srv->WorkerLoop();
  });
  return s;
}

template <typename S>
void RpcServer<S>::Stop() {
  std::call_once(stopped_, [this] {
    if (worker_.joinable()) {
      (void)dds_set_guardcondition(stop_condition_.get(), true);
      worker_.join();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
      // Never started, so never applied nor acknowledged.
      for (const auto& request : queue_) {
        if (budget_ != nullptr) budget_->Release(BytesOf(**request));
      }
      queue_.clear();
    }
    queued_.notify_all();
    for (std::thread& t : pool_) t.join();
    // Deleting the reader waits for a listener call in progress.
    reader_.Reset();
  });
}

template <typename S>
void RpcServer<S>::HandleOne(const Request& request, Reply* reply) {
  reply->client_id = request.client_id;
  reply->request_id = request.request_id;
  rpc_internal::leave_unanswered = false;
  try {
    handler_(request, reply);
  } catch (const std::exception& e) {
    SetReplyStatus(reply, Status::Internal(std::string("unexpected exception: ") + e.what()));
  } catch (...) {
    SetReplyStatus(reply, Status::Internal("unexpected exception"));
  }
  reply->client_id = request.client_id;
  reply->request_id = request.request_id;
  handled_.fetch_add(1, std::memory_order_relaxed);
}

template <typename S>
void RpcServer<S>::OnDataAvailable(dds_entity_t reader, void* arg) {
  static_cast<RpcServer*>(arg)->ServeInline(reader);
}

template <typename S>
void RpcServer<S>::ServeInline(dds_entity_t reader) {
  for (;;) {
    void* buffers[1] = {request_.get()};
    dds_sample_info_t info;
    const dds_return_t n = dds_take(reader, buffers, &info, 1, 1);
    if (n <= 0) return;
    if (!info.valid_data) continue;
    if (RoutedAway(request_->client_id)) continue;
    HandleOne(*request_, reply_.get());
    // A failed write is the client's loss (counted and told); the server goes on.
    WriteReply(reply_.get());
  }
}

template <typename S>
void RpcServer<S>::WorkerLoop() {
  for (;;) {
    for (;;) {
      bool stop = false;
      if (dds_read_guardcondition(stop_condition_.get(), &stop) == 0 && stop) return;
      auto request = std::make_unique<Sample<Request>>(S::RequestDescriptor());
      void* buffers[1] = {request->get()};
      dds_sample_info_t info;
      const dds_return_t n = dds_take(read_condition_.get(), buffers, &info, 1, 1);
      if (n <= 0) break;
      if (!info.valid_data) continue;
      if (RoutedAway((*request)->client_id)) continue;
      if (Refused(**request, info.publication_handle)) continue;
      const Key key((*request)->client_id, (*request)->request_id);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (S::IsMutation(**request)) {
          if (const Reply* cached = cache_.Find(key.first, key.second)) {
            duplicates_.fetch_add(1, std::memory_order_relaxed);
            WriteReply(cached);
            continue;
          }
        }
        if (!pool_.empty()) {
          if (!in_hand_.insert(key).second) {
            duplicates_.fetch_add(1, std::memory_order_relaxed);  // its first copy answers it
            continue;
          }
          if (budget_ != nullptr && !budget_->TryAcquire(BytesOf(**request))) {
            in_hand_.erase(key);
            over_budget_.fetch_add(1, std::memory_order_relaxed);
            constexpr double kMiB = 1 << 20;
            char message[256];
            std::snprintf(message, sizeof message,
                          "the server holds %.1f MiB of requests in flight, at most %.0f MiB "
                          "(trajlib-server --max-request-mib): this request of %.1f MiB is "
                          "refused; send it again when earlier ones are answered",
                          static_cast<double>(budget_->held()) / kMiB,
                          static_cast<double>(budget_->max_bytes()) / kMiB,
                          static_cast<double>(BytesOf(**request)) / kMiB);
            RefuseLocked(**request, Status::ResourceExhausted(message));
            continue;
          }
          queue_.push_back(std::move(request));
          NotePeakLocked(queue_.size());
        }
      }
      if (pool_.empty()) {
        Serve(std::move(request));
      } else {
        queued_.notify_one();
      }
    }
    const dds_return_t rc = dds_waitset_wait(waitset_.get(), nullptr, 0, DDS_INFINITY);
    if (rc < 0) {
      // Nothing more is taken: this service is silent from now on. Not a stop, so say so.
      ReportRpcFault(RpcFaultKind::kWorker, S::kRequestTopic, 0,
                     FromDds(rc,
                             "dds_waitset_wait: the worker thread stops; requests of this "
                             "service are no longer answered"));
      return;
    }
  }
}

template <typename S>
bool RpcServer<S>::Refused(const Request& request, dds_instance_handle_t publication) {
  if (!admission_.admit) return false;
  const Status verdict = admission_.admit(request, RequestRole(reader_.get(), publication));
  if (verdict.ok()) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  if (admission_.refused) admission_.refused(verdict);  // counted before the client can see it
  RefuseLocked(request, verdict);
  return true;
}

template <typename S>
void RpcServer<S>::RefuseLocked(const Request& request, const Status& status) {
  Sample<Reply> reply(S::ReplyDescriptor());
  reply->client_id = request.client_id;
  reply->request_id = request.request_id;
  SetReplyStatus(reply.get(), status);
  WriteReply(reply.get());
}

template <typename S>
void RpcServer<S>::PoolLoop() {
  for (;;) {
    std::unique_ptr<Sample<Request>> request;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      queued_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      request = std::move(queue_.front());
      queue_.pop_front();
    }
    Serve(std::move(request));
  }
}

template <typename S>
void RpcServer<S>::NotePeakLocked(size_t length) {
  const int64_t second = std::chrono::duration_cast<std::chrono::seconds>(
                             std::chrono::steady_clock::now().time_since_epoch())
                             .count();
  auto& peak = queue_peaks_[static_cast<size_t>(second) % queue_peaks_.size()];
  if (peak.first != second) peak = {second, 0};
  peak.second = std::max(peak.second, length);
}

template <typename S>
typename RpcServer<S>::Queue RpcServer<S>::Queued() const {
  const int64_t second = std::chrono::duration_cast<std::chrono::seconds>(
                             std::chrono::steady_clock::now().time_since_epoch())
                             .count();
  std::lock_guard<std::mutex> lock(mutex_);
  Queue q;
  q.length = queue_.size();
  q.max_last_minute = q.length;
  for (const auto& [at, most] : queue_peaks_) {
    if (at > second - static_cast<int64_t>(queue_peaks_.size()) && at <= second) {
      q.max_last_minute = std::max(q.max_last_minute, most);
    }
  }
  return q;
}

template <typename S>
void RpcServer<S>::Serve(std::unique_ptr<Sample<Request>> request) {
  auto reply = std::make_unique<Sample<Reply>>(S::ReplyDescriptor());
  HandleOne(**request, reply->get());
  const Key key((*request)->client_id, (*request)->request_id);
  const bool mutation = S::IsMutation(**request);
  const size_t bytes = budget_ != nullptr ? BytesOf(**request) : 0;
  request.reset();  // its memory is given back before its share of the budget is
  if (budget_ != nullptr) budget_->Release(bytes);
  const bool unanswered = rpc_internal::leave_unanswered;
  rpc_internal::leave_unanswered = false;
  std::lock_guard<std::mutex> lock(mutex_);
  in_hand_.erase(key);
  if (unanswered) return;
  WriteReply(reply->get());
  if (mutation) cache_.Insert(key.first, key.second, std::move(reply));
}

}  // namespace trajlib::dds
