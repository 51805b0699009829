// Names of the footstep planner's statuses (see footstep_plan.h).
#include "server/dog/footstep_plan.h"

namespace trajlib::dog {

const char* PlannerStatusName(PlannerStatus status) {
  switch (status) {
    case PlannerStatus::kExactSolution:
      return "EXACT_SOLUTION";
    case PlannerStatus::kApproximateSolution:
      return "APPROXIMATE_SOLUTION";
    case PlannerStatus::kTimeout:
      return "TIMEOUT";
    case PlannerStatus::kInfeasible:
      return "INFEASIBLE";
    case PlannerStatus::kInvalidStart:
      return "INVALID_START";
    case PlannerStatus::kInvalidGoal:
      return "INVALID_GOAL";
  }
  return "UNKNOWN";
}

}  // namespace trajlib::dog
