// The footstep service.
#include "server/service/footstep_handler.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/step_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/rpc_server.h"
#include "idl/plural.h"
#include "server/dog/footstep_planner.h"
#include "server/service/answers.h"

namespace trajlib::service {
namespace {

using dds::AssignSequence;
using dds::SetReplyStatus;
using dds::ViewString;

Status CheckFinite(double v, const char* name) {
  if (!std::isfinite(v)) return Status::InvalidArgument(std::string(name) + " is not finite");
  return Status::Ok();
}

}  // namespace

FootstepHandler::FootstepHandler(LibraryState* libraries, const FootstepOptions& options)
    : libraries_(libraries), options_(options), planners_(options.max_footstep_planners) {}

FootstepHandler::~FootstepHandler() = default;

size_t FootstepHandler::planners() const {
  std::lock_guard<std::mutex> lock(planners_mutex_);
  return planners_.size();
}

void FootstepHandler::Handle(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep) {
  rep->planner_status[0] = '\0';
  rep->message[0] = '\0';
  rep->steps._length = 0;
  rep->trajectory = 0;
  rep->version = 0;
  rep->planning_s = 0;
  rep->cost = 0;
  rep->epsilon = 0;
  rep->goal_distance = 0;
  rep->expansions = 0;
  if (ReplayAnswer<Service>(libraries_->store(), req, rep)) return;
  const Status st = Footstep(req, rep);
  if (!st.ok()) {
    // The planner's status, message and figures stay: they say why.
    rep->steps._length = 0;
    rep->trajectory = 0;
    rep->version = 0;
    spdlog::warn("footstep plan on '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status FootstepHandler::Footstep(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, libraries_->Loaded(ViewString(req.library)));
  const records::Library info = lib->info();
  if (info.robot() != records::ROBOT_DOG || info.action_dim() != dog::kStepActionDim) {
    return Status::FailedPrecondition("library '" + lib->name() +
                                      "' is not a dog step library: footsteps plan dog steps");
  }
  if (info.environment_id().empty()) {
    return Status::FailedPrecondition("library '" + lib->name() +
                                      "' names no terrain (`trajlib-dog run --terrain NAME "
                                      "--library LIB` creates a step library on one)");
  }
  if (req.start._length != dog::kStepStateDim) {
    return Status::InvalidArgument("start has " + std::to_string(req.start._length) +
                                   " numbers; a stance has 12 (FL FR HL HR, x y z each)");
  }
  dog::Vector12d feet;
  for (int i = 0; i < dog::kStepStateDim; ++i) {
    feet[i] = req.start._buffer[i];
    if (!std::isfinite(feet[i])) {
      return Status::InvalidArgument("start[" + std::to_string(i) + "] is not finite");
    }
  }
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(req.goal_x, "goal_x"));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(req.goal_y, "goal_y"));
  if (!std::isfinite(req.goal_radius) || req.goal_radius < 0 ||
      req.goal_radius > Service::kMaxGoalRadius) {
    return Status::InvalidArgument(
        fmt::format("goal_radius must be in 0..{} m", Service::kMaxGoalRadius));
  }
  if (req.first_leg < -1 || req.first_leg > 3) {
    return Status::InvalidArgument("first_leg must be -1 (any) or 0..3 (FL FR HL HR)");
  }
  if (!std::isfinite(req.time_limit_s) || req.time_limit_s < 0 ||
      req.time_limit_s > Service::kMaxTimeLimitS) {
    return Status::InvalidArgument(
        fmt::format("time_limit_s must be in 0..{}", Service::kMaxTimeLimitS));
  }
  if (!std::isfinite(req.max_slope) || req.max_slope < 0 || req.max_slope > Service::kMaxSlope) {
    return Status::InvalidArgument(
        fmt::format("max_slope must be in 0..{} rad", Service::kMaxSlope));
  }
  const double slope = req.max_slope > 0 ? req.max_slope : options_.default_max_slope;
  TRAJLIB_ASSIGN_OR_RETURN(auto planner, PlannerFor(info.environment_id(), slope));

  dog::FootstepRequest request;
  request.start = dog::Stance(feet);
  request.goal.center = {req.goal_x, req.goal_y};
  request.goal.radius = req.goal_radius > 0 ? req.goal_radius : 0.05;
  if (req.first_leg >= 0) request.first_leg = static_cast<dog::Leg>(req.first_leg);
  dog::FootstepPlannerLimits limits;
  limits.time = std::chrono::duration<double>(
      req.time_limit_s > 0 ? req.time_limit_s : options_.default_footstep_time_s);
  limits.max_expansions = 100000000;
  limits.stop = libraries_->stop_planning();
  const dog::FootstepPlan plan = planner->Plan(request, limits);
  const char* status_name = dog::PlannerStatusName(plan.status);
  dds::CopyString(rep->planner_status, status_name);
  dds::CopyString(rep->message, plan.message);
  if (plan.status == dog::PlannerStatus::kInvalidStart ||
      plan.status == dog::PlannerStatus::kInvalidGoal) {
    return Status::InvalidArgument(std::string(status_name) + ": " + plan.message);
  }
  if (plan.steps.size() * dog::kStepActionDim > Service::kMaxStepNumbers) {
    return Status::ResourceExhausted(
        "the plan has " + std::to_string(plan.steps.size()) + " steps; a reply holds at most " +
        std::to_string(Service::kMaxStepNumbers / dog::kStepActionDim));
  }
  std::vector<double> steps;
  steps.reserve(plan.steps.size() * dog::kStepActionDim);
  for (const dog::Step& s : plan.steps) {
    for (double a : dog::StepToAction(s)) steps.push_back(a);
  }
  AssignSequence(rep->steps, steps.data(), static_cast<uint32_t>(steps.size()));
  rep->planning_s = plan.seconds;
  rep->cost = plan.cost;
  rep->epsilon = plan.epsilon;
  rep->goal_distance = plan.goal_distance;
  rep->expansions = plan.expansions;
  rep->version = lib->version();
  if (req.add && plan.solved() && !plan.steps.empty()) {
    char note[96];
    std::snprintf(note, sizeof note, "footstep ARA* %s, epsilon %.2f, %.3f s", status_name,
                  plan.epsilon, plan.seconds);
    std::vector<records::Trajectory> added = {dog::StepsToTrajectory(
        request.start, plan.steps, records::ORIGIN_PLANNER, std::string(note))};
    TRAJLIB_ASSIGN_OR_RETURN(rep->version,
                             libraries_->Append(lib.get(), &added, {req.client_id, req.request_id},
                                                [&](uint64_t version) {
                                                  rep->version = version;
                                                  rep->trajectory = added.front().id();
                                                  return ToAnswer(*rep);
                                                }));
  }
  spdlog::info("footstep plan on '{}' ({}): {} with {} in {:.3f} s, epsilon {:.2f}{}", lib->name(),
               info.environment_id(), status_name, Plural(plan.steps.size(), "step"), plan.seconds,
               plan.epsilon,
               rep->trajectory != 0 ? fmt::format(", added as trajectory {}", rep->trajectory)
                                    : std::string());
  return Status::Ok();
}

StatusOr<std::shared_ptr<const dog::FootstepPlanner>> FootstepHandler::PlannerFor(
    const std::string& terrain, double max_slope) {
  auto key = std::make_pair(terrain, max_slope);
  uint64_t generation = 0;
  std::shared_ptr<const dog::FootstepPlanner> sibling;  // the same terrain, another slope limit
  {
    std::lock_guard<std::mutex> lock(planners_mutex_);
    if (auto kept = planners_.Find(key)) return kept;
    generation = generation_;
    sibling = planners_.FindIf([&](const auto& k) { return k.first == terrain; });
  }
  // Built outside the lock (a large terrain takes a while): other footstep requests go on.
  dog::FootstepPlannerParams params;
  params.foothold.max_slope = max_slope;
  StatusOr<std::unique_ptr<dog::FootstepPlanner>> made = Status::Internal("not built");
  if (sibling != nullptr) {
    // Its terrain and foothold features serve: only the lattice's costs are computed again.
    made = sibling->WithParams(params);
  } else {
    TRAJLIB_ASSIGN_OR_RETURN(dog::Heightmap map, LoadStoredHeightmap(libraries_->store(), terrain));
    made = dog::FootstepPlanner::Create(std::move(map), params);
  }
  if (!made.ok()) {
    return Status::FailedPrecondition("terrain '" + terrain + "': " + made.status().ToString());
  }
  std::shared_ptr<const dog::FootstepPlanner> planner = std::move(made).value();
  std::lock_guard<std::mutex> lock(planners_mutex_);
  // A terrain replaced or deleted meanwhile: this planner is of the ground as it was when the
  // request came; it serves the request but is not kept.
  if (generation != generation_) return planner;
  return planners_.Insert(std::move(key), std::move(planner));
}

void FootstepHandler::TerrainChanged(const std::string& terrain) {
  std::lock_guard<std::mutex> lock(planners_mutex_);
  planners_.EraseIf([&](const auto& key) { return key.first == terrain; });
  ++generation_;
}

}  // namespace trajlib::service
