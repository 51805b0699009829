// Algorithm 2's matching of one step (see algorithm2_match.h).
#include "server/dog/transfer/algorithm2_match.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <utility>

namespace trajlib::dog::transfer {
namespace {

constexpr double kTie = 1e-6;  // m: foot errors and margins closer than this are equal

}  // namespace

std::vector<Eigen::Vector3d> Algorithm2Matcher::SearchOffsets(const Algorithm2Params& p) {
  const int n = static_cast<int>(std::floor(p.search_radius / p.search_step + 1e-9));
  const int m = static_cast<int>(std::floor(p.search_yaw / p.search_yaw_step + 1e-9));
  // (dx, dy, dyaw) and the distance from the proposal: position, heading (1 rad as 1 mm) breaks
  // ties; nearest first, in a fixed order for equal distances.
  std::vector<std::pair<double, Eigen::Vector3d>> all;
  for (int a = -m; a <= m; ++a) {
    for (int j = -n; j <= n; ++j) {
      for (int i = -n; i <= n; ++i) {
        const Eigen::Vector3d o(i * p.search_step, j * p.search_step, a * p.search_yaw_step);
        all.emplace_back(std::hypot(o.x(), o.y()) + 1e-3 * std::abs(o.z()), o);
      }
    }
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first - 1e-12; });
  std::vector<Eigen::Vector3d> out;
  for (const auto& [away, o] : all) out.push_back(o);
  return out;
}

namespace {

bool Excluded(double x, double y, const std::vector<Eigen::Vector2d>& taken, double radius) {
  for (const Eigen::Vector2d& t : taken) {
    if ((Eigen::Vector2d(x, y) - t).squaredNorm() <= radius * radius) return true;
  }
  return false;
}

}  // namespace

StatusOr<PreparedStep> PrepareBehaviourStep(const Heightmap& source, const BehaviourStep& step,
                                            const SweptVolumeParams& volume,
                                            const std::optional<ModificationParams>& modification) {
  PreparedStep p;
  TRAJLIB_ASSIGN_OR_RETURN(p.source, MakeSourceStep(source, step.start));
  TRAJLIB_ASSIGN_OR_RETURN(p.feet, BehaviourFootPoints(step, p.source.frame, source));
  TRAJLIB_ASSIGN_OR_RETURN(SweptVolume v,
                           SweptVolume::OfBehaviour(step, p.source.frame, source, volume));
  p.volume = std::move(v);
  if (modification.has_value()) {
    TRAJLIB_ASSIGN_OR_RETURN(
        std::unique_ptr<SweptVolumeCache> cache,
        SweptVolumeCache::Create(step, p.source.frame, source, p.feet, *modification, volume));
    p.modifications = std::move(cache);
  }
  return p;
}

StatusOr<PreparedStep> PreparePlannerStep(const Heightmap& source, const Stance& start,
                                          const Step& step) {
  PreparedStep p;
  TRAJLIB_ASSIGN_OR_RETURN(p.source, MakeSourceStep(source, start));
  TRAJLIB_ASSIGN_OR_RETURN(p.feet, PlannerStepFootPoints(start, step, p.source.frame, source));
  return p;
}

LocalSearch SearchAround(const PreparedStep& step, const Heightmap& target, double x, double y,
                         double yaw, double pca_error, const Algorithm2Params& params,
                         const std::vector<Eigen::Vector2d>& taken) {
  return Algorithm2Matcher::Search(step, target, x, y, yaw, pca_error, params, taken,
                                   Algorithm2Matcher::SearchOffsets(params));
}

LocalSearch Algorithm2Matcher::Search(const PreparedStep& step, const Heightmap& target, double x,
                                      double y, double yaw, double pca_error,
                                      const Algorithm2Params& params,
                                      const std::vector<Eigen::Vector2d>& taken,
                                      const std::vector<Eigen::Vector3d>& offsets) {
  LocalSearch r;
  struct Pose {
    LocalFrame frame;  // at the step's height moved by the foot offset
    FootEvaluation feet;
  };
  std::vector<Pose> poses;
  poses.reserve(offsets.size());
  for (const Eigen::Vector3d& o : offsets) {
    if (Excluded(x + o.x(), y + o.y(), taken, params.exclusion_radius)) continue;
    Pose p;
    p.frame.origin = Eigen::Vector3d(x + o.x(), y + o.y(), step.source.frame.origin.z());
    p.frame.yaw = yaw + o.z();
    p.feet = EvaluateFeet(step.feet, target, p.frame);
    p.frame.origin.z() += p.feet.offset;
    poses.push_back(p);
  }
  r.poses = poses.size();
  if (poses.empty()) return r;
  double mean = 0;
  for (const Pose& p : poses) mean += p.feet.error;
  mean /= static_cast<double>(poses.size());
  double variance = 0;
  for (const Pose& p : poses) variance += (p.feet.error - mean) * (p.feet.error - mean);
  r.foot_spread = std::sqrt(variance / static_cast<double>(poses.size()));

  auto margin_of = [&](const Pose& p) {
    return step.volume.has_value() ? step.volume->Margin(target, p.frame)
                                   : std::numeric_limits<double>::infinity();
  };
  auto accept = [&](const Pose& p, double margin, bool by_clearance) {
    CheckedMatch m;
    m.match.frame = p.frame;
    m.match.error = pca_error;
    m.match.motion = FrameMotion(step.source.frame, p.frame);
    m.feet = p.feet;
    m.clearance_margin = margin;
    m.by_clearance = by_clearance;
    r.match = m;
    r.outcome = LocalSearch::Outcome::kMatched;
    return r;
  };

  // Behaviour modification at a pose whose feet fail the check: the stance deltas that would
  // explain the failure (at the pose's own height), and the modified step's foot check. Sets
  // *out (frame and feet of the modified step) and *entry when the deltas explain it; false
  // otherwise. A refused modification leaves *entry with its status.
  auto modify_at = [&](const Pose& p, Pose* out, std::vector<double>* deltas,
                       std::shared_ptr<const SweptVolumeCache::Entry>* entry) {
    SweptVolumeCache& cache = *step.modifications;
    LocalFrame at = p.frame;
    at.origin.z() = step.source.frame.origin.z();
    const StatusOr<DeltaChoice> choice =
        ChooseDeltas(step.feet, cache.stances().size(), target, at, cache.params());
    if (!choice.ok() || !FootCheckPasses(choice->expected, params.max_foot_change)) return false;
    *entry = cache.Get(choice->steps);
    *deltas = choice->deltas;
    if (!(*entry)->status.ok()) return true;
    out->feet = EvaluateFeet((*entry)->feet, target, at);
    out->frame = at;
    out->frame.origin.z() += out->feet.offset;
    return true;
  };
  const bool modify = params.modify && step.modifications != nullptr;
  auto accept_modified = [&](const Pose& p, double margin, bool by_clearance,
                             const std::vector<double>& deltas) {
    accept(p, margin, by_clearance);
    r.match->modified = true;
    r.match->deltas = deltas;
    return r;
  };

  // The least foot error; of equal ones, the pose nearest to where the step was recorded
  // (position, heading 1 rad as 1 mm; then the nearest to the proposal): on ground that
  // supports the feet alike everywhere near (flat, or uniform across) a step stays at its own
  // place, so that steps recorded one after another, matched back each on its own, still
  // follow on from one another.
  const Eigen::Vector2d home = step.source.frame.origin.head<2>();
  auto away = [&](const Pose& p) {
    const double turn =
        std::abs(std::remainder(p.frame.yaw - step.source.frame.yaw, 2 * std::numbers::pi));
    return (p.frame.origin.head<2>() - home).norm() + 1e-3 * turn;
  };
  // With `tie_by_feature`, before that: the pose whose terrain looks most like the source's
  // (the whole feature's squared error, computed only for tied poses).
  Feature sampled;
  auto feature_error = [&](const Pose& p) {
    SampleFeature(target, p.frame, &sampled);
    return (sampled - step.source.feature).squaredNorm();
  };
  const Pose* best = &poses.front();
  double best_feature = -1;  // best's feature error, once computed
  for (const Pose& p : poses) {
    if (&p == best) continue;
    if (p.feet.error < best->feet.error - kTie) {
      best = &p;
      best_feature = -1;
      continue;
    }
    if (p.feet.error > best->feet.error + kTie) continue;
    double e = -1;  // p's feature error, once computed
    if (params.tie_by_feature) {
      if (best_feature < 0) best_feature = feature_error(*best);
      e = feature_error(p);
      if (e < best_feature - params.feature_tie) {
        best = &p;
        best_feature = e;
        continue;
      }
      if (e > best_feature + params.feature_tie) continue;
    }
    if (away(p) < away(*best) - 1e-12) {
      best = &p;
      best_feature = e;
    }
  }
  if (!FootCheckPasses(best->feet, params.max_foot_change)) {
    r.outcome = LocalSearch::Outcome::kFootFailed;
    if (!modify) return r;
    Pose m;
    std::vector<double> deltas;
    std::shared_ptr<const SweptVolumeCache::Entry> entry;
    if (!modify_at(*best, &m, &deltas, &entry)) return r;
    r.modification_tried = true;
    if (!entry->status.ok()) {
      r.outcome = LocalSearch::Outcome::kModificationRefused;
      r.refusal = entry->status;
      return r;
    }
    if (!FootCheckPasses(m.feet, params.max_foot_change)) return r;
    const double margin = entry->volume->Margin(target, m.frame);
    if (ClearancePasses(margin, params.clearance_tolerance)) {
      return accept_modified(m, margin, false, deltas);
    }
  } else {
    const double margin = margin_of(*best);
    if (ClearancePasses(margin, params.clearance_tolerance)) return accept(*best, margin, false);
  }
  if (!(r.foot_spread < params.informative_spread)) {
    r.outcome = LocalSearch::Outcome::kClearanceFailed;
    return r;
  }
  // The foot errors told nothing: of the poses whose feet are supported (modified, with
  // `modify`, where the deltas explain them and the modification can be made), the clearest.
  r.fallback = true;
  std::optional<Pose> clearest;
  std::vector<double> clearest_deltas;
  bool clearest_modified = false;
  double clearest_margin = -std::numeric_limits<double>::infinity();
  auto consider = [&](const Pose& p, double m, bool modified, const std::vector<double>& deltas) {
    if (clearest.has_value() && !(m > clearest_margin + kTie)) return;
    clearest = p;
    clearest_margin = m;
    clearest_modified = modified;
    clearest_deltas = deltas;
  };
  for (const Pose& p : poses) {
    if (FootCheckPasses(p.feet, params.max_foot_change)) {
      consider(p, margin_of(p), false, {});
      continue;
    }
    if (!modify) continue;
    Pose m;
    std::vector<double> deltas;
    std::shared_ptr<const SweptVolumeCache::Entry> entry;
    if (!modify_at(p, &m, &deltas, &entry) || !entry->status.ok() ||
        !FootCheckPasses(m.feet, params.max_foot_change)) {
      continue;
    }
    consider(m, entry->volume->Margin(target, m.frame), true, deltas);
  }
  if (clearest.has_value() && ClearancePasses(clearest_margin, params.clearance_tolerance)) {
    return clearest_modified ? accept_modified(*clearest, clearest_margin, true, clearest_deltas)
                             : accept(*clearest, clearest_margin, true);
  }
  r.outcome = LocalSearch::Outcome::kFallbackFailed;
  return r;
}

Algorithm2Matcher::Algorithm2Matcher(const Heightmap& target, TargetFeatures features,
                                     const Algorithm2Params& params)
    : target_(&target),
      features_(std::move(features)),
      params_(params),
      offsets_(SearchOffsets(params)) {
  Algorithm2Params around = params;
  around.search_radius = params.chain_search_radius;
  around.search_yaw = params.chain_search_yaw;
  for (const Eigen::Vector3d& o : SearchOffsets(around)) {
    if (!o.isZero(0)) chain_offsets_.push_back(o);
  }
}

StatusOr<Algorithm2Matcher> Algorithm2Matcher::Create(const Heightmap& target,
                                                      const PcaBasis& basis,
                                                      const Algorithm2Params& params) {
  const Algorithm2Params& p = params;
  if (p.components < 1 || !(p.max_pca_error >= 0) || !(p.search_step > 0) ||
      !(p.search_radius >= 0) || !(p.search_yaw_step > 0) || !(p.search_yaw >= 0) ||
      !(p.max_foot_change >= 0) || !(p.clearance_tolerance >= 0) || !(p.informative_spread >= 0) ||
      !(p.exclusion_radius >= 0) || !std::isfinite(p.search_radius) ||
      !std::isfinite(p.search_yaw) || !(p.chain_follow > 0) || !(p.chain_follow_yaw > 0) ||
      !(p.chain_search_radius >= 0) || !(p.chain_search_yaw >= 0) ||
      !std::isfinite(p.chain_search_radius) || !std::isfinite(p.chain_search_yaw) ||
      !(p.feature_tie >= 0) || !std::isfinite(p.feature_tie)) {
    return Status::InvalidArgument(
        "algorithm 2 parameters: components >= 1, search steps > 0, radii, thresholds, the "
        "exclusion radius, the chain's search and the feature tie >= 0 and finite, the chain's "
        "follow-on tolerances > 0");
  }
  MatchParams sampling = p.sampling;
  sampling.components = p.components;
  sampling.max_error = p.max_pca_error;
  sampling.refine = false;
  TRAJLIB_ASSIGN_OR_RETURN(TargetFeatures features,
                           TargetFeatures::Create(target, basis, sampling));
  return Algorithm2Matcher(target, std::move(features), params);
}

void Algorithm2Matcher::Prepare(const std::vector<double>& step_yaws, int threads) {
  features_.Prepare(step_yaws, threads);
}

LocalFrame ChainedFrame(const PreparedStep& step, const Eigen::Isometry3d& motion) {
  const LocalFrame& own = step.source.frame;
  LocalFrame f;
  f.origin = motion * own.origin;
  f.yaw = own.yaw + std::atan2(motion.linear()(1, 0), motion.linear()(0, 0));
  return f;
}

LocalSearch Algorithm2Matcher::Chain(const PreparedStep& step, const LocalFrame& at,
                                     double error) const {
  static const std::vector<Eigen::Vector3d> kThisPose = {Eigen::Vector3d::Zero()};
  LocalSearch s =
      Search(step, *target_, at.origin.x(), at.origin.y(), at.yaw, error, params_, {}, kThisPose);
  if (!s.match.has_value() && !chain_offsets_.empty()) {
    const std::size_t exact = s.poses;
    s = Search(step, *target_, at.origin.x(), at.origin.y(), at.yaw, error, params_, {},
               chain_offsets_);
    s.poses += exact;
  }
  if (s.match.has_value()) s.match->chained = true;
  return s;
}

StepMatches Algorithm2Matcher::Match(const PreparedStep& step) {
  StepMatches out;
  const std::vector<TargetFeatures::Candidate> proposals =
      features_.Candidates(step.source, params_.max_pca_error);
  out.proposals = proposals.size();
  std::vector<Eigen::Vector2d> taken;
  for (const TargetFeatures::Candidate& c : proposals) {
    if (params_.max_matches > 0 && out.matches.size() >= params_.max_matches) break;
    if (Excluded(c.x, c.y, taken, params_.exclusion_radius)) continue;
    ++out.searched;
    const LocalSearch s =
        Search(step, *target_, c.x, c.y, c.yaw, c.error, params_, taken, offsets_);
    if (s.fallback) ++out.fallbacks;
    switch (s.outcome) {
      case LocalSearch::Outcome::kMatched:
        if (s.match->by_clearance) ++out.fallback_matches;
        if (s.match->modified) ++out.modified_matches;
        taken.push_back(s.match->match.frame.origin.head<2>());
        out.matches.push_back(*s.match);
        break;
      case LocalSearch::Outcome::kFootFailed:
        ++out.foot_failures;
        break;
      case LocalSearch::Outcome::kClearanceFailed:
      case LocalSearch::Outcome::kFallbackFailed:
        ++out.clearance_failures;
        break;
      case LocalSearch::Outcome::kModificationRefused:
        ++out.modification_refusals;
        break;
      case LocalSearch::Outcome::kNoPose:
        break;
    }
  }
  return out;
}

}  // namespace trajlib::dog::transfer
