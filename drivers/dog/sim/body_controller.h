// The integral body controllers of appendices B and C: per-foot integrators that move the feet
// in the trunk frame so that the measured trunk pose approaches a desired one. Shared by the
// step executor, the scripted joystick and the behaviour player.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "drivers/dog/model.h"

namespace trajlib::dog::sim {

/// Which form of the body controller.
enum class BodyControllerForm {
  /// Appendix B: the integrator of a stance foot f grows by gain × (x_d − x), where x is the
  /// foot's measured trunk-frame position FK(measured joints) and x_d the trunk-frame position
  /// its world position would have with the trunk at the desired pose.
  kAppendixB,
  /// Appendix C: the gain interpolates poses instead (position lerp, orientation slerp gain of
  /// the way from the measured to the desired trunk), and the full difference between the foot
  /// in that intermediate frame and x is integrated: no internal forces with an orientation
  /// error. What the step executor and the joystick use.
  kAppendixC,
};

struct BodyControllerParams {
  BodyControllerForm form = BodyControllerForm::kAppendixC;
  /// Per command period; 0 (or less) switches the controller off: the integrators stay as they
  /// are.
  double gain = 0.01;
  /// A flight foot's integrator is multiplied by this every command period (decays to zero).
  double decay = 0.9;
  /// Bound on the length of each foot's integrator (m), against wind-up.
  double limit = 0.03;
};

/// `k` of the way from `a` to `b`: position lerp, orientation slerp (normalised). Pure.
Eigen::Isometry3d InterpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double k);

/// One command period of the body controller. `integrators` holds the four feet's 3-vectors (m,
/// trunk frame, leg order) and is updated in place: a foot with stance[leg] gets the update of
/// params.form, bounded by params.limit; a foot without (in flight) decays by params.decay.
/// `measured_trunk` and `desired_trunk` map trunk-frame points into the world;
/// `measured_joints` are the 12 measured angles (rad, JointIndex order). The caller adds each
/// foot's integrator to its trunk-frame target before inverse kinematics. Pure; thread-safe.
void UpdateBodyIntegrators(const Eigen::Isometry3d& measured_trunk,
                           const Vector12d& measured_joints, const Eigen::Isometry3d& desired_trunk,
                           const std::array<bool, kNumLegs>& stance,
                           const BodyControllerParams& params, Vector12d* integrators);

}  // namespace trajlib::dog::sim
