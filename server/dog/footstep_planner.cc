// ARA* footstep planner over stance states (see footstep_planner.h).
#include "server/dog/footstep_planner.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <queue>
#include <string>
#include <unordered_map>
#include <utility>

#include "drivers/dog/flight_path.h"

namespace trajlib::dog {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

int PhaseOf(Leg leg) {
  for (int i = 0; i < kNumLegs; ++i) {
    if (kCrawlOrder[i] == leg) return i;
  }
  return 0;
}

// Appendix A.2's body target B1 while `flight` swings (drivers/dog/stance.h, with the
// planner's weights).
Eigen::Vector2d B1(const Stance& s, Leg flight, const FootstepPlannerParams& p) {
  return WeightedSupportPoint(s, flight, p.single_weight, p.action_weight, p.non_action_weight);
}

// A search state: the quantised feet and the phase (index into kCrawlOrder of the next leg).
struct Key {
  std::array<int32_t, 2 * kNumLegs> cells{};
  int32_t phase = 0;
  friend bool operator==(const Key& a, const Key& b) {
    return a.phase == b.phase && a.cells == b.cells;
  }
};

struct KeyHash {
  std::size_t operator()(const Key& k) const {
    uint64_t h = 1469598103934665603ull ^ static_cast<uint64_t>(k.phase);
    for (int32_t c : k.cells) {
      h ^= static_cast<uint64_t>(static_cast<uint32_t>(c));
      h *= 1099511628211ull;
    }
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

struct Node {
  Stance stance;
  int phase = 0;
  double g = kInf;
  double h = 0;
  double distance = 0;  // centroid to the goal region, m (0 inside)
  int parent = -1;
  Step step;           // from the parent
  int closed_in = -1;  // the search (epsilon) in which it was expanded
  bool open = false;
  bool incons = false;
};

struct OpenEntry {
  double f;
  double g;
  int node;
  friend bool operator>(const OpenEntry& a, const OpenEntry& b) {
    if (a.f != b.f) return a.f > b.f;
    return a.g < b.g;  // ties: deeper first
  }
};

std::string Cm(double metres) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.1f cm", 100.0 * metres);
  return buf;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

Status FootstepPlannerParams::Validate() const {
  TRAJLIB_RETURN_IF_ERROR(foothold.Validate());
  auto require = [](bool ok, const char* what) {
    if (ok) return Status::Ok();
    std::string m("FootstepPlanner: ");
    m.append(what);
    return Status::InvalidArgument(std::move(m));
  };
  TRAJLIB_RETURN_IF_ERROR(
      require(lattice > 0 && std::isfinite(lattice), "lattice must be positive"));
  TRAJLIB_RETURN_IF_ERROR(
      require(forward >= 0 && backward >= 0 && lateral >= 0, "windows must not be negative"));
  TRAJLIB_RETURN_IF_ERROR(require(max_step_length > 0 && std::isfinite(max_step_length),
                                  "max_step_length must be positive and finite"));
  TRAJLIB_RETURN_IF_ERROR(require(step_cost > 0, "step_cost must be positive"));
  TRAJLIB_RETURN_IF_ERROR(
      require(initial_epsilon >= 1 && epsilon_decrement > 0, "epsilons must be >= 1, > 0"));
  TRAJLIB_RETURN_IF_ERROR(require(start_height_tolerance > 0 && start_air_tolerance > 0 &&
                                      min_progress >= 0 && start_leg_extension > 0,
                                  "tolerances must be positive"));
  TRAJLIB_RETURN_IF_ERROR(
      require(body_margin >= 0 && std::isfinite(body_margin), "body_margin must not be negative"));
  TRAJLIB_RETURN_IF_ERROR(require(swing_clearance >= 0 && std::isfinite(swing_clearance) &&
                                      swing_sample > 0 && std::isfinite(swing_sample),
                                  "swing_clearance must not be negative, swing_sample must be "
                                  "positive"));
  TRAJLIB_RETURN_IF_ERROR(require(swing_roll_margin >= 0 && swing_roll_margin < 0.6,
                                  "swing_roll_margin must be in [0, 0.6) rad"));
  TRAJLIB_RETURN_IF_ERROR(require(single_weight >= 0 && action_weight >= 0 &&
                                      non_action_weight >= 0 &&
                                      single_weight + action_weight + non_action_weight > 0,
                                  "support weights must be >= 0 and not all 0"));
  TRAJLIB_RETURN_IF_ERROR(
      require(safety.min_inradius >= 0 && safety.max_diagonal > 0, "safety limits"));
  TRAJLIB_RETURN_IF_ERROR(require(safety_margin >= 0 && safety_margin < safety.max_diagonal,
                                  "safety_margin must not be negative"));
  return require(preferred_inradius >= 0 && support_weight >= 0 && std::isfinite(support_weight),
                 "preferred_inradius and support_weight must not be negative");
}

StatusOr<std::unique_ptr<FootstepPlanner>> FootstepPlanner::Create(
    Heightmap terrain, const FootstepPlannerParams& params) {
  TRAJLIB_RETURN_IF_ERROR(terrain.Validate("FootstepPlanner terrain"));
  TRAJLIB_RETURN_IF_ERROR(params.Validate());
  return std::unique_ptr<FootstepPlanner>(
      new FootstepPlanner(std::make_shared<const Heightmap>(std::move(terrain)), params, nullptr));
}

StatusOr<std::unique_ptr<FootstepPlanner>> FootstepPlanner::WithParams(
    const FootstepPlannerParams& params) const {
  TRAJLIB_RETURN_IF_ERROR(params.Validate());
  // The features depend on the lattice's points and on the two radii alone.
  const bool same_features = params.lattice == params_.lattice &&
                             params.foothold.plane_radius == params_.foothold.plane_radius &&
                             params.foothold.edge_radius == params_.foothold.edge_radius;
  return std::unique_ptr<FootstepPlanner>(
      new FootstepPlanner(terrain_, params, same_features ? lattice_features_ : nullptr));
}

FootstepPlanner::FootstepPlanner(std::shared_ptr<const Heightmap> terrain,
                                 const FootstepPlannerParams& params,
                                 std::shared_ptr<const LatticeFeatures> features)
    : terrain_(std::move(terrain)),
      params_(params),
      // Cannot fail: Create validated the terrain (not empty) and params.foothold.
      cost_(FootholdCost::Create(terrain_.get(), params.foothold).value()),
      lattice_features_(std::move(features)) {
  const FootstepPlannerParams& p = params_;
  const Heightmap& t = *terrain_;
  lx0_ = static_cast<int>(std::ceil(t.x0() / p.lattice - 1e-9));
  ly0_ = static_cast<int>(std::ceil(t.y0() / p.lattice - 1e-9));
  lnx_ = std::max(0, static_cast<int>(std::floor(t.x_max() / p.lattice + 1e-9)) - lx0_ + 1);
  lny_ = std::max(0, static_cast<int>(std::floor(t.y_max() / p.lattice + 1e-9)) - ly0_ + 1);
  const std::size_t n = static_cast<std::size_t>(lnx_) * static_cast<std::size_t>(lny_);
  if (lattice_features_ == nullptr) {
    auto computed = std::make_shared<LatticeFeatures>(n);
    for (int j = 0; j < lny_; ++j) {
      for (int i = 0; i < lnx_; ++i) {
        (*computed)[static_cast<std::size_t>(j) * lnx_ + i] =
            cost_.Features((lx0_ + i) * p.lattice, (ly0_ + j) * p.lattice);
      }
    }
    lattice_features_ = std::move(computed);
  }
  lattice_cost_.resize(n);
  for (std::size_t k = 0; k < n; ++k) lattice_cost_[k] = cost_.CostOf((*lattice_features_)[k]);
}

double FootstepPlanner::LatticeCost(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return FootholdCost::kForbidden;
  const int i = static_cast<int>(std::lround(x / params_.lattice)) - lx0_;
  const int j = static_cast<int>(std::lround(y / params_.lattice)) - ly0_;
  if (i < 0 || j < 0 || i >= lnx_ || j >= lny_) return FootholdCost::kForbidden;
  return lattice_cost_[static_cast<std::size_t>(j) * lnx_ + i];
}

Eigen::Vector3d FootstepPlanner::FootholdAt(double x, double y) const {
  return {x, y, terrain_->Height(x, y) + kFootRadius};
}

// ---------------------------------------------------------------------------------------------

// The state of one Plan call.
class FootstepPlanner::Search {
 public:
  /// `first_step_margin` false: the start's own steps need only the monitor's plain limits
  /// (the fallback of Plan when they cannot keep the margin).
  Search(const FootstepPlanner& planner, const FootstepRequest& request,
         const FootstepPlannerLimits& limits, bool first_step_margin = true)
      : pl_(planner),
        p_(planner.params_),
        req_(request),
        limits_(limits),
        first_step_margin_(first_step_margin) {}

  /// True when the search ended infeasible without a single first step.
  bool stuck() const { return stuck_; }

  FootstepPlan Run();

 private:
  Key KeyOf(const Stance& s, int phase) const {
    Key k;
    k.phase = phase;
    for (Leg leg : kAllLegs) {
      k.cells[2 * leg] = static_cast<int32_t>(std::lround(s.foot(leg).x() / p_.lattice));
      k.cells[2 * leg + 1] = static_cast<int32_t>(std::lround(s.foot(leg).y() / p_.lattice));
    }
    return k;
  }
  double GoalDistance(const Stance& s) const {
    const double d = (Centroid(s).head<2>() - req_.goal.center).norm();
    const double centroid = std::max(0.0, d - req_.goal.radius);
    if (!req_.goal.stance.has_value()) return centroid;
    // One step moves one foot at most max_step_length, the centroid a quarter of that: the
    // feet's excess over the tolerance, over 4, keeps the heuristic's scale.
    const double feet = FootDistance(s, *req_.goal.stance) - req_.goal.stance_tolerance;
    return std::max(centroid, 0.25 * std::max(0.0, feet));
  }
  double Heuristic(double distance) const {
    return distance / (0.25 * p_.max_step_length) * p_.step_cost;
  }
  Status CheckStart() const;
  void Expand(int index);
  void Reach(const Stance& s, int phase, const Step& step, double cost, int parent);
  void Push(int index) {
    Node& n = nodes_[index];
    n.open = true;
    open_.push({n.g + epsilon_ * n.h, n.g, index});
  }
  bool OutOfBudget() {
    if (expansions_ >= limits_.max_expansions) return true;
    if (limits_.stop != nullptr && limits_.stop->load(std::memory_order_relaxed)) return true;
    const auto now = Clock::now();
    if (best_goal_ >= 0 && now - found_at_ >= limits_.improvement_time) return true;
    return now - started_ >= limits_.time;
  }
  void Record(int goal_index);
  FootstepPlan Finish(PlannerStatus status, std::string message);
  void Extract(int index, FootstepPlan* plan) const;

  const FootstepPlanner& pl_;
  const FootstepPlannerParams& p_;
  const FootstepRequest& req_;
  const FootstepPlannerLimits& limits_;
  const bool first_step_margin_;
  bool stuck_ = false;
  Clock::time_point started_ = Clock::now();
  Clock::time_point found_at_;  // when the first plan was found (best_goal_ >= 0)

  std::vector<Node> nodes_;
  std::unordered_map<Key, int, KeyHash> index_;
  std::priority_queue<OpenEntry, std::vector<OpenEntry>, std::greater<OpenEntry>> open_;
  std::vector<int> incons_;
  double epsilon_ = 1;
  int search_ = 0;
  uint64_t expansions_ = 0;
  int best_goal_ = -1;  // the cheapest goal state reached
  double best_goal_g_ = kInf;
  // ARA*'s bound ε' (Likhachev, Gordon and Thrun 2003): the inflation of the last search that
  // completed with a plan, and the best lower bound on the optimal cost known — h of the start,
  // raised after each completed search to the least g + h over OPEN ∪ INCONS.
  double completed_epsilon_ = kInf;
  double lower_bound_ = 0;
  double Bound() const {
    double b = completed_epsilon_;
    if (lower_bound_ > 0) b = std::min(b, best_goal_g_ / lower_bound_);
    return std::max(1.0, b);  // h(start) > 0: step_cost and max_step_length are checked
  }
  int closest_ = -1;  // the state nearest the goal, for kApproximateSolution
  std::vector<PlanImprovement> improvements_;

  // Why the start's candidate steps were refused, per leg (for the message of an infeasible
  // plan: a user needs to know whether the stance itself is the problem).
  enum Refusal { kTooLong, kUnsafe, kNoMargin, kStanceReach, kSwingReach, kNumRefusals };
  struct FirstSteps {
    bool expanded = false;
    bool support_out_of_reach = false;  // a support foot out of reach while this leg swings
    int candidates = 0;
    int taken = 0;
    std::array<int, kNumRefusals> refused{};
  };
  std::array<FirstSteps, kNumLegs> first_{};
  std::string DescribeFirstSteps() const;

  // What every candidate step of one expansion shares.
  struct Expansion {
    int index = -1;  // the expanded node
    Stance s;        // its stance (a copy: nodes_ grows as candidates are reached)
    Leg leg = kFL;   // the leg that moves
    int next_phase = 0;
    Leg next_leg = kFL;
    bool at_start = false;
    FirstSteps* first = nullptr;  // counted at the start's first expansion only
    Eigen::Vector2d b1;           // B1 of this step
    Eigen::Quaterniond q_before;  // the stance's orientation
    Eigen::Isometry3d swing;      // the body at B1 while the foot swings
    Triangle2d support_triangle;
    Eigen::Vector3d from;        // the moving foot
    BodyPoseParams swing_reach;  // p_.body with swing_roll_margin of hip roll
    void Refuse(Refusal why) const {
      if (first != nullptr) ++first->refused[why];
    }
  };
  // The lattice cells of the moving foot's candidate window and the window's frame.
  struct Window {
    Eigen::Vector2d nominal;  // the foot's home place under the current body
    Eigen::Vector2d u, v;     // along and across the heading
    int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
  };
  // The pieces of Expand: whether the support feet reach from B1 (else none of the leg's
  // steps is tried), the window, one candidate's checks (ending in Reach when it passes) and,
  // among them, the flight path's.
  bool SupportReachable(const Expansion& e) const;
  Window CandidateWindow(const Expansion& e) const;
  void TryTarget(const Expansion& e, const Eigen::Vector3d& target, double foothold_cost);
  bool FlightPathReachable(const Expansion& e, const Eigen::Vector3d& target,
                           const Eigen::Vector2d& b2, const Eigen::Vector2d& b2p,
                           const Eigen::Quaterniond& q_after) const;
};

std::string FootstepPlanner::Search::DescribeFirstSteps() const {
  static constexpr std::array<const char*, kNumRefusals> kWhy = {
      "too long", "unsafe", "within the safety margin", "stance out of reach",
      "flight path out of reach"};
  std::string m;
  for (Leg leg : kAllLegs) {
    const FirstSteps& f = first_[leg];
    if (!f.expanded) continue;
    if (!m.empty()) m.append("; ");
    m.append(LegName(leg));
    if (f.support_out_of_reach) {
      m.append(": a support foot out of reach while it swings");
      continue;
    }
    m.append(": " + std::to_string(f.taken) + " of " + std::to_string(f.candidates) + " footholds");
    std::string why;
    for (int r = 0; r < kNumRefusals; ++r) {
      if (f.refused[r] == 0) continue;
      if (!why.empty()) why.append(", ");
      why.append(std::to_string(f.refused[r]) + " " + kWhy[r]);
    }
    if (!why.empty()) m.append(" (" + why + ")");
  }
  return m;
}

Status FootstepPlanner::CheckStartFeet(const Stance& s) const {
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d f = s.foot(leg);
    std::string name(LegName(leg));
    if (!f.allFinite()) {
      name.append(" has a non-finite coordinate");
      return Status::InvalidArgument(name);
    }
    if (!terrain_->Contains(f.x(), f.y())) {
      name.append(" is off the terrain");
      return Status::InvalidArgument(name);
    }
    // The terrain under the ball: its lowest and highest point within the foot radius.
    double low = terrain_->Height(f.x(), f.y()), high = low;
    for (int i = 0; i < 8; ++i) {
      const double a = i * std::numbers::pi / 4;
      const double h =
          terrain_->Height(f.x() + kFootRadius * std::cos(a), f.y() + kFootRadius * std::sin(a));
      low = std::min(low, h);
      high = std::max(high, h);
    }
    const double z = f.z() - kFootRadius;
    const double above = z > high ? z - high : (z < low ? z - low : 0.0);
    if (above > params_.start_air_tolerance || -above > params_.start_height_tolerance) {
      name.append(above > 0 ? " is in the air, " : " is in the ground, ");
      name.append(Cm(std::abs(above)));
      name.append(above > 0 ? " above" : " below");
      name.append(" resting on the terrain");
      return Status::InvalidArgument(name);
    }
  }
  return Status::Ok();
}

Status FootstepPlanner::Search::CheckStart() const {
  const Stance& s = req_.start;
  TRAJLIB_RETURN_IF_ERROR(pl_.CheckStartFeet(s));
  BodyPoseParams standing = p_.body;
  standing.max_leg_extension = std::max(p_.body.max_leg_extension, p_.start_leg_extension);
  return CheckReachable(ImpliedBodyPose(*pl_.terrain_, s, p_.body), s, standing);
}

void FootstepPlanner::Search::Reach(const Stance& s, int phase, const Step& step, double cost,
                                    int parent) {
  const double g = (parent >= 0 ? nodes_[parent].g : 0.0) + cost;
  const Key key = KeyOf(s, phase);
  auto [it, inserted] = index_.try_emplace(key, static_cast<int>(nodes_.size()));
  if (inserted) {
    Node n;
    n.stance = s;
    n.phase = phase;
    n.distance = GoalDistance(s);
    n.h = Heuristic(n.distance);
    nodes_.push_back(n);
  }
  const int index = it->second;
  Node& n = nodes_[index];
  if (!(g < n.g)) return;
  n.g = g;
  n.parent = parent;
  n.step = step;
  n.stance = s;  // the representative of the cell is the cheapest way into it
  if (closest_ < 0 || n.distance < nodes_[closest_].distance ||
      (n.distance == nodes_[closest_].distance && g < nodes_[closest_].g)) {
    closest_ = index;
  }
  if (n.distance <= 0) {  // goal states are not expanded
    if (g < best_goal_g_) Record(index);
    return;
  }
  if (n.closed_in == search_) {
    if (!n.incons) {
      n.incons = true;
      incons_.push_back(index);
    }
  } else {
    Push(index);
  }
}

void FootstepPlanner::Search::Record(int goal_index) {
  if (best_goal_ < 0) found_at_ = Clock::now();
  best_goal_ = goal_index;
  best_goal_g_ = nodes_[goal_index].g;
  int steps = 0;
  for (int i = goal_index; nodes_[i].parent >= 0; i = nodes_[i].parent) ++steps;
  improvements_.push_back({expansions_, Seconds(started_), best_goal_g_, epsilon_, steps});
}

void FootstepPlanner::Search::Expand(int index) {
  ++expansions_;
  Expansion e;
  e.index = index;
  e.s = nodes_[index].stance;
  const int phase = nodes_[index].phase;
  e.leg = kCrawlOrder[phase];
  e.next_phase = (phase + 1) % kNumLegs;
  e.next_leg = kCrawlOrder[e.next_phase];
  e.at_start = nodes_[index].parent < 0;
  if (e.at_start && !first_[e.leg].expanded) {
    e.first = &first_[e.leg];
    e.first->expanded = true;
  }
  // While the foot swings, the body is near B1 of this step: the support feet must reach.
  e.b1 = B1(e.s, e.leg, p_);
  // The stance's orientation, once (UprightFrame is a fifth of an expansion when recomputed).
  e.q_before = StanceOrientation(e.s);
  e.swing = BodyPoseAt(*pl_.terrain_, e.q_before, e.b1, p_.body);
  e.support_triangle = SupportTriangle(e.s, e.leg);
  e.from = e.s.foot(e.leg);
  e.swing_reach = p_.body;
  e.swing_reach.hip_roll_margin = p_.swing_roll_margin;
  if (!SupportReachable(e)) return;

  const Window w = CandidateWindow(e);
  const double d = p_.lattice;
  for (int j = w.j0; j <= w.j1; ++j) {
    for (int i = w.i0; i <= w.i1; ++i) {
      const Eigen::Vector2d q(i * d, j * d);
      const double along = (q - w.nominal).dot(w.u);
      const double across = (q - w.nominal).dot(w.v);
      if (along > p_.forward || along < -p_.backward || std::abs(across) > p_.lateral) continue;
      const double c = pl_.LatticeCost(q.x(), q.y());
      if (!std::isfinite(c)) continue;
      TryTarget(e, pl_.FootholdAt(q.x(), q.y()), c);
    }
  }
  if (p_.step_in_place) {
    const double c = pl_.cost_.Cost(e.from.x(), e.from.y());
    if (std::isfinite(c)) TryTarget(e, e.from, c);
  }
}

bool FootstepPlanner::Search::SupportReachable(const Expansion& e) const {
  for (Leg support : kAllLegs) {
    if (support != e.leg && !Reachable(e.swing, support, e.s.foot(support), p_.body)) {
      if (e.first != nullptr) e.first->support_out_of_reach = true;
      return false;
    }
  }
  return true;
}

FootstepPlanner::Search::Window FootstepPlanner::Search::CandidateWindow(const Expansion& e) const {
  // The candidate window: around the foot's home place under the current body, along a heading
  // turned from the body's towards the goal.
  const Eigen::Isometry3d body =
      BodyPoseAt(*pl_.terrain_, e.q_before, Centroid(e.s).head<2>(), p_.body);
  const Eigen::Vector2d centre = body.translation().head<2>();
  const Eigen::Vector2d body_x = body.linear().col(0).head<2>();
  const double yaw = std::atan2(body_x.y(), body_x.x());
  const Eigen::Vector2d to_goal = req_.goal.center - centre;
  double heading = yaw;
  if (to_goal.norm() > 1e-6) {
    const double turn = WrapAngle(std::atan2(to_goal.y(), to_goal.x()) - yaw);
    heading = yaw + std::clamp(turn, -p_.max_turn, p_.max_turn);
  }
  Window w;
  w.u = Eigen::Vector2d(std::cos(heading), std::sin(heading));
  w.v = Eigen::Vector2d(-w.u.y(), w.u.x());
  w.nominal = (body * NominalFoot(e.leg)).head<2>();

  const double reach = std::max({p_.forward, p_.backward}) + p_.lateral;
  const double d = p_.lattice;
  w.i0 = static_cast<int>(std::floor((w.nominal.x() - reach) / d));
  w.i1 = static_cast<int>(std::ceil((w.nominal.x() + reach) / d));
  w.j0 = static_cast<int>(std::floor((w.nominal.y() - reach) / d));
  w.j1 = static_cast<int>(std::ceil((w.nominal.y() + reach) / d));
  return w;
}

void FootstepPlanner::Search::TryTarget(const Expansion& e, const Eigen::Vector3d& target,
                                        double foothold_cost) {
  const Heightmap& terrain = *pl_.terrain_;
  const Leg leg = e.leg;
  const Eigen::Vector3d& from = e.from;
  if (e.first != nullptr) ++e.first->candidates;
  if ((target.head<2>() - from.head<2>()).norm() > p_.max_step_length) return e.Refuse(kTooLong);
  const Step step{leg, from, target};
  const SafetyVerdict verdict = CheckStep(e.s, step, p_.safety);
  if (!verdict.safe()) return e.Refuse(kUnsafe);
  const double margin = e.at_start && !first_step_margin_ ? 0.0 : p_.safety_margin;
  if (verdict.next_inradius < p_.safety.min_inradius + margin ||
      verdict.diagonal > p_.safety.max_diagonal - margin) {
    return e.Refuse(kNoMargin);
  }
  const double support_cost =
      p_.support_weight * std::max(0.0, p_.preferred_inradius - verdict.next_inradius) / 0.01;
  const Stance after = Apply(e.s, step);
  const Eigen::Quaterniond q_after = StanceOrientation(after);
  const Eigen::Isometry3d post = BodyPoseAt(terrain, q_after, Centroid(after).head<2>(), p_.body);
  for (Leg l : kAllLegs) {
    if (!Reachable(post, l, after.foot(l), p_.body)) return e.Refuse(kStanceReach);
  }
  const Eigen::Vector2d b2 = B1(after, e.next_leg, p_);
  const Eigen::Isometry3d next = BodyPoseAt(terrain, q_after, b2, p_.body);
  if (!Reachable(next, leg, target, p_.body)) return e.Refuse(kStanceReach);
  // The flight path (see swing_clearance): up from `from`, along the terrain's upper hull,
  // down onto the target; first its lift-off point, from the body at B1.
  const Eigen::Vector3d lift(0, 0, p_.swing_clearance);
  if (!Reachable(e.swing, leg, from + lift, e.swing_reach)) return e.Refuse(kSwingReach);
  // Where the body stops while the foot swings (B2'): the set-down point must reach from there.
  const Eigen::Vector2d b2p = StayInTriangle(e.b1, b2, e.support_triangle, p_.body_margin);
  const Eigen::Isometry3d land = BodyPoseAt(terrain, q_after, b2p, p_.body);
  if (!Reachable(land, leg, target, p_.body)) return e.Refuse(kStanceReach);
  if (!Reachable(land, leg, target + lift, e.swing_reach)) return e.Refuse(kSwingReach);
  if (!FlightPathReachable(e, target, b2, b2p, q_after)) return e.Refuse(kSwingReach);
  if (e.first != nullptr) ++e.first->taken;
  Reach(after, e.next_phase, step, p_.step_cost + foothold_cost + support_cost, e.index);
}

bool FootstepPlanner::Search::FlightPathReachable(const Expansion& e, const Eigen::Vector3d& target,
                                                  const Eigen::Vector2d& b2,
                                                  const Eigen::Vector2d& b2p,
                                                  const Eigen::Quaterniond& q_after) const {
  // The path between, as the executor flies it (FlightPathPoints: clearance over the
  // terrain's upper hull): every control point between the two checked above and the middle
  // of every segment. The executor moves the foot along the path by chord length and the body
  // from B1 to B2' and its orientation from the stance before the step towards the one after
  // it (as far as B2' is towards B2) by the same fraction; the path is checked from that body.
  // Checking only the highest point let a plan through whose hind foot, rising towards a
  // rock, met its hip-roll limit on the way while the body turned (the demo's course).
  const Heightmap& terrain = *pl_.terrain_;
  const Eigen::Vector2d& b1 = e.b1;
  const std::vector<Eigen::Vector3d> path =
      FlightPathPoints(terrain, e.from, target, p_.swing_clearance, p_.swing_sample);
  double path_length = 0;
  for (size_t k = 1; k < path.size(); ++k) path_length += (path[k] - path[k - 1]).norm();
  const double turn = (b2 - b1).norm() > 1e-9 ? (b2p - b1).norm() / (b2 - b1).norm() : 1.0;
  auto reach_at = [&](const Eigen::Vector3d& x, double flown) {
    const double u = path_length > 0 ? flown / path_length : 0.0;
    const Eigen::Isometry3d at =
        BodyPoseAt(terrain, e.q_before.slerp(u * turn, q_after), b1 + u * (b2p - b1), p_.body);
    return Reachable(at, e.leg, x, e.swing_reach);
  };
  // path = from, from + lift, (hull points), target + lift, target when the ends are the
  // hull's; the first and last two are checked above.
  double flown = (path.size() > 1 ? (path[1] - path[0]).norm() : 0.0);
  for (size_t k = 1; k + 2 < path.size(); ++k) {
    if (k > 1 && !reach_at(path[k], flown)) return false;
    const double segment = (path[k + 1] - path[k]).norm();
    if (!reach_at(0.5 * (path[k] + path[k + 1]), flown + 0.5 * segment)) return false;
    flown += segment;
  }
  return true;
}

void FootstepPlanner::Search::Extract(int index, FootstepPlan* plan) const {
  std::vector<int> chain;
  for (int i = index; i >= 0; i = nodes_[i].parent) chain.push_back(i);
  std::reverse(chain.begin(), chain.end());
  plan->stances.clear();
  plan->steps.clear();
  plan->stances.push_back(req_.start);
  for (std::size_t k = 1; k < chain.size(); ++k) {
    plan->steps.push_back(nodes_[chain[k]].step);
    plan->stances.push_back(nodes_[chain[k]].stance);
  }
  plan->cost = nodes_[index].g;
  plan->goal_distance = nodes_[index].distance;
}

FootstepPlan FootstepPlanner::Search::Finish(PlannerStatus status, std::string message) {
  FootstepPlan plan;
  plan.status = status;
  plan.message = std::move(message);
  if (status == PlannerStatus::kExactSolution && best_goal_ >= 0) {
    Extract(best_goal_, &plan);
    plan.epsilon = Bound();
  } else if (status == PlannerStatus::kApproximateSolution && closest_ >= 0) {
    Extract(closest_, &plan);
    plan.epsilon = epsilon_;
  } else if (status == PlannerStatus::kExactSolution) {  // the start is in the goal
    plan.stances.push_back(req_.start);
    plan.epsilon = 1;
  }
  plan.expansions = expansions_;
  plan.searches = search_ + (nodes_.empty() ? 0 : 1);
  plan.seconds = Seconds(started_);
  plan.improvements = std::move(improvements_);
  return plan;
}

FootstepPlan FootstepPlanner::Search::Run() {
  const GoalRegion& goal = req_.goal;
  if (!goal.center.allFinite() || !std::isfinite(goal.radius) || !(goal.radius > 0)) {
    return Finish(PlannerStatus::kInvalidGoal, "goal centre not finite or radius not positive");
  }
  if (goal.stance.has_value() &&
      (!goal.stance->feet.allFinite() || !std::isfinite(goal.stance_tolerance) ||
       !(goal.stance_tolerance > 0))) {
    return Finish(PlannerStatus::kInvalidGoal,
                  "goal stance not finite or stance tolerance not positive");
  }
  if (const Status start = CheckStart(); !start.ok()) {
    std::string m("start stance: ");
    m.append(start.message());
    return Finish(PlannerStatus::kInvalidStart, std::move(m));
  }
  const double start_distance = GoalDistance(req_.start);
  if (start_distance <= 0) return Finish(PlannerStatus::kExactSolution, "");
  // The goal region must overlap the terrain (the centroid lies within the feet's hull).
  const Heightmap& t = *pl_.terrain_;
  const double gx = std::clamp(goal.center.x(), t.x0(), t.x_max());
  const double gy = std::clamp(goal.center.y(), t.y0(), t.y_max());
  if ((Eigen::Vector2d(gx, gy) - goal.center).norm() > goal.radius) {
    return Finish(PlannerStatus::kInfeasible, "the goal region lies off the terrain");
  }

  epsilon_ = p_.initial_epsilon;
  lower_bound_ = Heuristic(start_distance);
  if (req_.first_leg.has_value()) {
    Reach(req_.start, PhaseOf(*req_.first_leg), Step{}, 0.0, -1);
  } else {
    for (int phase = 0; phase < kNumLegs; ++phase) Reach(req_.start, phase, Step{}, 0.0, -1);
  }
  const int start_closest = closest_;
  bool out_of_budget = false;
  for (;;) {
    // ImprovePath: expand until no open state could lead to a cheaper goal at this epsilon.
    while (!open_.empty()) {
      const OpenEntry top = open_.top();
      Node& n = nodes_[top.node];
      if (top.g != n.g || n.closed_in == search_ || !n.open) {
        open_.pop();
        continue;
      }
      if (best_goal_g_ <= top.f) break;
      if (OutOfBudget()) {
        out_of_budget = true;
        break;
      }
      open_.pop();
      n.open = false;
      n.closed_in = search_;
      Expand(top.node);
    }
    if (out_of_budget) break;
    if (best_goal_ < 0) break;  // exhausted without a plan
    completed_epsilon_ = epsilon_;
    if (limits_.improvement_time <= std::chrono::duration<double>::zero()) break;
    // Over OPEN ∪ INCONS (none left: every g is exact, the plan optimal). h from the stance
    // the node holds now: n.h is of the first stance that reached the cell, and the cheapest
    // arrival that replaced it may lie up to a lattice cell away.
    double least = kInf;
    for (const Node& n : nodes_) {
      if (n.open || n.incons) least = std::min(least, n.g + Heuristic(GoalDistance(n.stance)));
    }
    lower_bound_ = std::max(lower_bound_, std::isfinite(least) ? least : best_goal_g_);
    if (epsilon_ <= 1.0) break;
    // Next search: smaller epsilon, OPEN ∪ INCONS re-keyed, CLOSED emptied.
    epsilon_ = std::max(1.0, epsilon_ - p_.epsilon_decrement);
    ++search_;
    std::vector<int> again;
    while (!open_.empty()) {
      const int i = open_.top().node;
      open_.pop();
      if (nodes_[i].open) {  // once per state: the heap may hold stale duplicates
        nodes_[i].open = false;
        again.push_back(i);
      }
    }
    for (int i : incons_) {
      nodes_[i].incons = false;
      if (!nodes_[i].open) again.push_back(i);
    }
    incons_.clear();
    for (int i : again) Push(i);
  }

  if (best_goal_ >= 0) {
    std::string m;
    if (out_of_budget && Bound() > 1.0) {
      char buf[96];
      std::snprintf(buf, sizeof(buf), "budget ran out; plan within %.2f of optimal", Bound());
      m = buf;
    }
    return Finish(PlannerStatus::kExactSolution, std::move(m));
  }
  const bool progress = closest_ >= 0 && closest_ != start_closest &&
                        nodes_[closest_].distance <= start_distance - p_.min_progress;
  if (!out_of_budget) {
    std::string m("no safe, reachable footholds lead into the goal region");
    bool stuck = true;  // no first step at all
    for (const FirstSteps& f : first_) stuck = stuck && f.taken == 0;
    if (stuck) {
      stuck_ = true;
      m = "no safe, reachable first step from the start: " + DescribeFirstSteps();
    } else {
      m.append(" (" + std::to_string(expansions_) +
               " stances explored; first steps: " + DescribeFirstSteps() + ")");
    }
    return Finish(PlannerStatus::kInfeasible, std::move(m));
  }
  if (progress) {
    std::string m("budget ran out; plan ends ");
    m.append(Cm(nodes_[closest_].distance));
    m.append(" from the goal region");
    return Finish(PlannerStatus::kApproximateSolution, std::move(m));
  }
  return Finish(PlannerStatus::kTimeout, "budget ran out before any progress towards the goal");
}

FootstepPlan FootstepPlanner::Plan(const FootstepRequest& request,
                                   const FootstepPlannerLimits& limits) const {
  Search search(*this, request, limits);
  FootstepPlan plan = search.Run();
  if (!search.stuck() || params_.safety_margin <= 0 || !params_.first_step_fallback) return plan;
  // No first step keeps the margin (a slip can leave the robot on a stance whose every step is
  // at the monitor's limit): the first step may use the plain limits, the rest keep the margin.
  FootstepPlannerLimits rest = limits;
  rest.time = std::max(std::chrono::duration<double>(0),
                       limits.time - std::chrono::duration<double>(plan.seconds));
  rest.max_expansions =
      limits.max_expansions > plan.expansions ? limits.max_expansions - plan.expansions : 0;
  Search fallback(*this, request, rest, /*first_step_margin=*/false);
  FootstepPlan second = fallback.Run();
  second.seconds += plan.seconds;
  second.expansions += plan.expansions;
  if (fallback.stuck()) {
    // Not even the plain limits allow a first step: the first search's reasons stand.
    plan.seconds = second.seconds;
    plan.expansions = second.expansions;
    return plan;
  }
  if (!second.solved()) {
    second.message = "even with the first step within the safety margin: " + second.message;
  } else {
    second.message = second.message.empty()
                         ? "first step within the safety margin"
                         : "first step within the safety margin; " + second.message;
  }
  return second;
}

}  // namespace trajlib::dog
