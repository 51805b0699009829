// Heightmaps: bilinear lookup, gradients and normals, checks.
#include "drivers/dog/heightmap.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <utility>

namespace trajlib::dog {

namespace {

[[noreturn]] void Die(const char* what) {
  std::fprintf(stderr, "trajlib::dog::Heightmap: %s\n", what);
  std::abort();
}

}  // namespace

Heightmap::Heightmap(double x0, double y0, double resolution, int nx, int ny, double fill)
    : x0_(x0), y0_(y0), resolution_(resolution), nx_(nx), ny_(ny) {
  if (nx < 1 || ny < 1) Die("nx and ny must be >= 1");
  heights_.assign(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), fill);
}

Heightmap::Heightmap(double x0, double y0, double resolution, int nx, int ny,
                     std::vector<double> heights)
    : x0_(x0), y0_(y0), resolution_(resolution), nx_(nx), ny_(ny), heights_(std::move(heights)) {
  if (nx < 1 || ny < 1) Die("nx and ny must be >= 1");
  if (heights_.size() != static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny)) {
    Die("heights must have nx * ny entries");
  }
}

Eigen::Vector2i Heightmap::NearestNode(double x, double y) const {
  const int ix = static_cast<int>(std::lround((x - x0_) / resolution_));
  const int iy = static_cast<int>(std::lround((y - y0_) / resolution_));
  return {std::clamp(ix, 0, nx_ - 1), std::clamp(iy, 0, ny_ - 1)};
}

bool Heightmap::Contains(double x, double y) const {
  return !empty() && x >= x0_ && x <= x_max() && y >= y0_ && y <= y_max();
}

double Heightmap::Height(double x, double y) const {
  assert(!empty());
  // Continuous grid coordinates, clamped into [0, n − 1].
  const double u = std::clamp((x - x0_) / resolution_, 0.0, static_cast<double>(nx_ - 1));
  const double v = std::clamp((y - y0_) / resolution_, 0.0, static_cast<double>(ny_ - 1));
  if (std::isnan(u) || std::isnan(v)) return std::numeric_limits<double>::quiet_NaN();
  const int ix = std::min(static_cast<int>(std::floor(u)), std::max(nx_ - 2, 0));
  const int iy = std::min(static_cast<int>(std::floor(v)), std::max(ny_ - 2, 0));
  const double fx = u - ix;
  const double fy = v - iy;
  const int ix1 = std::min(ix + 1, nx_ - 1);
  const int iy1 = std::min(iy + 1, ny_ - 1);
  const double h00 = at(ix, iy);
  const double h10 = at(ix1, iy);
  const double h01 = at(ix, iy1);
  const double h11 = at(ix1, iy1);
  return (1 - fy) * ((1 - fx) * h00 + fx * h10) + fy * ((1 - fx) * h01 + fx * h11);
}

Eigen::Vector2d Heightmap::Gradient(double x, double y) const {
  const double h = resolution_;
  auto partial = [&](double lo_bound, double hi_bound, double c, auto eval) {
    if (c < lo_bound || c > hi_bound || hi_bound <= lo_bound) return 0.0;
    const double a = std::max(c - h, lo_bound);
    const double b = std::min(c + h, hi_bound);
    return (eval(b) - eval(a)) / (b - a);
  };
  const double gx = partial(x0_, x_max(), x, [&](double xx) { return Height(xx, y); });
  const double gy = partial(y0_, y_max(), y, [&](double yy) { return Height(x, yy); });
  return {gx, gy};
}

Eigen::Vector3d Heightmap::Normal(double x, double y) const {
  const Eigen::Vector2d g = Gradient(x, y);
  return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}

double Heightmap::MinHeight() const {
  return empty() ? 0.0 : *std::min_element(heights_.begin(), heights_.end());
}

double Heightmap::MaxHeight() const {
  return empty() ? 0.0 : *std::max_element(heights_.begin(), heights_.end());
}

Status Heightmap::Validate(std::string_view source) const {
  std::string prefix(source);
  prefix.append(": ");
  auto bad = [&](const std::string& what) {
    std::string m = prefix;
    m.append(what);
    return Status::InvalidArgument(std::move(m));
  };
  if (!std::isfinite(resolution_) || !(resolution_ > 0)) {
    return bad("resolution " + std::to_string(resolution_) + " is not a positive number");
  }
  if (!std::isfinite(x0_) || !std::isfinite(y0_)) return bad("origin is not finite");
  if (nx_ < 1 || ny_ < 1) {
    return bad("grid " + std::to_string(nx_) + " x " + std::to_string(ny_) + " is empty");
  }
  if (heights_.size() != static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_)) {
    return bad(std::to_string(heights_.size()) + " heights for a " + std::to_string(nx_) + " x " +
               std::to_string(ny_) + " grid");
  }
  for (std::size_t i = 0; i < heights_.size(); ++i) {
    if (!std::isfinite(heights_[i])) {
      const int ix = static_cast<int>(i % static_cast<std::size_t>(nx_));
      const int iy = static_cast<int>(i / static_cast<std::size_t>(nx_));
      return bad("height of node (" + std::to_string(ix) + ", " + std::to_string(iy) +
                 ") is not finite");
    }
  }
  return Status::Ok();
}

}  // namespace trajlib::dog
