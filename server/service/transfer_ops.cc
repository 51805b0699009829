// The pure parts of the transfer service (see transfer_ops.h).
#include "server/service/transfer_ops.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/body_pose.h"
#include "drivers/dog/model.h"
#include "drivers/dog/step_record.h"
#include "drivers/dog/terrain_generators.h"
#include "server/core/metric.h"
#include "server/dog/transfer/local_feature.h"
#include "storage/store.h"

namespace trajlib::service {

StatusOr<int> TransferAlgorithm(int32_t requested) {
  if (requested == 0 || requested == 1) return 1;
  if (requested == 2) return 2;
  return Status::InvalidArgument("transfer algorithm " + std::to_string(requested) +
                                 " (1 or 2; 0 means 1)");
}

StatusOr<std::vector<std::string>> ParseNameList(std::string_view list, const char* what,
                                                 std::size_t max_names) {
  std::vector<std::string> names;
  if (list.empty()) return names;
  std::set<std::string> seen;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = list.find(',', begin);
    const std::string name(list.substr(
        begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin));
    if (name.empty()) {
      return Status::InvalidArgument(std::string("an empty ") + what + " name in '" +
                                     std::string(list) + "'");
    }
    TRAJLIB_RETURN_IF_ERROR(
        storage::ValidateLibraryName(name).WithContext(std::string(what) + " '" + name + "'"));
    if (!seen.insert(name).second) {
      return Status::InvalidArgument(std::string(what) + " '" + name + "' is listed twice");
    }
    names.push_back(name);
    if (names.size() > max_names) {
      return Status::InvalidArgument("at most " + std::to_string(max_names) + " " + what +
                                     " names");
    }
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
  return names;
}

StatusOr<dog::Stance> StandingStance(const dog::Heightmap& terrain, double x, double y,
                                     double yaw) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(yaw)) {
    return Status::InvalidArgument("the start x, y, yaw must be finite");
  }
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  dog::Stance stance;
  for (dog::Leg leg : dog::kAllLegs) {
    const Eigen::Vector3d n = dog::NominalFoot(leg);
    const Eigen::Vector2d p(x + c * n.x() - s * n.y(), y + s * n.x() + c * n.y());
    if (!terrain.Contains(p.x(), p.y())) {
      return Status::InvalidArgument(
          "the stance at (" + storage::FormatDouble(x) + ", " + storage::FormatDouble(y) +
          ") heading " + storage::FormatDouble(yaw) + " rad has a foot off the terrain");
    }
    stance.set_foot(leg, Eigen::Vector3d(p.x(), p.y(), terrain.Height(p) + dog::kFootRadius));
  }
  return stance;
}

std::size_t MarkUnusableSteps(const dog::FootstepPlanner& planner,
                              std::vector<dog::transfer::GraphStep>* steps) {
  // A plan into the stance's own centroid checks the start and plans nothing.
  auto plannable = [&](const dog::Stance& s) {
    dog::FootstepRequest req;
    req.start = s;
    req.goal.center = dog::Centroid(s).head<2>();
    req.goal.radius = 0.01;
    return planner.Plan(req).status != dog::PlannerStatus::kInvalidStart;
  };
  // The feet on this terrain as a stance stands (on it, resting within the planner's
  // tolerances): a step that lands otherwise does not fit the terrain.
  auto fits = [&](const dog::Stance& s) { return planner.CheckStartFeet(s).ok(); };
  // Whether the planner can land within a lattice diagonal of every foot of `s`: a lattice
  // point with a finite foothold cost among the four around it.
  const double lattice = planner.params().lattice;
  auto landable = [&](const dog::Stance& s) {
    for (dog::Leg leg : dog::kAllLegs) {
      const Eigen::Vector3d f = s.foot(leg);
      const double x0 = std::floor(f.x() / lattice) * lattice;
      const double y0 = std::floor(f.y() / lattice) * lattice;
      bool any = false;
      for (double dx : {0.0, lattice}) {
        for (double dy : {0.0, lattice}) {
          any = any || std::isfinite(planner.LatticeCost(x0 + dx, y0 + dy));
        }
      }
      if (!any) return false;
    }
    return true;
  };
  std::size_t usable = 0;
  for (dog::transfer::GraphStep& s : *steps) {
    s.usable = s.usable && fits(s.start) && fits(s.end);
    if (!s.usable) continue;
    s.plannable_start = s.plannable_start && landable(s.start) && plannable(s.start);
    s.plannable_end = s.plannable_end && plannable(s.end);
    ++usable;
  }
  return usable;
}

double GapTimeLimit(double time_s, const dog::Stance& from, const dog::transfer::GapTarget& to) {
  const double d = (dog::Centroid(from).head<2>() - to.centre).norm();
  return time_s * std::clamp(d / kGapTimeLength, 1.0, kMaxGapTimeDistance / kGapTimeLength);
}

Status CheckGoalOn(const dog::Heightmap& terrain, const std::string& name, double x, double y) {
  if (terrain.Contains(x, y)) return Status::Ok();
  char m[200];
  std::snprintf(m, sizeof m, "goal (%g, %g) is off terrain '%s' (x %g..%g, y %g..%g m)", x, y,
                name.c_str(), terrain.x0(), terrain.x_max(), terrain.y0(), terrain.y_max());
  return Status::InvalidArgument(m);
}

dog::transfer::GapFiller PlannerGapFiller(std::shared_ptr<const dog::FootstepPlanner> planner,
                                          double time_s, double improve_s,
                                          const std::atomic<bool>* stop, GapObserver observe) {
  return [planner = std::move(planner), time_s, improve_s, stop, observe = std::move(observe)](
             const dog::Stance& from, const dog::transfer::GapTarget& to) {
    dog::FootstepRequest request;
    request.start = from;
    request.goal.center = to.centre;
    request.goal.radius = to.radius;
    request.goal.stance = to.stance;
    if (to.stance.has_value()) request.goal.stance_tolerance = to.stance_tolerance;
    dog::FootstepPlannerLimits limits;
    limits.time = std::chrono::duration<double>(GapTimeLimit(time_s, from, to));
    limits.improvement_time = std::chrono::duration<double>(std::max(0.0, improve_s));
    limits.max_expansions = 100000000;
    limits.stop = stop;
    const dog::FootstepPlan plan = planner->Plan(request, limits);
    if (observe) observe(from, to, plan);
    dog::transfer::GapPlan gap;
    gap.found = plan.status == dog::PlannerStatus::kExactSolution;
    if (gap.found) {
      gap.steps = plan.steps;
      gap.end = plan.stances.empty() ? from : plan.stances.back();
    }
    return gap;
  };
}

StatusOr<std::vector<LibraryStep>> LibrarySteps(const std::vector<records::Trajectory>& ts) {
  std::vector<LibraryStep> steps;
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const records::Trajectory& t = ts[i];
    const std::string who = "trajectory " + std::to_string(t.id());
    auto origin_of = [&](int segment, records::Trajectory* single) {
      if (segment < t.transfers_size()) *single->add_transfers() = t.transfers(segment);
    };
    if (t.behaviours_size() > 0) {
      StatusOr<std::vector<dog::BehaviourStep>> bs = dog::TrajectoryBehaviours(t);
      if (!bs.ok()) return bs.status().WithContext(who);
      for (std::size_t k = 0; k < bs->size(); ++k) {
        const dog::BehaviourStep& b = (*bs)[k];
        LibraryStep s;
        s.node = {b.start, b.end, true};
        s.trajectory = static_cast<int>(i);
        s.segment = static_cast<int>(k);
        s.single = dog::BehaviourTrajectory({b}, t.note(), t.label());
        s.single.set_origin(t.origin());
        origin_of(static_cast<int>(k), &s.single);
        steps.push_back(std::move(s));
      }
      continue;
    }
    StatusOr<dog::StoredSteps> stored = dog::TrajectorySteps(t);
    if (!stored.ok()) return stored.status().WithContext(who);
    for (std::size_t k = 0; k < stored->steps.size(); ++k) {
      const dog::Stance& before = stored->stances[k];
      const dog::Step& step = stored->steps[k];
      LibraryStep s;
      s.node = {before, dog::Apply(before, step), false};
      s.trajectory = static_cast<int>(i);
      s.segment = static_cast<int>(k);
      s.single = dog::StepsToTrajectory(before, {step}, t.origin(), t.note());
      origin_of(static_cast<int>(k), &s.single);
      steps.push_back(std::move(s));
    }
  }
  // Each step's successor where it was demonstrated: by its transfer origin (the source
  // library, trajectory and step + 1), else the next segment of the same trajectory.
  // Algorithm 2 transfers a step to several places: of the next step's matches, the nearest.
  std::multimap<std::tuple<std::string, uint64_t, uint32_t>, int> by_origin;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].single.transfers_size() == 0) continue;
    const records::TransferOrigin& o = steps[i].single.transfers(0);
    by_origin.emplace(std::make_tuple(o.library(), o.trajectory(), o.step()), static_cast<int>(i));
  }
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].single.transfers_size() > 0) {
      const records::TransferOrigin& o = steps[i].single.transfers(0);
      const auto [first, last] =
          by_origin.equal_range(std::make_tuple(o.library(), o.trajectory(), o.step() + 1));
      double nearest = std::numeric_limits<double>::infinity();
      for (auto it = first; it != last; ++it) {
        const double d =
            (dog::Centroid(steps[it->second].node.start) - dog::Centroid(steps[i].node.end)).norm();
        if (d < nearest) {
          nearest = d;
          steps[i].node.next = it->second;
        }
      }
    } else if (i + 1 < steps.size() && steps[i + 1].single.transfers_size() == 0 &&
               steps[i + 1].trajectory == steps[i].trajectory &&
               steps[i + 1].segment == steps[i].segment + 1) {
      steps[i].node.next = static_cast<int>(i + 1);
    }
  }
  return steps;
}

std::vector<records::Trajectory> PathTrajectories(const dog::Stance& start,
                                                  const dog::transfer::SearchResult& result,
                                                  const std::vector<LibraryStep>& steps) {
  std::vector<records::Trajectory> out;
  // Demonstrated steps played one right after another (joined, no filler between): one
  // trajectory, their segments in the path's order, each with its transfer origin.
  std::vector<dog::BehaviourStep> run;
  std::vector<records::TransferOrigin> origins;
  const records::Trajectory* first = nullptr;
  auto flush = [&] {
    if (run.empty()) return;
    records::Trajectory t = dog::BehaviourTrajectory(run, first->note(), first->label());
    t.set_origin(first->origin());
    for (const records::TransferOrigin& o : origins) *t.add_transfers() = o;
    out.push_back(std::move(t));
    run.clear();
    origins.clear();
    first = nullptr;
  };
  dog::Stance at = start;
  for (const dog::transfer::PathElement& e : result.path) {
    if (!e.filler.empty()) {
      flush();
      out.push_back(
          dog::StepsToTrajectory(at, e.filler, records::ORIGIN_PLANNER, "transfer search: gap"));
      for (const dog::Step& s : e.filler) at = dog::Apply(at, s);
    }
    if (e.step >= 0 && static_cast<std::size_t>(e.step) < steps.size()) {
      const LibraryStep& s = steps[static_cast<std::size_t>(e.step)];
      // One demonstrated behaviour with its one origin joins the run; anything else stands alone.
      std::optional<dog::BehaviourStep> behaviour;
      if (s.single.behaviours_size() == 1 && s.single.transfers_size() == 1) {
        StatusOr<std::vector<dog::BehaviourStep>> b = dog::TrajectoryBehaviours(s.single);
        if (b.ok() && b->size() == 1) behaviour = std::move(b->front());
      }
      if (behaviour) {
        if (first == nullptr) first = &s.single;
        run.push_back(std::move(*behaviour));
        origins.push_back(s.single.transfers(0));
      } else {
        flush();
        out.push_back(s.single);
      }
      at = s.node.end;
    }
  }
  flush();
  return out;
}

records::Library NewDogBehaviourLibrary(const std::string& name, const std::string& terrain,
                                        const std::string& description) {
  records::Library lib;
  lib.set_name(name);
  lib.set_robot(records::ROBOT_DOG);
  lib.set_kind(std::string(dog::kBehaviourKind));
  lib.set_environment_id(terrain);
  lib.set_description(description.substr(0, storage::kMaxDescriptionBytes));
  lib.set_state_dim(core::StateDim(records::ROBOT_DOG));
  lib.set_action_dim(core::ActionDim(records::ROBOT_DOG));
  *lib.mutable_metric() = core::DefaultMetric(records::ROBOT_DOG);
  lib.set_created_unix_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count());
  return lib;
}

}  // namespace trajlib::service
