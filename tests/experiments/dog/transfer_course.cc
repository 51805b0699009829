// exp-transfer's course mode (see transfer_course.h).
#include "tests/experiments/dog/transfer_course.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "drivers/dog/behaviour_record.h"
#include "server/dog/footstep_planner.h"
#include "server/dog/transfer/local_frame.h"
#include "server/service/transfer_ops.h"

namespace trajlib::experiments {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

json Summary(std::vector<double> v) {
  if (v.empty()) return json{{"count", 0}};
  std::sort(v.begin(), v.end());
  return json{
      {"count", v.size()}, {"min", v.front()}, {"median", v[v.size() / 2]}, {"max", v.back()}};
}

}  // namespace

StatusOr<json> SearchOnCourse(const std::vector<dog::transfer::TransferSource>& sources,
                              const dog::Heightmap& terrain, const dog::transfer::PcaBasis& basis,
                              const CourseSearchOptions& o,
                              std::vector<records::Trajectory>* path) {
  json out;
  const auto t0 = Clock::now();
  dog::transfer::TransferOptions topts;
  topts.match = o.match;
  topts.algorithm = o.algorithm;
  topts.algorithm2 = o.algorithm2;
  topts.algorithm2.sampling = o.match;
  TRAJLIB_ASSIGN_OR_RETURN(
      const dog::transfer::TransferResult transferred,
      dog::transfer::TransferLibraries(sources, terrain, "course", basis, topts));
  out["transfer_seconds"] = Since(t0);
  json matches = json::array();
  std::map<std::pair<std::string, uint32_t>, int> per_step;
  for (const records::Trajectory& t : transferred.trajectories) {
    const records::TransferOrigin& m = t.transfers(0);
    json match{{"source", m.library()}, {"step", m.step()},  {"x", m.x()}, {"y", m.y()},
               {"yaw", m.yaw()},        {"error", m.error()}};
    if (o.algorithm == 2) {
      match["match"] = m.match();
      match["foot_error"] = m.foot_error();
      match["modified"] = m.modified();
      match["fallback"] = m.fallback();
      match["chained"] = m.chained();
    }
    matches.push_back(std::move(match));
    ++per_step[{m.library(), m.step()}];
  }
  int most = 0;
  for (const auto& [step, n] : per_step) most = std::max(most, n);
  out["algorithm"] = o.algorithm;
  out["matches"] = matches;
  out["match_count"] = transferred.trajectories.size();
  out["steps_matched"] = per_step.size();
  out["most_matches"] = most;
  out["modified"] = transferred.modified;
  out["fallbacks"] = transferred.fallbacks;
  out["chained"] = transferred.chained;
  out["source_steps"] = transferred.source_steps;
  if (o.verbose) {
    // Where each source step ends against where the next one starts, as recorded.
    for (const dog::transfer::TransferSource& src : sources) {
      for (const records::Trajectory& t : *src.trajectories) {
        const StatusOr<std::vector<dog::BehaviourStep>> bs = dog::TrajectoryBehaviours(t);
        if (!bs.ok()) continue;
        for (size_t k = 0; k + 1 < bs->size(); ++k) {
          const StatusOr<dog::transfer::LocalFrame> f = dog::transfer::StepFrame((*bs)[k].start);
          std::fprintf(stderr, "%s step %2zu: start (%.4f %.4f) yaw %+.3f end->next start %.4f m\n",
                       src.library.c_str(), k, dog::Centroid((*bs)[k].start).x(),
                       dog::Centroid((*bs)[k].start).y(), f.ok() ? f->yaw : 0.0,
                       dog::FootDistance((*bs)[k].end, (*bs)[k + 1].start));
        }
      }
    }
    for (size_t i = 0; i < transferred.best_errors.size(); ++i) {
      std::fprintf(stderr, "source step %2zu: best error 464 * (%.2f mm)^2\n", i,
                   1e3 * std::sqrt(transferred.best_errors[i] / 464));
    }
  }
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<service::LibraryStep> steps,
                           service::LibrarySteps(transferred.trajectories));
  std::vector<dog::transfer::GraphStep> nodes;
  for (const service::LibraryStep& s : steps) nodes.push_back(s.node);
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Stance start,
                           service::StandingStance(terrain, o.start_x, o.start_y, o.start_yaw));
  dog::FootstepPlannerParams planner_params;
  planner_params.foothold.max_slope = 0.35;  // the server's default slope limit
  TRAJLIB_ASSIGN_OR_RETURN(std::shared_ptr<const dog::FootstepPlanner> planner,
                           dog::FootstepPlanner::Create(terrain, planner_params));

  const std::size_t usable = o.filter ? service::MarkUnusableSteps(*planner, &nodes) : nodes.size();
  out["usable_steps"] = usable;
  // How near each usable step's end lies to the nearest other usable step's start.
  std::vector<double> nearest;
  for (size_t i = 0; i < nodes.size(); ++i) {
    double best = 1e9;
    for (size_t j = 0; j < nodes.size(); ++j) {
      if (j != i && nodes[i].usable && nodes[j].usable) {
        best = std::min(best, dog::FootDistance(nodes[i].end, nodes[j].start));
      }
    }
    if (nodes[i].usable) nearest.push_back(best);
  }
  out["nearest_start_foot_distance"] = Summary(nearest);
  int forbidden = 0;
  for (const auto& n : nodes) forbidden += n.usable && !n.plannable_start ? 1 : 0;
  out["usable_starts_on_forbidden_footholds"] = forbidden;
  if (o.verbose) {
    // The graph's nodes: source step, match, usability, centroids, and the demonstrated
    // successor with the foot distance from this step's end to its start.
    for (size_t i = 0; i < nodes.size(); ++i) {
      const records::TransferOrigin& m = steps[i].single.transfers(0);
      const Eigen::Vector3d a = dog::Centroid(nodes[i].start);
      const Eigen::Vector3d b = dog::Centroid(nodes[i].end);
      const int next = nodes[i].next;
      std::fprintf(stderr,
                   "node %3zu: step %2u match %2u %s%s%s start (%.3f %.3f) end (%.3f %.3f) "
                   "yaw %+.3f next %d",
                   i, m.step(), m.match(), nodes[i].usable ? "usable" : "UNUSABLE",
                   nodes[i].plannable_start ? "" : " unplannable-start",
                   nodes[i].plannable_end ? "" : " unplannable-end", a.x(), a.y(), b.x(), b.y(),
                   m.yaw(), next);
      if (next >= 0) {
        std::fprintf(stderr, " (step %u) end->next start %.3f m",
                     steps[static_cast<size_t>(next)].single.transfers(0).step(),
                     dog::FootDistance(nodes[i].end, nodes[static_cast<size_t>(next)].start));
      }
      for (const dog::Stance* st : {&nodes[i].start, &nodes[i].end}) {
        dog::FootstepRequest req;
        req.start = *st;
        req.goal.center = dog::Centroid(*st).head<2>();
        req.goal.radius = 0.01;
        const dog::FootstepPlan p = planner->Plan(req);
        if (p.status == dog::PlannerStatus::kInvalidStart) {
          std::fprintf(stderr, " [%s: %s]", st == &nodes[i].start ? "start" : "end",
                       p.message.c_str());
        }
      }
      std::fprintf(stderr, "\n");
    }
  }

  std::mutex mu;
  std::map<std::string, int> kinds;
  std::map<std::string, std::vector<double>> distances, seconds;
  std::vector<double> mismatches, first_solution;
  int count = 0;
  auto observe = [&](const dog::Stance& from, const dog::transfer::GapTarget& to,
                     const dog::FootstepPlan& plan) {
    const double d = (dog::Centroid(from).head<2>() - to.centre).norm();
    std::lock_guard<std::mutex> lock(mu);
    const std::string kind = dog::PlannerStatusName(plan.status);
    ++kinds[kind];
    distances[kind].push_back(d);
    seconds[kind].push_back(plan.seconds);
    if (plan.status == dog::PlannerStatus::kExactSolution && to.stance.has_value()) {
      mismatches.push_back(
          dog::FootDistance(plan.stances.empty() ? from : plan.stances.back(), *to.stance));
    }
    if (!plan.improvements.empty()) first_solution.push_back(plan.improvements[0].seconds);
    if (o.verbose) {
      std::string feet;
      if (to.stance.has_value()) {
        const dog::Stance& end = plan.stances.empty() ? from : plan.stances.back();
        char buf[160];
        std::snprintf(buf, sizeof buf, " feet %.3f -> %.3f [", dog::FootDistance(from, *to.stance),
                      dog::FootDistance(end, *to.stance));
        feet = buf;
        for (dog::Leg leg : dog::kAllLegs) {
          std::snprintf(buf, sizeof buf, " %.3f", (end.foot(leg) - to.stance->foot(leg)).norm());
          feet += buf;
        }
        feet += " ]";
      }
      std::fprintf(stderr, "gap %3d: %.3f m%s: %s in %.2f s, %zu steps%s %s\n", ++count, d,
                   to.stance.has_value() ? "" : " (goal)", kind.c_str(), plan.seconds,
                   plan.steps.size(), feet.c_str(), plan.message.c_str());
    }
  };
  const dog::transfer::GapFiller filler =
      service::PlannerGapFiller(planner, o.gap_time_s, o.gap_improve_s, nullptr, observe);
  dog::transfer::SearchParams params = o.search;
  params.threads = o.threads;
  dog::transfer::GapCache cache;
  const auto t1 = Clock::now();
  const dog::transfer::SearchResult r = dog::transfer::SearchPath(
      start, Eigen::Vector2d(o.goal_x, o.goal_y), nodes, filler, params, &cache);
  const double search_s = Since(t1);
  if (o.verbose && r.found) {
    std::string line = "path:";
    for (const dog::transfer::PathElement& e : r.path) {
      if (!e.filler.empty()) line += " +" + std::to_string(e.filler.size()) + "p";
      if (e.step >= 0) {
        const records::TransferOrigin& m = steps[static_cast<size_t>(e.step)].single.transfers(0);
        line += " " + std::to_string(m.step()) + "/" + std::to_string(m.match());
      }
    }
    std::fprintf(stderr, "%s goal\n", line.c_str());
  }
  const auto t2 = Clock::now();
  const dog::transfer::SearchResult again = dog::transfer::SearchPath(
      start, Eigen::Vector2d(o.goal_x, o.goal_y), nodes, filler, params, &cache);
  const double cached_s = Since(t2);
  out["search"] = json{{"found", r.found},
                       {"steps", r.demonstrated + r.planned},
                       {"demonstrated", r.demonstrated},
                       {"planned", r.planned},
                       {"cost", r.cost},
                       {"gap_plans", r.gap_plans},
                       {"expansions", r.expansions},
                       {"batches", r.batches},
                       {"heuristic_move", r.heuristic_move},
                       {"threads", params.threads},
                       {"seconds", search_s},
                       {"cached_seconds", cached_s},
                       {"cached_gap_plans", again.gap_plans}};
  out["gaps"] = kinds;
  json by_kind;
  for (const auto& [k, v] : distances) {
    by_kind[k] = json{{"distance_m", Summary(v)}, {"seconds", Summary(seconds[k])}};
  }
  out["gap_detail"] = by_kind;
  out["filled_gap_end_to_step_start_foot_distance"] = Summary(mismatches);
  out["first_solution_seconds"] = Summary(first_solution);
  if (path != nullptr) {
    path->clear();
    if (r.found) *path = service::PathTrajectories(start, r, steps);
  }
  return out;
}

}  // namespace trajlib::experiments
