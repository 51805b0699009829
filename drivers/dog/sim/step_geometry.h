// The geometry of appendix A's step execution: support triangles and their margins, the body
// targets B1, B1', B2', the body frame from the feet, the body height over the terrain, and
// the flight-foot path over the 1-D convex hull of the terrain.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "drivers/dog/flight_path.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/stance.h"

namespace trajlib::dog::sim {

// Every function here is pure and thread-safe. Points are world-frame foot centres (m); the
// support polygon is taken in the horizontal (x, y) plane, where static stability is decided.

// SupportOf, StayInTriangle (B2') and the Stance form of WeightedSupportPoint are
// drivers/dog/stance.h's, shared with the footstep planner.

/// Signed distance (m) of `p` from the boundary of the triangle abc in the plane: positive
/// inside (the distance to the nearest edge line), negative outside. A degenerate triangle gives
/// a value <= 0 everywhere.
double TriangleMargin(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      const Eigen::Vector2d& c);
/// TriangleMargin of `p` for the support triangle of `flight` with the feet at `feet` (12
/// numbers, leg order).
double SupportMargin(const Eigen::Vector2d& p, const Vector12d& feet, Leg flight);

/// Weights of the three support legs in B1 (they are normalised). All equal would be the
/// centroid, which makes the body sway (A.2). The defaults lean towards the action leg (the
/// flight leg's partner across the body): in the crawl FL, HR, FR, HL that shortens the
/// back-and-forth motion between consecutive triangles (chosen by crossing times on flat
/// ground; see tests/experiments/RESULTS.md).
struct BodyTargetWeights {
  double single = 0.3;
  double action = 0.4;
  double non_action = 0.3;
};

/// B1: the weighted average (x, y) of the support feet of `flight`.
Eigen::Vector2d WeightedSupportPoint(const Vector12d& feet, Leg flight,
                                     const BodyTargetWeights& weights = {});

/// The point where the segment from `from` to `to` first lies `margin` inside the triangle
/// (B1' of A.2 with from = B0, to = B1). If `from` is already that deep inside, `from`. If the
/// segment never gets that deep, the segment is first redirected to the point of the triangle
/// furthest inside (its incentre) and the result is where that segment reaches the margin, or
/// the incentre itself when the triangle is too small for the margin.
Eigen::Vector2d EnterTriangle(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                              const std::array<Eigen::Vector2d, 3>& triangle, double margin);
/// The support triangle of `flight` in the plane.
std::array<Eigen::Vector2d, 3> SupportTriangle(const Vector12d& feet, Leg flight);
/// The incentre of a triangle (the point furthest inside).
Eigen::Vector2d Incentre(const std::array<Eigen::Vector2d, 3>& t);

/// The body orientation of A.2 for feet at `feet` (each entry where that foot stands or will
/// stand): drivers/dog's StanceOrientation, the body model the footstep planner (server/dog)
/// checks reachability with — x from the centroid of the hind feet to that of the front feet, y
/// from the centroid of the right feet to that of the left feet with its z halved against body
/// roll; orthonormalised, z up. The executor must use the planner's model: a body rolled
/// differently from it can put a foot the planner checked reachable beyond the hip-roll limit
/// (A.2's y from the flight leg's "single" foot does; see tests/experiments/RESULTS.md).
Eigen::Quaterniond BodyOrientation(const Vector12d& feet);

/// The desired trunk height: the mean terrain height under the trunk centre and the four
/// corners of a 0.2 x 0.1 m rectangle around it in the body frame (`orientation` at `xy`), plus
/// `nominal_height` (m).
double BodyHeight(const Heightmap& terrain, const Eigen::Vector2d& xy,
                  const Eigen::Quaterniond& orientation, double nominal_height);

/// A flight-foot trajectory (A.2): a cubic (Catmull-Rom) spline, parametrised by chord length,
/// through drivers/dog's FlightPathPoints: from the start foot centre up to `clearance` above
/// it, along points `clearance` above the upper convex hull of the terrain (foot centres resting
/// on it, sampled every `sample_step` along the straight horizontal path), down to `clearance`
/// above the target and onto the target. Position(u) for u in [0, 1]; u = 0 is the start, 1 the
/// target.
class FlightTrajectory {
 public:
  FlightTrajectory() = default;
  FlightTrajectory(const Heightmap& terrain, const Eigen::Vector3d& start,
                   const Eigen::Vector3d& target, double clearance, double sample_step = 0.005);

  Eigen::Vector3d Position(double u) const;
  /// Path length of the control polygon (m): the distance the foot travels, near enough.
  double length() const { return length_; }
  const std::vector<Eigen::Vector3d>& control_points() const { return points_; }
  /// The fraction u after which the path descends to the target (the last control point above
  /// the target).
  double descent_start() const { return descent_u_; }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> knots_;  // cumulative chord length / total, one per point
  double length_ = 0;
  double descent_u_ = 1;
};

/// Cubic Hermite interpolation of a body path through p0 (t = 0), p1 (t = t1) and p2 (t = t2),
/// at rest at both ends, with the Catmull-Rom velocity at p1.
Eigen::Vector3d BodyPath(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                         const Eigen::Vector3d& p2, double t1, double t2, double t);

}  // namespace trajlib::dog::sim
