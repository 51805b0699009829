// The server's LittleDog handlers: terrains, footstep planning and step penalties (thesis 3.4).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/step_record.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "idl/segment_id.h"
#include "server/dog/footstep_planner.h"
#include "server/service/answers.h"
#include "server/service/handlers.h"

namespace trajlib::service {
namespace {

using dds::AssignSequence;
using dds::ParsePayload;
using dds::SetPayload;
using dds::SetReplyStatus;
using dds::ViewString;

Status CheckFinite(double v, const char* name) {
  if (!std::isfinite(v)) return Status::InvalidArgument(std::string(name) + " is not finite");
  return Status::Ok();
}

}  // namespace

// ---- terrains ---------------------------------------------------------------------------------

void Handlers::HandleTerrain(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep) {
  rep->payload._length = 0;
  if (ReplayAnswer<dds::TerrainService>(*store_, req, rep)) return;
  const Status st = Terrain(req, rep);
  if (!st.ok()) {
    rep->payload._length = 0;
    spdlog::warn("terrain op {} on '{}' from client {:016x}: {}", req.op, ViewString(req.name),
                 req.client_id, st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status Handlers::Terrain(const trajlib_TerrainRequest& req, trajlib_TerrainReply* rep) {
  const std::string name(ViewString(req.name));
  switch (req.op) {
    case trajlib_TerrainList: {
      TRAJLIB_ASSIGN_OR_RETURN(std::vector<records::TerrainSummary> all, store_->ListTerrains());
      records::TerrainList list;
      for (records::TerrainSummary& s : all) *list.add_terrains() = std::move(s);
      return SetPayload(list, &rep->payload);
    }
    case trajlib_TerrainGet: {
      TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
      TRAJLIB_ASSIGN_OR_RETURN(records::Terrain t, store_->LoadTerrain(name));
      return SetPayload(t, &rep->payload);
    }
    case trajlib_TerrainImport: {
      records::Terrain t;
      if (!ParsePayload(req.payload, &t)) {
        return Status::InvalidArgument("payload is not a records.Terrain");
      }
      if (t.name().empty()) t.set_name(name);
      if (t.name() != name) {
        return Status::InvalidArgument("the terrain in the payload is named '" + t.name() +
                                       "', the request '" + name + "'");
      }
      std::lock_guard<std::mutex> lock(mutations_);
      records::TerrainSummary s;
      TRAJLIB_RETURN_IF_ERROR(store_->Journaled(
          {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
            TRAJLIB_ASSIGN_OR_RETURN(s, store_->PutTerrain(t, req.replace));
            return ToAnswer(*rep);
          }));
      ForgetPlanners(name);
      spdlog::info("terrain '{}' stored ({} x {} at {} m{})", name, s.nx(), s.ny(), s.resolution(),
                   req.replace ? ", replacing" : "");
      return Status::Ok();
    }
    case trajlib_TerrainDelete: {
      TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(name));
      std::lock_guard<std::mutex> lock(mutations_);
      TRAJLIB_RETURN_IF_ERROR(store_->Journaled(
          {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
            TRAJLIB_RETURN_IF_ERROR(store_->DeleteTerrain(name));
            return ToAnswer(*rep);
          }));
      ForgetPlanners(name);
      spdlog::info("terrain '{}' deleted", name);
      return Status::Ok();
    }
    default:
      return Status::InvalidArgument("unknown terrain op " + std::to_string(req.op));
  }
}

StatusOr<std::shared_ptr<const dog::FootstepPlanner>> Handlers::FootstepPlannerFor(
    const std::string& terrain, double max_slope) {
  auto key = std::make_pair(terrain, max_slope);
  uint64_t generation = 0;
  {
    std::lock_guard<std::mutex> lock(planners_mutex_);
    if (auto kept = planners_.Find(key)) return kept;
    generation = planners_generation_;
  }
  // Built outside the lock (a large terrain takes a while): other footstep requests go on.
  StatusOr<records::Terrain> record = store_->LoadTerrain(terrain);
  if (!record.ok()) {
    if (record.status().code() == StatusCode::kNotFound) {
      return Status::FailedPrecondition("terrain '" + terrain +
                                        "' is not in the store (trajlib terrain import)");
    }
    return record.status();
  }
  TRAJLIB_ASSIGN_OR_RETURN(dog::Heightmap map, dog::TerrainFromRecord(*record));
  dog::FootstepPlannerParams params;
  params.foothold.max_slope = max_slope;
  StatusOr<std::unique_ptr<dog::FootstepPlanner>> made =
      dog::FootstepPlanner::Create(std::move(map), params);
  if (!made.ok()) {
    return Status::FailedPrecondition("terrain '" + terrain + "': " + made.status().message());
  }
  std::shared_ptr<const dog::FootstepPlanner> planner = std::move(made).value();
  std::lock_guard<std::mutex> lock(planners_mutex_);
  // A terrain replaced or deleted meanwhile: this planner is of the ground as it was when the
  // request came; it serves the request but is not kept.
  if (generation != planners_generation_) return planner;
  return planners_.Insert(std::move(key), std::move(planner));
}

void Handlers::ForgetPlanners(const std::string& terrain) {
  std::lock_guard<std::mutex> lock(planners_mutex_);
  planners_.EraseIf([&](const auto& key) { return key.first == terrain; });
  ++planners_generation_;
}

// ---- footstep planning ------------------------------------------------------------------------

void Handlers::HandleFootstep(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep) {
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
  if (ReplayAnswer<dds::FootstepService>(*store_, req, rep)) return;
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

Status Handlers::Footstep(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, Loaded(ViewString(req.library)));
  const records::Library info = lib->info();
  if (info.robot() != records::ROBOT_DOG || info.action_dim() != dog::kStepActionDim) {
    return Status::FailedPrecondition("library '" + lib->name() +
                                      "' is not a dog step library: footsteps plan dog steps");
  }
  if (info.environment_id().empty()) {
    return Status::FailedPrecondition("library '" + lib->name() +
                                      "' names no terrain (create it with --terrain NAME)");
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
  if (!std::isfinite(req.goal_radius) || req.goal_radius < 0 || req.goal_radius > 10) {
    return Status::InvalidArgument("goal_radius must be in 0..10 m");
  }
  if (req.first_leg < -1 || req.first_leg > 3) {
    return Status::InvalidArgument("first_leg must be -1 (any) or 0..3 (FL FR HL HR)");
  }
  if (!std::isfinite(req.time_limit_s) || req.time_limit_s < 0 || req.time_limit_s > 600) {
    return Status::InvalidArgument("time_limit_s must be in 0..600");
  }
  if (!std::isfinite(req.max_slope) || req.max_slope < 0 || req.max_slope > 1.5) {
    return Status::InvalidArgument("max_slope must be in 0..1.5 rad");
  }
  const double slope = req.max_slope > 0 ? req.max_slope : options_.default_max_slope;
  TRAJLIB_ASSIGN_OR_RETURN(auto planner, FootstepPlannerFor(info.environment_id(), slope));

  dog::FootstepRequest request;
  request.start = dog::Stance(feet);
  request.goal.center = {req.goal_x, req.goal_y};
  request.goal.radius = req.goal_radius > 0 ? req.goal_radius : 0.05;
  if (req.first_leg >= 0) request.first_leg = static_cast<dog::Leg>(req.first_leg);
  dog::FootstepPlannerLimits limits;
  limits.time = std::chrono::duration<double>(
      req.time_limit_s > 0 ? req.time_limit_s : options_.default_footstep_time_s);
  limits.max_expansions = 100000000;
  limits.stop = &stop_planning_;
  const dog::FootstepPlan plan = planner->Plan(request, limits);
  const char* status_name = dog::PlannerStatusName(plan.status);
  dds::CopyString(rep->planner_status, status_name);
  dds::CopyString(rep->message, plan.message);
  if (plan.status == dog::PlannerStatus::kInvalidStart ||
      plan.status == dog::PlannerStatus::kInvalidGoal) {
    return Status::InvalidArgument(std::string(status_name) + ": " + plan.message);
  }
  if (plan.steps.size() * dog::kStepActionDim > 16384) {
    return Status::ResourceExhausted("the plan has " + std::to_string(plan.steps.size()) +
                                     " steps; a reply holds at most 4096");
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
    TRAJLIB_ASSIGN_OR_RETURN(
        rep->version,
        Append(lib.get(), &added, {req.client_id, req.request_id}, [&](uint64_t version) {
          rep->version = version;
          rep->trajectory = added.front().id();
          return ToAnswer(*rep);
        }));
  }
  spdlog::info("footstep plan on '{}' ({}): {} with {} steps in {:.3f} s, epsilon {:.2f}{}",
               lib->name(), info.environment_id(), status_name, plan.steps.size(), plan.seconds,
               plan.epsilon,
               rep->trajectory != 0 ? fmt::format(", added as trajectory {}", rep->trajectory)
                                    : std::string());
  return Status::Ok();
}

// ---- repeated steps ---------------------------------------------------------------------------

Status Handlers::PenalizeRepeated(core::PolicyLibrary* lib, const trajlib_FeedbackRequest& req,
                                  trajlib_FeedbackReply* rep) {
  if (req.segments._length != 1) {
    return Status::InvalidArgument("a repeated-step feedback names exactly one segment, not " +
                                   std::to_string(req.segments._length));
  }
  if (req.observations._length != 0) {
    return Status::InvalidArgument("a repeated-step feedback carries no observations");
  }
  const uint64_t segment = req.segments._buffer[0];
  const std::span<const double> state(req.state._buffer, req.state._length);
  std::lock_guard<std::mutex> lock(mutations_);
  // The library as it is now: another mutation may have replaced it since it was looked up.
  TRAJLIB_ASSIGN_OR_RETURN(const std::shared_ptr<core::PolicyLibrary> current, Loaded(lib->name()));
  lib = current.get();
  TRAJLIB_ASSIGN_OR_RETURN(core::SegmentFactors factors, lib->GetSegment(segment));
  TRAJLIB_ASSIGN_OR_RETURN(double distance, lib->SegmentDistance(state, segment));
  core::PolicyAnswer second;
  TRAJLIB_RETURN_IF_ERROR(lib->QueryExcluding(state, segment, &second));
  factors.penalty += std::max(0.0, second.distance - distance) + options_.repeat_penalty_margin;
  const std::vector<storage::SegmentChange> stored = {
      {SegmentTrajectory(segment), SegmentIndex(segment), factors.discount, factors.penalty}};
  uint64_t version = 0;
  TRAJLIB_RETURN_IF_ERROR(store_->Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(version, store_->RecordFeedback(lib->name(), stored, {}));
        rep->version = version;
        rep->updated = 1;
        rep->penalty = factors.penalty;
        return ToAnswer(*rep);
      }));
  TRAJLIB_RETURN_IF_ERROR(lib->SetSegments(std::span(&factors, 1), version));
  spdlog::info("step {} of '{}' chosen too often: penalty {:.4f} (second best {} at {:.4f})",
               segment, lib->name(), factors.penalty, second.segment, second.distance);
  return Status::Ok();
}

}  // namespace trajlib::service
