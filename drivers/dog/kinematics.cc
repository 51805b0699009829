// LittleDog leg kinematics (see kinematics.h; frames in model.h).
#include "drivers/dog/kinematics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

namespace trajlib::dog {

namespace {

constexpr double kPi = std::numbers::pi;
// Targets this close (m) beyond the reachable workspace are pulled onto its boundary, so that
// FK → IK round trips at a stretched or folded knee do not fail on rounding.
constexpr double kReachSlack = 1e-9;

// R_y(a) applied to (x, 0, z): positive a turns −z towards −x.
Eigen::Vector3d RotY(double a, const Eigen::Vector3d& v) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x() + s * v.z(), v.y(), -s * v.x() + c * v.z()};
}
// R_x(a) applied to v: positive a turns +y towards +z.
Eigen::Vector3d RotX(double a, const Eigen::Vector3d& v) {
  const double c = std::cos(a), s = std::sin(a);
  return {v.x(), c * v.y() - s * v.z(), s * v.y() + c * v.z()};
}

double WrapPi(double a) {
  a = std::remainder(a, 2 * kPi);
  return a;
}

// The angle a + 2πk inside [lo − tol, hi + tol] nearest to the middle of the range, if any.
bool IntoRange(double a, const JointLimit& lim, double tol, double* out) {
  const double mid = 0.5 * (lim.lower + lim.upper);
  const double k = std::round((mid - a) / (2 * kPi));
  for (double dk : {0.0, -1.0, 1.0}) {
    const double c = a + 2 * kPi * (k + dk);
    if (c >= lim.lower - tol && c <= lim.upper + tol) {
      *out = std::clamp(c, lim.lower, lim.upper);
      return true;
    }
  }
  return false;
}

// Foot offset f in the lower-leg frame as (A, B) of fx sin q − fz cos q = A sin q + B cos q,
// and the phase β with A sin q + B cos q = F sin(q + β).
double KneePhase(Leg leg) {
  const Eigen::Vector3d f = FootOffset(leg);
  return std::atan2(-f.z(), f.x());
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return std::string(buf);
}

std::string VecText(const Eigen::Vector3d& v) {
  std::string s("(");
  s.append(Fmt(v.x())).append(", ").append(Fmt(v.y())).append(", ").append(Fmt(v.z()));
  s.append(")");
  return s;
}

std::string LegPrefix(Leg leg) {
  std::string s("leg ");
  s.append(LegName(leg));
  return s;
}

// Solutions for the target t (relative to the hip, trunk frame). `branches` selects which knee
// branches to produce; fills `out`. Returns a non-ok status only for unreachable targets.
Status Solve(Leg leg, const Eigen::Vector3d& foot, bool want_home, bool want_flipped,
             std::vector<Eigen::Vector3d>* out) {
  if (!foot.allFinite()) {
    std::string m = LegPrefix(leg);
    m.append(": target is not finite");
    return Status::InvalidArgument(std::move(m));
  }
  const Eigen::Vector3d t = foot - HipPosition(leg);
  const double sy = LeftSign(leg);
  const double d = kPitchOffsetY;
  // Roll plane: (ty, tz) = R_x(r) (sy d, vz), so ty² + tz² = d² + vz².
  const double r2 = t.y() * t.y() + t.z() * t.z();
  double m2 = r2 - d * d;
  if (m2 < 0) {
    if (m2 < -kReachSlack) {
      std::string m = LegPrefix(leg);
      m.append(": target ").append(VecText(foot));
      m.append(" is within ").append(Fmt(d)).append(" m of the hip roll axis");
      return Status::FailedPrecondition(std::move(m));
    }
    m2 = 0;
  }
  const double m = std::sqrt(m2);
  // Pitch plane: v = (vx, vz) with |v|² = L1² + F² + 2 L1 F sin(q + β).
  const double L1 = kUpperLegLength;
  const Eigen::Vector3d f = FootOffset(leg);
  const double F = std::hypot(f.x(), f.z());
  const double beta = KneePhase(leg);
  const double v2 = t.x() * t.x() + m2;
  double c = (v2 - L1 * L1 - F * F) / (2 * L1 * F);
  if (c > 1 || c < -1) {
    const double v = std::sqrt(v2);
    if (v > L1 + F + kReachSlack || v < std::abs(L1 - F) - kReachSlack) {
      std::string msg = LegPrefix(leg);
      msg.append(": target ").append(VecText(foot)).append(" is ").append(Fmt(v));
      msg.append(" m from the hip pitch axis; reachable ").append(Fmt(std::abs(L1 - F)));
      msg.append(" to ").append(Fmt(L1 + F)).append(" m");
      return Status::FailedPrecondition(std::move(msg));
    }
    c = std::clamp(c, -1.0, 1.0);
  }
  const double a = std::asin(c);
  // Front legs: home branch q + β in [−π/2, π/2]; hind legs the other half.
  const double q_front_like = a - beta;
  const double q_other = kPi - a - beta;
  const bool front = IsFront(leg);
  std::vector<double> knees;
  if (want_home) knees.push_back(front ? q_front_like : q_other);
  if (want_flipped) knees.push_back(front ? q_other : q_front_like);
  const JointLimit roll_lim = Limit(leg, kHipRoll);
  const JointLimit pitch_lim = Limit(leg, kHipPitch);
  const JointLimit knee_lim = Limit(leg, kKnee);
  constexpr double kTol = 1e-12;
  for (double vz : {-m, m}) {
    double roll;
    if (!IntoRange(WrapPi(std::atan2(t.z(), t.y()) - std::atan2(vz, sy * d)), roll_lim, kTol,
                   &roll)) {
      continue;
    }
    for (double q0 : knees) {
      double knee;
      if (!IntoRange(WrapPi(q0), knee_lim, kTol, &knee)) continue;
      const Eigen::Vector3d u = KneeOffset(leg) + RotY(knee, f);
      // R_y(p) turns the (z, x) angle of u by p.
      const double p0 = std::atan2(t.x(), vz) - std::atan2(u.x(), u.z());
      double pitch;
      if (!IntoRange(WrapPi(p0), pitch_lim, kTol, &pitch)) continue;
      out->emplace_back(roll, pitch, knee);
    }
    if (m == 0) break;  // both roll solutions coincide
  }
  return Status::Ok();
}

}  // namespace

LegPoints LegPointsInTrunk(Leg leg, const Eigen::Vector3d& q) {
  LegPoints p;
  p.hip = HipPosition(leg);
  p.pitch = p.hip + RotX(q[0], PitchOffset(leg));
  const Eigen::Vector3d knee_in_hip = PitchOffset(leg) + RotY(q[1], KneeOffset(leg));
  p.knee = p.hip + RotX(q[0], knee_in_hip);
  const Eigen::Vector3d foot_in_hip = knee_in_hip + RotY(q[1] + q[2], FootOffset(leg));
  p.foot = p.hip + RotX(q[0], foot_in_hip);
  return p;
}

Eigen::Vector3d FootPosition(Leg leg, const Eigen::Vector3d& q) {
  return LegPointsInTrunk(leg, q).foot;
}

Eigen::Vector3d FootPosition(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& q) {
  return trunk * FootPosition(leg, q);
}

Vector12d FootPositions(const Eigen::Isometry3d& trunk, const Vector12d& q) {
  Vector12d feet;
  for (Leg leg : kAllLegs) {
    const int i = JointIndex(leg, kHipRoll);
    feet.segment<3>(i) = FootPosition(trunk, leg, q.segment<3>(i));
  }
  return feet;
}

Eigen::Matrix3d FootJacobian(Leg leg, const Eigen::Vector3d& q) {
  // Each joint turns the points below it about its axis: column = axis × (foot − joint).
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d ey = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d lower = RotY(q[1] + q[2], FootOffset(leg));   // knee → foot, hip frame
  const Eigen::Vector3d v = RotY(q[1], KneeOffset(leg)) + lower;      // pitch → foot, hip frame
  const Eigen::Vector3d foot_rel = RotX(q[0], PitchOffset(leg) + v);  // hip → foot, trunk
  Eigen::Matrix3d j;
  j.col(0) = ex.cross(foot_rel);
  j.col(1) = RotX(q[0], ey.cross(v));
  j.col(2) = RotX(q[0], ey.cross(lower));
  return j;
}

Eigen::Matrix3d FootJacobian(const Eigen::Isometry3d& trunk, Leg leg, const Eigen::Vector3d& q) {
  return trunk.rotation() * FootJacobian(leg, q);
}

double KneeStraight(Leg leg) { return WrapPi(kPi / 2 - KneePhase(leg)); }

KneeBranch BranchOf(Leg leg, double knee) {
  const bool front_like = std::cos(knee + KneePhase(leg)) >= 0;
  return front_like == IsFront(leg) ? KneeBranch::kHome : KneeBranch::kFlipped;
}

StatusOr<Eigen::Vector3d> InverseKinematics(Leg leg, const Eigen::Vector3d& foot,
                                            KneeBranch branch) {
  std::vector<Eigen::Vector3d> sols;
  TRAJLIB_RETURN_IF_ERROR(
      Solve(leg, foot, branch == KneeBranch::kHome, branch == KneeBranch::kFlipped, &sols));
  if (sols.empty()) {
    std::string m = LegPrefix(leg);
    m.append(": every solution for target ").append(VecText(foot));
    m.append(branch == KneeBranch::kHome ? " on the home knee branch"
                                         : " on the flipped knee branch");
    m.append(" violates a joint limit");
    return Status::FailedPrecondition(std::move(m));
  }
  return sols.front();
}

StatusOr<Eigen::Vector3d> InverseKinematics(const Eigen::Isometry3d& trunk, Leg leg,
                                            const Eigen::Vector3d& foot_world, KneeBranch branch) {
  return InverseKinematics(leg, trunk.inverse() * foot_world, branch);
}

std::vector<Eigen::Vector3d> InverseKinematicsAll(Leg leg, const Eigen::Vector3d& foot) {
  std::vector<Eigen::Vector3d> sols;
  if (!Solve(leg, foot, true, true, &sols).ok()) sols.clear();
  return sols;
}

StatusOr<Vector12d> InverseKinematics(const Eigen::Isometry3d& trunk, const Vector12d& feet) {
  Vector12d q;
  const Eigen::Isometry3d inv = trunk.inverse();
  for (Leg leg : kAllLegs) {
    const int i = JointIndex(leg, kHipRoll);
    auto sol = InverseKinematics(leg, inv * Eigen::Vector3d(feet.segment<3>(i)));
    if (!sol.ok()) return sol.status();
    q.segment<3>(i) = *sol;
  }
  return q;
}

bool WithinLimits(Leg leg, const Eigen::Vector3d& q, double tolerance) {
  return CheckJointLimits(leg, q, tolerance).ok();
}

Status CheckJointLimits(Leg leg, const Eigen::Vector3d& q, double tolerance) {
  for (int j = 0; j < kJointsPerLeg; ++j) {
    const Joint joint = static_cast<Joint>(j);
    const JointLimit lim = Limit(leg, joint);
    if (!std::isfinite(q[j]) || q[j] < lim.lower - tolerance || q[j] > lim.upper + tolerance) {
      std::string m = LegPrefix(leg);
      m.append(" ").append(JointName(joint)).append(" angle ").append(Fmt(q[j]));
      m.append(" rad is outside [").append(Fmt(lim.lower)).append(", ");
      m.append(Fmt(lim.upper)).append("]");
      return Status::FailedPrecondition(std::move(m));
    }
  }
  return Status::Ok();
}

Status CheckJointLimits(const Vector12d& q, double tolerance) {
  for (Leg leg : kAllLegs) {
    TRAJLIB_RETURN_IF_ERROR(
        CheckJointLimits(leg, q.segment<3>(JointIndex(leg, kHipRoll)), tolerance));
  }
  return Status::Ok();
}

Eigen::Vector3d ClampToLimits(Leg leg, const Eigen::Vector3d& q) {
  Eigen::Vector3d c;
  for (int j = 0; j < kJointsPerLeg; ++j) {
    const JointLimit lim = Limit(leg, static_cast<Joint>(j));
    c[j] = std::clamp(q[j], lim.lower, lim.upper);
  }
  return c;
}

Eigen::Quaterniond UprightFrame(Eigen::Vector3d x, Eigen::Vector3d y) {
  if (!(x.norm() > 1e-9) || !x.allFinite()) x = Eigen::Vector3d::UnitX();
  x.normalize();
  y.z() *= 0.5;
  y -= y.dot(x) * x;
  if (!(y.norm() > 1e-9) || !y.allFinite()) {
    y = Eigen::Vector3d::UnitZ().cross(x);
    if (!(y.norm() > 1e-9)) y = Eigen::Vector3d::UnitY();
  }
  y.normalize();
  Eigen::Vector3d z = x.cross(y);
  if (z.z() < 0) {
    y = -y;
    z = -z;
  }
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Eigen::Quaterniond(r).normalized();
}

}  // namespace trajlib::dog
