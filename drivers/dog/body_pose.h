// The trunk pose a stance implies (thesis A.2: orientation from the feet, height over the
// terrain) and whether feet are kinematically reachable from it through trajlib_dog's IK.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/stance.h"
#include "idl/status.h"

namespace trajlib::dog {

struct BodyPoseParams {
  /// Trunk frame above the mean terrain height under it (m): the home stance height.
  double nominal_height = kHomeTrunkHeight;
  /// Half the sides of the rectangle (trunk frame) at whose corners and centre the terrain is
  /// averaged for the height (A.2 "a number of points"; the same 0.2 m × 0.1 m as
  /// drivers/dog/sim's BodyHeight).
  double half_length = 0.1;
  double half_width = 0.05;
  /// Largest distance (m) from a leg's pitch joint to its foot centre accepted as reachable:
  /// below the 0.1771 m of a straight leg, so that the body can move inside the support
  /// triangle during a step without stretching a leg straight.
  double max_leg_extension = 0.165;
  /// Hip roll (rad) kept in reserve from the joint's ±0.6 limit: a foot needing more counts as
  /// out of reach. 0 accepts the whole range.
  double hip_roll_margin = 0.0;
};

/// The trunk orientation implied by the feet, after A.2 but independent of the flight leg: x
/// along the line from the centroid of the hind feet to that of the front feet, y from the
/// centroid of the right feet to that of the left feet with its z component halved (against
/// body roll), orthonormalised; z up.
Eigen::Quaterniond StanceOrientation(const Stance& stance);

/// The trunk pose at horizontal position `xy` for the feet of `stance`: StanceOrientation, and
/// the height of A.2 — the mean terrain height under the centre and the four corners of the
/// params' rectangle, plus nominal_height. Pure and thread-safe.
Eigen::Isometry3d BodyPoseAt(const Heightmap& terrain, const Stance& stance,
                             const Eigen::Vector2d& xy, const BodyPoseParams& params = {});
/// The same with the orientation given (for a body turning between two stances' orientations).
Eigen::Isometry3d BodyPoseAt(const Heightmap& terrain, const Eigen::Quaterniond& orientation,
                             const Eigen::Vector2d& xy, const BodyPoseParams& params = {});
/// BodyPoseAt the horizontal centroid of the four feet: the body pose "estimated from the feet".
Eigen::Isometry3d ImpliedBodyPose(const Heightmap& terrain, const Stance& stance,
                                  const BodyPoseParams& params = {});

/// Where the foot of `leg` stands in the home pose, in the trunk frame
/// (FootPosition(leg, HomeAngles(leg))).
Eigen::Vector3d NominalFoot(Leg leg);

/// True when the foot centre `foot` (world frame) of `leg` has a home-branch IK solution within
/// the joint limits (the hip roll params.hip_roll_margin inside them) from `trunk`, with the
/// pitch joint at most params.max_leg_extension away.
bool Reachable(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& foot,
               const BodyPoseParams& params = {});
/// Ok when every foot of `stance` is Reachable from `trunk`; otherwise kFailedPrecondition
/// naming the first leg that is not and why (the IK's error, or the extension).
Status CheckReachable(const Eigen::Isometry3d& trunk, const Stance& stance,
                      const BodyPoseParams& params = {});

}  // namespace trajlib::dog
