// Growing a maze trajectory library (thesis 3.3.1).
#include "server/maze/library_growth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace trajlib::maze {

MazeGrower::MazeGrower(Layout layout, CSpaceGrid grid, const AStarParams& params,
                       const SimParams& sim)
    : layout_(std::move(layout)), model_(layout_, sim), grid_(std::move(grid)), params_(params) {}

StatusOr<const AStarPlanner*> MazeGrower::PlannerFor(const MazeModel* model,
                                                     std::unique_ptr<AStarPlanner>* own) const {
  if (model == nullptr) return planner_.get();
  TRAJLIB_ASSIGN_OR_RETURN(*own, AStarPlanner::Create(model, &grid_, params_));
  return own->get();
}

StatusOr<std::unique_ptr<MazeGrower>> MazeGrower::Create(const std::string& layout_json,
                                                         const AStarParams& params,
                                                         const SimParams& sim) {
  TRAJLIB_ASSIGN_OR_RETURN(Layout layout, ParseLayout(layout_json, "the library's layout"));
  TRAJLIB_ASSIGN_OR_RETURN(CSpaceGrid grid, CSpaceGrid::Create(layout));
  std::unique_ptr<MazeGrower> grower(
      new MazeGrower(std::move(layout), std::move(grid), params, sim));
  TRAJLIB_ASSIGN_OR_RETURN(grower->planner_,
                           AStarPlanner::Create(&grower->model_, &grower->grid_, params));
  return grower;
}

records::Trajectory MazeGrower::ToTrajectory(const PlanResult& plan, const MazeModel* model) const {
  records::Trajectory t;
  t.set_origin(records::ORIGIN_PLANNER);
  t.set_state_dim(4);
  t.set_action_dim(2);
  std::string note = planner_->name();
  note.append(model != nullptr ? " on the updated model of " : " on ");
  note.append(layout_.name);
  t.set_note(note);
  for (const PlannedStep& s : plan.steps) {
    for (double v :
         {s.state.position.x(), s.state.position.y(), s.state.velocity.x(), s.state.velocity.y()}) {
      t.add_states(v);
    }
    t.add_actions(s.action.x());
    t.add_actions(s.action.y());
  }
  return t;
}

namespace {

// The relaxed retry's heuristic weight at most (AStarParams' own bound is 100).
constexpr double kMaxRelaxedWeight = 100;

// "A* (heuristic x15, 10 s): TIMEOUT: no plan within the time limit"
std::string Attempt(const AStarParams& params, const PlannerLimits& limits,
                    const PlanResult& result) {
  char head[96];
  std::snprintf(head, sizeof head, "A* (heuristic x%g, %g s): ", params.heuristic_weight,
                limits.time.count());
  return std::string(head) + PlannerStatusName(result.status) + ": " + result.message;
}

}  // namespace

StatusOr<GrowthReport> MazeGrower::Initial(uint32_t extra, uint64_t seed,
                                           const PlannerLimits& limits,
                                           const MazeModel* model) const {
  std::unique_ptr<AStarPlanner> own;
  TRAJLIB_ASSIGN_OR_RETURN(const AStarPlanner* planner, PlannerFor(model, &own));
  GrowthReport report;
  MazeState start;
  start.position = layout_.start;
  PlanResult first = planner->Plan(start, limits);
  ++report.tried;
  report.planning_s += first.seconds;
  report.last_status = first.status;
  std::string tried = Attempt(params_, limits, first);
  if (first.status == PlannerStatus::kTimeout && !limits.Ended()) {
    // A valid layout whose first plan ran out of time: once more with the heuristic inflated
    // further (a plan found sooner, if longer) and three times the time, within the request's.
    AStarParams relaxed = params_;
    relaxed.heuristic_weight = std::min(kMaxRelaxedWeight, params_.heuristic_weight * 3);
    PlannerLimits longer = limits;
    longer.time = limits.time * 3;
    std::unique_ptr<AStarPlanner> relaxed_planner;
    TRAJLIB_ASSIGN_OR_RETURN(
        relaxed_planner, AStarPlanner::Create(model != nullptr ? model : &model_, &grid_, relaxed));
    const PlanResult again = relaxed_planner->Plan(start, longer);
    ++report.tried;
    report.planning_s += again.seconds;
    report.last_status = again.status;
    tried += "; then " + Attempt(relaxed, longer, again);
    const double closest = std::min(first.closest_to_goal, again.closest_to_goal);
    first = again;
    first.closest_to_goal = closest;
  }
  if (first.status != PlannerStatus::kExactSolution) {
    std::string m = "no plan from the start: " + tried;
    if (std::isfinite(first.closest_to_goal)) {
      char closest[96];
      std::snprintf(closest, sizeof closest,
                    "; the closest the search came is %.3f m from the goal (through free space)",
                    first.closest_to_goal);
      m += closest;
    }
    return Status::FailedPrecondition(std::move(m));
  }
  report.trajectories.push_back(ToTrajectory(first, model));
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, first.steps.size() - 1);
  std::uniform_real_distribution<double> dp(-0.01, 0.01), dv(-0.05, 0.05);
  // The near-path plans share one plan's time limit in all (within the request's deadline):
  // extras that keep running out of time would otherwise stretch the initial growth to the
  // request's whole budget, past what a client waits for it.
  PlannerLimits near = limits;
  near.deadline =
      std::min(limits.deadline,
               std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(limits.time));
  // A bounded number of draws: near-path states in walls or holes are drawn again.
  for (uint32_t draws = 0; report.trajectories.size() < extra + 1u && draws < 20 * (extra + 1u);
       ++draws) {
    if (near.Ended()) break;
    MazeState s = first.steps[pick(rng)].state;
    s.position += Eigen::Vector2d(dp(rng), dp(rng));
    s.velocity += Eigen::Vector2d(dv(rng), dv(rng));
    if (!grid_.FreeAt(s.position)) continue;
    const PlanResult plan = planner->Plan(s, near);
    ++report.tried;
    report.planning_s += plan.seconds;
    report.last_status = plan.status;
    if (plan.status == PlannerStatus::kExactSolution)
      report.trajectories.push_back(ToTrajectory(plan, model));
  }
  return report;
}

StatusOr<GrowthReport> MazeGrower::From(std::span<const double> states, const PlannerLimits& limits,
                                        uint32_t extra, const MazeModel* model) const {
  std::unique_ptr<AStarPlanner> own;
  TRAJLIB_ASSIGN_OR_RETURN(const AStarPlanner* planner, PlannerFor(model, &own));
  if (states.size() % 4 != 0) {
    return Status::InvalidArgument("states hold " + std::to_string(states.size()) +
                                   " numbers; maze states have 4 each");
  }
  GrowthReport report;
  for (size_t i = 0; i + 4 <= states.size() && !limits.Ended(); i += 4) {
    MazeState s;
    s.position = Eigen::Vector2d(states[i], states[i + 1]);
    s.velocity = Eigen::Vector2d(states[i + 2], states[i + 3]);
    const PlanResult plan = planner->Plan(s, limits);
    report.planning_s += plan.seconds;
    report.last_status = plan.status;
    if (plan.status == PlannerStatus::kInvalidStart) continue;
    ++report.tried;
    if (plan.status == PlannerStatus::kExactSolution) {
      report.trajectories.push_back(ToTrajectory(plan, model));
      if (report.trajectories.size() > extra) break;
    }
  }
  return report;
}

}  // namespace trajlib::maze
