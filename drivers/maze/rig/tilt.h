// The rig's action conversion: a planned force on the marble to the two board tilt angles.
#pragma once

#include <Eigen/Core>

namespace trajlib::maze::rig {

/// How a force (fx, fy) planned on the simulator's sliding block becomes a board tilt.
enum class TiltConversion {
  /// force = m g sin(theta), the thesis's conversion "using the known weight of the ball"
  /// (1.2.1). A rolling solid ball then accelerates at only 5/7 of what the plan assumed.
  kSlidingBlock,
  /// force = (5/7) m g sin(theta): the tilt under which a rolling solid ball accelerates at
  /// force / m, as the sliding block of the plan does (7/5 of the kSlidingBlock tilt).
  kRollingBall,
};

/// Board tilt, rad. The board turns first about the world x axis by `about_x` (positive raises
/// the +y side), then about its own y axis by `about_y` (positive lowers the +x side), so that
/// gravity along the board is g (cos(about_x) sin(about_y), -sin(about_x)).
struct Tilt {
  double about_x = 0;
  double about_y = 0;
};

/// The tilt under which gravity pulls the ball along the board with the acceleration that
/// `force` (N, board frame) gives a block of `mass` (kg) — times 7/5 for kRollingBall — so that
/// the direction is exact at any angle. Each angle is limited to [-max_tilt, max_tilt] rad;
/// a force beyond what that tilt gives is cut to it, keeping its direction where it can.
/// `mass`, `gravity` and `max_tilt` must be positive (max_tilt < pi/2); not checked here.
Tilt ForceToTilt(const Eigen::Vector2d& force, double mass, double gravity,
                 TiltConversion conversion, double max_tilt);

/// Gravity's component along the board (m/s^2, board frame) at `tilt`: what a sliding block
/// would feel; a rolling solid ball feels 5/7 of it.
Eigen::Vector2d BoardGravity(const Tilt& tilt, double gravity);

}  // namespace trajlib::maze::rig
