// LittleDog leg kinematics: foot-centre forward and closed-form inverse kinematics, Jacobians,
// joint limits (thesis appendix A.1; frames and signs in drivers/dog/model.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "drivers/dog/model.h"
#include "idl/status.h"

namespace trajlib::dog {

// The reference point of every function here is the CENTRE of the ball foot (thesis A.1): it
// does not stay fixed on the ground while the foot rolls, but on level ground it stays one foot
// radius above the ground and directly above the contact point. All functions are pure and
// thread-safe. Angles are (roll, pitch, knee) of one leg in rad, in model.h's convention.

/// The joint positions and foot centre of one leg, in the frame asked for.
struct LegPoints {
  Eigen::Vector3d hip;    ///< roll joint
  Eigen::Vector3d pitch;  ///< pitch joint (0.0236 m outwards of the roll axis)
  Eigen::Vector3d knee;
  Eigen::Vector3d foot;  ///< foot centre
};

/// Foot centre of `leg` in the trunk frame for joint angles `q`.
Eigen::Vector3d FootPosition(Leg leg, const Eigen::Vector3d& q);
/// Foot centre in the world frame; `trunk` maps trunk-frame points into the world.
Eigen::Vector3d FootPosition(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& q);
/// All joint positions and the foot centre of `leg` in the trunk frame.
LegPoints LegPointsInTrunk(Leg leg, const Eigen::Vector3d& q);
/// `a` − 2πk in [−π, π]: std::remainder(a, 2π) to the bit, at a fraction of its cost for
/// |a| < 2^50 (beyond, and for a non-finite `a`, std::remainder itself).
double WrapToPi(double a);

/// The pitch joint of `leg` in the trunk frame at hip roll `roll` (LegPointsInTrunk's `pitch`).
Eigen::Vector3d PitchJointInTrunk(Leg leg, double roll);

/// The four foot centres (12 numbers in leg order, x y z each) in the world frame, for the 12
/// joint angles `q` (JointIndex order): the dog's stance state (Stance; idl/README.md).
Vector12d FootPositions(const Eigen::Isometry3d& trunk, const Vector12d& q);

/// d(foot centre in the trunk frame) / d(roll, pitch, knee): column j is the velocity of the
/// foot for a unit rate of joint j.
Eigen::Matrix3d FootJacobian(Leg leg, const Eigen::Vector3d& q);
/// The same in the world frame: trunk.rotation() * FootJacobian(leg, q).
Eigen::Matrix3d FootJacobian(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& q);

/// Which of the two knee solutions inverse kinematics returns. kHome is the branch of the home
/// pose: front knees bent backwards (knee <= KneeStraight(front) ≈ −0.2628 rad), hind knees
/// forwards (knee >= +0.2628 rad); kFlipped is the other one. The leg is stretched furthest
/// (hip pitch axis to foot centre 0.1771 m) at the boundary between the two.
enum class KneeBranch { kHome, kFlipped };

/// The knee angle at which `leg` is stretched furthest (the boundary of the two branches):
/// −0.2628 front, +0.2628 hind.
double KneeStraight(Leg leg);
/// The branch `knee` lies on.
KneeBranch BranchOf(Leg leg, double knee);

/// Closed-form inverse kinematics: joint angles that put the foot centre of `leg` at `foot`
/// (trunk frame), on the knee branch `branch`, within the joint limits. Of the two roll
/// solutions the one with the foot below the pitch axis (in the rolled leg plane) is preferred;
/// the other is returned when only it is within the limits.
/// Errors: kInvalidArgument for a non-finite target; kFailedPrecondition, naming the leg and the
/// reason, when the point is out of reach (closer than 0.0236 m to the roll axis, nearer than
/// 0.0269 m or further than 0.1771 m from the pitch axis) or every solution on the branch
/// violates a joint limit.
StatusOr<Eigen::Vector3d> InverseKinematics(Leg leg, const Eigen::Vector3d& foot,
                                            KneeBranch branch = KneeBranch::kHome);
/// InverseKinematics(leg, foot, branch) without the error: true and the angles in *q, or false.
/// Builds no message and allocates nothing (for searches that test many targets).
bool SolveInverseKinematics(Leg leg, const Eigen::Vector3d& foot, KneeBranch branch,
                            Eigen::Vector3d* q);
/// The same for a world-frame target and trunk pose.
StatusOr<Eigen::Vector3d> InverseKinematics(const Eigen::Isometry3d& trunk, Leg leg,
                                            const Eigen::Vector3d& foot_world,
                                            KneeBranch branch = KneeBranch::kHome);
/// Every solution (both knee branches, both roll solutions) within the joint limits, possibly
/// none. Same reachability rules as InverseKinematics, but no error: an empty vector.
std::vector<Eigen::Vector3d> InverseKinematicsAll(Leg leg, const Eigen::Vector3d& foot);

/// Joint angles for all four legs that put the foot centres at `feet` (12 numbers, leg order,
/// world frame) with the trunk at `trunk`, all on the home knee branch. The error of the first
/// leg that fails, prefixed with its name.
StatusOr<Vector12d> InverseKinematics(const Eigen::Isometry3d& trunk, const Vector12d& feet);

/// True when every angle of `q` is within Limit(leg, joint) widened by `tolerance` (rad).
bool WithinLimits(Leg leg, const Eigen::Vector3d& q, double tolerance = 0.0);
/// kFailedPrecondition naming the leg, joint, angle and limits of the first violation (or a
/// non-finite angle); ok otherwise.
Status CheckJointLimits(Leg leg, const Eigen::Vector3d& q, double tolerance = 0.0);
/// The same for 12 joint angles in JointIndex order.
Status CheckJointLimits(const Vector12d& q, double tolerance = 0.0);
/// `q` with every angle clamped into its limits.
Eigen::Vector3d ClampToLimits(Leg leg, const Eigen::Vector3d& q);

/// The upright trunk frame (appendix A.2) from a forward direction `x` (hind feet to front
/// feet) and a sideways one `y` (to the left): x normalised; y with its z halved (against body
/// roll), made orthogonal to x and normalised; z = x × y, and y and z flipped when z points
/// down. Degenerate inputs fall back to +x and z-up × x.
Eigen::Quaterniond UprightFrame(Eigen::Vector3d x, Eigen::Vector3d y);

}  // namespace trajlib::dog
