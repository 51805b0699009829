// Algorithm 2's swept volume and clearance check (see swept_volume.h).
#include "server/dog/transfer/swept_volume.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording.h"

namespace trajlib::dog::transfer {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Calls fn(centre in the frame, radius) for every sphere (radius 0: a point) of the rasterised
// rows of `step`.
template <typename Fn>
void ForEachSample(const BehaviourStep& step, const LocalFrame& frame,
                   const SweptVolumeParams& params, Fn&& fn) {
  const Eigen::Isometry3d to_frame = frame.Pose().inverse();
  const double spacing = 0.5 * params.cell;
  const int bx = static_cast<int>(std::ceil(2 * params.trunk_half.x() / spacing));
  const int by = static_cast<int>(std::ceil(2 * params.trunk_half.y() / spacing));
  const std::size_t n = step.rows.size();
  const std::size_t stride = static_cast<std::size_t>(std::max(1, params.row_stride));
  // Every stride-th row, and the last one.
  for (std::size_t r = 0; r < n; r = (r + 1 < n && r + stride >= n) ? n - 1 : r + stride) {
    const RecordingRow& row = step.rows[r];
    const Eigen::Isometry3d trunk = to_frame * TrunkPose(row);
    for (int i = 0; i <= bx; ++i) {
      const double x = -params.trunk_half.x() + 2 * params.trunk_half.x() * i / bx;
      for (int j = 0; j <= by; ++j) {
        const double y = -params.trunk_half.y() + 2 * params.trunk_half.y() * j / by;
        fn(trunk * Eigen::Vector3d(x, y, -params.trunk_half.z()), 0.0);
      }
    }
    for (Leg leg : kAllLegs) {
      const LegPoints p = LegPointsInTrunk(leg, row.q.segment<3>(JointIndex(leg, kHipRoll)));
      for (const auto& [a, b] :
           {std::pair{p.hip, p.pitch}, std::pair{p.pitch, p.knee}, std::pair{p.knee, p.foot}}) {
        const int k = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
        for (int i = 0; i < k; ++i) {
          fn(trunk * (a + (b - a) * (static_cast<double>(i) / k)), params.link_radius);
        }
      }
      fn(trunk * p.foot, params.foot_radius);
    }
  }
}

}  // namespace

StatusOr<SweptVolume> SweptVolume::OfBehaviour(const BehaviourStep& step, const LocalFrame& frame,
                                               const Heightmap& source,
                                               const SweptVolumeParams& params) {
  if (step.rows.empty()) return Status::InvalidArgument("swept volume: the step has no rows");
  if (!(params.cell > 0) || !(params.trunk_half.minCoeff() > 0) || !params.trunk_half.allFinite() ||
      !(params.link_radius >= 0) || !(params.foot_radius >= 0) || params.row_stride < 1 ||
      !std::isfinite(params.cell) || !std::isfinite(params.link_radius) ||
      !std::isfinite(params.foot_radius)) {
    return Status::InvalidArgument(
        "swept volume: the cell and trunk sizes must be > 0, the radii >= 0, the row stride >= 1");
  }
  for (std::size_t i = 0; i < step.rows.size(); ++i) {
    const RecordingRow& row = step.rows[i];
    if (!row.trunk_position.allFinite() || !row.trunk_orientation.coeffs().allFinite() ||
        !row.q.allFinite() || row.trunk_orientation.norm() < 0.5) {
      return Status::InvalidArgument("swept volume: row " + std::to_string(i) +
                                     " has a non-finite trunk pose or joint angle");
    }
  }
  // First the extent, then the lowest point per cell.
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(kInf), hi = Eigen::Vector2d::Constant(-kInf);
  ForEachSample(step, frame, params, [&](const Eigen::Vector3d& c, double r) {
    lo = lo.cwiseMin(c.head<2>() - Eigen::Vector2d::Constant(r));
    hi = hi.cwiseMax(c.head<2>() + Eigen::Vector2d::Constant(r));
  });
  SweptVolume v;
  v.cell_ = params.cell;
  v.x0_ = lo.x() + 0.5 * params.cell;
  v.y0_ = lo.y() + 0.5 * params.cell;
  v.nx_ = static_cast<int>(std::ceil((hi.x() - lo.x()) / params.cell)) + 1;
  v.ny_ = static_cast<int>(std::ceil((hi.y() - lo.y()) / params.cell)) + 1;
  v.lowest_.assign(static_cast<std::size_t>(v.nx_) * static_cast<std::size_t>(v.ny_), kInf);
  auto cell_of = [&](double x, double x0, int n) {
    return std::clamp(static_cast<int>(std::lround((x - x0) / params.cell)), 0, n - 1);
  };
  ForEachSample(step, frame, params, [&](const Eigen::Vector3d& c, double r) {
    // The cell under the centre holds the sphere's bottom; the cells whose centres lie under
    // the sphere hold its surface there.
    const int cx = cell_of(c.x(), v.x0_, v.nx_), cy = cell_of(c.y(), v.y0_, v.ny_);
    double& here = v.lowest_[v.Index(cx, cy)];
    here = std::min(here, c.z() - r);
    if (r < 0.5 * params.cell) return;
    for (int iy = cell_of(c.y() - r, v.y0_, v.ny_); iy <= cell_of(c.y() + r, v.y0_, v.ny_); ++iy) {
      for (int ix = cell_of(c.x() - r, v.x0_, v.nx_); ix <= cell_of(c.x() + r, v.x0_, v.nx_);
           ++ix) {
        const double dx = v.x0_ + ix * params.cell - c.x(), dy = v.y0_ + iy * params.cell - c.y();
        const double d2 = dx * dx + dy * dy;
        if (d2 > r * r) continue;
        double& z = v.lowest_[v.Index(ix, iy)];
        z = std::min(z, c.z() - std::sqrt(r * r - d2));
      }
    }
  });
  v.clearance_.assign(v.lowest_.size(), kInf);
  for (int iy = 0; iy < v.ny_; ++iy) {
    for (int ix = 0; ix < v.nx_; ++ix) {
      const std::size_t i = v.Index(ix, iy);
      if (!std::isfinite(v.lowest_[i])) continue;
      const Eigen::Vector3d local(v.x0_ + ix * params.cell, v.y0_ + iy * params.cell, v.lowest_[i]);
      const Eigen::Vector3d world = frame.ToWorld(local);
      v.clearance_[i] = world.z() - source.Height(world.x(), world.y());
      v.cells_.push_back({local.x(), local.y(), local.z(), std::min(v.clearance_[i], 0.0)});
    }
  }
  return v;
}

double SweptVolume::MinClearance() const {
  double m = kInf;
  for (double c : clearance_) m = std::min(m, c);
  return m;
}

double SweptVolume::Margin(const Heightmap& target, const LocalFrame& candidate) const {
  const double c = std::cos(candidate.yaw), s = std::sin(candidate.yaw);
  double margin = kInf;
  for (const Cell& cell : cells_) {
    const double x = candidate.origin.x() + c * cell.x - s * cell.y;
    const double y = candidate.origin.y() + s * cell.x + c * cell.y;
    const double clearance = candidate.origin.z() + cell.lowest - target.Height(x, y);
    margin = std::min(margin, clearance - cell.allowed);
  }
  return margin;
}

}  // namespace trajlib::dog::transfer
