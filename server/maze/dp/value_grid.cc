// The uniform state grid of thesis 2.3 and its multilinear interpolation.
#include "server/maze/dp/value_grid.h"

#include <algorithm>
#include <cmath>

namespace trajlib::maze::dp {
namespace {

StatusOr<int> Cells(double extent, double step) {
  if (!std::isfinite(extent) || !std::isfinite(step) || extent <= 0 || step <= 0) {
    return Status::InvalidArgument("ValueGrid: extents and resolutions must be positive");
  }
  const double n = std::round(extent / step);
  if (!(n >= 2) || n > 1e6) {
    return Status::InvalidArgument("ValueGrid: need 2 to 10^6 cells per axis");
  }
  return static_cast<int>(n);
}

}  // namespace

StatusOr<ValueGrid> ValueGrid::Create(double width, double height, const GridResolution& r) {
  const double vrange = 2 * r.max_speed;
  std::array<int, 4> n{};
  TRAJLIB_ASSIGN_OR_RETURN(n[0], Cells(width, r.position));
  TRAJLIB_ASSIGN_OR_RETURN(n[1], Cells(height, r.position));
  TRAJLIB_ASSIGN_OR_RETURN(n[2], Cells(vrange, r.velocity));
  TRAJLIB_ASSIGN_OR_RETURN(n[3], Cells(vrange, r.velocity));
  const double total = static_cast<double>(n[0]) * n[1] * n[2] * n[3];
  if (total > 2147483647.0) return Status::InvalidArgument("ValueGrid: more than 2^31 nodes");
  return ValueGrid(width, height, r, n);
}

ValueGrid::ValueGrid(double width, double height, const GridResolution& r, std::array<int, 4> n)
    : n_(n) {
  const double vrange = 2 * r.max_speed;
  const std::array<double, 4> extent = {width, height, vrange, vrange};
  const std::array<double, 4> origin = {0.0, 0.0, -r.max_speed, -r.max_speed};
  for (size_t d = 0; d < 4; ++d) {
    spacing_[d] = extent[d] / n_[d];
    lo_[d] = origin[d] + 0.5 * spacing_[d];
  }
  const double total = static_cast<double>(n_[0]) * n_[1] * n_[2] * n_[3];
  // Order (y, x, dy, dx): dx fastest.
  stride_[2] = 1;
  stride_[3] = static_cast<uint32_t>(n_[2]);
  stride_[0] = stride_[3] * static_cast<uint32_t>(n_[3]);
  stride_[1] = stride_[0] * static_cast<uint32_t>(n_[0]);
  size_ = static_cast<size_t>(total);
}

uint32_t ValueGrid::Index(int ix, int iy, int ivx, int ivy) const {
  return static_cast<uint32_t>(ix) * stride_[0] + static_cast<uint32_t>(iy) * stride_[1] +
         static_cast<uint32_t>(ivx) * stride_[2] + static_cast<uint32_t>(ivy) * stride_[3];
}

std::array<int, 4> ValueGrid::Coordinates(uint32_t index) const {
  std::array<int, 4> c{};
  c[1] = static_cast<int>(index / stride_[1]);
  index %= stride_[1];
  c[0] = static_cast<int>(index / stride_[0]);
  index %= stride_[0];
  c[3] = static_cast<int>(index / stride_[3]);
  c[2] = static_cast<int>(index % stride_[3]);
  return c;
}

MazeState ValueGrid::StateOf(uint32_t index) const {
  const std::array<int, 4> c = Coordinates(index);
  MazeState s;
  s.position = {lo_[0] + c[0] * spacing_[0], lo_[1] + c[1] * spacing_[1]};
  s.velocity = {lo_[2] + c[2] * spacing_[2], lo_[3] + c[3] * spacing_[3]};
  return s;
}

uint32_t ValueGrid::Nearest(const MazeState& s) const {
  const std::array<double, 4> v = {s.position.x(), s.position.y(), s.velocity.x(), s.velocity.y()};
  std::array<int, 4> c{};
  for (size_t d = 0; d < 4; ++d) {
    const double u = (v[d] - lo_[d]) / spacing_[d];
    c[d] = std::isfinite(u) ? static_cast<int>(std::clamp(std::round(u), 0.0, n_[d] - 1.0)) : 0;
  }
  return Index(c[0], c[1], c[2], c[3]);
}

Interpolant ValueGrid::Locate(const MazeState& s) const {
  const std::array<double, 4> v = {s.position.x(), s.position.y(), s.velocity.x(), s.velocity.y()};
  Interpolant out;
  uint32_t base = 0;
  for (size_t d = 0; d < 4; ++d) {
    double u = (v[d] - lo_[d]) / spacing_[d];
    if (!(u >= 0)) u = 0;  // NaN lands on node 0
    // A state on a node (up to rounding) takes that node's value exactly.
    const double r = std::round(u);
    if (std::abs(u - r) < 1e-9) u = r;
    const double top = n_[d] - 1.0;
    if (u > top) u = top;
    const int i = std::min(static_cast<int>(u), n_[d] - 2);
    out.frac[d] = static_cast<float>(u - i);
    base += static_cast<uint32_t>(i) * stride_[d];
  }
  out.base = base;
  return out;
}

void ValueGrid::Corners(const Interpolant& w, std::array<uint32_t, 16>* index,
                        std::array<float, 16>* weight) const {
  for (uint32_t k = 0; k < 16; ++k) {
    uint32_t i = w.base;
    float p = 1.0f;
    for (uint32_t d = 0; d < 4; ++d) {
      const bool up = ((k >> d) & 1u) != 0;
      i += up ? stride_[d] : 0;
      p *= up ? w.frac[d] : 1.0f - w.frac[d];
    }
    (*index)[k] = i;
    (*weight)[k] = p;
  }
}

}  // namespace trajlib::maze::dp
