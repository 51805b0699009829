// Foothold features and cost from a heightmap (see foothold_cost.h).
#include "server/dog/foothold_cost.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace trajlib::dog {

Status FootholdCostParams::Validate() const {
  if (!(plane_radius > 0) || !(edge_radius > 0) || !(max_slope > 0) || !(max_roughness > 0) ||
      !(max_edge_height > 0)) {
    return Status::InvalidArgument("FootholdCost: radii and maxima must be positive");
  }
  return Status::Ok();
}

StatusOr<FootholdCost> FootholdCost::Create(const Heightmap* terrain,
                                            const FootholdCostParams& params) {
  if (terrain == nullptr || terrain->empty()) {
    return Status::InvalidArgument("FootholdCost: terrain is null or empty");
  }
  TRAJLIB_RETURN_IF_ERROR(params.Validate());
  return FootholdCost(terrain, params);
}

FootholdCost::FootholdCost(const Heightmap* terrain, const FootholdCostParams& params)
    : terrain_(terrain), params_(params) {}

FootholdFeatures FootholdCost::Features(double x, double y) const {
  FootholdFeatures f;
  const Heightmap& map = *terrain_;
  if (!std::isfinite(x) || !std::isfinite(y) || !map.Contains(x, y)) return f;
  f.on_terrain = true;
  f.height = map.Height(x, y);
  f.border = std::min({x - map.x0(), map.x_max() - x, y - map.y0(), map.y_max() - y});

  // Least-squares plane h = a + b dx + c dy over the nodes within plane_radius (always at least
  // the nearest node and its neighbours, so that coarse maps still give a slope).
  const double res = map.resolution();
  const double plane_r = std::max(params_.plane_radius, 1.01 * res);
  const double reach = std::max(plane_r, params_.edge_radius);
  // Clamped to the grid as doubles, before any conversion: a reach of many cells on a fine map
  // is beyond an int.
  auto node = [](double v, int n) { return static_cast<int>(std::clamp(v, 0.0, n - 1.0)); };
  const int ix0 = node(std::floor((x - reach - map.x0()) / res), map.nx());
  const int ix1 = node(std::ceil((x + reach - map.x0()) / res), map.nx());
  const int iy0 = node(std::floor((y - reach - map.y0()) / res), map.ny());
  const int iy1 = node(std::ceil((y + reach - map.y0()) / res), map.ny());

  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  int n = 0;
  for (int iy = iy0; iy <= iy1; ++iy) {
    for (int ix = ix0; ix <= ix1; ++ix) {
      const Eigen::Vector2d d = map.NodePosition(ix, iy) - Eigen::Vector2d(x, y);
      if (d.squaredNorm() > plane_r * plane_r) continue;
      const Eigen::Vector3d row(1.0, d.x(), d.y());
      ata += row * row.transpose();
      atb += row * (map.at(ix, iy) - f.height);
      ++n;
    }
  }
  Eigen::Vector3d plane = Eigen::Vector3d::Zero();  // relative to f.height
  if (n >= 3) {
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
    if (ldlt.info() == Eigen::Success) plane = ldlt.solve(atb);
    if (!plane.allFinite()) plane.setZero();
  }
  f.slope = std::atan(std::hypot(plane.y(), plane.z()));

  double sum_sq = 0;
  double edge = 0;
  for (int iy = iy0; iy <= iy1; ++iy) {
    for (int ix = ix0; ix <= ix1; ++ix) {
      const Eigen::Vector2d d = map.NodePosition(ix, iy) - Eigen::Vector2d(x, y);
      const double r2 = d.squaredNorm();
      const double residual =
          map.at(ix, iy) - f.height - (plane.x() + plane.y() * d.x() + plane.z() * d.y());
      if (r2 <= plane_r * plane_r) sum_sq += residual * residual;
      if (r2 <= params_.edge_radius * params_.edge_radius) {
        edge = std::max(edge, std::abs(residual));
      }
    }
  }
  f.roughness = n > 0 ? std::sqrt(sum_sq / n) : 0.0;
  f.edge_height = edge;
  return f;
}

double FootholdCost::CostOf(const FootholdFeatures& f) const {
  const FootholdCostParams& p = params_;
  if (!f.on_terrain || f.border < p.edge_radius) return kForbidden;
  if (!(f.slope <= p.max_slope) || !(f.roughness <= p.max_roughness) ||
      !(f.edge_height <= p.max_edge_height)) {
    return kForbidden;
  }
  const double s = f.slope / p.max_slope;
  const double r = f.roughness / p.max_roughness;
  const double e = f.edge_height / p.max_edge_height;
  return p.slope_weight * s * s + p.roughness_weight * r * r + p.edge_weight * e * e;
}

double FootholdCost::Cost(double x, double y) const { return CostOf(Features(x, y)); }

}  // namespace trajlib::dog
