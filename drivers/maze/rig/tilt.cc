// Force to board tilt for the maze rig.
#include "drivers/maze/rig/tilt.h"

#include <algorithm>
#include <cmath>

namespace trajlib::maze::rig {

Tilt ForceToTilt(const Eigen::Vector2d& force, double mass, double gravity,
                 TiltConversion conversion, double max_tilt) {
  const double gain = conversion == TiltConversion::kRollingBall ? 7.0 / 5.0 : 1.0;
  // The wanted gravity along the board, as a fraction of g.
  Eigen::Vector2d u = gain * force / (mass * gravity);
  const double s_max = std::sin(max_tilt);
  // sin(about_x) = -u.y and cos(about_x) sin(about_y) = u.x; past the limits, shrink the whole
  // vector first (direction kept), then clip what is still out of reach.
  const double over = std::max({1.0, std::abs(u.x()) / s_max, std::abs(u.y()) / s_max});
  u /= over;
  Tilt t;
  t.about_x = std::asin(std::clamp(-u.y(), -s_max, s_max));
  const double cx = std::cos(t.about_x);
  t.about_y = std::asin(std::clamp(u.x() / cx, -s_max, s_max));
  return t;
}

Eigen::Vector2d BoardGravity(const Tilt& tilt, double gravity) {
  return gravity *
         Eigen::Vector2d(std::cos(tilt.about_x) * std::sin(tilt.about_y), -std::sin(tilt.about_x));
}

}  // namespace trajlib::maze::rig
