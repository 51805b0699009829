// The topological graph search (see topological_search.h).
#include "server/dog/transfer/topological_search.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <queue>
#include <set>
#include <thread>
#include <tuple>

namespace trajlib::dog::transfer {
namespace {

// Rounding slack (m) in the comparisons with radii and distances.
constexpr double kSlack = 1e-9;

// The feet's horizontal centroid.
Eigen::Vector2d Centre(const Stance& s) { return Centroid(s).head<2>(); }

// The sum of the four feet's horizontal distances (m).
double HorizontalFootDistance(const Stance& a, const Stance& b) {
  double d = 0;
  for (Leg leg : kAllLegs) d += (a.foot_xy(leg) - b.foot_xy(leg)).norm();
  return d;
}

// SearchParams::heuristic_move, or when 0 the median centroid move of the usable demonstrated
// steps within [min_heuristic_move, max_centroid_move].
double HeuristicMove(const std::vector<GraphStep>& steps, const SearchParams& p) {
  if (p.heuristic_move > 0) return p.heuristic_move;
  std::vector<double> moves;
  for (const GraphStep& s : steps) {
    if (s.usable && s.demonstrated) moves.push_back((Centre(s.end) - Centre(s.start)).norm());
  }
  if (moves.empty()) return p.max_centroid_move;
  const auto mid = moves.begin() + static_cast<std::ptrdiff_t>(moves.size() / 2);
  std::nth_element(moves.begin(), mid, moves.end());
  return std::clamp(*mid, std::min(p.min_heuristic_move, p.max_centroid_move), p.max_centroid_move);
}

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

GapCache::Key GapCache::MakeKey(const Stance& from, const GapTarget& to) {
  Key k;
  k.reserve(28);
  auto mm = [&](double v) { k.push_back(std::llround(v * 1000)); };
  for (int i = 0; i < 12; ++i) mm(from.feet[i]);
  mm(to.centre.x());
  mm(to.centre.y());
  mm(to.radius);
  if (to.stance.has_value()) {
    for (int i = 0; i < 12; ++i) mm(to.stance->feet[i]);
    mm(to.stance_tolerance);
  }
  return k;
}

const GapPlan* GapCache::Find(const Stance& from, const GapTarget& to) const {
  auto it = plans_.find(MakeKey(from, to));
  return it == plans_.end() ? nullptr : &it->second;
}

void GapCache::Put(const Stance& from, const GapTarget& to, GapPlan plan) {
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
  r.heuristic_move = HeuristicMove(steps, params);
  const double cheapest = std::min(params.demonstrated_cost, params.planned_cost);
  auto h = [&](const Eigen::Vector2d& c) {
    return params.heuristic_weight * std::max(0.0, (c - goal).norm() - params.goal_radius) /
           r.heuristic_move * cheapest;
  };
  auto end_of = [&](int node) -> const Stance& { return node == 0 ? start : steps[node - 1].end; };
  auto own_cost = [&](int node) {
    if (node == goal_node) return 0.0;
    return steps[node - 1].demonstrated ? params.demonstrated_cost : params.planned_cost;
  };
  // The cost of playing step node `head` from `arrival` without a planner step between (none
  // for the goal).
  auto mismatch = [&](const Stance& arrival, int head) {
    if (head == goal_node || !(params.stance_tolerance > 0)) return 0.0;
    return params.mismatch_cost * FootDistance(arrival, steps[head - 1].start) /
           params.stance_tolerance;
  };
  auto target_of = [&](int head) {
    GapTarget t;
    if (head == goal_node) {
      t.centre = goal;
      t.radius = params.goal_radius;
    } else {
      t.centre = Centre(steps[head - 1].start);
      t.radius = params.gap_radius;
      t.stance = steps[head - 1].start;
      t.stance_tolerance = params.stance_tolerance;
    }
    return t;
  };
  // Whether `from` already lies within the gap target of step `i`'s start (the planner's goal
  // region: centroid within gap_radius, feet within stance_tolerance): a join.
  auto joins = [&](const Stance& from, int i) {
    const Stance& to = steps[static_cast<size_t>(i)].start;
    return (Centre(from) - Centre(to)).norm() <= params.gap_radius + kSlack &&
           FootDistance(from, to) <= params.stance_tolerance + kSlack;
  };
  // The gap of edge (tail -> head) when it needs no planner: the head's start joined from the
  // tail's end, or the goal already reached. Else null.
  auto trivial_gap = [&](int tail, int head) -> const GapPlan* {
    static const GapPlan kJoined{true, {}, {}};
    const Stance& from = end_of(tail);
    if (head != goal_node && joins(from, head - 1)) return &kJoined;
    if (head == goal_node && (Centre(from) - goal).norm() <= params.goal_radius + kSlack) {
      return &kJoined;
    }
    return nullptr;
  };
  // The gap plan of edge (tail -> head) when it needs none or is cached; else null.
  auto known_gap = [&](int tail, int head) -> const GapPlan* {
    if (const GapPlan* p = trivial_gap(tail, head)) return p;
    return gaps.Find(end_of(tail), target_of(head));
  };
  // The optimistic cost of an edge: the planner steps its gap needs at least, by the centroid
  // (max_centroid_move a step) and, into a step, by the feet (one foot max_step_length a step).
  auto optimistic = [&](int tail, int head) {
    const Stance& from = end_of(tail);
    if (head != goal_node && joins(from, head - 1)) return own_cost(head) + mismatch(from, head);
    const GapTarget to = target_of(head);
    const double gap = std::max(0.0, (Centre(from) - to.centre).norm() - to.radius);
    double planner_steps = std::ceil(gap / per_move - kSlack);
    if (to.stance.has_value() && params.max_step_length > 0) {
      const double feet =
          std::max(0.0, HorizontalFootDistance(from, *to.stance) - to.stance_tolerance);
      planner_steps = std::max(planner_steps, std::ceil(feet / params.max_step_length - kSlack));
    }
    return planner_steps * params.planned_cost + own_cost(head);
  };
  auto head_centroid = [&](int node) {
    return node == goal_node ? goal : Centre(steps[node - 1].end);
  };

  std::vector<double> best(static_cast<size_t>(n + 2), std::numeric_limits<double>::infinity());
  std::vector<int> parent(static_cast<size_t>(n + 2), -1);
  std::vector<bool> closed(static_cast<size_t>(n + 2), false);
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  // An unplanned entry worth planning: its head still open and its optimistic cost (a lower
  // bound of the true one) below the best known.
  auto worth_planning = [&](const Entry& e) {
    return !e.planned && !closed[static_cast<size_t>(e.node)] &&
           e.g < best[static_cast<size_t>(e.node)];
  };
  // Plans the gap of `first` (not cached) and those of the next unplanned entries of the queue,
  // batch_gaps in all and within max_gap_plans, on `threads` threads; caches every result.
  const int threads = params.threads > 0
                          ? params.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  auto plan_batch = [&](const Entry& first) {
    const int room = params.max_gap_plans - r.gap_plans;
    const int want = std::min(std::max(1, params.batch_gaps), room);
    if (want <= 0) return;
    std::vector<std::pair<int, int>> todo{{first.parent, first.node}};
    std::set<std::pair<int, int>> seen{{first.parent, first.node}};
    std::vector<Entry> held;
    const size_t scan = static_cast<size_t>(want) * 16;
    while (static_cast<int>(todo.size()) < want && !open.empty() && held.size() < scan) {
      const Entry x = open.top();
      open.pop();
      held.push_back(x);
      if (!worth_planning(x) || known_gap(x.parent, x.node) != nullptr) continue;
      if (seen.insert({x.parent, x.node}).second) todo.emplace_back(x.parent, x.node);
    }
    for (const Entry& x : held) open.push(x);
    std::vector<GapPlan> plans(todo.size());
    auto plan_one = [&](size_t i) {
      plans[i] = filler(end_of(todo[i].first), target_of(todo[i].second));
    };
    const int workers = std::min(threads, static_cast<int>(todo.size()));
    if (workers <= 1) {
      for (size_t i = 0; i < todo.size(); ++i) plan_one(i);
    } else {
      std::atomic<size_t> next{0};
      auto work = [&] {
        for (size_t i; (i = next.fetch_add(1)) < todo.size();) plan_one(i);
      };
      std::vector<std::thread> pool;
      for (int t = 1; t < workers; ++t) pool.emplace_back(work);
      work();
      for (std::thread& t : pool) t.join();
    }
    for (size_t i = 0; i < todo.size(); ++i) {
      gaps.Put(end_of(todo[i].first), target_of(todo[i].second), std::move(plans[i]));
    }
    r.gap_plans += static_cast<int>(todo.size());
    ++r.batches;
  };

  best[0] = 0;
  open.push({h(Centre(start)), 0, 0, -1, true});
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    if (closed[static_cast<size_t>(e.node)]) continue;
    if (!e.planned) {
      if (!worth_planning(e)) continue;  // its true cost cannot beat the best known
      // Plan the edge now (with a batch of others) and put it back with its true cost.
      const GapPlan* gap = known_gap(e.parent, e.node);
      if (gap == nullptr) {
        plan_batch(e);
        gap = known_gap(e.parent, e.node);
      }
      if (gap == nullptr || !gap->found) continue;
      const double g = best[static_cast<size_t>(e.parent)] +
                       static_cast<double>(gap->steps.size()) * params.planned_cost +
                       own_cost(e.node) +
                       (gap->steps.empty() ? mismatch(end_of(e.parent), e.node) : 0.0);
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
    // Successors: the nearest step starts by foot distance, and the goal when it is as near;
    // from an end no plan leaves, or into a start no plan lands on, joins only.
    const Stance& from = end_of(e.node);
    const bool plannable_end = e.node == 0 || steps[static_cast<size_t>(e.node - 1)].plannable_end;
    auto enterable = [&](int i) {
      return (plannable_end && steps[static_cast<size_t>(i)].plannable_start) || joins(from, i);
    };
    std::vector<std::pair<double, int>> near;
    for (int i = 0; i < n; ++i) {
      if (i + 1 == e.node || closed[static_cast<size_t>(i + 1)] || !steps[i].usable) continue;
      if (!enterable(i)) continue;
      near.emplace_back(FootDistance(from, steps[i].start), i + 1);
    }
    const size_t k =
        std::min<size_t>(near.size(), static_cast<size_t>(std::max(0, params.neighbours)));
    std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(k), near.end());
    near.resize(k);
    // The goal's "foot distance": four times the centroid's distance to it.
    const double goal_distance = 4 * (Centre(from) - goal).norm();
    const bool goal_enterable =
        plannable_end || (Centre(from) - goal).norm() <= params.goal_radius + kSlack;
    if (goal_enterable &&
        (params.goal_from_every_node || near.size() < static_cast<size_t>(params.neighbours) ||
         near.empty() || goal_distance <= near.back().first)) {
      near.emplace_back(goal_distance, goal_node);
    }
    // The step that followed this one where it was demonstrated.
    if (e.node != 0) {
      const int next = steps[static_cast<size_t>(e.node - 1)].next;
      if (next >= 0 && next < n && next + 1 != e.node && steps[static_cast<size_t>(next)].usable &&
          !closed[static_cast<size_t>(next + 1)] &&
          std::none_of(near.begin(), near.end(),
                       [&](const auto& x) { return x.second == next + 1; })) {
        if (enterable(next)) {
          near.emplace_back(FootDistance(from, steps[static_cast<size_t>(next)].start), next + 1);
        }
      }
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
    const GapPlan* gap = known_gap(tail, v);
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
