// The grow service.
#include "server/service/grow_handler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/rpc_server.h"
#include "idl/plural.h"
#include "server/maze/library_growth.h"
#include "server/service/answers.h"
#include "storage/clock.h"

namespace trajlib::service {
namespace {

using dds::SetReplyStatus;
using dds::ViewString;
using State = storage::WorkItem::State;

/// Ok when the library can be grown; else kFailedPrecondition saying why.
Status CheckGrowable(const core::PolicyLibrary& lib) {
  const records::Library info = lib.info();
  if (info.robot() != records::ROBOT_MAZE) {
    return Status::FailedPrecondition("library '" + lib.name() +
                                      "' is not a maze library: growth plans maze trajectories");
  }
  if (info.environment().empty()) {
    return Status::FailedPrecondition("library '" + lib.name() +
                                      "' has no maze layout to plan in (create it with one)");
  }
  if (info.kind() == "value-policy") {
    return Status::FailedPrecondition("library '" + lib.name() +
                                      "' is a value-function policy (exp-dp-library): growth "
                                      "would mix planned trajectories into it");
  }
  return Status::Ok();
}

records::GrowSpec SpecOf(const trajlib_GrowRequest& req) {
  records::GrowSpec spec;
  spec.set_library(std::string(ViewString(req.library)));
  spec.set_mode(req.mode);
  spec.mutable_states()->Add(req.states._buffer, req.states._buffer + req.states._length);
  spec.set_extra(req.extra);
  spec.set_seed(req.seed);
  spec.set_time_limit_s(req.time_limit_s);
  spec.set_model_update(req.model_update);
  return spec;
}

/// A failed growth's reply: what the planner tried stays (it says why nothing was added), the
/// rest is cleared.
void KeepTried(trajlib_GrowReply* rep) {
  const uint32_t tried = rep->tried;
  const double planning_s = rep->planning_s;
  std::string planner_status(ViewString(rep->planner_status));
  ClearReply(rep);
  rep->tried = tried;
  rep->planning_s = planning_s;
  dds::CopyString(rep->planner_status, planner_status);
}

std::string OutcomeBytes(const Status& st, const records::MutationAnswer& answer) {
  records::GrowOutcome outcome;
  outcome.set_status(static_cast<int32_t>(st.code()));
  outcome.set_error(st.message());
  *outcome.mutable_answer() = answer;
  return outcome.SerializeAsString();
}

std::string WorkName(storage::RequestKey key) {
  return "growth request " + std::to_string(key.client) + ":" + std::to_string(key.request);
}

}  // namespace

GrowHandler::GrowHandler(LibraryState* libraries, const GrowOptions& options,
                         const WorkClaims& claims)
    : libraries_(libraries),
      options_(options),
      growers_(options.max_maze_growers),
      anonymous_client_(dds::RandomClientId()) {
  BatchWorkerOptions workers;
  workers.kind = kGrowWorkKind;
  workers.threads = options_.workers > 0
                        ? options_.workers
                        : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  workers.claims = claims;
  workers.stopping = libraries_->stop_planning();
  workers_ = std::make_unique<BatchWorkers>(&libraries_->store(), workers,
                                            [this](HeldWork& held) { RunItem(held); });
}

GrowHandler::~GrowHandler() { workers_->Stop(); }

size_t GrowHandler::maze_growers() const {
  std::lock_guard<std::mutex> lock(growers_mutex_);
  return growers_.size();
}

StatusOr<std::shared_ptr<const maze::MazeGrower>> GrowHandler::Grower(
    const core::PolicyLibrary& lib) {
  TRAJLIB_RETURN_IF_ERROR(CheckGrowable(lib));
  const records::Library info = lib.info();
  {
    std::lock_guard<std::mutex> lock(growers_mutex_);
    if (auto kept = growers_.Find(info.environment())) return kept;
  }
  // Built outside the lock: other growth requests go on meanwhile.
  TRAJLIB_ASSIGN_OR_RETURN(auto grower,
                           maze::MazeGrower::Create(info.environment(), options_.astar));
  std::lock_guard<std::mutex> lock(growers_mutex_);
  return growers_.Insert(info.environment(),
                         std::shared_ptr<const maze::MazeGrower>(std::move(grower)));
}

void GrowHandler::Handle(const trajlib_GrowRequest& req, trajlib_GrowReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<Service>(libraries_->store(), req, rep)) return;
  const Status st = Request(req, rep);
  if (!st.ok()) {
    KeepTried(rep);
    spdlog::warn("grow '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status GrowHandler::Check(const trajlib_GrowRequest& req) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, libraries_->Loaded(ViewString(req.library)));
  if (!std::isfinite(req.time_limit_s) || req.time_limit_s < 0 ||
      req.time_limit_s > Service::kMaxTimeLimitS) {
    return Status::InvalidArgument(
        fmt::format("time_limit_s must be in 0..{}", Service::kMaxTimeLimitS));
  }
  if (req.extra > Service::kMaxExtra) {
    return Status::InvalidArgument("extra is at most " + std::to_string(Service::kMaxExtra));
  }
  for (uint32_t i = 0; i < req.states._length; ++i) {
    if (!std::isfinite(req.states._buffer[i])) {
      return Status::InvalidArgument("states[" + std::to_string(i) + "] is not finite");
    }
  }
  // The planning context, built (or found) here: a layout it cannot be built from is refused
  // before any work is opened, and this server's worker finds it built.
  TRAJLIB_RETURN_IF_ERROR(Grower(*lib).status());
  if (req.mode != trajlib_GrowInitial && req.mode != trajlib_GrowFrom) {
    return Status::InvalidArgument("mode " + std::to_string(req.mode) +
                                   " is neither initial (1) nor from (2)");
  }
  if (req.mode == trajlib_GrowFrom) {
    if (req.states._length == 0) return Status::InvalidArgument("no states to plan from");
    constexpr uint32_t kStateNumbers = Service::kMaxStateNumbers / Service::kMaxStates;
    if (req.states._length % kStateNumbers != 0) {
      return Status::InvalidArgument("states hold " + std::to_string(req.states._length) +
                                     " numbers; maze states have " + std::to_string(kStateNumbers) +
                                     " each");
    }
  }
  return Status::Ok();
}

Status GrowHandler::Request(const trajlib_GrowRequest& req, trajlib_GrowReply* rep) {
  TRAJLIB_RETURN_IF_ERROR(Check(req));
  storage::Store& store = libraries_->store();
  // A request of client 0 (no trajlib client sends one) names no request to journal or join:
  // its work gets a key of this server's own, which no copy of it will name.
  const storage::RequestKey key =
      req.client_id != 0 ? storage::RequestKey{req.client_id, req.request_id}
                         : storage::RequestKey{anonymous_client_, ++anonymous_requests_};
  storage::WorkBatch batch;
  batch.key = key;
  batch.kind = kGrowWorkKind;
  batch.owner = workers_->options().claims.owner;
  batch.items = 1;
  if (!SpecOf(req).SerializeToString(&batch.spec)) {
    return Status::Internal("cannot serialise a growth spec");
  }
  // A copy of a request whose work is open already (its server stopped or died) joins it.
  TRAJLIB_ASSIGN_OR_RETURN(const bool opened, store.OpenWorkBatch(batch));
  if (!opened) {
    TRAJLIB_ASSIGN_OR_RETURN(const storage::WorkBatch open, store.LoadWorkBatch(key));
    TRAJLIB_RETURN_IF_ERROR(
        CheckJoinedWork(open, kGrowWorkKind, batch.spec, batch.items, "growth request"));
  }
  workers_->Wake();

  storage::WorkItem item;
  bool last_look = false;
  // The longest a request waits: a whole growth's limit and two leases (a takeover) with time
  // to spare. Its client gave up long before (a growth call's default deadline is 300 s).
  const auto give_up = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(options_.max_growth_request_s) +
                           2 * workers_->options().claims.lease + std::chrono::seconds(60));
  for (;;) {
    const uint64_t seen = workers_->ended();
    StatusOr<std::vector<storage::WorkItem>> listed = store.ListWork(key);
    if (listed.ok() && listed->size() == 1) {
      item = std::move(listed->front());
      if (item.state >= State::kDone) break;
      // Pending, or its lease run out (its server died): idle workers look again.
      if (Claimable(item, storage::NowUnixMs())) workers_->Wake();
    } else if (!listed.ok()) {
      const StatusCode c = listed.status().code();
      if (c == StatusCode::kNotFound || c == StatusCode::kDataLoss) return listed.status();
      // The store away for a moment (a lost connection): the work goes on; so does the wait.
      spdlog::warn("{}: cannot read its work: {}", WorkName(key), listed.status().ToString());
    } else {
      return Status::DataLoss(WorkName(key) + ": its work has " + Plural(listed->size(), "item") +
                              ", not 1");
    }
    if (libraries_->stop_planning()->load(std::memory_order_relaxed)) {
      if (last_look) {
        // Left unanswered: the client's next copy joins the work on another server, or on this
        // one restarted.
        dds::LeaveUnanswered();
        return Status::Cancelled("the server stopped before the growth was planned here");
      }
      // This server's worker ends its plans at the stop and adds what they planned: waited for.
      // Else one more look, for an end that came a moment ago.
      last_look = !workers_->Holds(key, 0);
      if (last_look) continue;
    }
    if (std::chrono::steady_clock::now() >= give_up) {
      // The work goes on (some server finishes it); a later copy of the request joins it.
      dds::LeaveUnanswered();
      return Status::DeadlineExceeded(WorkName(key) + " was not planned within " +
                                      fmt::format("{:.0f} s", options_.max_growth_request_s) +
                                      " and two leases");
    }
    workers_->WaitEnded(seen, kGrowPoll);
  }
  records::GrowOutcome outcome;
  if (!outcome.ParseFromString(item.result)) {
    if (item.state == State::kCancelled) return Status::Cancelled("the growth was cancelled");
    return Status::DataLoss(WorkName(key) + ": its outcome in the store does not parse");
  }
  FromAnswer(outcome.answer(), rep);
  const auto code = static_cast<StatusCode>(outcome.status());
  if (code == StatusCode::kOk && rep->added > 0) CatchUp(ViewString(req.library), rep->version);
  return Status(code, outcome.error());
}

void GrowHandler::CatchUp(std::string_view library, uint64_t version) {
  const auto behind = [&] {
    const auto here = libraries_->registry().Find(library);
    return here != nullptr && here->version() < version;
  };
  // The store's watch brings another server's change within milliseconds.
  const auto deadline = std::chrono::steady_clock::now() + kCatchUpWait;
  while (behind() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!behind()) return;
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  if (!behind()) return;
  const Status reloaded = libraries_->Reload(std::string(library));
  if (!reloaded.ok()) {
    spdlog::warn("library '{}' grown on another server, not reloaded here: {}", library,
                 reloaded.ToString());
  }
}

void GrowHandler::RunItem(HeldWork& held) {
  storage::Store& store = libraries_->store();
  trajlib_GrowReply rep{};
  ClearReply(&rep);
  bool finished = false;
  Status st;
  StatusOr<storage::WorkBatch> batch = store.LoadWorkBatch(held.item.batch);
  records::GrowSpec spec;
  if (!batch.ok()) {
    st = batch.status();
  } else if (batch->kind != kGrowWorkKind || !spec.ParseFromString(batch->spec)) {
    st = Status::DataLoss(WorkName(held.item.batch) + ": its spec is not a growth request's");
  } else {
    st = Grow(held, spec, &rep, &finished);
  }
  if (held.lost || finished) return;  // another claim's now, or finished with what it added
  if ((st.code() == StatusCode::kUnavailable || st.code() == StatusCode::kIo) &&
      held.item.attempts < kMaxGrowClaims) {
    // The store away for a moment (nothing was committed): the next claim plans it again.
    spdlog::warn("{}: {}; handed on", WorkName(held.item.batch), st.ToString());
    workers_->HandOn(held);
    return;
  }
  State state = st.ok() ? State::kDone : State::kFailed;
  if (st.ok() && rep.added == 0 && held.stop) {
    if (!held.cancelled) {
      // The server stops before anything was planned: the next claim (another server's, or this
      // one's restarted) plans it.
      workers_->HandOn(held);
      return;
    }
    state = State::kCancelled;
    st = Status::Cancelled("the growth was cancelled");
  }
  if (!st.ok()) KeepTried(&rep);
  const Status ended = store.FinishWork(held.item, state, OutcomeBytes(st, ToAnswer(rep)));
  if (!ended.ok()) spdlog::warn("{}: {}", WorkName(held.item.batch), ended.ToString());
}

Status GrowHandler::Grow(HeldWork& held, const records::GrowSpec& spec, trajlib_GrowReply* rep,
                         bool* finished) {
  storage::Store& store = libraries_->store();
  StatusOr<std::shared_ptr<core::PolicyLibrary>> loaded = libraries_->Loaded(spec.library());
  if (!loaded.ok() && loaded.status().code() == StatusCode::kNotFound &&
      store.GetLibrary(spec.library()).ok()) {
    // Created on another server of the store a moment ago, not yet loaded here.
    std::lock_guard<std::mutex> lock(libraries_->mutations());
    if (libraries_->Reload(spec.library()).ok()) loaded = libraries_->Loaded(spec.library());
  }
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, std::move(loaded));
  TRAJLIB_ASSIGN_OR_RETURN(auto grower, Grower(*lib));
  maze::PlannerLimits limits;
  limits.time = std::chrono::duration<double>(
      spec.time_limit_s() > 0 ? spec.time_limit_s() : options_.default_plan_time_s);
  // The server's stop (HaltWork), the item lost to another claim, or its batch cancelled.
  limits.stop = &held.stop;
  limits.deadline = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(options_.max_growth_request_s));
  std::unique_ptr<maze::UpdatedModel> updated;
  if (spec.model_update()) {
    const std::shared_ptr<const std::vector<double>> observed =
        libraries_->Observations(lib->name());
    if (!observed->empty()) {
      TRAJLIB_ASSIGN_OR_RETURN(
          updated, maze::UpdatedModel::Create(&grower->model(), *observed, options_.model_update));
    }
  }
  StatusOr<maze::GrowthReport> report = Status::InvalidArgument("unknown growth mode");
  switch (spec.mode()) {
    case trajlib_GrowInitial:
      report = grower->Initial(spec.extra(), spec.seed(), limits, updated.get());
      break;
    case trajlib_GrowFrom:
      if (spec.states().empty()) return Status::InvalidArgument("no states to plan from");
      report = grower->From(std::span<const double>(spec.states().data(), spec.states_size()),
                            limits, spec.extra(), updated.get());
      break;
    default:
      return Status::InvalidArgument("mode " + std::to_string(spec.mode()) +
                                     " is neither initial (1) nor from (2)");
  }
  if (!report.ok()) return report.status();
  rep->tried = report->tried;
  rep->planning_s = report->planning_s;
  dds::CopyString(rep->planner_status, maze::PlannerStatusName(report->last_status));
  rep->version = lib->version();
  rep->added = static_cast<uint32_t>(report->trajectories.size());
  if (updated != nullptr) {
    rep->model_observations = updated->size();
    rep->model_steps = updated->observed_steps();
  }
  if (!report->trajectories.empty()) {
    uint64_t new_pairs = 0;
    for (const records::Trajectory& t : report->trajectories) {
      new_pairs += static_cast<uint64_t>(t.states_size()) / lib->state_dim();
    }
    // The trajectories, the request's answer and the item's end in one transaction: a growth
    // is added once, by the server that still holds its item.
    TRAJLIB_ASSIGN_OR_RETURN(
        rep->version, libraries_->Append(
                          lib.get(), &report->trajectories, held.item.batch,
                          [&](uint64_t version) {
                            // The library the trajectories join: `lib`, or the one that replaced it
                            // (Append, under the mutation lock).
                            const auto joined = libraries_->registry().Find(lib->name());
                            rep->version = version;
                            rep->pairs = (joined != nullptr ? joined : lib)->pairs() + new_pairs;
                            return ToAnswer(*rep);
                          },
                          [&](const records::MutationAnswer& answer) {
                            const Status ended = store.FinishWork(
                                held.item, State::kDone, OutcomeBytes(Status::Ok(), answer));
                            if (ended.code() == StatusCode::kFailedPrecondition) held.lost = true;
                            return ended;
                          }));
    *finished = true;
  }
  const std::shared_ptr<core::PolicyLibrary> now = libraries_->registry().Find(lib->name());
  rep->pairs = (now != nullptr ? now : lib)->pairs();
  spdlog::info(
      "grew '{}': {} from {} in {:.2f} s ({}){}{}{}", lib->name(),
      Plural(rep->added, "trajectory", "trajectories"), Plural(rep->tried, "plan"), rep->planning_s,
      Plural(rep->pairs, "pair"),
      !limits.Stopped() ? std::string()
      : held.lost       ? "; cut short: another claim holds the request now"
      : held.cancelled  ? "; cut short: cancelled"
                        : "; cut short: the server is stopping",
      limits.PastDeadline() ? fmt::format("; cut short at the request's {:.0f} s limit",
                                          options_.max_growth_request_s)
                            : std::string(),
      updated == nullptr
          ? std::string()
          : fmt::format("; model update over {}, {} of {} observed",
                        Plural(updated->size(), "observation"), updated->observed_steps(),
                        Plural(updated->observed_steps() + updated->simulated_steps(), "step")));
  return Status::Ok();
}

}  // namespace trajlib::service
