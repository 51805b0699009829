// Algorithm 1's matching (see feature_match.h).
#include "server/dog/transfer/feature_match.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <thread>
#include <tuple>
#include <utility>

#include "server/dog/transfer/local_feature.h"

namespace trajlib::dog::transfer {

StatusOr<SourceStep> MakeSourceStep(const Heightmap& terrain, const Stance& start) {
  SourceStep s;
  s.start = start;
  TRAJLIB_ASSIGN_OR_RETURN(s.frame, StepFrame(start));
  if (!terrain.Contains(s.frame.origin.x(), s.frame.origin.y())) {
    return Status::InvalidArgument("the step's frame origin lies off its terrain");
  }
  s.feature_mean = SampleFeature(terrain, s.frame, &s.feature);
  return s;
}

struct TargetFeatures::Impl {
  const Heightmap& terrain;
  const PcaBasis& basis;
  MatchParams params;
  int k = 0;                             // components compared
  std::vector<Eigen::Vector2d> origins;  // the grid's origins on the terrain
  // Per yaw index: coefficients (k × origins). Written only by Prepare and by Table on a miss.
  std::map<int, Eigen::MatrixXd> tables;

  // The table of one heading, computed (not stored).
  Eigen::MatrixXd Compute(int yaw_index) const {
    const double yaw = yaw_index * params.yaw_step;
    Eigen::MatrixXd t(k, static_cast<Eigen::Index>(origins.size()));
    Feature scratch;
    Eigen::VectorXd coefficients(k);
    for (size_t j = 0; j < origins.size(); ++j) {
      SampleFeature(terrain, origins[j].x(), origins[j].y(), yaw, &scratch);
      basis.Project(scratch, &coefficients, k);
      t.col(static_cast<Eigen::Index>(j)) = coefficients;
    }
    return t;
  }

  const Eigen::MatrixXd& Table(int yaw_index) {
    auto it = tables.find(yaw_index);
    if (it != tables.end()) return it->second;
    return tables.emplace(yaw_index, Compute(yaw_index)).first->second;
  }

  // Squared PCA distance of the target window at (x, y, yaw) to `q`; infinity for an origin off
  // the terrain. `scratch` and `coefficients` are the caller's.
  double ErrorAt(double x, double y, double yaw, const Eigen::VectorXd& q, Feature* scratch,
                 Eigen::VectorXd* coefficients) const {
    if (!terrain.Contains(x, y)) return std::numeric_limits<double>::infinity();
    SampleFeature(terrain, x, y, yaw, scratch);
    basis.Project(*scratch, coefficients, k);
    return (*coefficients - q).squaredNorm();
  }

  // The heading indices a step is compared at.
  std::pair<int, int> YawRange(double step_yaw) const {
    return {static_cast<int>(std::ceil((step_yaw - params.yaw_range) / params.yaw_step - 1e-9)),
            static_cast<int>(std::floor((step_yaw + params.yaw_range) / params.yaw_step + 1e-9))};
  }
};

TargetFeatures::TargetFeatures(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TargetFeatures::TargetFeatures(TargetFeatures&&) noexcept = default;
TargetFeatures& TargetFeatures::operator=(TargetFeatures&&) noexcept = default;
TargetFeatures::~TargetFeatures() = default;

StatusOr<TargetFeatures> TargetFeatures::Create(const Heightmap& terrain, const PcaBasis& basis,
                                                const MatchParams& params) {
  if (!(params.position_step > 0) || !(params.yaw_step > 0) || !(params.yaw_range >= 0) ||
      !(params.max_error >= 0)) {
    return Status::InvalidArgument(
        "match parameters: the steps must be > 0, the yaw range and the error threshold >= 0");
  }
  auto impl = std::make_unique<Impl>(Impl{terrain, basis, params});
  impl->k = params.components <= 0 || params.components > basis.components() ? basis.components()
                                                                             : params.components;
  const GridSize grid = OriginGrid(terrain, params.position_step);
  if (grid.count() > kMaxTargetOrigins) {
    return Status::InvalidArgument("the target terrain holds " + std::to_string(grid.count()) +
                                   " frame origins at " + std::to_string(params.position_step) +
                                   " m; at most " + std::to_string(kMaxTargetOrigins) +
                                   " (about 10 m x 4 m at 2 cm)");
  }
  impl->origins.reserve(grid.count());
  ForEachOrigin(terrain, params.position_step,
                [&](double x, double y) { impl->origins.emplace_back(x, y); });
  return TargetFeatures(std::move(impl));
}

void TargetFeatures::Prepare(const std::vector<double>& step_yaws, int threads) {
  Impl& m = *impl_;
  std::set<int> wanted;
  for (double yaw : step_yaws) {
    const auto [lo, hi] = m.YawRange(yaw);
    for (int yi = lo; yi <= hi; ++yi) {
      if (m.tables.find(yi) == m.tables.end()) wanted.insert(yi);
    }
  }
  const std::vector<int> todo(wanted.begin(), wanted.end());
  std::vector<Eigen::MatrixXd> built(todo.size());
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t i = next++; i < todo.size(); i = next++) built[i] = m.Compute(todo[i]);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  for (size_t i = 0; i < todo.size(); ++i) m.tables.emplace(todo[i], std::move(built[i]));
}

int TargetFeatures::yaw_tables() const { return static_cast<int>(impl_->tables.size()); }
std::size_t TargetFeatures::origins_per_table() const { return impl_->origins.size(); }

std::optional<Match> TargetFeatures::Best(const SourceStep& step, double* best_error) {
  Impl& m = *impl_;
  const MatchParams& p = m.params;
  Eigen::VectorXd q;
  m.basis.Project(step.feature, &q, m.k);
  const Eigen::Vector2d home = step.frame.origin.head<2>();
  auto turn_of = [&](double yaw) {
    return std::abs(std::remainder(yaw - step.frame.yaw, 2 * std::numbers::pi));
  };
  // How far a pose is from where the step was recorded: position decides, heading (1 rad as
  // 1 mm) breaks ties within a position.
  auto away = [&](double x, double y, double yaw) {
    return (Eigen::Vector2d(x, y) - home).norm() + 1e-3 * turn_of(yaw);
  };

  // The grid: of its kPool lowest errors, the kCandidates lowest that lie apart (no better one
  // within one grid step in x and y and one heading step: those would be refined into the same
  // basin), and of the points within tie_error of the lowest, the one nearest to where the step
  // was recorded.
  struct Pose {
    double e, x, y, yaw;
  };
  constexpr size_t kPool = 128, kCandidates = 16;
  std::vector<Pose> lowest;  // ascending by error, at most kPool
  const auto [lo, hi] = m.YawRange(step.frame.yaw);
  for (int yi = lo; yi <= hi; ++yi) {
    const Eigen::MatrixXd& t = m.Table(yi);
    for (Eigen::Index j = 0; j < t.cols(); ++j) {
      const double e = (t.col(j) - q).squaredNorm();
      if (lowest.size() == kPool && !(e < lowest.back().e)) continue;
      const Eigen::Vector2d& o = m.origins[static_cast<size_t>(j)];
      const Pose pose{e, o.x(), o.y(), yi * p.yaw_step};
      lowest.insert(std::upper_bound(lowest.begin(), lowest.end(), pose,
                                     [](const Pose& a, const Pose& b) { return a.e < b.e; }),
                    pose);
      if (lowest.size() > kPool) lowest.pop_back();
    }
  }
  if (lowest.empty()) {
    if (best_error != nullptr) *best_error = std::numeric_limits<double>::infinity();
    return std::nullopt;
  }
  std::vector<Pose> candidates;
  for (const Pose& c : lowest) {
    bool apart = true;
    for (const Pose& d : candidates) {
      if (std::abs(c.x - d.x) <= p.position_step + 1e-9 &&
          std::abs(c.y - d.y) <= p.position_step + 1e-9 &&
          std::abs(c.yaw - d.yaw) <= p.yaw_step + 1e-9) {
        apart = false;
        break;
      }
    }
    if (apart) candidates.push_back(c);
    if (candidates.size() == kCandidates) break;
  }
  Pose nearest_tied = lowest.front();
  double nearest = away(nearest_tied.x, nearest_tied.y, nearest_tied.yaw);
  for (int yi = lo; yi <= hi; ++yi) {
    const Eigen::MatrixXd& t = m.Table(yi);
    for (Eigen::Index j = 0; j < t.cols(); ++j) {
      const Eigen::Vector2d& o = m.origins[static_cast<size_t>(j)];
      const double d = away(o.x(), o.y(), yi * p.yaw_step);
      if (d >= nearest) continue;
      const double e = (t.col(j) - q).squaredNorm();
      if (e <= lowest.front().e + p.tie_error) {
        nearest = d;
        nearest_tied = {e, o.x(), o.y(), yi * p.yaw_step};
      }
    }
  }
  candidates.push_back(nearest_tied);

  // Pattern search from each candidate: moves of half, a quarter and an eighth of the grid's
  // steps in x, y and yaw within the yaw range, each taken while it lowers the error by more
  // than a hundredth of tie_error when it comes closer to the step's own place, by more than
  // tie_error when it goes away (so that nearly featureless ground, where every pose fits about
  // equally, does not drift).
  // Pattern search from `pose`: at each of `scales` (fractions of the grid's steps), moves of
  // ± the scaled step in x, in y and in yaw, each taken while its error is below the pose's by
  // more than gain(pose, x, y, yaw).
  Feature scratch;
  Eigen::VectorXd coefficients(m.k);
  auto descend = [&](Pose& pose, std::initializer_list<double> scales, auto&& gain) {
    for (double scale : scales) {
      const double dx = scale * p.position_step, da = scale * p.yaw_step;
      for (bool moved = true; moved;) {
        moved = false;
        for (const auto& [mx, my, ma] :
             {std::tuple{dx, 0.0, 0.0}, std::tuple{-dx, 0.0, 0.0}, std::tuple{0.0, dx, 0.0},
              std::tuple{0.0, -dx, 0.0}, std::tuple{0.0, 0.0, da}, std::tuple{0.0, 0.0, -da}}) {
          const double x = pose.x + mx, y = pose.y + my, yaw = pose.yaw + ma;
          if (turn_of(yaw) > p.yaw_range + 1e-9) continue;
          const double e = m.ErrorAt(x, y, yaw, q, &scratch, &coefficients);
          if (e < pose.e - gain(pose, x, y, yaw)) {
            pose = {e, x, y, yaw};
            moved = true;
          }
        }
      }
    }
  };
  if (p.refine) {
    for (Pose& c : candidates) {
      // A move away from the step's own place must gain more than a tie.
      descend(c, {0.5, 0.25, 0.125}, [&](const Pose& at, double x, double y, double yaw) {
        return (away(x, y, yaw) <= away(at.x, at.y, at.yaw) ? 0.01 : 1.0) * p.tie_error;
      });
    }
  }
  // The lowest refined error; within tie_error of it, the candidate nearest to home.
  double least = std::numeric_limits<double>::infinity();
  for (const Pose& c : candidates) least = std::min(least, c.e);
  const Pose* chosen = nullptr;
  for (const Pose& c : candidates) {
    if (c.e <= least + p.tie_error &&
        (chosen == nullptr || away(c.x, c.y, c.yaw) < away(chosen->x, chosen->y, chosen->yaw))) {
      chosen = &c;
    }
  }
  // The chosen pose refined further, by moves of 1/16 to 1/64 of the grid's steps, each taken
  // while it lowers the error by more than a hundredth of tie_error: the match's error is then
  // what the two terrains differ by, not how coarsely the pose was sampled (on the edge of a
  // trench a pose 1 mm off costs more than the threshold).
  Pose fine = *chosen;
  if (p.refine) {
    descend(fine, {1.0 / 16, 1.0 / 32, 1.0 / 64},
            [&](const Pose&, double, double, double) { return 0.01 * p.tie_error; });
  }
  chosen = &fine;
  if (best_error != nullptr) *best_error = chosen->e;
  if (!(chosen->e <= p.max_error)) return std::nullopt;
  Match match;
  match.error = chosen->e;
  Feature target;
  const double mean = SampleFeature(m.terrain, chosen->x, chosen->y, chosen->yaw, &target);
  match.frame.origin =
      Eigen::Vector3d(chosen->x, chosen->y, step.frame.origin.z() + (mean - step.feature_mean));
  match.frame.yaw = chosen->yaw;
  match.motion = FrameMotion(step.frame, match.frame);
  return match;
}

std::vector<TargetFeatures::Candidate> TargetFeatures::Candidates(const SourceStep& step,
                                                                  double max_error) {
  Impl& m = *impl_;
  Eigen::VectorXd q;
  m.basis.Project(step.feature, &q, m.k);
  std::vector<Candidate> out;
  const auto [lo, hi] = m.YawRange(step.frame.yaw);
  for (int yi = lo; yi <= hi; ++yi) {
    const Eigen::MatrixXd& t = m.Table(yi);
    for (Eigen::Index j = 0; j < t.cols(); ++j) {
      const double e = (t.col(j) - q).squaredNorm();
      if (!(e <= max_error)) continue;
      const Eigen::Vector2d& o = m.origins[static_cast<size_t>(j)];
      out.push_back({o.x(), o.y(), yi * m.params.yaw_step, e});
    }
  }
  // The pose where the step was recorded, sampled too: the grid's poses lie up to half a step
  // off it, which near a sharp edge costs more than a wrong pose elsewhere (a step whose window
  // reaches a trench's edge fits better turned 20° than 4 mm off its place on the grid).
  {
    Feature scratch;
    Eigen::VectorXd coefficients(m.k);
    const double e = m.ErrorAt(step.frame.origin.x(), step.frame.origin.y(), step.frame.yaw, q,
                               &scratch, &coefficients);
    if (e <= max_error) {
      out.push_back({step.frame.origin.x(), step.frame.origin.y(), step.frame.yaw, e});
    }
  }
  // Ascending by error in steps of tie_error; within one, nearest to where the step was recorded
  // (position, heading 1 rad as 1 mm), as Best breaks ties: on ground that fits everywhere alike
  // (flat, or uniform across a course) table order would put the first match at the course's
  // corner and the lowest heading, and the exclusion around it would keep the step's own place
  // out.
  const Eigen::Vector2d home = step.frame.origin.head<2>();
  auto key = [&](const Candidate& c) {
    const double tier = m.params.tie_error > 0 ? std::floor(c.error / m.params.tie_error) : c.error;
    const double turn = std::abs(std::remainder(c.yaw - step.frame.yaw, 2 * std::numbers::pi));
    return std::pair(tier, (Eigen::Vector2d(c.x, c.y) - home).norm() + 1e-3 * turn);
  };
  std::vector<std::pair<std::pair<double, double>, size_t>> order;
  order.reserve(out.size());
  for (size_t i = 0; i < out.size(); ++i) order.emplace_back(key(out[i]), i);
  std::sort(order.begin(), order.end());
  std::vector<Candidate> sorted;
  sorted.reserve(out.size());
  for (const auto& [k, i] : order) sorted.push_back(out[i]);
  return sorted;
}

}  // namespace trajlib::dog::transfer
