// The trunk pose implied by a stance and IK reachability (see body_pose.h).
#include "drivers/dog/body_pose.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "drivers/dog/kinematics.h"

namespace trajlib::dog {

Eigen::Quaterniond StanceOrientation(const Stance& stance) {
  const Eigen::Vector3d front = 0.5 * (stance.foot(kFL) + stance.foot(kFR));
  const Eigen::Vector3d hind = 0.5 * (stance.foot(kHL) + stance.foot(kHR));
  const Eigen::Vector3d left = 0.5 * (stance.foot(kFL) + stance.foot(kHL));
  const Eigen::Vector3d right = 0.5 * (stance.foot(kFR) + stance.foot(kHR));
  return UprightFrame(front - hind, left - right);
}

Eigen::Isometry3d BodyPoseAt(const Heightmap& terrain, const Stance& stance,
                             const Eigen::Vector2d& xy, const BodyPoseParams& params) {
  return BodyPoseAt(terrain, StanceOrientation(stance), xy, params);
}

Eigen::Isometry3d BodyPoseAt(const Heightmap& terrain, const Eigen::Quaterniond& orientation,
                             const Eigen::Vector2d& xy, const BodyPoseParams& params) {
  const Eigen::Matrix3d r = orientation.toRotationMatrix();
  const Eigen::Vector2d ax = r.col(0).head<2>();
  const Eigen::Vector2d ay = r.col(1).head<2>();
  double sum = terrain.Height(xy);
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      sum += terrain.Height(xy + sx * params.half_length * ax + sy * params.half_width * ay);
    }
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r;
  pose.translation() << xy.x(), xy.y(), sum / 5.0 + params.nominal_height;
  return pose;
}

Eigen::Isometry3d ImpliedBodyPose(const Heightmap& terrain, const Stance& stance,
                                  const BodyPoseParams& params) {
  return BodyPoseAt(terrain, stance, Centroid(stance).head<2>(), params);
}

Eigen::Vector3d NominalFoot(Leg leg) { return FootPosition(leg, HomeAngles(leg)); }

namespace {

// Ok, or why `foot` is not reachable. With `why` null nothing is formatted and nothing
// allocated (the planner's checks): only the verdict.
bool Reach(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& foot,
           const BodyPoseParams& params, Status* why) {
  const Eigen::Vector3d local = trunk.inverse() * foot;
  Eigen::Vector3d q;
  if (!SolveInverseKinematics(leg, local, KneeBranch::kHome, &q)) {
    if (why != nullptr) *why = InverseKinematics(leg, local, KneeBranch::kHome).status();
    return false;
  }
  if (params.hip_roll_margin > 0) {
    const JointLimit roll = Limit(leg, kHipRoll);
    if (q[kHipRoll] < roll.lower + params.hip_roll_margin ||
        q[kHipRoll] > roll.upper - params.hip_roll_margin) {
      if (why != nullptr) {
        char buf[128];
        std::snprintf(buf, sizeof(buf), "hip roll %.3f rad within %.3f rad of its limits",
                      q[kHipRoll], params.hip_roll_margin);
        *why = Status::FailedPrecondition(buf);
      }
      return false;
    }
  }
  const double extension = (PitchJointInTrunk(leg, q[kHipRoll]) - local).norm();
  if (extension > params.max_leg_extension) {
    if (why != nullptr) {
      char buf[128];
      std::snprintf(buf, sizeof(buf), "leg stretched to %.4f m from the pitch joint (limit %.4f m)",
                    extension, params.max_leg_extension);
      *why = Status::FailedPrecondition(buf);
    }
    return false;
  }
  return true;
}

}  // namespace

bool Reachable(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& foot,
               const BodyPoseParams& params) {
  return Reach(trunk, leg, foot, params, nullptr);
}

Status CheckReachable(const Eigen::Isometry3d& trunk, const Stance& stance,
                      const BodyPoseParams& params) {
  for (Leg leg : kAllLegs) {
    Status s;
    if (!Reach(trunk, leg, stance.foot(leg), params, &s)) {
      std::string context(LegName(leg));
      context.append(" out of reach");
      return Status::FailedPrecondition(s.WithContext(context).message());
    }
  }
  return Status::Ok();
}

}  // namespace trajlib::dog
