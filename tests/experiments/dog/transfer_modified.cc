// exp-transfer's modified-terrain mode (see transfer_modified.h).
#include "tests/experiments/dog/transfer_modified.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/model.h"
#include "drivers/dog/terrain_modify.h"
#include "server/dog/transfer/local_feature.h"
#include "server/dog/transfer/local_frame.h"

namespace trajlib::experiments {

namespace transfer = dog::transfer;
using json = nlohmann::json;

bool FootTouchesReplaced(double x, double x_from) { return x + dog::kFootRadius >= x_from; }

bool StepTouchesReplaced(const dog::BehaviourStep& step, double x_from) {
  for (dog::Leg leg : dog::kAllLegs) {
    if (FootTouchesReplaced(step.start.foot(leg).x(), x_from) ||
        FootTouchesReplaced(step.end.foot(leg).x(), x_from)) {
      return true;
    }
  }
  return false;
}

namespace {

// The largest height change (m) of a node within kFootRadius (horizontally) of `foot`.
double ChangeUnderFoot(const Eigen::Vector3d& foot, const dog::Heightmap& before,
                       const dog::Heightmap& after) {
  const double r = dog::kFootRadius, res = before.resolution();
  const int ix0 = std::max(0, static_cast<int>(std::floor((foot.x() - r - before.x0()) / res)));
  const int ix1 =
      std::min(before.nx() - 1, static_cast<int>(std::ceil((foot.x() + r - before.x0()) / res)));
  const int iy0 = std::max(0, static_cast<int>(std::floor((foot.y() - r - before.y0()) / res)));
  const int iy1 =
      std::min(before.ny() - 1, static_cast<int>(std::ceil((foot.y() + r - before.y0()) / res)));
  double change = 0;
  for (int iy = iy0; iy <= iy1; ++iy) {
    for (int ix = ix0; ix <= ix1; ++ix) {
      if ((before.NodePosition(ix, iy) - foot.head<2>()).norm() > r) continue;
      change = std::max(change, std::abs(before.at(ix, iy) - after.at(ix, iy)));
    }
  }
  return change;
}

json Summary(std::vector<double> v) {
  if (v.empty()) return json{{"n", 0}};
  std::sort(v.begin(), v.end());
  return json{{"n", v.size()}, {"min", v.front()}, {"median", v[v.size() / 2]}, {"max", v.back()}};
}

}  // namespace

double ChangeUnderFootholds(const dog::BehaviourStep& step, const dog::Heightmap& before,
                            const dog::Heightmap& after) {
  double change = 0;
  for (dog::Leg leg : dog::kAllLegs) {
    change = std::max({change, ChangeUnderFoot(step.start.foot(leg), before, after),
                       ChangeUnderFoot(step.end.foot(leg), before, after)});
  }
  return change;
}

bool StepTouchesChangedCells(const dog::BehaviourStep& step, const dog::Heightmap& before,
                             const dog::Heightmap& after, double tolerance) {
  return ChangeUnderFootholds(step, before, after) > tolerance;
}

bool WindowBefore(double x, double y, double yaw, double x_from) {
  (void)y;
  const double hx = 0.5 * (transfer::kFeatureNx - 1) * transfer::kFeatureSpacing;
  const double hy = 0.5 * (transfer::kFeatureNy - 1) * transfer::kFeatureSpacing;
  // The window's farthest corner along +x.
  const double reach = hx * std::abs(std::cos(yaw)) + hy * std::abs(std::sin(yaw));
  return x + reach < x_from;
}

StatusOr<json> TransferOntoModified(const ModifiedCourseSource& source,
                                    const transfer::PcaBasis& basis, const ModifiedOptions& options,
                                    std::FILE* log) {
  const double seam = options.replace_after;
  TRAJLIB_ASSIGN_OR_RETURN(
      const dog::Heightmap modified,
      dog::ReplaceWithNewTerrain(*source.terrain, dog::TerrainKind::kModularRocks,
                                 options.replace_seed, seam, options.seam));
  const auto t0 = std::chrono::steady_clock::now();
  TRAJLIB_ASSIGN_OR_RETURN(
      const transfer::TransferResult r,
      transfer::TransferLibraries(source.libraries, modified, source.name + "-modified", basis,
                                  {options.match, 0, {}}));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Per source step, in TransferLibraries's order: demonstration after demonstration.
  std::map<std::string, size_t> demo_index, offset;
  size_t total = 0;
  for (size_t i = 0; i < source.libraries.size(); ++i) {
    demo_index[source.libraries[i].library] = i;
    offset[source.libraries[i].library] = total;
    total += source.steps[i]->size();
  }
  struct Recorded {
    bool unchanged = false, window_before = false, replaced = false;
    transfer::LocalFrame frame;
  };
  std::vector<Recorded> recorded;
  int unchanged = 0, window_before = 0, replaced = 0;
  std::vector<double> replaced_own;
  for (size_t i = 0; i < source.libraries.size(); ++i) {
    for (const dog::BehaviourStep& step : *source.steps[i]) {
      Recorded rec;
      const StatusOr<transfer::LocalFrame> f = transfer::StepFrame(step.start);
      if (f.ok()) rec.frame = *f;
      rec.replaced = StepTouchesReplaced(step, seam);
      rec.unchanged = !rec.replaced && f.ok();
      rec.window_before = f.ok() && WindowBefore(f->origin.x(), f->origin.y(), f->yaw, seam);
      unchanged += rec.unchanged;
      window_before += rec.window_before;
      replaced += rec.replaced;
      if (rec.replaced && recorded.size() < r.best_errors.size() &&
          std::isfinite(r.best_errors[recorded.size()])) {
        replaced_own.push_back(r.best_errors[recorded.size()]);
      }
      recorded.push_back(rec);
    }
  }
  if (recorded.size() != total || r.best_errors.size() != total) {
    return Status::Internal("transfer onto the modified course: step counts disagree");
  }
  int back = 0, back_window = 0, on_replaced = 0, on_changed = 0;
  // For the threshold: matches on changed cells (false) and matches back on unchanged cells (true).
  std::vector<double> back_errors, replaced_errors, changed_errors, kept_errors;
  for (const records::Trajectory& t : r.trajectories) {
    const records::TransferOrigin& origin = t.transfers(0);
    const Recorded& rec = recorded[offset.at(origin.library()) + origin.step()];
    TRAJLIB_ASSIGN_OR_RETURN(const std::vector<dog::BehaviourStep> moved,
                             dog::TrajectoryBehaviours(t));
    const dog::BehaviourStep& step = moved.front();
    const double dp =
        std::hypot(origin.x() - rec.frame.origin.x(), origin.y() - rec.frame.origin.y());
    const double dyaw =
        std::abs(std::remainder(origin.yaw() - rec.frame.yaw, 2 * std::numbers::pi)) * 180 /
        std::numbers::pi;
    const bool matched_back = dp <= options.position_m && dyaw <= options.yaw_deg;
    if (rec.unchanged && matched_back) {
      ++back;
      back_errors.push_back(origin.error());
    }
    if (rec.window_before && matched_back) ++back_window;
    if (StepTouchesReplaced(step, seam)) {
      ++on_replaced;
      replaced_errors.push_back(origin.error());
      if (options.verbose && log != nullptr) {
        std::fprintf(
            log,
            "  on the replaced part: %s step %u recorded at (%.3f, %.3f) matched at "
            "(%.3f, %.3f, %.1f deg), error %.2e m^2, height change under its feet %.1f mm\n",
            origin.library().c_str(), origin.step(), rec.frame.origin.x(), rec.frame.origin.y(),
            origin.x(), origin.y(), origin.yaw() * 180 / std::numbers::pi, origin.error(),
            1000 * ChangeUnderFootholds(step, *source.terrain, modified));
      }
    }
    if (StepTouchesChangedCells(step, *source.terrain, modified, options.changed_height)) {
      ++on_changed;
      changed_errors.push_back(origin.error());
    } else if (rec.unchanged && matched_back) {
      kept_errors.push_back(origin.error());
    }
  }
  auto fraction = [](int a, int b) { return b > 0 ? static_cast<double>(a) / b : 0.0; };
  // What each threshold would keep: a discard only drops matches, the best poses stay the same.
  json sweep = json::array();
  for (double mm : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 4.0}) {
    const double t = transfer::kFeatureSize * (mm * 1e-3) * (mm * 1e-3);
    auto count = [t](const std::vector<double>& v) {
      return std::count_if(v.begin(), v.end(), [t](double e) { return e <= t; });
    };
    sweep.push_back(json{{"rms_mm", mm},
                         {"max_error", t},
                         {"matched_back", count(back_errors)},
                         {"on_replaced", count(replaced_errors)},
                         {"on_changed_cells", count(changed_errors)}});
  }
  return json{
      {"name", source.name},
      {"replace_after_m", seam},
      {"replace_seed", std::to_string(options.replace_seed)},
      {"steps", total},
      {"matched", r.trajectories.size()},
      {"discarded", r.discarded + r.unplaceable},
      {"unchanged",
       {{"steps", unchanged}, {"matched_back", back}, {"fraction", fraction(back, unchanged)}}},
      {"window_before",
       {{"steps", window_before},
        {"matched_back", back_window},
        {"fraction", fraction(back_window, window_before)}}},
      {"replaced_steps", replaced},
      {"matches_on_replaced", on_replaced},
      {"matches_on_changed_cells", on_changed},
      {"errors",
       {{"matched_back", Summary(back_errors)},
        {"replaced_own", Summary(replaced_own)},
        {"on_replaced", Summary(replaced_errors)},
        {"on_changed_cells", Summary(changed_errors)},
        {"matched_back_unchanged_cells", Summary(kept_errors)}}},
      {"threshold_sweep", sweep},
      {"seconds", seconds}};
}

}  // namespace trajlib::experiments
