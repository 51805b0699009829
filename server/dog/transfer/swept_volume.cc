// Algorithm 2's swept volume and clearance check (see swept_volume.h).
#include "server/dog/transfer/swept_volume.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording.h"
#include "server/dog/transfer/swept_samples.h"

namespace trajlib::dog::transfer {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Calls fn(centre in the frame, radius) for every sphere (radius 0: a point) of the rasterised
// rows of `step`.
template <typename Fn>
void ForEachSample(const BehaviourStep& step, const LocalFrame& frame,
                   const SweptVolumeParams& params, Fn&& fn) {
  const Eigen::Isometry3d to_frame = frame.Pose().inverse();
  ForEachRasterRow(step.rows.size(), params.row_stride, [&](std::size_t r) {
    const RecordingRow& row = step.rows[r];
    const Eigen::Isometry3d trunk = to_frame * TrunkPose(row);
    ForEachTrunkSample(trunk, params, fn);
    for (Leg leg : kAllLegs) {
      ForEachLegSample(trunk, leg, row.q.segment<3>(JointIndex(leg, kHipRoll)), params, fn);
    }
  });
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
  TRAJLIB_RETURN_IF_ERROR(CheckSweptSpan(lo, hi));
  LowestGrid grid =
      LowestGrid::Empty(lo.x() + 0.5 * params.cell, lo.y() + 0.5 * params.cell, params.cell,
                        static_cast<int>(std::ceil((hi.x() - lo.x()) / params.cell)) + 1,
                        static_cast<int>(std::ceil((hi.y() - lo.y()) / params.cell)) + 1);
  ForEachSample(step, frame, params, [&](const Eigen::Vector3d& c, double r) { grid.Add(c, r); });
  SweptVolume v;
  v.cell_ = grid.cell;
  v.x0_ = grid.x0;
  v.y0_ = grid.y0;
  v.nx_ = grid.nx;
  v.ny_ = grid.ny;
  v.lowest_ = std::move(grid.lowest);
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

double VolumeMargin(const std::vector<VolumeCell>& cells, const Heightmap& target,
                    const LocalFrame& candidate) {
  const double c = std::cos(candidate.yaw), s = std::sin(candidate.yaw);
  double margin = kInf;
  for (const VolumeCell& cell : cells) {
    const double x = candidate.origin.x() + c * cell.x - s * cell.y;
    const double y = candidate.origin.y() + s * cell.x + c * cell.y;
    const double clearance = candidate.origin.z() + cell.lowest - target.Height(x, y);
    margin = std::min(margin, clearance - cell.allowed);
  }
  return margin;
}

double SweptVolume::Margin(const Heightmap& target, const LocalFrame& candidate) const {
  return VolumeMargin(cells_, target, candidate);
}

}  // namespace trajlib::dog::transfer
