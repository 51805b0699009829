// The grow service.
#include "server/service/grow_handler.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/rpc_server.h"
#include "idl/plural.h"
#include "server/maze/library_growth.h"
#include "server/service/answers.h"

namespace trajlib::service {
namespace {

using dds::SetReplyStatus;
using dds::ViewString;

}  // namespace

GrowHandler::GrowHandler(LibraryState* libraries, const GrowOptions& options)
    : libraries_(libraries), options_(options), growers_(options.max_maze_growers) {}

GrowHandler::~GrowHandler() = default;

size_t GrowHandler::maze_growers() const {
  std::lock_guard<std::mutex> lock(growers_mutex_);
  return growers_.size();
}

StatusOr<std::shared_ptr<const maze::MazeGrower>> GrowHandler::Grower(
    const core::PolicyLibrary& lib) {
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
  const Status st = Grow(req, rep);
  if (!st.ok()) {
    // What the planner tried stays: it says why nothing was added.
    const uint32_t tried = rep->tried;
    const double planning_s = rep->planning_s;
    std::string planner_status(ViewString(rep->planner_status));
    ClearReply(rep);
    rep->tried = tried;
    rep->planning_s = planning_s;
    dds::CopyString(rep->planner_status, planner_status);
    spdlog::warn("grow '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status GrowHandler::Grow(const trajlib_GrowRequest& req, trajlib_GrowReply* rep) {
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
  TRAJLIB_ASSIGN_OR_RETURN(auto grower, Grower(*lib));
  maze::PlannerLimits limits;
  limits.time = std::chrono::duration<double>(req.time_limit_s > 0 ? req.time_limit_s
                                                                   : options_.default_plan_time_s);
  limits.stop = libraries_->stop_planning();
  limits.deadline = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(options_.max_growth_request_s));
  std::unique_ptr<maze::UpdatedModel> updated;
  if (req.model_update) {
    const std::shared_ptr<const std::vector<double>> observed =
        libraries_->Observations(lib->name());
    if (!observed->empty()) {
      TRAJLIB_ASSIGN_OR_RETURN(
          updated, maze::UpdatedModel::Create(&grower->model(), *observed, options_.model_update));
    }
  }
  StatusOr<maze::GrowthReport> report = Status::InvalidArgument("unknown growth mode");
  switch (req.mode) {
    case trajlib_GrowInitial:
      report = grower->Initial(req.extra, req.seed, limits, updated.get());
      break;
    case trajlib_GrowFrom:
      if (req.states._length == 0) return Status::InvalidArgument("no states to plan from");
      report = grower->From(std::span<const double>(req.states._buffer, req.states._length), limits,
                            req.extra, updated.get());
      break;
    default:
      return Status::InvalidArgument("mode " + std::to_string(req.mode) +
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
    TRAJLIB_ASSIGN_OR_RETURN(
        rep->version,
        libraries_->Append(lib.get(), &report->trajectories, {req.client_id, req.request_id},
                           [&](uint64_t version) {
                             // The library the trajectories join: `lib`, or the one that
                             // replaced it (Append, under the mutation lock).
                             const auto joined = libraries_->registry().Find(lib->name());
                             rep->version = version;
                             rep->pairs = (joined != nullptr ? joined : lib)->pairs() + new_pairs;
                             return ToAnswer(*rep);
                           }));
  }
  const std::shared_ptr<core::PolicyLibrary> now = libraries_->registry().Find(lib->name());
  rep->pairs = (now != nullptr ? now : lib)->pairs();
  spdlog::info(
      "grew '{}': {} from {} in {:.2f} s ({}){}{}", lib->name(),
      Plural(rep->added, "trajectory", "trajectories"), Plural(rep->tried, "plan"), rep->planning_s,
      Plural(rep->pairs, "pair"),
      limits.Stopped()        ? "; cut short: the server is stopping"
      : limits.PastDeadline() ? fmt::format("; cut short at the request's {:.0f} s limit",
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
