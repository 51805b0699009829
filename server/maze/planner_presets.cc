// The maze planner's named settings (see planner_presets.h).
#include "server/maze/planner_presets.h"

namespace trajlib::maze {
namespace {

constexpr const char* kDefaultPreset = "speed2";

std::vector<PlannerPreset> MakePresets() {
  std::vector<PlannerPreset> presets;
  PlannerPreset thesis;
  thesis.name = "thesis";
  thesis.description =
      "the thesis's A* (3.3.1): hole cost 1e-3 per period over the squared distance to a hole, "
      "c-space distance heuristic inflated x15, 10 s per plan";
  presets.push_back(thesis);

  // The hole cost per distance, growing with the square of the speed, and a heuristic that
  // counts the least hole cost to the goal (measured by exp-maze-learning and exp-maze-sweep;
  // see tests/experiments/RESULTS.md).
  PlannerPreset speed2;
  speed2.name = "speed2";
  speed2.description =
      "hole cost 3e-3 per distance, scaled by (speed / 0.15 m/s)^2; heuristic with the least hole "
      "cost to the goal, inflated x3; 30 s per plan";
  speed2.astar.hole_cost = 3e-3;
  speed2.astar.hole_cost_speed = 0.15;
  speed2.astar.hole_cost_speed_exponent = 2;
  speed2.astar.hole_heuristic = true;
  speed2.astar.heuristic_weight = 3;
  speed2.plan_time_s = 30;
  presets.push_back(speed2);
  return presets;
}

}  // namespace

const std::vector<PlannerPreset>& PlannerPresets() {
  static const std::vector<PlannerPreset> kPresets = MakePresets();
  return kPresets;
}

const PlannerPreset& DefaultPlannerPreset() {
  static const PlannerPreset kDefault = *FindPlannerPreset(kDefaultPreset);
  return kDefault;
}

StatusOr<PlannerPreset> FindPlannerPreset(std::string_view name) {
  for (const PlannerPreset& p : PlannerPresets()) {
    if (p.name == name) return p;
  }
  return Status::NotFound("no maze planner preset '" + std::string(name) +
                          "' (known: " + PlannerPresetNames() + ")");
}

std::string PlannerPresetNames() {
  std::string names;
  for (const PlannerPreset& p : PlannerPresets()) {
    if (!names.empty()) names += ", ";
    names += p.name;
  }
  return names;
}

}  // namespace trajlib::maze
