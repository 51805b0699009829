// The footstep planner of thesis 3.4.1 (the thesis used an external one, [10]): ARA* over stance
// states with the fixed crawl order, footholds on a lattice, IK reachability and the safety
// monitor as constraints, foothold costs from the heightmap.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "drivers/dog/body_pose.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/safety_monitor.h"
#include "drivers/dog/stance.h"
#include "idl/status.h"
#include "server/dog/foothold_cost.h"
#include "server/dog/footstep_plan.h"

namespace trajlib::dog {

/// Where the dog should go: the horizontal centroid of its four feet within `radius` of
/// `center` (world frame, m), and, when `stance` is set, also the four feet within
/// `stance_tolerance` of its feet (the sum of the four 3-D foot distances, FootDistance, m): how
/// the topological search lands the dog on the start of a stored step. Footholds lie on the
/// lattice, so a tolerance below about 4 · lattice / √2 may be unreachable.
struct GoalRegion {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.05;
  std::optional<Stance> stance;
  double stance_tolerance = 0.08;
};

/// One planning request.
struct FootstepRequest {
  Stance start;  ///< foot centres, each resting on the terrain
  GoalRegion goal;
  /// The leg to move first; the rest follow kCrawlOrder. Unset: any leg may begin (the search
  /// starts from all four phases at once) — the client that knows which leg moved last sets it.
  std::optional<Leg> first_leg;
};

/// Budget of one request: whichever runs out first. Tests use max_expansions (deterministic);
/// the server uses time.
struct FootstepPlannerLimits {
  std::chrono::duration<double> time = std::chrono::seconds(1);
  uint64_t max_expansions = 1000000;
  /// When set and true, the search ends as if its time had run out (the anytime answer so far):
  /// how a server that stops ends the plans in progress. Must outlive the call.
  const std::atomic<bool>* stop = nullptr;
  /// Once a first plan is found, the search goes on improving it (ARA*'s smaller inflations)
  /// for at most this long, then answers with the best so far (kExactSolution). 0: it answers
  /// with the first plan, the most inflated search's, as soon as that search completes (a caller
  /// that needs a feasible plan, not a short one: the transfer search's gap filler). The
  /// default never ends the improvement before `time` does.
  std::chrono::duration<double> improvement_time = std::chrono::duration<double>::max();
};

/// Parameters of the search. Lengths in m. The thesis gives none of these ([10] is external);
/// each default says where it comes from.
struct FootstepPlannerParams {
  FootholdCostParams foothold;
  SafetyLimits safety;  ///< 3.4.1's 4 cm and 36 cm, as hard constraints on every step
  /// The support the plan itself creates keeps this much (m) inside the monitor's limits: every
  /// step's next support triangle (the monitor's "probable next step", after this one) has an
  /// in-circle radius of at least safety.min_inradius + safety_margin, and the flight foot ends
  /// at most safety.max_diagonal - safety_margin from its diagonal partner. Only the first
  /// step's own support, which the start gives, is held to the plain limit. The robot's monitor
  /// checks the measured feet, which land a little off their targets; the margin keeps plans
  /// off the limit the monitor would reject them at (2 mm chosen by exp-dog-table31 and
  /// exp-dog-rocks; see tests/experiments/RESULTS.md). When no first step from the start
  /// keeps the margin (a slip can leave every step of a stance at the limit), Plan searches
  /// again with the plain limits for the first step alone and says so in the plan's message
  /// (first_step_fallback false: not).
  double safety_margin = 0.002;
  bool first_step_fallback = true;
  /// A soft preference for support beyond the monitor's limit: a step whose next support
  /// triangle (the monitor's "probable next step", after this one) has an in-circle radius below
  /// `preferred_inradius` (m) costs `support_weight` more per centimetre it lacks. Off by
  /// default (0): safety_margin does its job, and the wider stances the cost buys were harder to
  /// execute (exp-dog-table31, exp-dog-rocks; see tests/experiments/RESULTS.md). (The
  /// home stance gives 0.041 m, which is why the margin leaves the start's own support to the
  /// plain limit.)
  double preferred_inradius = 0.045;
  double support_weight = 0.0;
  BodyPoseParams body;
  /// Spacing of the world-aligned lattice on which footholds lie; also the resolution at which
  /// stances count as the same search state.
  double lattice = 0.02;
  /// The candidate window of the moving foot, around its home place under the body pose implied
  /// by the current stance, along the heading (forward/backward) and across it (lateral). The
  /// home-pose reach on flat ground is −5.4…+12.2 cm along the body (front feet; mirrored for
  /// hind ones) and ±5 cm inwards, so the window covers what IK allows.
  double forward = 0.12;
  double backward = 0.05;
  double lateral = 0.04;
  /// The window's heading turns from the body's towards the goal by at most this (rad).
  double max_turn = 0.35;
  /// Largest horizontal length of one step. Also the heuristic's bound: one step moves the body
  /// centroid at most max_step_length / 4, so h = distance / (max_step_length / 4) · step_cost is
  /// admissible.
  double max_step_length = 0.2;
  /// Whether a foot may be put down where it is (a step in place, as the thesis's planner did when
  /// a foot could not move forward): it lets the crawl order go on.
  bool step_in_place = true;
  /// Cost of one step; the foothold cost of its target is added.
  double step_cost = 1.0;
  /// ARA*: the first search inflates the heuristic by initial_epsilon, each next one by
  /// epsilon_decrement less, down to 1. The admissible heuristic underestimates a crawl's steps
  /// about twofold, so a large first inflation: too small finds no first plan within the
  /// budget, too large wanders over ramps and leaves no time to improve (5 chosen by
  /// bench-footstep-planner, exp-dog-rocks and exp-dog-table31; see
  /// tests/experiments/RESULTS.md).
  double initial_epsilon = 5.0;
  double epsilon_decrement = 0.5;
  /// A start foot may be this far below (m) resting on the terrain, or start_air_tolerance
  /// above it; more is kInvalidStart ("in the ground" / "in the air"). Resting means on any
  /// terrain point under the foot ball. The start is a measured stance: a foot pressed against
  /// a rock's side stands higher than the ground at its centre, so the air tolerance is wider
  /// (exp-dog-table31 replans from such stances; see tests/experiments/RESULTS.md).
  double start_height_tolerance = 0.02;
  double start_air_tolerance = 0.05;
  /// The start's feet count as reachable up to this distance (m) from their pitch joints: the
  /// robot stands there, so up to nearly a straight leg (0.1771 m), while new footholds keep
  /// to body.max_leg_extension (0.165 m, which measured stances exceed a little; see
  /// tests/experiments/RESULTS.md).
  double start_leg_extension = 0.175;
  /// A plan that stops short must end at least this much closer to the goal than the start to be
  /// kApproximateSolution rather than kTimeout.
  double min_progress = 0.01;
  /// Weights of the body target B1 inside the support triangle while a foot swings (appendix A.2,
  /// the same leaning towards the "action" leg as drivers/dog/sim): the support feet must be
  /// reachable from there, and the target from the next step's B1.
  double single_weight = 0.3;
  double action_weight = 0.4;
  double non_action_weight = 0.3;
  /// The flight foot's path as drivers/dog/sim flies it: straight up by swing_clearance, over
  /// the terrain's profile between the footholds at that clearance, down onto the target (the
  /// sim's StepParams::clearance, 2.5 cm). Its lift-off point must be reachable from the body at
  /// B1 of the step, the path's points from the body on the way from B1 to B2' (see the class
  /// comment), and its point above the target from B2'. Without this a plan could ask a
  /// hind foot far behind the body to lift over a rock it cannot reach over, and the executor
  /// would drop or topple the body (seen by exp-dog-rocks on modular rocks).
  double swing_clearance = 0.025;
  /// Hip roll (rad) the flight path's points must keep from the joint's limits
  /// (BodyPoseParams::hip_roll_margin), against the executor's body differing from this model
  /// of it while the foot swings.
  double swing_roll_margin = 0.05;
  /// Spacing (m) at which the terrain profile under the flight path is sampled (the sim's 5 mm).
  double swing_sample = 0.005;
  /// While the foot swings, the executor moves the body from B1 towards the next step's B1 only
  /// as far as it stays this far inside the current support triangle (B2' of appendix A, the
  /// sim's StepParams::margin, 2 cm): the set-down point is checked from there, not from the
  /// next step's B1, which often lies outside the triangle.
  double body_margin = 0.02;

  /// kInvalidArgument naming the parameter when one is out of range: foothold does not
  /// Validate(), lattice, windows, max_step_length, step_cost, tolerances or swing_sample not
  /// positive, swing_clearance or body_margin negative, epsilons below 1 or a decrement not
  /// positive, and the like (the message says which).
  Status Validate() const;
};

/// ARA* (Likhachev, Gordon, Thrun 2003) over stance states: a state is the four feet, quantised
/// to the lattice, and the leg to move next in kCrawlOrder. From a state, the next leg may land on
/// every lattice point of its candidate window (and in place) for which
///   - the foothold cost is finite (slope, roughness, edges: FootholdCost),
///   - the step is no longer than max_step_length,
///   - the safety monitor passes it (CheckStep with params.safety) with safety_margin to spare on
///     the support it creates,
///   - all four feet are reachable (Reachable) from the body pose the new stance implies
///     (ImpliedBodyPose), the three support feet from the body at B1 of the step, and the target
///     from the body at B1 of the probable next step and from B2' (where the body stops on its
///     way there while the foot swings, see body_margin),
///   - the flight path is reachable with swing_roll_margin of hip roll to spare: its
///     lift-off point from B1, its set-down point from B2', and between them every point of
///     the path the executor flies (FlightPathPoints, swing_clearance over the terrain's upper
///     hull, and the middle of each segment) from the body moving from B1 to B2' and turning
///     from the stance before the step towards the one after it by the fraction of the path
///     flown.
/// The first search runs with the heuristic inflated by initial_epsilon; when it finds a plan,
/// the next search reuses its states with a smaller inflation, and so on to 1, until the budget
/// runs out: the best plan so far is returned (anytime), with the bound it was found under.
///
/// Holds the terrain (shared with the planners WithParams makes from it), the foothold features of
/// every lattice point on it (one FootholdCost query per lattice point, computed when the planner
/// is made; shared likewise) and their costs under its own parameters. Plan is const and keeps
/// its search on its stack: several threads may plan on one planner at once.
class FootstepPlanner {
 public:
  FootstepPlanner(const FootstepPlanner&) = delete;
  FootstepPlanner& operator=(const FootstepPlanner&) = delete;
  FootstepPlanner(FootstepPlanner&&) = delete;
  FootstepPlanner& operator=(FootstepPlanner&&) = delete;

  /// The planner on `terrain`. kInvalidArgument if the terrain does not Validate() or params
  /// do not Validate(). Not movable (the foothold cost points into it): held by pointer.
  static StatusOr<std::unique_ptr<FootstepPlanner>> Create(
      Heightmap terrain, const FootstepPlannerParams& params = {});

  /// A planner on this one's terrain with other parameters, e.g. another slope limit: it shares
  /// the terrain (no copy) and, when `params` keeps the lattice spacing and the foothold cost's
  /// plane_radius and edge_radius, the lattice's foothold features, so that only their costs are
  /// computed again. Plans exactly as Create(terrain(), params) would. kInvalidArgument if
  /// params do not Validate(). Thread-safe.
  StatusOr<std::unique_ptr<FootstepPlanner>> WithParams(const FootstepPlannerParams& params) const;

  /// Plans from request.start into request.goal. Statuses: kInvalidStart (a foot not finite, off
  /// the terrain, more than start_height_tolerance from resting on it, or out of reach from the
  /// implied body pose — the message names the leg), kInvalidGoal, kExactSolution (also when the
  /// start is already in the goal: no steps), kApproximateSolution, kTimeout, kInfeasible (also,
  /// at once, when the goal region does not meet the terrain). Never throws on a request.
  FootstepPlan Plan(const FootstepRequest& request, const FootstepPlannerLimits& limits = {}) const;

  /// The feet part of Plan's kInvalidStart check of a start stance: every foot finite, on the
  /// terrain and resting on it (within start_height_tolerance below, start_air_tolerance above);
  /// kInvalidArgument naming the leg and the fault otherwise. A stance that passes it and is
  /// still kInvalidStart has a foot out of reach from the body pose the feet imply (a recorded
  /// behaviour's own body pose may reach it). Thread-safe.
  Status CheckStartFeet(const Stance& stance) const;

  /// The foothold cost at lattice point (x, y) as the planner sees it (the cached value at the
  /// nearest lattice point; kForbidden off the terrain).
  double LatticeCost(double x, double y) const;
  /// The foot centre resting on the terrain at (x, y): terrain height + kFootRadius.
  Eigen::Vector3d FootholdAt(double x, double y) const;

  const Heightmap& terrain() const { return *terrain_; }
  const FootstepPlannerParams& params() const { return params_; }
  const FootholdCost& foothold_cost() const { return cost_; }

 private:
  class Search;

  using LatticeFeatures = std::vector<FootholdFeatures>;  // row-major, x fastest

  // Checks nothing: Create and WithParams do. `features` null: computed here.
  FootstepPlanner(std::shared_ptr<const Heightmap> terrain, const FootstepPlannerParams& params,
                  std::shared_ptr<const LatticeFeatures> features);

  std::shared_ptr<const Heightmap> terrain_;
  FootstepPlannerParams params_;
  FootholdCost cost_;
  // Lattice points (ix, iy) at (ix * lattice, iy * lattice), ix in [lx0_, lx0_ + lnx_).
  int lx0_ = 0;
  int ly0_ = 0;
  int lnx_ = 0;
  int lny_ = 0;
  std::shared_ptr<const LatticeFeatures> lattice_features_;
  std::vector<double> lattice_cost_;  // row-major, x fastest
};

}  // namespace trajlib::dog
