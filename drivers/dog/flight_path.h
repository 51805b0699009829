// The shape of appendix A.2's flight-foot path, shared by the step executor (drivers/dog/sim),
// which flies it, and the footstep planner (server/dog), which checks that the leg can reach it.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "drivers/dog/heightmap.h"

namespace trajlib::dog {

/// The upper 1-D convex hull of points (s, z) with increasing s: the vertices, in order, of the
/// smallest concave piecewise-linear function above all of them. Input must be sorted by s.
std::vector<Eigen::Vector2d> UpperHull(const std::vector<Eigen::Vector2d>& points);

/// The control points of the flight path of a foot centre from `start` to `target` (world
/// frame, m): `start`; then, `clearance` above them, the vertices of the upper convex hull of
/// the terrain under the straight horizontal path (foot centres resting on it, sampled every
/// `sample_step`; the ends no lower than `start` and `target`); then `target`. Consecutive
/// repeated points are dropped (a zero-length step lifts straight up and down). The points
/// between the first and the last are where the path is highest relative to the ground.
std::vector<Eigen::Vector3d> FlightPathPoints(const Heightmap& terrain,
                                              const Eigen::Vector3d& start,
                                              const Eigen::Vector3d& target, double clearance,
                                              double sample_step = 0.005);

}  // namespace trajlib::dog
