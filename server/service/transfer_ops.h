// The pure parts of the transfer service (transfer_handler.h): its name lists, the standing
// stance a search starts from, a basis fitted on terrains, the graph steps of a transferred
// library and the path library a search stores.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/stance.h"
#include "idl/status.h"
#include "records.pb.h"
#include "server/dog/footstep_planner.h"
#include "server/dog/transfer/pca_basis.h"
#include "server/dog/transfer/topological_search.h"

namespace trajlib::service {

/// The transfer algorithm a request asks for (TransferRequest.algorithm): 1 or 2, 0 meaning 1.
/// kInvalidArgument for any other number.
StatusOr<int> TransferAlgorithm(int32_t requested);

/// The names of a comma-separated list ("a,b"), in order. kInvalidArgument, saying `what`
/// ("source library", "terrain"), for an empty name (",," or a trailing comma), a name that
/// storage::ValidateLibraryName refuses, a name listed twice, or more than `max_names`. An
/// empty list is no names.
StatusOr<std::vector<std::string>> ParseNameList(std::string_view list, const char* what,
                                                 std::size_t max_names);

/// The dog standing in its home pose with the trunk's horizontal centre at (x, y) heading `yaw`
/// (rad): each foot at (x, y) + R(yaw) · NominalFoot(leg).xy, resting on `terrain` (its centre
/// kFootRadius above the height there). kInvalidArgument when a number is not finite or a foot
/// is off the terrain.
StatusOr<dog::Stance> StandingStance(const dog::Heightmap& terrain, double x, double y, double yaw);

/// One step of a library as a node of the topological graph, and where it came from.
struct LibraryStep {
  dog::transfer::GraphStep node;
  int trajectory = 0;  ///< index into the library's trajectories
  int segment = 0;     ///< the step's segment within it
  /// The step as a trajectory of its own (a behaviour's BehaviourTrajectory of that one step,
  /// or a planner step's StepsToTrajectory), its TransferOrigin kept; no id.
  records::Trajectory single;
};

/// Every step of a dog library's trajectories, in order: each segment of a trajectory with
/// behaviours (TrajectoryBehaviours: start and end feet of the step, demonstrated), each step of
/// one without (TrajectorySteps: the stance before and after, a planner step). GraphStep::next
/// links a step to the one that followed it where it was demonstrated: the step whose transfer
/// origin names the same source library and trajectory and the next source step (of several
/// such, Algorithm 2's matches of one step, the one whose start centroid lies nearest to this
/// step's end centroid, the first of equals), or (neither transferred) the next segment of the
/// same trajectory.
/// kInvalidArgument naming the trajectory when it is neither.
StatusOr<std::vector<LibraryStep>> LibrarySteps(const std::vector<records::Trajectory>& ts);

/// Marks unusable (GraphStep::usable false) every step whose start or end stance does not fit
/// its terrain (a foot off it, in the ground or in the air: FootstepPlanner::CheckStartFeet): a
/// transferred step can land so. Of the others, marks GraphStep::plannable_end false for a step
/// whose end `planner` refuses as a start all the same (a foot out of reach of the body pose
/// it assumes: FootstepPlanner::Plan's kInvalidStart; a demonstrated gap crossing ends so, and
/// is left by a join into its successor), and GraphStep::plannable_start false for one whose
/// start it refuses so or whose start has a foot with no lattice point of finite foothold cost
/// (FootstepPlanner::LatticeCost) among the four around it: no plan lands there. Returns the
/// steps left usable.
std::size_t MarkUnusableSteps(const dog::FootstepPlanner& planner,
                              std::vector<dog::transfer::GraphStep>* steps);

/// Hears one gap plan of a search: its start, target and the planner's answer. Called on the
/// thread that planned it.
using GapObserver = std::function<void(const dog::Stance& from, const dog::transfer::GapTarget& to,
                                       const dog::FootstepPlan& plan)>;

/// The time limit (s) of a gap plan from `from` to `to`: `time_s` per kGapTimeLength of the
/// centroid's distance to the target centre, at least `time_s` (a long gap, e.g. across new
/// ground to the goal, needs more than the short ones between steps), and at most `time_s` per
/// kGapTimeLength of kMaxGapTimeDistance (a terrain's diagonal at its longest).
inline constexpr double kGapTimeLength = 0.1;        ///< m
inline constexpr double kMaxGapTimeDistance = 30.0;  ///< m
double GapTimeLimit(double time_s, const dog::Stance& from, const dog::transfer::GapTarget& to);

/// Ok when the search goal (x, y) lies on `terrain`; kInvalidArgument "goal (x, y) is off
/// terrain 'NAME' (x a..b, y c..d m)" otherwise.
Status CheckGoalOn(const dog::Heightmap& terrain, const std::string& name, double x, double y);

/// The search's gap filler on `planner`: a plan from the gap's start into its target (the
/// GoalRegion of its centre, radius and stance), within GapTimeLimit(time_s, ...), improving a
/// first plan for at most `improve_s` more (FootstepPlannerLimits::improvement_time; 0: the first
/// plan is the answer, a gap needs a feasible filler, not the shortest), ending early (with what it
/// has) when `stop` (may be null) is set. A gap is filled by an exact solution only.
/// Thread-safe: `planner` plans on several threads at once; `observe` (may be empty) must be
/// thread-safe too.
dog::transfer::GapFiller PlannerGapFiller(std::shared_ptr<const dog::FootstepPlanner> planner,
                                          double time_s, double improve_s,
                                          const std::atomic<bool>* stop, GapObserver observe = {});

/// The trajectories of a found path (SearchPath's result over `steps`) from `start`, in order:
/// for each element its filler steps as one planner step trajectory (StepsToTrajectory, origin
/// planner), when it has any, then its graph step's `single`; demonstrated steps that follow
/// one another without filler (joined) as one behaviour trajectory instead, a segment each in
/// the path's order with its transfer origin, note, label and origin of the first: the
/// library-mode client plays a behaviour's recorded successor (the next segment) after it,
/// which the nearest-step query alone would not (the step just played can start nearer).
/// No ids.
std::vector<records::Trajectory> PathTrajectories(const dog::Stance& start,
                                                  const dog::transfer::SearchResult& result,
                                                  const std::vector<LibraryStep>& steps);

/// A new dog library of kind "behaviour" named `name` on terrain `terrain`, with the dog's
/// dimensions and default metric, created now.
records::Library NewDogBehaviourLibrary(const std::string& name, const std::string& terrain,
                                        const std::string& description);

}  // namespace trajlib::service
