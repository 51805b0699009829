// How a step's robot is rasterised into a swept volume (thesis 4.5.1, fig 4.13): the rows that
// are sampled, the points of the trunk box's bottom face and the spheres along the leg links and
// at the feet, and a grid of the lowest point per cell. Shared by SweptVolume (one volume per
// step) and SweptVolumeCache (a volume per body and per leg segment, for modified steps), so that
// both see the same robot.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/model.h"
#include "idl/status.h"
#include "server/dog/transfer/swept_volume.h"

namespace trajlib::dog::transfer {

/// Calls fn(row index) for the rows of a step of `n` rows that are rasterised: every
/// stride-th from row 0 (stride < 1 counts as 1), and the last one. None for n = 0.
template <typename Fn>
void ForEachRasterRow(std::size_t n, int stride, Fn&& fn) {
  const std::size_t s = static_cast<std::size_t>(std::max(1, stride));
  for (std::size_t r = 0; r < n; r = (r + 1 < n && r + s >= n) ? n - 1 : r + s) fn(r);
}

/// Calls fn(point, 0.0) for the sample points of the trunk box's bottom face (spaced at most
/// half a cell, corners included), `trunk` mapping trunk-frame points into the volume's frame.
template <typename Fn>
void ForEachTrunkSample(const Eigen::Isometry3d& trunk, const SweptVolumeParams& params, Fn&& fn) {
  const double spacing = 0.5 * params.cell;
  const int bx = static_cast<int>(std::ceil(2 * params.trunk_half.x() / spacing));
  const int by = static_cast<int>(std::ceil(2 * params.trunk_half.y() / spacing));
  for (int i = 0; i <= bx; ++i) {
    const double x = -params.trunk_half.x() + 2 * params.trunk_half.x() * i / bx;
    for (int j = 0; j <= by; ++j) {
      const double y = -params.trunk_half.y() + 2 * params.trunk_half.y() * j / by;
      fn(trunk * Eigen::Vector3d(x, y, -params.trunk_half.z()), 0.0);
    }
  }
}

/// Calls fn(centre, radius) for the spheres of one leg at joint angles `q` (roll, pitch, knee):
/// link_radius spheres along hip → pitch joint → knee → foot centre (spaced at most half a
/// cell; LegPointsInTrunk), and the foot_radius ball at the foot centre.
template <typename Fn>
void ForEachLegSample(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& q,
                      const SweptVolumeParams& params, Fn&& fn) {
  const double spacing = 0.5 * params.cell;
  const LegPoints p = LegPointsInTrunk(leg, q);
  for (const auto& [a, b] :
       {std::pair{p.hip, p.pitch}, std::pair{p.pitch, p.knee}, std::pair{p.knee, p.foot}}) {
    const int k = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
    for (int i = 0; i < k; ++i) {
      fn(trunk * (a + (b - a) * (static_cast<double>(i) / k)), params.link_radius);
    }
  }
  fn(trunk * p.foot, params.foot_radius);
}

/// The longest span (m) along x or y a step's swept volume may cover: a step moves the robot by
/// centimetres, its body is 0.3 m long. A behaviour record whose rows lie further apart (a trunk
/// at 1e7 m) would size a grid of 1e9 cells.
inline constexpr double kMaxSweptSpan = 5.0;

/// Ok when the samples' extent `lo`..`hi` spans at most kMaxSweptSpan along x and y;
/// kInvalidArgument "swept volume: the step's samples span X m; at most 5 m" otherwise.
inline Status CheckSweptSpan(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const double span = (hi - lo).maxCoeff();
  if (span <= kMaxSweptSpan) return Status::Ok();  // false for NaN
  return Status::InvalidArgument("swept volume: the step's samples span " + std::to_string(span) +
                                 " m; at most " + std::to_string(kMaxSweptSpan) + " m");
}

/// A grid in a step's frame (x fastest) holding the lowest frame z anything reached above each
/// cell (+infinity where nothing did). Cell (ix, iy) is centred at (x0 + ix · cell,
/// y0 + iy · cell). A value type.
struct LowestGrid {
  double x0 = 0, y0 = 0, cell = 0.01;
  int nx = 0, ny = 0;
  std::vector<double> lowest;

  /// An empty grid (all +infinity) of nx × ny cells.
  static LowestGrid Empty(double x0, double y0, double cell, int nx, int ny) {
    LowestGrid g{x0, y0, cell, nx, ny, {}};
    g.lowest.assign(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny),
                    std::numeric_limits<double>::infinity());
    return g;
  }
  std::size_t Index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx) +
           static_cast<std::size_t>(ix);
  }
  /// The cell index along one axis nearest to `x`, clamped into [0, n − 1]: a sample beyond the
  /// grid counts in the edge cell.
  int CellOf(double x, double origin, int n) const {
    return std::clamp(static_cast<int>(std::lround((x - origin) / cell)), 0, n - 1);
  }
  /// Adds a sphere of radius r (0: a point) centred at c: the cell under the centre holds its
  /// bottom, and when r >= half a cell the cells whose centres lie under it hold its surface.
  void Add(const Eigen::Vector3d& c, double r) {
    const int cx = CellOf(c.x(), x0, nx), cy = CellOf(c.y(), y0, ny);
    double& here = lowest[Index(cx, cy)];
    here = std::min(here, c.z() - r);
    if (r < 0.5 * cell) return;
    for (int iy = CellOf(c.y() - r, y0, ny); iy <= CellOf(c.y() + r, y0, ny); ++iy) {
      for (int ix = CellOf(c.x() - r, x0, nx); ix <= CellOf(c.x() + r, x0, nx); ++ix) {
        const double dx = x0 + ix * cell - c.x(), dy = y0 + iy * cell - c.y();
        const double d2 = dx * dx + dy * dy;
        if (d2 > r * r) continue;
        double& z = lowest[Index(ix, iy)];
        z = std::min(z, c.z() - std::sqrt(r * r - d2));
      }
    }
  }
};

}  // namespace trajlib::dog::transfer
