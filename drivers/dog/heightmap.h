// Heightmaps: terrain as a regular grid of heights, with interpolated lookup and normals.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string_view>
#include <vector>

#include "idl/status.h"

namespace trajlib::dog {

/// A terrain surface z = h(x, y) sampled on a regular grid in the world frame (m, z up).
///
/// Node (ix, iy), 0 <= ix < nx, 0 <= iy < ny, sits at (x0 + ix * resolution, y0 + iy *
/// resolution); (x0, y0) is the centre of cell (0, 0). Heights are stored ROW-MAJOR with x
/// fastest: heights()[iy * nx + ix] is the height of node (ix, iy), so one row is one y. The
/// surface between nodes is the bilinear interpolant of the four surrounding nodes; outside the
/// grid, lookups clamp to the nearest edge node (the terrain extends flat-edged). A heightmap
/// covers [x0, x0 + (nx − 1) * resolution] × [y0, y0 + (ny − 1) * resolution].
///
/// A value type; copy and move are cheap (a vector) and thread-compatible. Construction does
/// not check the numbers: call Validate() on heightmaps from outside (files, user input).
class Heightmap {
 public:
  Heightmap() = default;
  Heightmap(const Heightmap&) = default;
  Heightmap& operator=(const Heightmap&) = default;
  Heightmap(Heightmap&&) noexcept = default;
  Heightmap& operator=(Heightmap&&) noexcept = default;

  /// nx × ny nodes at height `fill`. nx, ny must be >= 1 (aborts otherwise).
  Heightmap(double x0, double y0, double resolution, int nx, int ny, double fill = 0.0);
  /// nx × ny nodes with the given row-major heights (size nx * ny, aborts otherwise).
  Heightmap(double x0, double y0, double resolution, int nx, int ny, std::vector<double> heights);

  double x0() const { return x0_; }
  double y0() const { return y0_; }
  double resolution() const { return resolution_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  bool empty() const { return heights_.empty(); }
  /// Last node coordinates: x0 + (nx − 1) * resolution, y0 + (ny − 1) * resolution.
  double x_max() const { return x0_ + (nx_ - 1) * resolution_; }
  double y_max() const { return y0_ + (ny_ - 1) * resolution_; }
  /// Extent covered by the nodes: (nx − 1) * resolution, (ny − 1) * resolution.
  double size_x() const { return (nx_ - 1) * resolution_; }
  double size_y() const { return (ny_ - 1) * resolution_; }

  /// Row-major heights, x fastest (see the class comment).
  const std::vector<double>& heights() const { return heights_; }
  std::vector<double>& mutable_heights() { return heights_; }
  /// Height of node (ix, iy); no bounds check beyond a debug assert.
  double at(int ix, int iy) const { return heights_[Index(ix, iy)]; }
  double& at(int ix, int iy) { return heights_[Index(ix, iy)]; }
  std::size_t Index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) +
           static_cast<std::size_t>(ix);
  }
  /// World position of node (ix, iy) (without its height).
  Eigen::Vector2d NodePosition(int ix, int iy) const {
    return {x0_ + ix * resolution_, y0_ + iy * resolution_};
  }
  /// The node nearest to (x, y), clamped into the grid.
  Eigen::Vector2i NearestNode(double x, double y) const;

  /// True when (x, y) lies within the covered rectangle [x0, x_max()] × [y0, y_max()].
  bool Contains(double x, double y) const;

  /// Bilinearly interpolated height at (x, y); outside the grid the point is first clamped
  /// into the covered rectangle. Exact at nodes, linear along grid lines. NaN at a NaN
  /// coordinate. The map must not be empty (Height, Gradient and Normal of a
  /// default-constructed map are undefined).
  double Height(double x, double y) const;
  double Height(const Eigen::Vector2d& p) const { return Height(p.x(), p.y()); }

  /// Gradient (dh/dx, dh/dy) of the interpolated surface at (x, y), by central differences of
  /// Height() over one cell (one-sided at the edges); zero outside the covered rectangle along
  /// the clamped direction.
  Eigen::Vector2d Gradient(double x, double y) const;

  /// Upward unit normal at (x, y): (−dh/dx, −dh/dy, 1) normalised, from Gradient().
  Eigen::Vector3d Normal(double x, double y) const;

  /// Smallest and largest node height (0 for an empty map).
  double MinHeight() const;
  double MaxHeight() const;

  /// kInvalidArgument, after `source: `, unless: resolution is finite and > 0, x0/y0 are
  /// finite, nx and ny >= 1, heights has nx * ny entries, and every height is finite (the
  /// error names the first bad node).
  Status Validate(std::string_view source = "heightmap") const;

 private:
  double x0_ = 0;
  double y0_ = 0;
  double resolution_ = 0;
  int nx_ = 0;
  int ny_ = 0;
  std::vector<double> heights_;
};

}  // namespace trajlib::dog
