// Typed calls to a trajlib server over DDS.
#include "clients/common/client.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "idl/dds/participant.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/server_announce.h"
#include "idl/dds/services.h"

namespace trajlib::client {
namespace {

using dds::AssignSequence;
using dds::ParsePayload;
using dds::RpcClient;
using dds::Sample;
using dds::SetPayload;

Status CheckName(std::string_view name) {
  if (name.empty()) return Status::InvalidArgument("library name is empty");
  if (name.size() > dds::kMaxNameBytes) {
    return Status::InvalidArgument("library name has " + std::to_string(name.size()) +
                                   " bytes; at most " + std::to_string(dds::kMaxNameBytes));
  }
  return Status::Ok();
}

Status CheckState(std::span<const double> state) {
  if (state.size() > dds::kMaxStateNumbers) {
    return Status::InvalidArgument("a state has at most " + std::to_string(dds::kMaxStateNumbers) +
                                   " numbers");
  }
  return Status::Ok();
}

/// The deadline and re-sends of a call of a service that retries as `kind` (service_traits.h).
/// `work`: how long the server is asked to work on the request, when known (kPlanning).
dds::CallOptions CallTiming(dds::RetryKind kind, const ClientOptions& options,
                            std::chrono::nanoseconds work) {
  dds::CallOptions call;
  call.deadline = options.call_timeout;
  call.first_attempt = options.first_attempt;
  switch (kind) {
    case dds::RetryKind::kStandard:
      break;
    case dds::RetryKind::kHotPath:
      call.spin = options.policy_spin;
      if (options.policy_timeout.count() > 0) call.deadline = options.policy_timeout;
      if (options.policy_first_attempt.count() > 0) {
        call.first_attempt = options.policy_first_attempt;
      }
      break;
    case dds::RetryKind::kBulk:
      // Imports, exports and adds carry up to 64 MiB and take the server seconds: a copy sent
      // while it works is dropped there, but is still copied across and held.
      call.first_attempt = std::max(call.first_attempt, call.deadline / 2);
      break;
    case dds::RetryKind::kPlanning:
      // Planning takes long: wait for it instead of re-sending the request every attempt.
      call.deadline = work.count() > 0 ? work + options.call_timeout : options.grow_timeout;
      call.first_attempt = call.deadline / 2;
      break;
  }
  return call;
}

/// A call sent again at least every `resend` (0: as it was timed).
void ResendAtLeastEvery(std::chrono::nanoseconds resend, dds::CallOptions* call) {
  if (resend.count() <= 0) return;
  call->first_attempt = std::min(call->first_attempt, resend);
  call->max_attempt = resend;
}

template <typename Reply>
Status ReplyStatus(const Reply& rep) {
  if (rep.status == 0) return Status::Ok();
  return Status(static_cast<StatusCode>(rep.status), std::string(dds::ViewString(rep.error)));
}

int32_t RobotToWire(records::Robot robot) {
  switch (robot) {
    case records::ROBOT_MAZE:
      return trajlib_RobotMaze;
    case records::ROBOT_DOG:
      return trajlib_RobotDog;
    default:
      return 0;
  }
}

}  // namespace

struct Client::Impl {
  ClientOptions options;
  uint64_t client_id = 0;
  dds::Entity participant;
  // The servers' announcements, for ListServers and for the RpcClients' one-server check; before
  // the RpcClients, so that it outlives them.
  std::unique_ptr<dds::ServerDirectory> servers;
  std::unique_ptr<RpcClient<dds::PolicyService>> policy;
  std::unique_ptr<RpcClient<dds::StatusService>> status;
  std::unique_ptr<RpcClient<dds::LibraryService>> library;
  std::unique_ptr<RpcClient<dds::TrajectoriesService>> trajectories;
  std::unique_ptr<RpcClient<dds::FeedbackService>> feedback;
  std::unique_ptr<RpcClient<dds::GrowService>> grow;
  std::unique_ptr<RpcClient<dds::TerrainService>> terrain;
  std::unique_ptr<RpcClient<dds::FootstepService>> footstep;
  std::unique_ptr<RpcClient<dds::TransferService>> transfer;
  std::unique_ptr<RpcClient<dds::TransferControlService>> transfer_control;
  std::unique_ptr<RpcClient<dds::StoreService>> store;
  // The policy query's samples, kept between calls so that their sequences keep their storage.
  std::unique_ptr<Sample<trajlib_PolicyRequest>> policy_request;
  std::unique_ptr<Sample<trajlib_PolicyReply>> policy_reply;

  template <typename S>
  StatusOr<RpcClient<S>*> Endpoint(std::unique_ptr<RpcClient<S>>* slot) {
    if (*slot == nullptr) {
      TRAJLIB_ASSIGN_OR_RETURN(auto c,
                               RpcClient<S>::Create(participant.get(), client_id, servers.get()));
      if (options.on_server_wait) options.on_server_wait(true);
      const Status waited = c->WaitForServer(options.connect_timeout);
      if (options.on_server_wait) options.on_server_wait(false);
      TRAJLIB_RETURN_IF_ERROR(waited);
      *slot = std::move(c);
    }
    return slot->get();
  }

  /// Timed as S's RetryKind says (CallTiming). `work`: how long the server is asked to work on
  /// the request (a footstep plan's time limit), when known; for a planning service the
  /// deadline is that plus call_timeout. `resend` (0: as the RetryKind says): the request is
  /// sent again at least this often.
  template <typename S>
  Status Call(std::unique_ptr<RpcClient<S>>* slot, typename S::Request* req, typename S::Reply* rep,
              std::chrono::nanoseconds work = {}, std::chrono::nanoseconds resend = {}) {
    TRAJLIB_ASSIGN_OR_RETURN(RpcClient<S> * c, Endpoint(slot));
    dds::CallOptions call = CallTiming(S::kRetry, options, work);
    ResendAtLeastEvery(resend, &call);
    TRAJLIB_RETURN_IF_ERROR(c->Call(req, rep, call));
    return ReplyStatus(*rep);
  }

  /// A transfer service call, watched as `watch` says (TransferWatch) by a thread of its own
  /// that talks to the control service while this thread waits for the reply. `what` names the
  /// payload's record in the error when it does not parse; `work` as Call's (0: grow_timeout).
  template <typename Record>
  StatusOr<Record> TransferCall(trajlib_TransferRequest* req, const TransferWatch& watch,
                                const char* what, std::chrono::nanoseconds work = {},
                                std::chrono::nanoseconds resend = {}) {
    Sample<trajlib_TransferReply> rep(&trajlib_TransferReply_desc);
    TRAJLIB_ASSIGN_OR_RETURN(RpcClient<dds::TransferService> * c, Endpoint(&transfer));
    const bool watched = watch.progress || watch.cancel != nullptr;
    RpcClient<dds::TransferControlService>* control = nullptr;
    if (watched) {
      TRAJLIB_ASSIGN_OR_RETURN(control, Endpoint(&transfer_control));
    }
    const uint64_t request_id = c->next_request_id();
    std::mutex mutex;
    std::condition_variable wake;
    bool finished = false;
    std::thread watcher;
    if (watched) {
      watcher = std::thread([&, control, request_id] {
        Sample<trajlib_TransferControlRequest> creq(&trajlib_TransferControlRequest_desc);
        Sample<trajlib_TransferControlReply> crep(&trajlib_TransferControlReply_desc);
        dds::CallOptions timing;
        timing.deadline = std::max(std::chrono::nanoseconds(watch.interval) * 4,
                                   std::chrono::nanoseconds(std::chrono::seconds(1)));
        timing.first_attempt = timing.deadline / 2;
        bool cancel_sent = false;
        std::unique_lock<std::mutex> lock(mutex);
        while (!wake.wait_for(lock, watch.interval, [&] { return finished; })) {
          lock.unlock();
          const bool cancel = watch.cancel != nullptr &&
                              watch.cancel->load(std::memory_order_relaxed) && !cancel_sent;
          creq->op = cancel ? trajlib_TransferControlCancel : trajlib_TransferControlProgress;
          creq->transfer_request_id = request_id;
          if (cancel || watch.progress) {
            const bool answered =
                control->Call(creq.get(), crep.get(), timing).ok() && crep->status == 0;
            if (cancel && answered) cancel_sent = true;
            if (answered && crep->running && watch.progress) {
              TransferProgress p{std::string(dds::ViewString(crep->stage)), crep->done,
                                 crep->total};
              records::TransferJobList one;
              if (ParsePayload(crep->payload, &one) && one.jobs_size() == 1) {
                p.terrains_done = one.jobs(0).terrains_done();
                p.terrains_total = one.jobs(0).terrains_total();
                p.steps_matched = one.jobs(0).steps_matched();
              }
              watch.progress(p);
            }
          }
          lock.lock();
        }
      });
    }
    dds::CallOptions call = CallTiming(dds::TransferService::kRetry, options, work);
    ResendAtLeastEvery(resend, &call);
    Status st = c->Call(req, rep.get(), call);
    if (watched) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        finished = true;
      }
      wake.notify_all();
      watcher.join();
    }
    TRAJLIB_RETURN_IF_ERROR(st);
    TRAJLIB_RETURN_IF_ERROR(ReplyStatus(*rep));
    Record record;
    if (!ParsePayload(rep->payload, &record)) {
      return Status::DataLoss(std::string("unreadable ") + what);
    }
    return record;
  }

  Status LibraryCall(Sample<trajlib_LibraryRequest>* req, Sample<trajlib_LibraryReply>* rep) {
    return Call(&library, req->get(), rep->get());
  }

  /// A library op that takes a name and answers with a record in the payload (get, export,
  /// trajectories). `what` names the record in the error when the payload does not parse.
  template <typename Record>
  StatusOr<Record> ReadLibraryRecord(int32_t op, std::string_view name, const char* what) {
    TRAJLIB_RETURN_IF_ERROR(CheckName(name));
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->op = op;
    dds::CopyString(req->name, name);
    TRAJLIB_RETURN_IF_ERROR(LibraryCall(&req, &rep));
    Record record;
    if (!ParsePayload(rep->payload, &record))
      return Status::DataLoss(std::string("unreadable ") + what);
    return record;
  }
};

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Client::~Client() = default;

StatusOr<std::unique_ptr<Client>> Client::Connect(const ClientOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->client_id = dds::RandomClientId();
  TRAJLIB_ASSIGN_OR_RETURN(impl->participant, dds::CreateParticipant(options.domain));
  TRAJLIB_ASSIGN_OR_RETURN(impl->servers, dds::ServerDirectory::Create(impl->participant.get()));
  return std::unique_ptr<Client>(new Client(std::move(impl)));
}

uint64_t Client::client_id() const { return impl_->client_id; }

Client::PolicyCounters Client::policy_counters() const {
  PolicyCounters c;
  if (impl_->policy != nullptr) {
    c.replies_taken = impl_->policy->replies_taken();
    c.stale_replies = impl_->policy->stale_replies();
    c.retries = impl_->policy->retries();
  }
  return c;
}

StatusOr<ServerStatus> Client::GetStatus() {
  Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->status, req.get(), rep.get()));
  ServerStatus s;
  s.server_version = std::string(dds::ViewString(rep->server_version));
  s.libraries = rep->libraries;
  s.uptime_s = rep->uptime_s;
  s.policy_queries = rep->policy_queries;
  s.store = std::string(dds::ViewString(rep->store));
  s.server_id = rep->server_id;
  if (rep->metrics._length > 0) {
    if (!ParsePayload(rep->metrics, &s.metrics)) {
      return Status::DataLoss("the status reply's metrics do not parse");
    }
    s.has_metrics = true;
  }
  return s;
}

StatusOr<std::vector<AnnouncedServer>> Client::ListServers() {
  const dds_time_t first_deadline = dds_time() + impl_->options.connect_timeout.count();
  // Waiting for the first announcement is waiting for a server: say so while it lasts.
  const auto& on_wait = impl_->options.on_server_wait;
  if (on_wait) on_wait(true);
  struct WaitEnd {
    const std::function<void(bool)>& on_wait;
    ~WaitEnd() {
      if (on_wait) on_wait(false);
    }
  } wait_end{on_wait};
  std::vector<dds::ServerInfo> heard;
  dds_time_t settled_at = first_deadline;
  for (;;) {
    TRAJLIB_ASSIGN_OR_RETURN(std::vector<dds::ServerInfo> now_heard, impl_->servers->Servers());
    const dds_time_t now = dds_time();
    const bool news = now_heard.size() != heard.size() ||
                      !std::equal(heard.begin(), heard.end(), now_heard.begin(),
                                  [](const dds::ServerInfo& a, const dds::ServerInfo& b) {
                                    return a.id == b.id && a.listening == b.listening;
                                  });
    if (news) {
      heard = std::move(now_heard);
      if (!heard.empty()) settled_at = now + DDS_MSECS(kServersSettleMs);
    }
    // A server still listening decides within a second whether it goes on: wait for that.
    const bool deciding = std::any_of(heard.begin(), heard.end(),
                                      [](const dds::ServerInfo& h) { return h.listening; });
    const dds_time_t until = heard.empty() || deciding ? first_deadline : settled_at;
    if (now >= until) break;
    TRAJLIB_RETURN_IF_ERROR(impl_->servers->WaitForNews(until));
  }
  if (heard.empty()) {
    return Status::DeadlineExceeded("no trajlib server announces itself on DDS domain " +
                                    std::to_string(impl_->options.domain) +
                                    " (is trajlib-server running on this DDS domain?)");
  }
  const int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
  std::vector<AnnouncedServer> servers;
  for (const dds::ServerInfo& h : heard) {
    AnnouncedServer a;
    a.id = h.id;
    a.store = h.store;
    a.host = h.host;
    a.pid = h.pid;
    a.version = h.version;
    a.uptime_s = std::max<double>(0, static_cast<double>(now_ns - h.started_at_ns) * 1e-9);
    a.shared_store = h.shared_store;
    a.listening = h.listening;
    servers.push_back(std::move(a));
  }
  return servers;
}

StatusOr<std::vector<records::LibrarySummary>> Client::ListLibraries() {
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryList;
  TRAJLIB_RETURN_IF_ERROR(impl_->LibraryCall(&req, &rep));
  records::LibraryList list;
  if (!ParsePayload(rep->payload, &list)) return Status::DataLoss("unreadable library list");
  return std::vector<records::LibrarySummary>(list.libraries().begin(), list.libraries().end());
}

StatusOr<records::LibrarySummary> Client::GetLibrary(std::string_view name) {
  return impl_->ReadLibraryRecord<records::LibrarySummary>(trajlib_LibraryGet, name,
                                                           "library summary");
}

StatusOr<uint64_t> Client::CreateLibrary(const records::Library& library) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library.name()));
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryCreate;
  dds::CopyString(req->name, library.name());
  req->robot = RobotToWire(library.robot());
  if (!dds::CopyString(req->kind, library.kind()) ||
      !dds::CopyString(req->environment_id, library.environment_id()) ||
      !dds::CopyString(req->description, library.description())) {
    return Status::InvalidArgument("kind, environment id or description is too long");
  }
  if (library.metric().weights_size() > static_cast<int>(dds::LibraryService::kMaxWeights)) {
    return Status::InvalidArgument("too many weights");
  }
  AssignSequence(req->weights, library.metric().weights().data(),
                 static_cast<uint32_t>(library.metric().weights_size()));
  req->group_size = library.metric().group_size();
  if (!library.environment().empty() || library.has_tracking()) {
    records::Library extra;
    extra.set_environment(library.environment());
    if (library.has_tracking()) *extra.mutable_tracking() = library.tracking();
    TRAJLIB_RETURN_IF_ERROR(SetPayload(extra, &req->payload));
  }
  TRAJLIB_RETURN_IF_ERROR(impl_->LibraryCall(&req, &rep));
  return rep->version;
}

Status Client::DeleteLibrary(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(name));
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryDelete;
  dds::CopyString(req->name, name);
  return impl_->LibraryCall(&req, &rep);
}

StatusOr<uint64_t> Client::ImportLibrary(const records::LibraryFile& file, bool replace) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(file.library().name()));
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryImport;
  dds::CopyString(req->name, file.library().name());
  req->robot = RobotToWire(file.library().robot());
  req->replace = replace;
  TRAJLIB_RETURN_IF_ERROR(SetPayload(file, &req->payload));
  TRAJLIB_RETURN_IF_ERROR(impl_->LibraryCall(&req, &rep));
  return rep->version;
}

StatusOr<records::LibraryFile> Client::ExportLibrary(std::string_view name) {
  return impl_->ReadLibraryRecord<records::LibraryFile>(trajlib_LibraryExport, name,
                                                        "library file");
}

StatusOr<records::TrajectoryCatalog> Client::ListTrajectories(std::string_view name) {
  return impl_->ReadLibraryRecord<records::TrajectoryCatalog>(trajlib_LibraryTrajectories, name,
                                                              "trajectory catalog");
}

StatusOr<DemonstrationResult> Client::AddDemonstration(std::string_view library,
                                                       std::string_view terrain,
                                                       const records::Recording& recording,
                                                       bool whole) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  if (terrain.empty() || terrain.size() > dds::kMaxNameBytes) {
    return Status::InvalidArgument("a terrain name has 1 to " + std::to_string(dds::kMaxNameBytes) +
                                   " bytes");
  }
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryAddDemonstration;
  dds::CopyString(req->name, library);
  dds::CopyString(req->environment_id, terrain);
  req->whole = whole;
  TRAJLIB_RETURN_IF_ERROR(SetPayload(recording, &req->payload));
  TRAJLIB_RETURN_IF_ERROR(impl_->LibraryCall(&req, &rep));
  DemonstrationResult r;
  r.version = rep->version;
  if (!ParsePayload(rep->payload, &r.added)) {
    return Status::DataLoss("unreadable answer to a demonstration");
  }
  return r;
}

StatusOr<AddResult> Client::AddTrajectories(std::string_view library,
                                            const std::vector<records::Trajectory>& trajectories) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  Sample<trajlib_AddTrajectoriesRequest> req(&trajlib_AddTrajectoriesRequest_desc);
  Sample<trajlib_AddTrajectoriesReply> rep(&trajlib_AddTrajectoriesReply_desc);
  dds::CopyString(req->library, library);
  records::TrajectoryList list;
  for (const records::Trajectory& t : trajectories) *list.add_trajectories() = t;
  TRAJLIB_RETURN_IF_ERROR(SetPayload(list, &req->trajectories));
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->trajectories, req.get(), rep.get()));
  AddResult r;
  r.version = rep->version;
  r.ids.assign(rep->ids._buffer, rep->ids._buffer + rep->ids._length);
  return r;
}

StatusOr<uint32_t> Client::Feedback(std::string_view library, std::span<const uint64_t> segments,
                                    Outcome outcome, double discount_step) {
  TRAJLIB_ASSIGN_OR_RETURN(FeedbackResult r,
                           Feedback(library, segments, outcome, {}, discount_step));
  return r.updated;
}

StatusOr<FeedbackResult> Client::Feedback(std::string_view library,
                                          std::span<const uint64_t> segments, Outcome outcome,
                                          std::span<const double> observations,
                                          double discount_step) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  if (segments.size() > dds::FeedbackService::kMaxSegments) {
    return Status::InvalidArgument("at most " + std::to_string(dds::FeedbackService::kMaxSegments) +
                                   " segments");
  }
  if (observations.size() > kMaxFeedbackObservationNumbers) {
    return Status::InvalidArgument("at most " + std::to_string(kMaxFeedbackObservationNumbers) +
                                   " observation numbers per feedback request");
  }
  Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
  dds::CopyString(req->library, library);
  AssignSequence(req->segments, segments.data(), static_cast<uint32_t>(segments.size()));
  AssignSequence(req->observations, observations.data(),
                 static_cast<uint32_t>(observations.size()));
  req->outcome = static_cast<int32_t>(outcome);
  req->discount_step = discount_step;
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->feedback, req.get(), rep.get()));
  FeedbackResult r;
  r.version = rep->version;
  r.updated = rep->updated;
  r.observed = rep->observed;
  r.observations = rep->observations;
  return r;
}

StatusOr<GrowResult> Client::Grow(std::string_view library, GrowMode mode,
                                  std::span<const double> states, uint32_t extra, uint64_t seed,
                                  double time_limit_s, bool model_update) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  if (states.size() > dds::GrowService::kMaxStateNumbers) {
    return Status::InvalidArgument(
        "at most " + std::to_string(dds::GrowService::kMaxStates) + " states (" +
        std::to_string(dds::GrowService::kMaxStateNumbers) + " numbers)");
  }
  Sample<trajlib_GrowRequest> req(&trajlib_GrowRequest_desc);
  Sample<trajlib_GrowReply> rep(&trajlib_GrowReply_desc);
  dds::CopyString(req->library, library);
  req->mode = static_cast<int32_t>(mode);
  AssignSequence(req->states, states.data(), static_cast<uint32_t>(states.size()));
  req->extra = extra;
  req->seed = seed;
  req->time_limit_s = time_limit_s;
  req->model_update = model_update;
  // Sent again every kBatchResend while it is planned: a copy reaching the server that has it is
  // dropped there (it is in hand), one reaching another server of a shared store after the
  // first died joins its work there (taken over after its lease) and is answered.
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->grow, req.get(), rep.get(), {}, kBatchResend));
  GrowResult r;
  r.version = rep->version;
  r.added = rep->added;
  r.tried = rep->tried;
  r.planner_status = std::string(dds::ViewString(rep->planner_status));
  r.pairs = rep->pairs;
  r.planning_s = rep->planning_s;
  r.model_observations = rep->model_observations;
  r.model_steps = rep->model_steps;
  return r;
}

StatusOr<double> Client::PenalizeRepeated(std::string_view library, uint64_t segment,
                                          std::span<const double> state) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  TRAJLIB_RETURN_IF_ERROR(CheckState(state));
  Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
  dds::CopyString(req->library, library);
  AssignSequence(req->segments, &segment, 1);
  AssignSequence(req->state, state.data(), static_cast<uint32_t>(state.size()));
  req->outcome = trajlib_OutcomeRepeated;
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->feedback, req.get(), rep.get()));
  return rep->penalty;
}

StatusOr<FootstepResult> Client::PlanFootsteps(std::string_view library,
                                               const FootstepQuery& query) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  if (query.start.size() != dds::FootstepService::kStartNumbers) {
    return Status::InvalidArgument("a start stance has 12 numbers, not " +
                                   std::to_string(query.start.size()));
  }
  Sample<trajlib_FootstepRequest> req(&trajlib_FootstepRequest_desc);
  Sample<trajlib_FootstepReply> rep(&trajlib_FootstepReply_desc);
  dds::CopyString(req->library, library);
  AssignSequence(req->start, query.start.data(), dds::FootstepService::kStartNumbers);
  req->goal_x = query.goal_x;
  req->goal_y = query.goal_y;
  req->goal_radius = query.goal_radius;
  req->first_leg = query.first_leg;
  req->time_limit_s = query.time_limit_s;
  req->max_slope = query.max_slope;
  req->add = query.add;
  // A footstep plan is bounded by its time limit (0: the server's default): a server that does
  // not answer within that and call_timeout is gone, not busy.
  const double work_s = std::isfinite(query.time_limit_s) && query.time_limit_s > 0
                            ? std::min(query.time_limit_s, dds::FootstepService::kMaxTimeLimitS)
                            : dds::FootstepService::kDefaultTimeLimitS;
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(
      &impl_->footstep, req.get(), rep.get(),
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(work_s))));
  FootstepResult r;
  r.planner_status = std::string(dds::ViewString(rep->planner_status));
  r.message = std::string(dds::ViewString(rep->message));
  r.steps.assign(rep->steps._buffer, rep->steps._buffer + rep->steps._length);
  r.trajectory = rep->trajectory;
  r.version = rep->version;
  r.planning_s = rep->planning_s;
  r.cost = rep->cost;
  r.epsilon = rep->epsilon;
  r.goal_distance = rep->goal_distance;
  r.expansions = rep->expansions;
  return r;
}

StatusOr<records::BackupReport> Client::Backup(const std::string& path, bool replace) {
  if (path.size() > dds::StoreService::kMaxPathBytes) {
    return Status::InvalidArgument("backup path has " + std::to_string(path.size()) +
                                   " bytes; at most " +
                                   std::to_string(dds::StoreService::kMaxPathBytes));
  }
  Sample<trajlib_StoreRequest> req(&trajlib_StoreRequest_desc);
  Sample<trajlib_StoreReply> rep(&trajlib_StoreReply_desc);
  req->op = trajlib_StoreBackup;
  dds::CopyString(req->path, path);
  req->replace = replace;
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->store, req.get(), rep.get()));
  records::BackupReport report;
  if (!ParsePayload(rep->payload, &report)) return Status::DataLoss("unreadable backup report");
  return report;
}

StatusOr<records::VerifyReport> Client::Verify() {
  Sample<trajlib_StoreRequest> req(&trajlib_StoreRequest_desc);
  Sample<trajlib_StoreReply> rep(&trajlib_StoreReply_desc);
  req->op = trajlib_StoreVerify;
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->store, req.get(), rep.get()));
  records::VerifyReport report;
  if (!ParsePayload(rep->payload, &report)) return Status::DataLoss("unreadable verify report");
  return report;
}

StatusOr<std::vector<records::TerrainSummary>> Client::ListTerrains() {
  Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
  Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
  req->op = trajlib_TerrainList;
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->terrain, req.get(), rep.get()));
  records::TerrainList list;
  if (!ParsePayload(rep->payload, &list)) return Status::DataLoss("unreadable terrain list");
  return std::vector<records::TerrainSummary>(list.terrains().begin(), list.terrains().end());
}

StatusOr<records::Terrain> Client::GetTerrain(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(name));
  Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
  Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
  req->op = trajlib_TerrainGet;
  dds::CopyString(req->name, name);
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->terrain, req.get(), rep.get()));
  records::Terrain t;
  if (!ParsePayload(rep->payload, &t)) return Status::DataLoss("unreadable terrain");
  return t;
}

Status Client::ImportTerrain(const records::Terrain& terrain, bool replace) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(terrain.name()));
  Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
  Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
  req->op = trajlib_TerrainImport;
  dds::CopyString(req->name, terrain.name());
  req->replace = replace;
  TRAJLIB_RETURN_IF_ERROR(SetPayload(terrain, &req->payload));
  return impl_->Call(&impl_->terrain, req.get(), rep.get());
}

Status Client::DeleteTerrain(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(name));
  Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
  Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
  req->op = trajlib_TerrainDelete;
  dds::CopyString(req->name, name);
  return impl_->Call(&impl_->terrain, req.get(), rep.get());
}

StatusOr<PolicyResult> Client::Query(std::string_view library, std::span<const double> state) {
  PolicyResult r;
  TRAJLIB_RETURN_IF_ERROR(Query(library, state, &r));
  return r;
}

Status Client::Query(std::string_view library, std::span<const double> state, PolicyResult* out) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  TRAJLIB_RETURN_IF_ERROR(CheckState(state));
  if (impl_->policy_request == nullptr) {
    impl_->policy_request =
        std::make_unique<Sample<trajlib_PolicyRequest>>(&trajlib_PolicyRequest_desc);
    impl_->policy_reply = std::make_unique<Sample<trajlib_PolicyReply>>(&trajlib_PolicyReply_desc);
  }
  trajlib_PolicyRequest* req = impl_->policy_request->get();
  trajlib_PolicyReply* rep = impl_->policy_reply->get();
  dds::CopyString(req->library, library);
  AssignSequence(req->state, state.data(), static_cast<uint32_t>(state.size()));
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->policy, req, rep));
  out->action.assign(rep->action._buffer, rep->action._buffer + rep->action._length);
  out->segment = rep->segment;
  out->distance = rep->distance;
  return Status::Ok();
}

namespace {

/// `names` comma-separated, checked as the wire bounds them.
StatusOr<std::string> JoinNames(const std::vector<std::string>& names, const char* what) {
  if (names.size() > dds::TransferBounds::kMaxNames) {
    return Status::InvalidArgument("at most " + std::to_string(dds::TransferBounds::kMaxNames) +
                                   " " + what + " names");
  }
  std::string joined;
  for (const std::string& n : names) {
    TRAJLIB_RETURN_IF_ERROR(CheckName(n));
    if (n.find(',') != std::string::npos) {
      return Status::InvalidArgument(std::string(what) + " name '" + n + "' holds a comma");
    }
    joined += (joined.empty() ? "" : ",") + n;
  }
  return joined;
}

}  // namespace

StatusOr<records::TransferBasisReport> Client::FitTransferBasis(
    const std::vector<std::string>& terrains, const TransferWatch& watch) {
  TRAJLIB_ASSIGN_OR_RETURN(const std::string names, JoinNames(terrains, "terrain"));
  Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  req->op = trajlib_TransferOpBasis;
  dds::CopyString(req->names, names);
  return impl_->TransferCall<records::TransferBasisReport>(req.get(), watch, "basis report");
}

StatusOr<records::TransferReport> Client::TransferLibraries(const std::vector<std::string>& sources,
                                                            std::string_view terrain,
                                                            std::string_view out, bool replace,
                                                            const TransferWatch& watch,
                                                            int algorithm) {
  TRAJLIB_ASSIGN_OR_RETURN(const std::string names, JoinNames(sources, "source library"));
  TRAJLIB_RETURN_IF_ERROR(CheckName(terrain));
  TRAJLIB_RETURN_IF_ERROR(CheckName(out));
  Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  req->op = trajlib_TransferOpLibraries;
  dds::CopyString(req->names, names);
  dds::CopyString(req->terrain, terrain);
  dds::CopyString(req->name, out);
  req->replace = replace;
  req->algorithm = algorithm;
  return impl_->TransferCall<records::TransferReport>(req.get(), watch, "transfer report");
}

StatusOr<records::SearchReport> Client::SearchTransferred(std::string_view library,
                                                          const SearchQuery& query,
                                                          std::string_view path,
                                                          const TransferWatch& watch) {
  TRAJLIB_RETURN_IF_ERROR(CheckName(library));
  TRAJLIB_RETURN_IF_ERROR(CheckName(path));
  Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  req->op = trajlib_TransferOpSearch;
  dds::CopyString(req->library, library);
  dds::CopyString(req->name, path);
  req->start_x = query.start_x;
  req->start_y = query.start_y;
  req->start_yaw = query.start_yaw;
  req->goal_x = query.goal_x;
  req->goal_y = query.goal_y;
  req->replace = query.replace;
  return impl_->TransferCall<records::SearchReport>(req.get(), watch, "search report");
}

StatusOr<records::TransferBatchReport> Client::TransferBatch(const records::TransferBatchSpec& spec,
                                                             const TransferWatch& watch) {
  Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  req->op = trajlib_TransferOpBatch;
  req->algorithm = spec.algorithm();
  TRAJLIB_RETURN_IF_ERROR(dds::SetPayload(spec, &req->spec));
  // A batch is as long as its terrains: each may take a whole planning call's deadline.
  const auto work = impl_->options.grow_timeout * std::max(1, spec.targets_size());
  // Sent again every kBatchResend while it runs: a copy reaching the server that has it is
  // dropped there (it is in hand), one reaching another server of a shared store after the
  // first died joins the batch's work there (its terrains are taken over) and is answered.
  return impl_->TransferCall<records::TransferBatchReport>(req.get(), watch, "batch report", work,
                                                           kBatchResend);
}

StatusOr<records::TransferJobList> Client::TransferJobs() {
  Sample<trajlib_TransferControlRequest> req(&trajlib_TransferControlRequest_desc);
  Sample<trajlib_TransferControlReply> rep(&trajlib_TransferControlReply_desc);
  req->op = trajlib_TransferControlList;
  TRAJLIB_RETURN_IF_ERROR(impl_->Call(&impl_->transfer_control, req.get(), rep.get()));
  records::TransferJobList list;
  if (!ParsePayload(rep->payload, &list)) return Status::DataLoss("unreadable transfer job list");
  return list;
}

}  // namespace trajlib::client
