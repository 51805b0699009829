// The A* trajectory planner of thesis 3.3.1.
#include "server/maze/astar_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <unordered_set>

namespace trajlib::maze {
namespace {

struct Node {
  MazeState state;
  Eigen::Vector2d action = Eigen::Vector2d::Zero();  // applied from the parent
  int repeats = 0;                                   // periods from the parent
  int32_t parent = -1;
  double g = 0;
  double h = 0;
  int multiplier = 1;     // for this node's next expansion
  int live_children = 0;  // children not (yet) known to lead nowhere
};

struct OpenEntry {
  double f;
  int32_t node;
  bool operator<(const OpenEntry& o) const { return f > o.f; }  // min-heap
};

}  // namespace

const char* PlannerStatusName(PlannerStatus status) {
  switch (status) {
    case PlannerStatus::kExactSolution:
      return "EXACT_SOLUTION";
    case PlannerStatus::kTimeout:
      return "TIMEOUT";
    case PlannerStatus::kInfeasible:
      return "INFEASIBLE";
    case PlannerStatus::kInvalidStart:
      return "INVALID_START";
  }
  return "UNKNOWN";
}

Status AStarParams::Validate() const {
  if (!(hole_cost_speed_exponent >= 1)) {
    return Status::InvalidArgument("AStarParams::hole_cost_speed_exponent must be at least 1");
  }
  if (hole_heuristic && hole_cost_speed > 0 && hole_cost_speed_exponent > 1 && step_cost <= 0) {
    // Then crawling past a hole costs next to nothing per metre: no positive field to search.
    return Status::InvalidArgument(
        "AStarParams: the hole heuristic with hole_cost_speed_exponent > 1 needs step_cost > 0");
  }
  return Status::Ok();
}

StatusOr<std::unique_ptr<AStarPlanner>> AStarPlanner::Create(const MazeModel* model,
                                                             const CSpaceGrid* grid,
                                                             const AStarParams& params) {
  TRAJLIB_RETURN_IF_ERROR(params.Validate());
  std::unique_ptr<AStarPlanner> planner(new AStarPlanner(model, grid, params));
  if (params.hole_heuristic) {
    const AStarPlanner& p = *planner;
    TRAJLIB_ASSIGN_OR_RETURN(planner->hole_field_,
                             grid->CostToGoalField([&](const Eigen::Vector2d& q) {
                               return p.LeastCostPerMetre(p.HoleTerm(q));
                             }));
  }
  return planner;
}

AStarPlanner::AStarPlanner(const MazeModel* model, const CSpaceGrid* grid,
                           const AStarParams& params)
    : model_(model), grid_(grid), params_(params) {
  const int n = static_cast<int>(std::lround(params_.max_force / params_.force_resolution));
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      actions_.emplace_back(i * params_.force_resolution, j * params_.force_resolution);
    }
  }
  walls_ = model_->layout().AllWalls();
  distance_per_period_ = params_.distance_per_period > 0
                             ? params_.distance_per_period
                             : model_->MaxDistancePerPeriod(params_.max_force, 0.25);
}

double AStarPlanner::Heuristic(const Eigen::Vector2d& p) const {
  if (params_.hole_heuristic) return params_.heuristic_weight * grid_->Interpolate(hole_field_, p);
  return params_.heuristic_weight * grid_->InterpolatedDistanceToGoal(p) / distance_per_period_;
}

double AStarPlanner::HoleTerm(const Eigen::Vector2d& p) const {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Hole& hole : model_->layout().holes) {
    nearest = std::min(nearest, (p - hole.center).norm() - hole.radius);
  }
  if (std::isinf(nearest)) return 0.0;
  const double d = std::max(nearest, 0.001);
  return params_.hole_cost / (d * d);
}

double AStarPlanner::LeastCostPerMetre(double hole) const {
  // Per period over the largest distance per period: a lower bound.
  if (params_.hole_cost_speed <= 0) return (params_.step_cost + hole) / distance_per_period_;
  const double period = model_->period();
  // At speed v a metre takes 1 / (v period) periods, each costing step_cost + hole (v / v0)^n:
  // (step_cost / v + hole v^(n-1) / v0^n) / period, least at v* where
  // (v* / v0)^n = step_cost / ((n - 1) hole), or at the top speed when v* is above it.
  const double v0 = params_.hole_cost_speed, n = params_.hole_cost_speed_exponent;
  // Exponent 1 (a cost per distance): least at the top speed. Kept in this form, not derived
  // from the general one below, so that exponent-1 plans stay the same to the last bit.
  if (n == 1 || hole <= 0) {
    return params_.step_cost / distance_per_period_ + hole / (v0 * period);
  }
  // step_cost > 0 here (the constructor refuses the hole heuristic otherwise).
  const double top_speed = distance_per_period_ / period;
  const double v =
      std::min(top_speed, v0 * std::pow(params_.step_cost / ((n - 1) * hole), 1.0 / n));
  return (params_.step_cost / v + hole * std::pow(v / v0, n) / v) / period;
}

double AStarPlanner::StepCost(const Eigen::Vector2d& p, const Eigen::Vector2d& v) const {
  double speed_factor = 1.0;
  if (params_.hole_cost_speed > 0) {
    speed_factor = v.norm() / params_.hole_cost_speed;
    if (params_.hole_cost_speed_exponent != 1) {
      speed_factor = std::pow(speed_factor, params_.hole_cost_speed_exponent);
    }
  }
  double cost = params_.step_cost + speed_factor * HoleTerm(p);
  if (params_.wall_cost > 0) {
    const Layout& layout = model_->layout();
    double clearance = std::numeric_limits<double>::infinity();
    for (const Wall& w : walls_) {
      clearance = std::min(clearance, DistanceToSegment(p, w.a, w.b) - layout.ContactDistance(w));
    }
    const double c = std::max(clearance, 0.001);
    cost += params_.wall_cost / (c * c);
  }
  return cost;
}

PlanResult AStarPlanner::Plan(const MazeState& from, const PlannerLimits& limits) const {
  const auto started = std::chrono::steady_clock::now();
  PlanResult result;
  auto finish = [&](PlannerStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return result;
  };
  const Layout& layout = model_->layout();
  const Eigen::Vector2d& p0 = from.position;
  if (!p0.allFinite() || !from.velocity.allFinite()) {
    return finish(PlannerStatus::kInvalidStart, "the start state has a non-finite number");
  }
  if (p0.x() < 0 || p0.y() < 0 || p0.x() > layout.width || p0.y() > layout.height) {
    return finish(PlannerStatus::kInvalidStart, "the start is off the board");
  }
  for (const Hole& hole : layout.holes) {
    if ((p0 - hole.center).norm() < hole.radius) {
      return finish(PlannerStatus::kInvalidStart, "the start is inside a hole");
    }
  }
  // Within the contact distance of a wall (beyond a rounding tolerance) is inside the wall.
  for (const Wall& w : layout.AllWalls()) {
    if (DistanceToSegment(p0, w.a, w.b) < layout.ContactDistance(w) - 5e-4) {
      return finish(PlannerStatus::kInvalidStart, "the start is inside a wall");
    }
  }
  const double h0 = Heuristic(p0);
  if (!std::isfinite(h0)) {
    return finish(PlannerStatus::kInfeasible, "the goal cannot be reached from the start");
  }

  auto bin = [&](const MazeState& s) {
    const auto q = [](double v, double r) {
      // Clamped before the conversion: a state of absurd speed (finite, as a request may give it)
      // must not overflow int64 (undefined); such bins wrap like any other.
      const double cell = std::clamp(std::floor(v / r), -0x1p62, 0x1p62);
      return static_cast<uint64_t>(static_cast<int64_t>(cell) & 0xffff);
    };
    return q(s.position.x(), params_.position_bin) | q(s.position.y(), params_.position_bin) << 16 |
           q(s.velocity.x(), params_.velocity_bin) << 32 |
           q(s.velocity.y(), params_.velocity_bin) << 48;
  };

  std::vector<Node> nodes;
  nodes.reserve(1 << 16);
  std::priority_queue<OpenEntry> open;
  std::unordered_set<uint64_t> closed;
  Node root;
  root.state = from;
  root.h = h0;
  nodes.push_back(root);
  open.push({h0, 0});

  // A node none of whose children leads on: expanded again with half the multiplier, or, at 1,
  // given up, which may leave its parent with no live child in turn.
  auto died = [&](int32_t n) {
    while (n >= 0) {
      Node& node = nodes[n];
      if (params_.action_multiplier && node.multiplier > 1) {
        node.multiplier /= 2;
        node.live_children = -1;  // waiting in the open list for its re-expansion
        open.push({node.g + node.h, n});
        return;
      }
      const int32_t parent = node.parent;
      if (parent < 0 || --nodes[parent].live_children > 0) return;
      n = parent;
    }
  };

  int32_t goal_node = -1;
  while (!open.empty()) {
    const int32_t n = open.top().node;
    open.pop();
    if ((result.expansions & 255) == 0 &&
        (std::chrono::steady_clock::now() - started > limits.time)) {
      return finish(PlannerStatus::kTimeout, "no plan within the time limit");
    }
    if ((result.expansions & 255) == 0 && limits.Stopped()) {
      return finish(PlannerStatus::kTimeout, "stopped: the server is shutting down");
    }
    if ((result.expansions & 255) == 0 && limits.PastDeadline()) {
      return finish(PlannerStatus::kTimeout, "no plan within the request's time budget");
    }
    if (result.expansions >= limits.max_expansions) {
      return finish(PlannerStatus::kTimeout, "no plan within the expansion limit");
    }
    const uint64_t key = bin(nodes[n].state);
    const bool reexpansion = nodes[n].live_children < 0;
    if (!reexpansion && !closed.insert(key).second && n != 0) continue;  // pruned (fig 3.2)
    ++result.expansions;
    result.closest_to_goal = std::min(result.closest_to_goal,
                                      grid_->InterpolatedDistanceToGoal(nodes[n].state.position));
    const int k = params_.action_multiplier ? nodes[n].multiplier : 1;
    int live = 0;
    for (const Eigen::Vector2d& action : actions_) {
      MazeState s = nodes[n].state;
      double g = nodes[n].g;
      bool lost = false, reached = false;
      int applied = 0;
      for (; applied < k; ++applied) {
        const StepResult r = model_->Step(s, action);
        s = r.state;
        g += StepCost(s.position, s.velocity);
        if (r.event == MazeEvent::kHole) {
          lost = true;
          break;
        }
        if (r.event == MazeEvent::kGoal) {
          reached = true;
          ++applied;
          break;
        }
      }
      // A step the model could not take finitely (from a state of absurd speed a request may
      // give, the positions overflow and meet as inf - inf) leads nowhere, like a lost marble;
      // dropped before it is binned (a NaN converts to no integer). So is one whose cost is not
      // finite (an infinite speed's hole term, inf * 0 on a board without holes): a NaN cost in
      // the open list would break its ordering.
      if (lost || !s.position.allFinite() || !s.velocity.allFinite() || !std::isfinite(g)) {
        continue;
      }
      Node child;
      child.state = s;
      child.action = action;
      child.repeats = applied;
      child.parent = n;
      child.g = g;
      child.multiplier = k + 1;
      if (reached) {
        nodes.push_back(child);
        goal_node = static_cast<int32_t>(nodes.size() - 1);
        break;
      }
      if (closed.count(bin(s)) != 0) continue;
      child.h = Heuristic(s.position);
      if (!std::isfinite(child.h)) continue;
      nodes.push_back(child);
      open.push({child.g + child.h, static_cast<int32_t>(nodes.size() - 1)});
      ++live;
    }
    if (goal_node >= 0) break;
    nodes[n].live_children = live;
    if (live == 0) died(n);
  }
  if (goal_node < 0) {
    return finish(PlannerStatus::kInfeasible, "the search space is exhausted: no plan from here");
  }
  // Rebuild the steps by replaying the (deterministic) model along the chain of nodes.
  std::vector<int32_t> chain;
  for (int32_t n = goal_node; n > 0; n = nodes[n].parent) chain.push_back(n);
  std::reverse(chain.begin(), chain.end());
  MazeState s = from;
  for (int32_t n : chain) {
    for (int i = 0; i < nodes[n].repeats; ++i) {
      result.steps.push_back({s, nodes[n].action});
      s = model_->Step(s, nodes[n].action).state;
    }
  }
  result.final_state = s;
  result.closest_to_goal = 0;
  return finish(PlannerStatus::kExactSolution, "");
}

}  // namespace trajlib::maze
