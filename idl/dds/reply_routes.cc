// Per-client reply writers (see reply_routes.h).
#include "idl/dds/reply_routes.h"

#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <utility>

#include "idl/dds/dds_status.h"
#include "idl/dds/qos.h"
#include "idl/dds/rpc_faults.h"

namespace trajlib::dds {
namespace {

constexpr std::string_view kPrefix = "trajlib.client.";

/// The client id of the first ReplyPartition among an endpoint's partitions; 0 if none.
uint64_t ClientIdOfEndpoint(const dds_builtintopic_endpoint_t& ep) {
  uint32_t np = 0;
  char** ps = nullptr;
  uint64_t client = 0;
  if (ep.qos != nullptr && dds_qget_partition(ep.qos, &np, &ps)) {
    for (uint32_t k = 0; k < np; ++k) {
      if (client == 0) client = ClientIdOfReplyPartition(ps[k]);
      dds_free(ps[k]);
    }
    dds_free(ps);
  }
  return client;
}

std::mutex hook_mutex;
UnroutedReadersHook unrouted_hook;  // guarded by hook_mutex

}  // namespace

void SetUnroutedReadersHook(UnroutedReadersHook hook) {
  std::lock_guard<std::mutex> lock(hook_mutex);
  unrouted_hook = std::move(hook);
}

std::string ReplyPartition(uint64_t client_id) {
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016" PRIx64, client_id);
  std::string name(kPrefix);
  name.append(hex, 16);
  return name;
}

uint64_t ClientIdOfReplyPartition(std::string_view partition) {
  if (partition.size() != kPrefix.size() + 16 || partition.substr(0, kPrefix.size()) != kPrefix) {
    return 0;
  }
  uint64_t id = 0;
  for (const char c : partition.substr(kPrefix.size())) {
    uint64_t digit = 0;
    if (c >= '0' && c <= '9') {
      digit = static_cast<uint64_t>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      digit = static_cast<uint64_t>(c - 'a' + 10);
    } else {
      return 0;
    }
    id = id << 4 | digit;
  }
  return id;
}

bool HasOwnReplyRoute(dds_entity_t reply_reader, uint64_t client_id) {
  dds_instance_handle_t writers[64];
  const dds_return_t n = dds_get_matched_publications(reply_reader, writers, 64);
  for (dds_return_t i = 0; i < n && i < 64; ++i) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reply_reader, writers[i]);
    if (ep == nullptr) continue;
    const bool own = ClientIdOfEndpoint(*ep) == client_id;
    dds_builtintopic_free_endpoint(ep);
    if (own) return true;
  }
  return false;
}

StatusOr<std::unique_ptr<ReplyRoutes>> ReplyRoutes::Create(dds_entity_t participant,
                                                           dds_entity_t reply_topic,
                                                           std::string topic_name,
                                                           dds_entity_t shared_writer,
                                                           size_t max_routes) {
  std::unique_ptr<ReplyRoutes> r(new ReplyRoutes());
  r->participant_ = participant;
  r->reply_topic_ = reply_topic;
  r->topic_name_ = std::move(topic_name);
  r->shared_writer_ = shared_writer;
  r->max_routes_ = max_routes;
  r->routes_.reserve(64);
  {
    std::lock_guard<std::mutex> lock(hook_mutex);
    r->unrouted_hook_ = unrouted_hook;
  }
  TRAJLIB_ASSIGN_OR_RETURN(
      r->builtin_reader_,
      MakeEntity(
          dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
          "dds_create_reader(DCPSSubscription)"));
  TRAJLIB_ASSIGN_OR_RETURN(
      r->read_condition_,
      MakeEntity(dds_create_readcondition(r->builtin_reader_.get(), DDS_ANY_STATE),
                 "dds_create_readcondition(DCPSSubscription)"));
  TRAJLIB_ASSIGN_OR_RETURN(r->stop_condition_, MakeEntity(dds_create_guardcondition(participant),
                                                          "dds_create_guardcondition"));
  TRAJLIB_ASSIGN_OR_RETURN(r->waitset_,
                           MakeEntity(dds_create_waitset(participant), "dds_create_waitset"));
  TRAJLIB_RETURN_IF_ERROR(FromDds(
      dds_waitset_attach(r->waitset_.get(), r->read_condition_.get(), 0), "dds_waitset_attach"));
  TRAJLIB_RETURN_IF_ERROR(FromDds(
      dds_waitset_attach(r->waitset_.get(), r->stop_condition_.get(), 1), "dds_waitset_attach"));
  r->thread_ = std::thread([p = r.get()] { p->Loop(); });
  return r;
}

ReplyRoutes::~ReplyRoutes() {
  if (thread_.joinable()) {
    (void)dds_set_guardcondition(stop_condition_.get(), true);
    thread_.join();
  }
  // The serving thread has stopped (its RpcServer stops before destroying this); the Route
  // and retired_ publishers delete their writers.
}

void ReplyRoutes::TakeUpdates() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    taken_.swap(updates_);
    applied_ = published_;
    pending_.store(false, std::memory_order_relaxed);
  }
  for (const Update& u : taken_) {
    if (u.writer != 0) {
      routes_[u.client] = u.writer;
    } else {
      routes_.erase(u.client);
    }
  }
  taken_.clear();
  routes_size_.store(routes_.size(), std::memory_order_relaxed);
}

void ReplyRoutes::Publish(Update update) {
  std::lock_guard<std::mutex> lock(mu_);
  updates_.push_back(update);
  ++published_;
  pending_.store(true, std::memory_order_release);
}

void ReplyRoutes::Loop() {
  for (;;) {
    bool stop = false;
    if (dds_read_guardcondition(stop_condition_.get(), &stop) == 0 && stop) return;
    OnSubscriptions();
    CheckMatches();
    // Poll quickly while a fresh writer waits for its match; otherwise wake on discovery.
    bool waiting = false;
    const int64_t now = dds_time();
    for (const auto& [client, route] : by_client_) {
      waiting |= route.writer > 0 && !route.published && now - route.created_ns < DDS_SECS(10);
    }
    const dds_return_t rc =
        dds_waitset_wait(waitset_.get(), nullptr, 0, waiting ? DDS_MSECS(1) : DDS_SECS(1));
    if (rc >= 0) {
      wait_failed_ = false;
      continue;
    }
    // Not a busy loop: look again in a second (new clients get no route meanwhile), stopping
    // within 0.1 s when told to.
    if (!wait_failed_) {
      wait_failed_ = true;
      ReportRpcFault(RpcFaultKind::kRoute, topic_name_, 0,
                     FromDds(rc, "dds_waitset_wait: reply routes are looked for once a second"));
    }
    for (int k = 0; k < 10 && !(dds_read_guardcondition(stop_condition_.get(), &stop) == 0 && stop);
         ++k) {
      dds_sleepfor(DDS_MSECS(100));
    }
  }
}

void ReplyRoutes::OnSubscriptions() {
  constexpr int kBatch = 16;
  for (;;) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n =
        dds_take(builtin_reader_.get(), samples, infos, kBatch, static_cast<uint32_t>(kBatch));
    if (n <= 0) return;
    for (dds_return_t i = 0; i < n; ++i) {
      const dds_sample_info_t& info = infos[i];
      if (info.instance_state != DDS_IST_ALIVE) {
        if (unrouted_.erase(info.instance_handle) > 0) {
          unrouted_size_.store(unrouted_.size(), std::memory_order_relaxed);
        } else {
          RemoveReader(info.instance_handle);
        }
        continue;
      }
      if (!info.valid_data || client_of_.count(info.instance_handle) > 0) continue;
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      if (ep->topic_name == nullptr || topic_name_ != ep->topic_name) continue;
      const uint64_t client = ClientIdOfEndpoint(*ep);
      if (client == 0) {
        NoteUnrouted(info.instance_handle);
        continue;
      }
      AddReader(info.instance_handle, client);
    }
    (void)dds_return_loan(builtin_reader_.get(), samples, n);
  }
}

void ReplyRoutes::AddReader(dds_instance_handle_t reader, uint64_t client) {
  Route& route = by_client_[client];
  ++route.readers;  // a writer the client has, in its partition, matches this reader too
  client_of_.emplace(reader, client);
  client_readers_size_.store(client_of_.size(), std::memory_order_relaxed);
  if (route.writer <= 0) MakeWriter(client, &route);
}

void ReplyRoutes::MakeWriter(uint64_t client, Route* route) {
  if (writers_ >= max_routes_) {
    if (!route->told) {
      route->told = true;
      ReportRpcFault(RpcFaultKind::kRoute, topic_name_, client,
                     Status::ResourceExhausted(
                         "more than " + std::to_string(max_routes_) +
                         " clients have reply routes: this one is answered through the shared "
                         "writer, to every reader in the default partition, until one goes"));
    }
    return;
  }
  QosPtr pub_qos(dds_create_qos());
  const std::string partition = ReplyPartition(client);
  dds_qset_partition1(pub_qos.get(), partition.c_str());
  Entity publisher(dds_create_publisher(participant_, pub_qos.get(), nullptr));
  dds_entity_t writer = publisher.get();
  if (publisher.valid()) {
    writer = dds_create_writer(publisher.get(), reply_topic_, RequestReplyQos().get(), nullptr);
  }
  if (writer <= 0) {  // tried again on the next pass of the route thread; told once
    if (!route->told) {
      route->told = true;
      ReportRpcFault(RpcFaultKind::kRoute, topic_name_, client,
                     FromDds(writer, "dds_create_publisher/writer(reply route)"));
    }
    return;
  }
  route->publisher = std::move(publisher);
  route->writer = writer;
  route->created_ns = dds_time();
  ++writers_;
}

void ReplyRoutes::RemoveReader(dds_instance_handle_t reader) {
  const auto of = client_of_.find(reader);
  if (of == client_of_.end()) return;
  const uint64_t client = of->second;
  client_of_.erase(of);
  client_readers_size_.store(client_of_.size(), std::memory_order_relaxed);
  const auto it = by_client_.find(client);
  if (it == by_client_.end() || --it->second.readers > 0) return;
  // The client's last reader is gone: drop its route (the writer goes once the serving thread
  // knows).
  if (it->second.writer > 0) --writers_;
  if (it->second.published) {
    Publish({client, 0});
    std::lock_guard<std::mutex> lock(mu_);
    retired_.emplace_back(published_, std::move(it->second.publisher));
  }
  by_client_.erase(it);
}

void ReplyRoutes::NoteUnrouted(dds_instance_handle_t reader) {
  if (!unrouted_.insert(reader).second) return;
  unrouted_size_.store(unrouted_.size(), std::memory_order_relaxed);
  if (unrouted_.size() <= unrouted_told_) return;
  unrouted_told_ = 2 * unrouted_.size();
  if (unrouted_hook_) unrouted_hook_(topic_name_, unrouted_.size());
}

void ReplyRoutes::CheckMatches() {
  for (auto& [client, route] : by_client_) {
    if (route.published) continue;
    if (route.writer <= 0) {
      MakeWriter(client, &route);  // a route went, or the last try failed
      if (route.writer <= 0) continue;
    }
    dds_publication_matched_status_t st{};
    if (dds_get_publication_matched_status(route.writer, &st) == 0 && st.current_count > 0) {
      Publish({client, route.writer});
      route.published = true;
    }
  }
  std::vector<Entity> done;  // deleted outside the lock: a writer's deletion may linger
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [number, publisher] : retired_) {
      if (number <= applied_) done.push_back(std::move(publisher));
    }
    std::erase_if(retired_, [](const auto& r) { return !r.second.valid(); });
  }
}

}  // namespace trajlib::dds
