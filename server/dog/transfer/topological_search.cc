// The topological graph search (see topological_search.h).
#include "server/dog/transfer/topological_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <tuple>

namespace trajlib::dog::transfer {
namespace {

// Rounding slack (m) in the comparisons with radii and distances.
constexpr double kSlack = 1e-9;

// The feet's horizontal centroid.
Eigen::Vector2d Centre(const Stance& s) { return Centroid(s).head<2>(); }

// Node ids: 0 the start, 1..n the steps (step i is node i + 1), n + 1 the goal.
struct Entry {
  double f;      // g + h, or the optimistic g + h of an unplanned edge
  double g;      // cost to reach the edge's head (optimistic when !planned)
  int node;      // the edge's head
  int parent;    // the edge's tail
  bool planned;  // the edge's gap has been planned (g is exact)
  bool operator>(const Entry& o) const {
    return std::tie(f, node, parent) > std::tie(o.f, o.node, o.parent);
  }
};

}  // namespace

GapCache::Key GapCache::MakeKey(const Stance& from, const Eigen::Vector2d& to) {
  Key k;
  k.reserve(14);
  for (int i = 0; i < 12; ++i) k.push_back(std::llround(from.feet[i] * 1000));
  k.push_back(std::llround(to.x() * 1000));
  k.push_back(std::llround(to.y() * 1000));
  return k;
}

const GapPlan* GapCache::Find(const Stance& from, const Eigen::Vector2d& to) const {
  auto it = plans_.find(MakeKey(from, to));
  return it == plans_.end() ? nullptr : &it->second;
}

void GapCache::Put(const Stance& from, const Eigen::Vector2d& to, GapPlan plan) {
  plans_[MakeKey(from, to)] = std::move(plan);
}

SearchResult SearchPath(const Stance& start, const Eigen::Vector2d& goal,
                        const std::vector<GraphStep>& steps, const GapFiller& filler,
                        const SearchParams& params, GapCache* cache) {
  SearchResult r;
  const int n = static_cast<int>(steps.size());
  const int goal_node = n + 1;
  GapCache local;
  GapCache& gaps = cache != nullptr ? *cache : local;
  const double per_move = params.max_centroid_move;
  const double cheapest = std::min(params.demonstrated_cost, params.planned_cost);
  auto h = [&](const Eigen::Vector2d& c) {
    return std::max(0.0, (c - goal).norm() - params.goal_radius) / per_move * cheapest;
  };
  auto end_of = [&](int node) -> const Stance& { return node == 0 ? start : steps[node - 1].end; };
  auto own_cost = [&](int node) {
    if (node == goal_node) return 0.0;
    return steps[node - 1].demonstrated ? params.demonstrated_cost : params.planned_cost;
  };
  // The gap plan of edge (tail -> head): from the tail's end to the head's start centroid (or the
  // goal). Planned once per stance pair.
  auto plan_gap = [&](int tail, int head) -> const GapPlan* {
    const Stance& from = end_of(tail);
    if (head != goal_node &&
        FootDistance(from, steps[head - 1].start) <= params.join_distance + kSlack) {
      static const GapPlan kJoined{true, {}, {}};
      return &kJoined;
    }
    if (head == goal_node && (Centre(from) - goal).norm() <= params.goal_radius + kSlack) {
      static const GapPlan kThere{true, {}, {}};
      return &kThere;
    }
    const Eigen::Vector2d to = head == goal_node ? goal : Centre(steps[head - 1].start);
    if (const GapPlan* p = gaps.Find(from, to)) return p;
    if (r.gap_plans >= params.max_gap_plans) return nullptr;
    ++r.gap_plans;
    const double radius = head == goal_node ? params.goal_radius : params.gap_radius;
    gaps.Put(from, to, filler(from, to, radius));
    return gaps.Find(from, to);
  };
  // The optimistic cost of an edge: the planner steps its centroid gap needs at least.
  auto optimistic = [&](int tail, int head) {
    const Stance& from = end_of(tail);
    if (head != goal_node &&
        FootDistance(from, steps[head - 1].start) <= params.join_distance + kSlack) {
      return own_cost(head);
    }
    const Eigen::Vector2d to = head == goal_node ? goal : Centre(steps[head - 1].start);
    const double radius = head == goal_node ? params.goal_radius : params.gap_radius;
    const double gap = std::max(0.0, (Centre(from) - to).norm() - radius);
    return std::ceil(gap / per_move - kSlack) * params.planned_cost + own_cost(head);
  };
  auto head_centroid = [&](int node) {
    return node == goal_node ? goal : Centre(steps[node - 1].end);
  };

  std::vector<double> best(static_cast<size_t>(n + 2), std::numeric_limits<double>::infinity());
  std::vector<int> parent(static_cast<size_t>(n + 2), -1);
  std::vector<bool> closed(static_cast<size_t>(n + 2), false);
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  best[0] = 0;
  open.push({h(Centre(start)), 0, 0, -1, true});
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    if (closed[static_cast<size_t>(e.node)]) continue;
    if (!e.planned) {
      // Plan the edge now and put it back with its true cost.
      const GapPlan* gap = plan_gap(e.parent, e.node);
      if (gap == nullptr || !gap->found) continue;
      const double g = best[static_cast<size_t>(e.parent)] +
                       static_cast<double>(gap->steps.size()) * params.planned_cost +
                       own_cost(e.node);
      if (g < best[static_cast<size_t>(e.node)]) {
        best[static_cast<size_t>(e.node)] = g;
        parent[static_cast<size_t>(e.node)] = e.parent;
        open.push({g + h(head_centroid(e.node)), g, e.node, e.parent, true});
      }
      continue;
    }
    if (e.parent != parent[static_cast<size_t>(e.node)] ||
        e.g > best[static_cast<size_t>(e.node)]) {
      continue;  // a stale entry
    }
    closed[static_cast<size_t>(e.node)] = true;
    ++r.expansions;
    if (e.node == goal_node) {
      r.found = true;
      r.cost = e.g;
      break;
    }
    // Successors: the nearest step starts by foot distance, and the goal when it is as near.
    const Stance& from = end_of(e.node);
    std::vector<std::pair<double, int>> near;
    for (int i = 0; i < n; ++i) {
      if (i + 1 == e.node || closed[static_cast<size_t>(i + 1)]) continue;
      near.emplace_back(FootDistance(from, steps[i].start), i + 1);
    }
    const size_t k =
        std::min<size_t>(near.size(), static_cast<size_t>(std::max(0, params.neighbours)));
    std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(k), near.end());
    near.resize(k);
    // The goal's "foot distance": four times the centroid's distance to it.
    const double goal_distance = 4 * (Centre(from) - goal).norm();
    if (near.size() < static_cast<size_t>(params.neighbours) || near.empty() ||
        goal_distance <= near.back().first) {
      near.emplace_back(goal_distance, goal_node);
    }
    for (const auto& [d, head] : near) {
      (void)d;
      const double g = e.g + optimistic(e.node, head);
      if (g >= best[static_cast<size_t>(head)]) continue;
      open.push({g + h(head_centroid(head)), g, head, e.node, false});
    }
  }
  if (!r.found) return r;
  // The path back from the goal; each element's filler is its edge's gap plan (cached).
  std::vector<int> nodes;
  for (int v = goal_node; v != 0; v = parent[static_cast<size_t>(v)]) nodes.push_back(v);
  std::reverse(nodes.begin(), nodes.end());
  int tail = 0;
  for (int v : nodes) {
    const GapPlan* gap = plan_gap(tail, v);
    PathElement el;
    el.filler = gap->steps;
    el.step = v == goal_node ? -1 : v - 1;
    r.planned += static_cast<int>(el.filler.size());
    if (v != goal_node) {
      if (steps[v - 1].demonstrated) {
        ++r.demonstrated;
      } else {
        ++r.planned;
      }
    }
    r.path.push_back(std::move(el));
    tail = v;
  }
  return r;
}

}  // namespace trajlib::dog::transfer
