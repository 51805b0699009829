// A footsteps file: the footholds `trajlib-dog walk --steps` executes, one after another, each a
// leg and a point on the terrain. This file parses the JSON form and checks that the robot can
// follow it; step_execution.h executes the steps.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/sim/step_execution.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

// The JSON form, an array of steps or an object holding it as "steps" (other fields are ignored):
//
//   {"steps": [{"leg": "FL", "x": 0.12, "y": 0.0736},
//              {"leg": "HR", "x": 0.0, "y": -0.0736, "z": 0.012}]}
//
// x, y in m on the terrain; z, optional, the foot centre's height (m; by default the terrain's
// height there plus the foot radius, FootholdOn).

/// The steps of `text` on `terrain`, in order. kInvalidArgument "LABEL: ..." naming the step and
/// the field for a document that is not JSON, a step that is not an object, an unknown leg, a
/// missing or non-finite number, or a foothold off the terrain.
StatusOr<std::vector<Footstep>> ParseFootsteps(std::string_view text, const std::string& label,
                                               const Heightmap& terrain);

/// Each step from the stance the ones before it leave (the feet exactly on their targets, from
/// the feet `start`): every foot within its leg's reach from the body pose that stance implies
/// (ImpliedBodyPose, CheckReachable: the robot client's check of a step, without the footstep
/// planner's limits). kInvalidArgument "LABEL: steps[i] (LEG to x, y, z): out of reach ..." for
/// the first step that is not.
Status CheckFootstepsReachable(const std::string& label, const Heightmap& terrain,
                               const Vector12d& start, const std::vector<Footstep>& steps);

}  // namespace trajlib::dog::sim
