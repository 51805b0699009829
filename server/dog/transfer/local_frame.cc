// A step's local frame (see local_frame.h).
#include "server/dog/transfer/local_frame.h"

#include <cmath>

namespace trajlib::dog::transfer {

Eigen::Isometry3d LocalFrame::Pose() const {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = origin;
  return p;
}

Eigen::Vector3d LocalFrame::ToWorld(const Eigen::Vector3d& local) const { return Pose() * local; }

Eigen::Vector3d LocalFrame::ToLocal(const Eigen::Vector3d& world) const {
  return Pose().inverse() * world;
}

StatusOr<LocalFrame> StepFrame(const Stance& start) {
  if (!start.feet.allFinite()) {
    return Status::InvalidArgument("step frame: the start feet are not all finite");
  }
  const Eigen::Vector2d front = 0.5 * (start.foot_xy(kFL) + start.foot_xy(kFR));
  const Eigen::Vector2d hind = 0.5 * (start.foot_xy(kHL) + start.foot_xy(kHR));
  const Eigen::Vector2d heading = front - hind;
  if (heading.norm() < 1e-3) {
    return Status::InvalidArgument(
        "step frame: the front and hind feet's centres are within 1 mm of each other");
  }
  LocalFrame f;
  for (Leg leg : kAllLegs) f.origin += 0.25 * start.foot(leg);
  f.yaw = std::atan2(heading.y(), heading.x());
  return f;
}

Eigen::Isometry3d FrameMotion(const LocalFrame& from, const LocalFrame& to) {
  return to.Pose() * from.Pose().inverse();
}

Stance MoveStance(const Stance& stance, const Eigen::Isometry3d& motion) {
  Stance moved;
  for (Leg leg : kAllLegs) moved.set_foot(leg, motion * stance.foot(leg));
  return moved;
}

}  // namespace trajlib::dog::transfer
