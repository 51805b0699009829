// The client half of trajlib's request/reply over DDS: one typed caller per service.
#pragma once

#include <dds/dds.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <thread>

#include "idl/dds/dds_status.h"
#include "idl/dds/entity.h"
#include "idl/dds/qos.h"
#include "idl/dds/reply_routes.h"
#include "idl/dds/security.h"
#include "idl/dds/server_announce.h"
#include "idl/dds/server_match.h"
#include "idl/status.h"

namespace trajlib::dds {

/// How long a call may take and how it retries.
struct CallOptions {
  /// The whole call, all attempts included.
  std::chrono::nanoseconds deadline = std::chrono::seconds(5);
  /// The first attempt waits this long for its reply before the request is sent again with the
  /// same request_id; each further attempt waits twice as long as the one before.
  std::chrono::nanoseconds first_attempt = std::chrono::milliseconds(200);
  /// The longest an attempt waits (0: no bound, each twice the one before). A long call that
  /// another server may have to take over (a batch transfer whose server died) is sent again
  /// at least this often.
  std::chrono::nanoseconds max_attempt = std::chrono::nanoseconds(0);
  /// After sending, poll for the reply this long (yielding the CPU between polls) before
  /// blocking in a waitset. Saves the thread wake-up on a fast reply at the cost of CPU; meant
  /// for a robot's control loop. 0: block at once.
  std::chrono::nanoseconds spin = std::chrono::nanoseconds(0);
};

/// A random, non-zero 64-bit client id ("random per client process", idl/README.md).
uint64_t RandomClientId();

/// Calls service S (see services.h) of a trajlib server.
///
/// Routing: the reply topic of this client carries a filter that admits only replies whose
/// client_id is this client's, so its reader never holds another client's replies (Cyclone
/// applies the filter before a sample enters the reader's history). replies_taken() and
/// foreign_replies() count what reached the reader, to measure that. The reader is in the
/// default partition and in ReplyPartition(client_id), where a trajlib server gives it a reply
/// writer of its own, so that other clients' replies do not even reach this process (see
/// reply_routes.h).
///
/// Retries: a call re-sends its request with the same request_id until a reply with that
/// request_id arrives or the deadline passes; the server applies a mutation once per
/// (client_id, request_id). Replies to earlier request_ids (late answers to retries) are
/// dropped.
///
/// One server: the client talks to one server participant, the one its endpoints matched in
/// WaitForServer, or (after a restart) the one that replaces it; a reply from another while
/// that one is still there fails the call with kFailedPrecondition naming both, and every later
/// call with it (ServerMatch). The check costs one comparison per reply taken.
///
/// Secured (UseSecurity): the requests of a service whose operations belong to different roles
/// (S::kByRole) are written in this process's RolePartition, the only one its permissions let
/// it write them in; the others' in the default partition, as without security.
///
/// Thread-compatible: one thread calls at a time. Several clients, each in its own thread,
/// may share a participant. Not movable (the topic filter points at it).
template <typename S>
class RpcClient {
 public:
  using Request = typename S::Request;
  using Reply = typename S::Reply;

  RpcClient(const RpcClient&) = delete;
  RpcClient& operator=(const RpcClient&) = delete;
  RpcClient(RpcClient&&) = delete;
  RpcClient& operator=(RpcClient&&) = delete;
  ~RpcClient() = default;

  /// Creates the topics, the request writer and the filtered reply reader on `participant`.
  /// `client_id` 0 picks a random one. `servers` (may be null; then a conflict names no store
  /// and servers of a shared store are not told apart) must outlive this client.
  static StatusOr<std::unique_ptr<RpcClient>> Create(dds_entity_t participant,
                                                     uint64_t client_id = 0,
                                                     const ServerDirectory* servers = nullptr);

  /// Waits until a server's request reader and reply writer are both matched, and then (up to
  /// 0.5 s more, within `timeout`) for the server's reply route to this client.
  /// kDeadlineExceeded when no server appears within `timeout`; kFailedPrecondition when the
  /// endpoints matched more than one server (ServerMatch::Connected).
  Status WaitForServer(std::chrono::nanoseconds timeout);

  /// Sends `*request` (its client_id and request_id are set here) and waits for the reply,
  /// which is taken into `*reply` (whose sequence buffers are reused or reallocated).
  /// Returns kDeadlineExceeded if no reply came in time; a DDS failure names the call. The
  /// server's verdict is in reply->status, not in the returned Status. kFailedPrecondition,
  /// naming both, when a reply came from another server than this client's (ServerMatch).
  Status Call(Request* request, Reply* reply, const CallOptions& options = {});

  uint64_t client_id() const { return client_id_; }
  /// Samples taken by this client's reply reader, its own and (never, if routing works) others'.
  uint64_t replies_taken() const { return replies_taken_; }
  /// Replies taken whose client_id was another client's.
  uint64_t foreign_replies() const { return foreign_replies_; }
  /// Replies to an earlier request_id, dropped.
  uint64_t stale_replies() const { return stale_replies_; }
  /// Requests sent again after an attempt timed out.
  uint64_t retries() const { return retries_; }
  /// When the server wrote the reply the last successful Call returned (its source timestamp,
  /// dds_time's clock): with dds_time() around the call it splits a round trip into the
  /// request and the server's work, and the reply's way back (bench-policy-query's tail).
  dds_time_t last_reply_written_at() const { return last_reply_written_at_; }
  /// The request_id the next Call sends: what a request in flight is named by elsewhere (the
  /// transfer service's control: its progress and cancel).
  uint64_t next_request_id() const { return next_request_id_ + 1; }

 private:
  explicit RpcClient(const ServerDirectory* servers) : match_(servers, S::kRequestTopic) {}
  static bool AcceptReply(const void* sample, void* arg) {
    return static_cast<const Reply*>(sample)->client_id ==
           static_cast<const RpcClient*>(arg)->client_id_;
  }

  uint64_t client_id_ = 0;
  uint64_t next_request_id_ = 0;
  uint64_t replies_taken_ = 0;
  uint64_t foreign_replies_ = 0;
  uint64_t stale_replies_ = 0;
  uint64_t retries_ = 0;
  dds_time_t last_reply_written_at_ = 0;
  ServerMatch match_;
  Entity request_topic_;
  Entity reply_topic_;
  Entity publisher_;  // kByRole services when secured: the request writer's, in the role partition
  Entity writer_;
  Entity subscriber_;
  Entity reader_;
  Entity read_condition_;
  Entity waitset_;
};

// ---- implementation ---------------------------------------------------------------------------

template <typename S>
StatusOr<std::unique_ptr<RpcClient<S>>> RpcClient<S>::Create(dds_entity_t participant,
                                                             uint64_t client_id,
                                                             const ServerDirectory* servers) {
  std::unique_ptr<RpcClient> c(new RpcClient(servers));
  c->client_id_ = client_id != 0 ? client_id : RandomClientId();
  // Request ids start at a random point so that a restarted process that happened to draw the
  // same client id is not mistaken for a retry.
  c->next_request_id_ = RandomClientId() >> 16;
  QosPtr qos = RequestReplyQos();
  TRAJLIB_ASSIGN_OR_RETURN(c->request_topic_,
                           MakeEntity(dds_create_topic(participant, S::RequestDescriptor(),
                                                       S::kRequestTopic, qos.get(), nullptr),
                                      std::string("dds_create_topic(") + S::kRequestTopic + ")"));
  TRAJLIB_ASSIGN_OR_RETURN(c->reply_topic_,
                           MakeEntity(dds_create_topic(participant, S::ReplyDescriptor(),
                                                       S::kReplyTopic, qos.get(), nullptr),
                                      "dds_create_topic(reply)"));
  dds_topic_filter filter{};
  filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
  filter.f.sample_arg = &RpcClient::AcceptReply;
  filter.arg = c.get();
  TRAJLIB_RETURN_IF_ERROR(FromDds(dds_set_topic_filter_extended(c->reply_topic_.get(), &filter),
                                  "dds_set_topic_filter_extended"));
  dds_entity_t publisher = participant;
  if (S::kByRole && !SecurityRole().empty()) {
    QosPtr pub_qos(dds_create_qos());
    const std::string role_partition = RolePartition(SecurityRole());
    const char* role_partitions[1] = {role_partition.c_str()};
    dds_qset_partition(pub_qos.get(), 1, role_partitions);
    TRAJLIB_ASSIGN_OR_RETURN(c->publisher_,
                             MakeEntity(dds_create_publisher(participant, pub_qos.get(), nullptr),
                                        "dds_create_publisher(request)"));
    publisher = c->publisher_.get();
  }
  TRAJLIB_ASSIGN_OR_RETURN(
      c->writer_,
      MakeEntity(dds_create_writer(publisher, c->request_topic_.get(), qos.get(), nullptr),
                 "dds_create_writer(request)"));
  // Partition is a subscriber's QoS: the reply reader gets a subscriber of its own.
  QosPtr sub_qos(dds_create_qos());
  const std::string partition = ReplyPartition(c->client_id_);
  const char* partitions[2] = {"", partition.c_str()};
  dds_qset_partition(sub_qos.get(), 2, partitions);
  TRAJLIB_ASSIGN_OR_RETURN(c->subscriber_,
                           MakeEntity(dds_create_subscriber(participant, sub_qos.get(), nullptr),
                                      "dds_create_subscriber(reply)"));
  TRAJLIB_ASSIGN_OR_RETURN(
      c->reader_,
      MakeEntity(dds_create_reader(c->subscriber_.get(), c->reply_topic_.get(), qos.get(), nullptr),
                 "dds_create_reader(reply)"));
  TRAJLIB_ASSIGN_OR_RETURN(c->read_condition_,
                           MakeEntity(dds_create_readcondition(c->reader_.get(), DDS_ANY_STATE),
                                      "dds_create_readcondition"));
  TRAJLIB_ASSIGN_OR_RETURN(c->waitset_,
                           MakeEntity(dds_create_waitset(participant), "dds_create_waitset"));
  TRAJLIB_RETURN_IF_ERROR(FromDds(
      dds_waitset_attach(c->waitset_.get(), c->read_condition_.get(), 0), "dds_waitset_attach"));
  return c;
}

template <typename S>
Status RpcClient<S>::WaitForServer(std::chrono::nanoseconds timeout) {
  TRAJLIB_RETURN_IF_ERROR(FromDds(
      dds_set_status_mask(writer_.get(), DDS_PUBLICATION_MATCHED_STATUS), "dds_set_status_mask"));
  TRAJLIB_RETURN_IF_ERROR(FromDds(
      dds_set_status_mask(reader_.get(), DDS_SUBSCRIPTION_MATCHED_STATUS), "dds_set_status_mask"));
  TRAJLIB_ASSIGN_OR_RETURN(
      Entity ws,
      MakeEntity(dds_create_waitset(dds_get_participant(writer_.get())), "dds_create_waitset"));
  TRAJLIB_RETURN_IF_ERROR(
      FromDds(dds_waitset_attach(ws.get(), writer_.get(), 1), "dds_waitset_attach"));
  TRAJLIB_RETURN_IF_ERROR(
      FromDds(dds_waitset_attach(ws.get(), reader_.get(), 2), "dds_waitset_attach"));
  const dds_time_t deadline = dds_time() + timeout.count();
  dds_time_t matched_at = 0;
  for (;;) {
    dds_publication_matched_status_t pub{};
    dds_subscription_matched_status_t sub{};
    TRAJLIB_RETURN_IF_ERROR(FromDds(dds_get_publication_matched_status(writer_.get(), &pub),
                                    "dds_get_publication_matched_status"));
    TRAJLIB_RETURN_IF_ERROR(FromDds(dds_get_subscription_matched_status(reader_.get(), &sub),
                                    "dds_get_subscription_matched_status"));
    const dds_time_t now = dds_time();
    if (pub.current_count > 0 && sub.current_count > 0) {
      // Matched. A trajlib server then gives this client a reply writer of its own within
      // milliseconds; wait a little for it so that the first replies do not go to every client
      // (a server that makes no routes costs this wait once).
      if (matched_at == 0) matched_at = now;
      if (HasOwnReplyRoute(reader_.get(), client_id_) || now >= deadline ||
          now - matched_at >= DDS_MSECS(500)) {
        return match_.Connected(writer_.get(), reader_.get());
      }
      dds_sleepfor(DDS_MSECS(1));
      continue;
    }
    if (now >= deadline) {
      return Status::DeadlineExceeded(std::string("no trajlib server answers on ") +
                                      S::kRequestTopic +
                                      " (is trajlib-server running on this "
                                      "DDS domain?)");
    }
    const dds_return_t rc = dds_waitset_wait_until(ws.get(), nullptr, 0, deadline);
    if (rc < 0) return FromDds(rc, "dds_waitset_wait_until");
  }
}

template <typename S>
Status RpcClient<S>::Call(Request* request, Reply* reply, const CallOptions& options) {
  if (!match_.conflict().ok()) return match_.conflict();
  request->client_id = client_id_;
  request->request_id = ++next_request_id_;
  const dds_time_t deadline = dds_time() + options.deadline.count();
  dds_duration_t attempt = options.first_attempt.count();
  for (bool first = true;; first = false) {
    if (!first) ++retries_;
    TRAJLIB_RETURN_IF_ERROR(FromDds(dds_write(writer_.get(), request), "dds_write(request)"));
    const dds_time_t attempt_end = std::min<dds_time_t>(deadline, dds_time() + attempt);
    const dds_time_t spin_end =
        std::min<dds_time_t>(attempt_end, dds_time() + options.spin.count());
    attempt *= 2;
    if (options.max_attempt.count() > 0) attempt = std::min(attempt, options.max_attempt.count());
    for (;;) {
      void* buffers[1] = {reply};
      dds_sample_info_t info;
      dds_return_t n = dds_take(read_condition_.get(), buffers, &info, 1, 1);
      if (n < 0) return FromDds(n, "dds_take(reply)");
      if (n == 1) {
        if (!info.valid_data) continue;
        ++replies_taken_;
        if (!match_.FromServer(reader_.get(), info.publication_handle)) return match_.conflict();
        if (reply->client_id != client_id_) {
          ++foreign_replies_;
          continue;
        }
        if (reply->request_id != request->request_id) {
          ++stale_replies_;
          continue;
        }
        last_reply_written_at_ = info.source_timestamp;
        return Status::Ok();
      }
      const dds_time_t now = dds_time();
      if (now >= attempt_end) break;
      if (now < spin_end) {
        std::this_thread::yield();
        continue;
      }
      const dds_return_t rc = dds_waitset_wait_until(waitset_.get(), nullptr, 0, attempt_end);
      if (rc < 0) return FromDds(rc, "dds_waitset_wait_until");
    }
    if (dds_time() >= deadline) {
      return Status::DeadlineExceeded(std::string("no reply on ") + S::kReplyTopic + " within " +
                                      std::to_string(options.deadline.count() / 1000000) + " ms");
    }
  }
}

}  // namespace trajlib::dds
