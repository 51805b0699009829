// Algorithm 1's matching (see feature_match.h).
#include "server/dog/transfer/feature_match.h"

#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <tuple>
#include <utility>

namespace trajlib::dog::transfer {

StatusOr<SourceStep> MakeSourceStep(const Heightmap& terrain, const Stance& start) {
  SourceStep s;
  s.start = start;
  TRAJLIB_ASSIGN_OR_RETURN(s.frame, StepFrame(start));
  if (!FeatureInside(terrain, s.frame.origin.x(), s.frame.origin.y(), s.frame.yaw)) {
    return Status::InvalidArgument("the step's feature window leaves its terrain");
  }
  s.feature_mean = SampleFeature(terrain, s.frame, &s.feature);
  return s;
}

struct TargetFeatures::Impl {
  const Heightmap& terrain;
  const PcaBasis& basis;
  MatchParams params;
  int k = 0;                             // components compared
  std::vector<Eigen::Vector2d> origins;  // the grid's origins whose windows fit at some yaw
  // Per yaw index: coefficients (k × origins), origins whose window leaves the terrain at that
  // yaw get NaN columns.
  std::map<int, Eigen::MatrixXd> tables;
  Feature scratch;
  Eigen::VectorXd coefficients;

  const Eigen::MatrixXd& Table(int yaw_index) {
    auto it = tables.find(yaw_index);
    if (it != tables.end()) return it->second;
    const double yaw = yaw_index * params.yaw_step;
    Eigen::MatrixXd t(k, static_cast<Eigen::Index>(origins.size()));
    for (size_t j = 0; j < origins.size(); ++j) {
      const auto c = static_cast<Eigen::Index>(j);
      if (!FeatureInside(terrain, origins[j].x(), origins[j].y(), yaw)) {
        t.col(c).setConstant(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      SampleFeature(terrain, origins[j].x(), origins[j].y(), yaw, &scratch);
      basis.Project(scratch, &coefficients, k);
      t.col(c) = coefficients;
    }
    return tables.emplace(yaw_index, std::move(t)).first->second;
  }

  // Squared PCA distance of the target window at (x, y, yaw) to `q`; infinity off the terrain.
  double ErrorAt(double x, double y, double yaw, const Eigen::VectorXd& q) {
    if (!FeatureInside(terrain, x, y, yaw)) return std::numeric_limits<double>::infinity();
    SampleFeature(terrain, x, y, yaw, &scratch);
    basis.Project(scratch, &coefficients, k);
    return (coefficients - q).squaredNorm();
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
  // Every origin whose window can fit at some yaw: at least half the window's short side
  // (0.09 m) inside the terrain's edges.
  const double margin = 0.5 * (kFeatureNy - 1) * kFeatureSpacing;
  for (double y = terrain.y0() + margin; y <= terrain.y_max() - margin + 1e-9;
       y += params.position_step) {
    for (double x = terrain.x0() + margin; x <= terrain.x_max() - margin + 1e-9;
         x += params.position_step) {
      impl->origins.emplace_back(x, y);
    }
  }
  return TargetFeatures(std::move(impl));
}

int TargetFeatures::yaw_tables() const { return static_cast<int>(impl_->tables.size()); }
std::size_t TargetFeatures::origins_per_table() const { return impl_->origins.size(); }

std::optional<Match> TargetFeatures::Best(const SourceStep& step, double* best_error) {
  Impl& m = *impl_;
  const MatchParams& p = m.params;
  Eigen::VectorXd q;
  m.basis.Project(step.feature, &q, m.k);
  double best = std::numeric_limits<double>::infinity();
  double bx = 0, by = 0, byaw = 0;
  const int lo = static_cast<int>(std::ceil((step.frame.yaw - p.yaw_range) / p.yaw_step - 1e-9));
  const int hi = static_cast<int>(std::floor((step.frame.yaw + p.yaw_range) / p.yaw_step + 1e-9));
  for (int yi = lo; yi <= hi; ++yi) {
    const Eigen::MatrixXd& t = m.Table(yi);
    for (Eigen::Index j = 0; j < t.cols(); ++j) {
      const double e = (t.col(j) - q).squaredNorm();  // NaN (off the terrain) never wins
      if (e < best) {
        best = e;
        bx = m.origins[static_cast<size_t>(j)].x();
        by = m.origins[static_cast<size_t>(j)].y();
        byaw = yi * p.yaw_step;
      }
    }
  }
  if (std::isfinite(best) && p.refine) {
    // Pattern search from the grid's best: moves of half, a quarter and an eighth of the grid's
    // steps in x, y and yaw, each taken while it lowers the error, within the yaw range.
    for (double scale : {0.5, 0.25, 0.125}) {
      const double dx = scale * p.position_step, da = scale * p.yaw_step;
      for (bool moved = true; moved;) {
        moved = false;
        for (const auto& [mx, my, ma] :
             {std::tuple{dx, 0.0, 0.0}, std::tuple{-dx, 0.0, 0.0}, std::tuple{0.0, dx, 0.0},
              std::tuple{0.0, -dx, 0.0}, std::tuple{0.0, 0.0, da}, std::tuple{0.0, 0.0, -da}}) {
          const double yaw = byaw + ma;
          if (std::abs(std::remainder(yaw - step.frame.yaw, 2 * std::numbers::pi)) >
              p.yaw_range + 1e-9) {
            continue;
          }
          const double e = m.ErrorAt(bx + mx, by + my, yaw, q);
          if (e < best) {
            best = e;
            bx += mx;
            by += my;
            byaw = yaw;
            moved = true;
          }
        }
      }
    }
  }
  if (best_error != nullptr) *best_error = best;
  if (!(best <= p.max_error)) return std::nullopt;
  Match match;
  match.error = best;
  Feature target;
  const double mean = SampleFeature(m.terrain, bx, by, byaw, &target);
  match.frame.origin = Eigen::Vector3d(bx, by, step.frame.origin.z() + (mean - step.feature_mean));
  match.frame.yaw = byaw;
  match.motion = FrameMotion(step.frame, match.frame);
  return match;
}

}  // namespace trajlib::dog::transfer
