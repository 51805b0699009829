// Named settings of the maze planner for library growth: the thesis's A* (3.3.1) and the
// settings measured to learn better. trajlib-server --maze-planner NAME takes one; its other A*
// options then change single values of it.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "idl/status.h"
#include "server/maze/astar_planner.h"

namespace trajlib::maze {

struct PlannerPreset {
  std::string name;
  std::string description;
  AStarParams astar;
  /// Time limit of one plan when a growth request gives none (s).
  double plan_time_s = 10.0;
};

/// Every preset, the thesis's first. Names are unique, lower case.
const std::vector<PlannerPreset>& PlannerPresets();

/// The preset trajlib-server grows maze libraries with unless told otherwise: the one that
/// learned best over maze A, maze B and generated mazes (exp-maze-sweep; see
/// tests/experiments/RESULTS.md).
const PlannerPreset& DefaultPlannerPreset();

/// The preset of that name; kNotFound naming the known ones otherwise.
StatusOr<PlannerPreset> FindPlannerPreset(std::string_view name);

/// The names, comma-separated (for --help and errors).
std::string PlannerPresetNames();

}  // namespace trajlib::maze
