// The integral body controllers (see body_controller.h).
#include "drivers/dog/sim/body_controller.h"

#include "drivers/dog/kinematics.h"

namespace trajlib::dog::sim {

Eigen::Isometry3d InterpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                  double k) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = a.translation() + k * (b.translation() - a.translation());
  p.linear() = Eigen::Quaterniond(a.linear())
                   .slerp(k, Eigen::Quaterniond(b.linear()))
                   .normalized()
                   .toRotationMatrix();
  return p;
}

void UpdateBodyIntegrators(const Eigen::Isometry3d& measured_trunk,
                           const Vector12d& measured_joints, const Eigen::Isometry3d& desired_trunk,
                           const std::array<bool, kNumLegs>& stance,
                           const BodyControllerParams& params, Vector12d* integrators) {
  if (!(params.gain > 0)) return;
  const bool form_b = params.form == BodyControllerForm::kAppendixB;
  // B: x_d = POSE_d^-1 X; C: the same in the frame gain of the way to the desired pose.
  const Eigen::Isometry3d frame_inv =
      (form_b ? desired_trunk : InterpolatePose(measured_trunk, desired_trunk, params.gain))
          .inverse();
  for (Leg leg : kAllLegs) {
    auto integ = integrators->segment<3>(3 * leg);
    if (!stance[leg]) {
      integ *= params.decay;
      continue;
    }
    const Eigen::Vector3d local = FootPosition(leg, measured_joints.segment<3>(3 * leg));
    const Eigen::Vector3d global = measured_trunk * local;
    if (form_b) {
      integ += params.gain * (frame_inv * global - local);
    } else {
      integ += frame_inv * global - local;
    }
    const double n = integ.norm();
    if (n > params.limit) integ *= params.limit / n;
  }
}

}  // namespace trajlib::dog::sim
