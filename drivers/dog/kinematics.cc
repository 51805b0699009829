// LittleDog leg kinematics (see kinematics.h; frames in model.h).
#include "drivers/dog/kinematics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

namespace trajlib::dog {

namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

double WrapToPi(double a) {
  // std::remainder(a, 2π) is exact, and so is a − n·2π done in one fma when n is remainder's
  // quotient; the division can round the quotient across a half, so n is corrected from r.
  constexpr double kTwoPi = 2 * kPi;
  // Beyond 2^50 the rounded quotient can be off by more than one: remainder's own way there
  // (also for the non-finite).
  if (!(std::abs(a) < 0x1p50)) return std::remainder(a, kTwoPi);
  double n = std::nearbyint(a / kTwoPi);
  double r = std::fma(-n, kTwoPi, a);
  const auto odd = [](double k) { return std::fmod(k, 2.0) != 0; };
  if (r > 0.5 * kTwoPi || (r == 0.5 * kTwoPi && odd(n))) {
    n += 1;
    r = std::fma(-n, kTwoPi, a);
  } else if (r < -0.5 * kTwoPi || (r == -0.5 * kTwoPi && odd(n))) {
    n -= 1;
    r = std::fma(-n, kTwoPi, a);
  }
  return r == 0 ? std::copysign(0.0, a) : r;  // remainder's zero has the sign of a
}

namespace {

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

// Why SolveInto found no solution (kNone: it found some, or every one violates a limit).
enum class SolveError { kNone, kNotFinite, kNearRollAxis, kOutOfReach };

// The constants of one leg's pitch-plane geometry, computed once. Do not rearrange the
// expressions: IK results are relied on to the bit.
struct PitchPlane {
  double F;     // |foot offset| in the knee's (x, z) plane
  double beta;  // KneePhase(leg)
};
const PitchPlane& PitchPlaneOf(Leg leg) {
  static const std::array<PitchPlane, kNumLegs> planes = [] {
    std::array<PitchPlane, kNumLegs> p{};
    for (Leg l : kAllLegs) {
      const Eigen::Vector3d f = FootOffset(l);
      p[l] = {std::hypot(f.x(), f.z()), KneePhase(l)};
    }
    return p;
  }();
  return planes[leg];
}

// Solutions for the foot target (trunk frame) on the knee branches asked for, in the order
// InverseKinematics prefers them (the foot below the pitch axis first), at most `max_out` of
// them, into `out`; returns how many. No allocation and no message: the searches test many
// targets, most of them out of reach. On 0 with *error != kNone the target is out of reach;
// *distance is then its distance from the pitch axis (kOutOfReach).
int SolveInto(Leg leg, const Eigen::Vector3d& foot, bool want_home, bool want_flipped, int max_out,
              Eigen::Vector3d* out, SolveError* error, double* distance) {
  *error = SolveError::kNone;
  if (!foot.allFinite()) {
    *error = SolveError::kNotFinite;
    return 0;
  }
  const Eigen::Vector3d t = foot - HipPosition(leg);
  const double sy = LeftSign(leg);
  const double d = kPitchOffsetY;
  // Roll plane: (ty, tz) = R_x(r) (sy d, vz), so ty² + tz² = d² + vz².
  const double r2 = t.y() * t.y() + t.z() * t.z();
  double m2 = r2 - d * d;
  if (m2 < 0) {
    if (m2 < -kReachSlack) {
      *error = SolveError::kNearRollAxis;
      return 0;
    }
    m2 = 0;
  }
  const double m = std::sqrt(m2);
  // Pitch plane: v = (vx, vz) with |v|² = L1² + F² + 2 L1 F sin(q + β).
  const double L1 = kUpperLegLength;
  const Eigen::Vector3d f = FootOffset(leg);
  const PitchPlane& plane = PitchPlaneOf(leg);
  const double F = plane.F;
  const double beta = plane.beta;
  const double v2 = t.x() * t.x() + m2;
  double c = (v2 - L1 * L1 - F * F) / (2 * L1 * F);
  if (c > 1 || c < -1) {
    const double v = std::sqrt(v2);
    if (v > L1 + F + kReachSlack || v < std::abs(L1 - F) - kReachSlack) {
      *error = SolveError::kOutOfReach;
      *distance = v;
      return 0;
    }
    c = std::clamp(c, -1.0, 1.0);
  }
  const double a = std::asin(c);
  // Front legs: home branch q + β in [−π/2, π/2]; hind legs the other half.
  const double q_front_like = a - beta;
  const double q_other = kPi - a - beta;
  const bool front = IsFront(leg);
  std::array<double, 2> knees{};
  int num_knees = 0;
  if (want_home) knees[num_knees++] = front ? q_front_like : q_other;
  if (want_flipped) knees[num_knees++] = front ? q_other : q_front_like;
  const JointLimit roll_lim = Limit(leg, kHipRoll);
  const JointLimit pitch_lim = Limit(leg, kHipPitch);
  const JointLimit knee_lim = Limit(leg, kKnee);
  constexpr double kTol = 1e-12;
  const double roll_of_target = std::atan2(t.z(), t.y());
  int count = 0;
  for (double vz : {-m, m}) {
    double roll;
    if (!IntoRange(WrapToPi(roll_of_target - std::atan2(vz, sy * d)), roll_lim, kTol, &roll)) {
      continue;
    }
    for (int k = 0; k < num_knees; ++k) {
      double knee;
      if (!IntoRange(WrapToPi(knees[k]), knee_lim, kTol, &knee)) continue;
      const Eigen::Vector3d u = KneeOffset(leg) + RotY(knee, f);
      // R_y(p) turns the (z, x) angle of u by p.
      const double p0 = std::atan2(t.x(), vz) - std::atan2(u.x(), u.z());
      double pitch;
      if (!IntoRange(WrapToPi(p0), pitch_lim, kTol, &pitch)) continue;
      out[count++] = Eigen::Vector3d(roll, pitch, knee);
      if (count == max_out) return count;
    }
    if (m == 0) break;  // both roll solutions coincide
  }
  return count;
}

// SolveInto with the reason as a Status: ok with *count solutions in out (possibly none within
// the limits), or why the target is out of reach.
Status Solve(Leg leg, const Eigen::Vector3d& foot, bool want_home, bool want_flipped, int max_out,
             Eigen::Vector3d* out, int* count) {
  SolveError error;
  double v = 0;
  *count = SolveInto(leg, foot, want_home, want_flipped, max_out, out, &error, &v);
  switch (error) {
    case SolveError::kNone:
      return Status::Ok();
    case SolveError::kNotFinite: {
      std::string m = LegPrefix(leg);
      m.append(": target is not finite");
      return Status::InvalidArgument(std::move(m));
    }
    case SolveError::kNearRollAxis: {
      std::string m = LegPrefix(leg);
      m.append(": target ").append(VecText(foot));
      m.append(" is within ").append(Fmt(kPitchOffsetY)).append(" m of the hip roll axis");
      return Status::FailedPrecondition(std::move(m));
    }
    case SolveError::kOutOfReach: {
      const double L1 = kUpperLegLength, F = PitchPlaneOf(leg).F;
      std::string msg = LegPrefix(leg);
      msg.append(": target ").append(VecText(foot)).append(" is ").append(Fmt(v));
      msg.append(" m from the hip pitch axis; reachable ").append(Fmt(std::abs(L1 - F)));
      msg.append(" to ").append(Fmt(L1 + F)).append(" m");
      return Status::FailedPrecondition(std::move(msg));
    }
  }
  return Status::Internal("unreachable");
}

}  // namespace

Eigen::Vector3d PitchJointInTrunk(Leg leg, double roll) {
  return HipPosition(leg) + RotX(roll, PitchOffset(leg));
}

LegPoints LegPointsInTrunk(Leg leg, const Eigen::Vector3d& q) {
  LegPoints p;
  p.hip = HipPosition(leg);
  p.pitch = PitchJointInTrunk(leg, q[0]);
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

double KneeStraight(Leg leg) { return WrapToPi(kPi / 2 - KneePhase(leg)); }

KneeBranch BranchOf(Leg leg, double knee) {
  const bool front_like = std::cos(knee + KneePhase(leg)) >= 0;
  return front_like == IsFront(leg) ? KneeBranch::kHome : KneeBranch::kFlipped;
}

StatusOr<Eigen::Vector3d> InverseKinematics(Leg leg, const Eigen::Vector3d& foot,
                                            KneeBranch branch) {
  Eigen::Vector3d q;
  int n = 0;
  TRAJLIB_RETURN_IF_ERROR(
      Solve(leg, foot, branch == KneeBranch::kHome, branch == KneeBranch::kFlipped, 1, &q, &n));
  if (n == 0) {
    std::string m = LegPrefix(leg);
    m.append(": every solution for target ").append(VecText(foot));
    m.append(branch == KneeBranch::kHome ? " on the home knee branch"
                                         : " on the flipped knee branch");
    m.append(" violates a joint limit");
    return Status::FailedPrecondition(std::move(m));
  }
  return q;
}

bool SolveInverseKinematics(Leg leg, const Eigen::Vector3d& foot, KneeBranch branch,
                            Eigen::Vector3d* q) {
  SolveError error;
  double v;
  return SolveInto(leg, foot, branch == KneeBranch::kHome, branch == KneeBranch::kFlipped, 1, q,
                   &error, &v) == 1;
}

StatusOr<Eigen::Vector3d> InverseKinematics(const Eigen::Isometry3d& trunk, Leg leg,
                                            const Eigen::Vector3d& foot_world, KneeBranch branch) {
  return InverseKinematics(leg, trunk.inverse() * foot_world, branch);
}

std::vector<Eigen::Vector3d> InverseKinematicsAll(Leg leg, const Eigen::Vector3d& foot) {
  std::array<Eigen::Vector3d, 4> sols;
  int n = 0;
  if (!Solve(leg, foot, true, true, 4, sols.data(), &n).ok()) return {};
  return {sols.begin(), sols.begin() + n};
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
