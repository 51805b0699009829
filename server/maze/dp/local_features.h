// Local, task-independent descriptions of a marble maze state (thesis 2.3.1 and 2.5), and
// actions expressed in the same local frame.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "drivers/maze/cspace_grid.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/simulator.h"

namespace trajlib::maze::dp {

enum class Description {
  /// 2.3.1: seen from the marble looking along its motion. 7 numbers: speed; then (forward,
  /// right) components of the squashed vectors along the path to the goal, to the closest wall
  /// and to the closest hole.
  kMotion,
  /// 2.5: aligned with the path to the goal. 10 numbers: the velocity's (forward, right)
  /// components; then per quadrant (ahead, right, behind, left; 90° each, centred on those
  /// directions) the squashed distance to the closest wall and to the closest hole in it, holes
  /// hidden behind a wall left out.
  kGoalAligned,
};

struct FeatureParams {
  Description description = Description::kMotion;
  /// Length scale of the squashing: a vector of length d becomes length
  /// 2 / (1 + exp(−d / scale)) − 1 (the logistic function moved to map 0 to 0 and ∞ to 1).
  /// 20 mm puts the thesis's examples (lengths 0.48–0.81) at 2–5 cm clearances.
  double distance_scale = 0.02;
  /// Multiplies speed and velocity components (m/s). 1 is the thesis's raw value (2.3.1:
  /// speeds like .037); larger values weigh speed more in the nearest-neighbour metric.
  double speed_weight = 1.0;
  /// How far along the position-only path the goal direction looks (m): the vector points
  /// from the marble to the path's point this far on, its length squashes the path's
  /// remaining length to the goal.
  double lookahead = 0.02;
  /// Below this speed (m/s) the motion frame is undefined and the goal direction is used.
  double rest_speed = 1e-4;
};

/// The local frame a description is expressed in: unit `forward` and `right` (forward
/// turned −90°).
struct LocalFrame {
  Eigen::Vector2d forward = Eigen::Vector2d::UnitX();
  Eigen::Vector2d right = -Eigen::Vector2d::UnitY();
  Eigen::Vector2d ToLocal(const Eigen::Vector2d& v) const { return {v.dot(forward), v.dot(right)}; }
  Eigen::Vector2d ToGlobal(const Eigen::Vector2d& l) const {
    return l.x() * forward + l.y() * right;
  }
  static LocalFrame Along(const Eigen::Vector2d& direction);
};

/// The number of features of a description: 7 for kMotion, 10 for kGoalAligned.
int FeatureDimension(Description description);

/// 2 / (1 + exp(−d / scale)) − 1 for d ≥ 0.
double Squash(double d, double scale);

/// Computes local descriptions on one layout. The path to the goal is the steepest descent of
/// the configuration-space distance field (CSpaceGrid at 2 mm: Dijkstra through free space,
/// i.e. the A* position-only path); from a blocked position the nearest reachable cell within
/// 2 cm is used. Clearances are measured to the marble's contact distance of each wall and to
/// the rim of each hole, 0 when inside. The layout must pass ValidateLayout.
/// Immutable after construction; thread-safe to read.
class LocalFeatures {
 public:
  static constexpr int kMotionDim = 7;
  static constexpr int kGoalAlignedDim = 10;

  LocalFeatures(const Layout& layout, const FeatureParams& params = {});
  LocalFeatures(const LocalFeatures&) = delete;
  LocalFeatures& operator=(const LocalFeatures&) = delete;

  const FeatureParams& params() const { return params_; }
  int dim() const;
  /// Writes dim() numbers for `s` to `out` and returns the frame they are expressed in (the
  /// one that relativises actions for this state).
  LocalFrame Compute(const MazeState& s, float* out) const;
  /// Unit direction along the path to the goal from `p` and the path length remaining (m);
  /// length 0 and direction towards the goal centre where no path is known.
  Eigen::Vector2d PathDirection(const Eigen::Vector2d& p, double* remaining) const;
  /// Vector to the closest point of the closest wall's contact zone (board edges included);
  /// its length is the clearance.
  Eigen::Vector2d ClosestWall(const Eigen::Vector2d& p) const;
  /// Vector to the rim of the closest hole, towards its centre; zero vector with
  /// *found == false when there are no holes.
  Eigen::Vector2d ClosestHole(const Eigen::Vector2d& p, bool* found) const;

 private:
  void MotionFeatures(const MazeState& s, float* out, LocalFrame* frame) const;
  void GoalAlignedFeatures(const MazeState& s, float* out, LocalFrame* frame) const;

  Layout layout_;
  std::vector<Wall> walls_;
  FeatureParams params_;
  std::unique_ptr<CSpaceGrid> cspace_;
};

}  // namespace trajlib::maze::dp
