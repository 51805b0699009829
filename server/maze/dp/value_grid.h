// The uniform grid over the marble's state (x, y, dx, dy) of thesis 2.3 and multilinear
// interpolation of values stored at its nodes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "drivers/maze/simulator.h"
#include "idl/status.h"

namespace trajlib::maze::dp {

/// The resolution of the grid: thesis 2.3 uses 3 mm, 12.5 mm/s and speeds in −50…+50 mm/s.
struct GridResolution {
  double position = 0.003;   ///< m
  double velocity = 0.0125;  ///< m/s
  double max_speed = 0.05;   ///< m/s, per axis
};

/// Where a continuous state falls in the grid: the node at the lower corner of its cell and the
/// fractions (0…1) towards the upper neighbour per dimension, ordered (x, y, dx, dy). The 16
/// corners are base + sum_i bit_i * stride_i.
struct Interpolant {
  uint32_t base = 0;
  std::array<float, 4> frac{};
};

/// A uniform grid of nodes, cell-centred: the board of width W is cut into round(W / position)
/// cells of equal size (3.01 mm for 289 mm) whose centres are the nodes, and [−max_speed,
/// max_speed] into round(2 max_speed / velocity) cells (8 at the thesis's values, nodes at
/// ±6.25 … ±43.75 mm/s). On the thesis's 289 × 184 mm board this gives 96 × 61 × 8 × 8 =
/// 374,784 states ("about 380,000"). Cell-centred nodes keep zero speed off the grid, so every
/// node has a direction of motion for the local features of 2.3.1.
///
/// Node index order is (y, x, dy, dx) from slowest to fastest varying, so the velocity corners
/// of a cell lie close in memory. States outside the nodes' box are clamped onto it (a speed
/// above the range takes the value of the fastest nodes).
/// Immutable after construction; thread-safe to read.
class ValueGrid {
 public:
  /// kInvalidArgument when the board or any resolution is not positive and finite, or the
  /// grid would hold fewer than 2 nodes per dimension or more than 2^31 nodes.
  static StatusOr<ValueGrid> Create(double width, double height,
                                    const GridResolution& resolution = {});

  int nx() const { return n_[0]; }
  int ny() const { return n_[1]; }
  int nvx() const { return n_[2]; }
  int nvy() const { return n_[3]; }
  size_t size() const { return size_; }
  /// Index step of dimension d (0 x, 1 y, 2 dx, 3 dy).
  uint32_t stride(int d) const { return stride_[static_cast<size_t>(d)]; }
  /// Node spacing of dimension d (m or m/s).
  double spacing(int d) const { return spacing_[static_cast<size_t>(d)]; }

  /// Index of node (ix, iy, ivx, ivy); arguments must be in range.
  uint32_t Index(int ix, int iy, int ivx, int ivy) const;
  /// The state at node `index` (< size()).
  MazeState StateOf(uint32_t index) const;
  /// The node coordinates (ix, iy, ivx, ivy) of `index`.
  std::array<int, 4> Coordinates(uint32_t index) const;
  /// The node nearest to `s` (clamped onto the grid).
  uint32_t Nearest(const MazeState& s) const;

  /// The cell of `s` and its fractions, after clamping `s` onto the nodes' box.
  Interpolant Locate(const MazeState& s) const;
  /// Multilinear interpolation of `values` (one per node) at `where`.
  float Interpolate(const std::vector<float>& values, const Interpolant& where) const {
    return Interpolate(values.data(), where);
  }
  float Interpolate(const float* values, const Interpolant& where) const {
    return Interpolate(values, where.base, where.frac.data());
  }
  /// The same from a base node and four fractions (x, y, dx, dy); inline for the DP sweeps.
  float Interpolate(const float* values, uint32_t base, const float* frac) const {
    // Nested lerps: dx (stride 1) innermost, then dy, x, y.
    const float* p = values + base;
    const uint32_t sx = stride_[0], sy = stride_[1], svy = stride_[3];
    float by[2];
    for (int j = 0; j < 2; ++j) {
      const float* q = p + (j != 0 ? sy : 0);
      float bx[2];
      for (int i = 0; i < 2; ++i) {
        const float* r = q + (i != 0 ? sx : 0);
        const float a0 = r[0] + frac[2] * (r[1] - r[0]);
        const float a1 = r[svy] + frac[2] * (r[svy + 1] - r[svy]);
        bx[i] = a0 + frac[3] * (a1 - a0);
      }
      by[j] = bx[0] + frac[0] * (bx[1] - bx[0]);
    }
    return by[0] + frac[1] * (by[1] - by[0]);
  }
  /// The 16 corner indices and weights of `where` (weights sum to 1).
  void Corners(const Interpolant& where, std::array<uint32_t, 16>* index,
               std::array<float, 16>* weight) const;

 private:
  // Cells per dimension `n` (x, y, dx, dy); checks nothing (Create does).
  ValueGrid(double width, double height, const GridResolution& resolution, std::array<int, 4> n);

  std::array<int, 4> n_{};
  std::array<double, 4> lo_{};  // coordinate of node 0
  std::array<double, 4> spacing_{};
  std::array<uint32_t, 4> stride_{};
  size_t size_ = 0;
};

}  // namespace trajlib::maze::dp
