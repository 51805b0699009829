// The LittleDog model: masses, link geometry, joint limits, home pose and the joint conventions.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string_view>

namespace trajlib::dog {

// Frames and sign convention (every other LittleDog component follows this; the MuJoCo model
// of drivers/dog/sim builds its bodies and hinge axes from exactly these numbers).
//
// Trunk frame: origin at the trunk centre, at the height of the hip joints; x forward, y left,
// z up. World frame: z up, the dog walks along +x.
//
// Each leg is a chain of three hinges. At zero joint angles every link frame is parallel to
// the trunk frame, and every joint turns its child positively by the right-hand rule about a
// FIXED trunk-aligned axis, the same on all four legs (no mirrored axes):
//   hip roll   about +x, at the hip joint HipPosition(leg) in the trunk frame;
//   hip pitch  about +y, at PitchOffset(leg) = (0, ±0.0236, 0) in the hip (roll) frame,
//              + for left legs, − for right legs (outwards);
//   knee       about +y, at (0, 0, −kUpperLegLength) in the upper-leg (pitch) frame;
//   foot centre at FootOffset(leg) = (∓0.0265, 0, −0.0985) in the lower-leg (knee) frame,
//              − for front legs, + for hind legs.
// Consequences: a positive pitch or knee angle swings the leg below it backwards (−z turns
// towards −x); a positive roll swings a leg towards +y, i.e. outwards for LEFT legs and
// inwards for RIGHT legs. The limits are therefore per leg, and the home pose is
//   FL (+0.1, +1.0, −1.55)   FR (−0.1, +1.0, −1.55)
//   HL (+0.1, −1.0, +1.55)   HR (−0.1, −1.0, +1.55)      (roll, pitch, knee; rad)
// which is the published home "roll 0.1, pitch 1.0, knee 1.55" with the signs this convention
// gives: front knees bend backwards, hind knees forwards (front knee range −3.1…1.0 forbids
// +1.55), and the roll splays every foot outwards by ~1.4 cm. In that pose the foot centres
// lie 0.1353 m below the hips, so with a foot radius of 0.0103 m the trunk frame stands
// 0.1456 m above flat ground (the published figure is 0.146 m).

/// Legs in the order used everywhere (state vectors, joint vectors): front-left, front-right,
/// hind-left, hind-right.
enum Leg : int { kFL = 0, kFR = 1, kHL = 2, kHR = 3 };
inline constexpr int kNumLegs = 4;
inline constexpr std::array<Leg, kNumLegs> kAllLegs = {kFL, kFR, kHL, kHR};

/// Joints of one leg, in the order used within a leg.
enum Joint : int { kHipRoll = 0, kHipPitch = 1, kKnee = 2 };
inline constexpr int kJointsPerLeg = 3;
inline constexpr int kNumJoints = kNumLegs * kJointsPerLeg;  // 12
/// 12 joint angles (rad) in JointIndex order, or 12 foot coordinates in leg order.
using Vector12d = Eigen::Matrix<double, kNumJoints, 1>;

/// Index of `joint` of `leg` in a 12-vector of joint angles: 3 * leg + joint
/// (FL roll, FL pitch, FL knee, FR roll, ..., HR knee).
constexpr int JointIndex(Leg leg, Joint joint) { return kJointsPerLeg * leg + joint; }
constexpr Leg LegOfJoint(int index) { return static_cast<Leg>(index / kJointsPerLeg); }
constexpr Joint JointOfIndex(int index) { return static_cast<Joint>(index % kJointsPerLeg); }

constexpr bool IsFront(Leg leg) { return leg == kFL || leg == kFR; }
constexpr bool IsLeft(Leg leg) { return leg == kFL || leg == kHL; }
/// +1 for front legs, −1 for hind legs.
constexpr double FrontSign(Leg leg) { return IsFront(leg) ? 1.0 : -1.0; }
/// +1 for left legs, −1 for right legs.
constexpr double LeftSign(Leg leg) { return IsLeft(leg) ? 1.0 : -1.0; }

/// "FL", "FR", "HL", "HR".
constexpr std::string_view LegName(Leg leg) {
  constexpr std::array<std::string_view, kNumLegs> kNames = {"FL", "FR", "HL", "HR"};
  return kNames[leg];
}
/// "hip_roll", "hip_pitch", "knee".
constexpr std::string_view JointName(Joint joint) {
  constexpr std::array<std::string_view, kJointsPerLeg> kNames = {"hip_roll", "hip_pitch", "knee"};
  return kNames[joint];
}

// Masses (kg).
inline constexpr double kTrunkMass = 1.8;
inline constexpr double kHipMass = 0.0623;       ///< the link between roll and pitch joints
inline constexpr double kUpperLegMass = 0.1279;  ///< between pitch joint and knee
inline constexpr double kLowerLegMass = 0.0464;  ///< below the knee, foot included
inline constexpr double kTotalMass =
    kTrunkMass + kNumLegs * (kHipMass + kUpperLegMass + kLowerLegMass);  // ≈ 2.747 kg

// Geometry (m).
inline constexpr double kHipX = 0.101;             ///< |x| of the hip joints in the trunk frame
inline constexpr double kHipY = 0.03625;           ///< |y| of the hip joints in the trunk frame
inline constexpr double kPitchOffsetY = 0.0236;    ///< pitch axis, outwards from the roll axis
inline constexpr double kUpperLegLength = 0.0751;  ///< pitch axis to knee axis
inline constexpr double kFootX = 0.0265;       ///< |x| of the foot centre in the lower-leg frame
inline constexpr double kFootZ = -0.0985;      ///< z of the foot centre in the lower-leg frame
inline constexpr double kFootRadius = 0.0103;  ///< ball feet
/// Height of the trunk frame above flat ground in the published home pose.
inline constexpr double kHomeTrunkHeight = 0.146;

/// The hip (roll) joint of `leg` in the trunk frame: (±kHipX, ±kHipY, 0).
inline Eigen::Vector3d HipPosition(Leg leg) {
  return {FrontSign(leg) * kHipX, LeftSign(leg) * kHipY, 0.0};
}
/// The pitch joint in the hip frame: (0, ±kPitchOffsetY, 0), outwards.
inline Eigen::Vector3d PitchOffset(Leg leg) { return {0.0, LeftSign(leg) * kPitchOffsetY, 0.0}; }
/// The knee in the upper-leg frame: (0, 0, −kUpperLegLength).
inline Eigen::Vector3d KneeOffset(Leg /*leg*/) { return {0.0, 0.0, -kUpperLegLength}; }
/// The foot centre in the lower-leg frame: (−kFootX, 0, kFootZ) front, (+kFootX, 0, kFootZ) hind.
inline Eigen::Vector3d FootOffset(Leg leg) { return {-FrontSign(leg) * kFootX, 0.0, kFootZ}; }

/// Joint axes in their parent frames (the same for every leg, see the convention above).
inline Eigen::Vector3d JointAxis(Joint joint) {
  return joint == kHipRoll ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
}

/// Joint limits of one joint (rad), lower <= upper.
struct JointLimit {
  double lower = 0;
  double upper = 0;
};

/// The limits of `joint` on `leg` in this file's sign convention: hip roll ±0.6 on all legs;
/// hip pitch −3.5…2.4 front, −2.4…3.5 hind; knee −3.1…1.0 front, −1.0…3.1 hind.
constexpr JointLimit Limit(Leg leg, Joint joint) {
  switch (joint) {
    case kHipRoll:
      return {-0.6, 0.6};
    case kHipPitch:
      return IsFront(leg) ? JointLimit{-3.5, 2.4} : JointLimit{-2.4, 3.5};
    case kKnee:
    default:
      return IsFront(leg) ? JointLimit{-3.1, 1.0} : JointLimit{-1.0, 3.1};
  }
}

/// Published home-pose magnitudes (rad); HomeAngles() gives them their signs.
inline constexpr double kHomeRoll = 0.1;
inline constexpr double kHomePitch = 1.0;
inline constexpr double kHomeKnee = 1.55;

/// Home angles (roll, pitch, knee) of `leg`: roll +0.1 left / −0.1 right (feet splayed
/// outwards), pitch +1.0 front / −1.0 hind, knee −1.55 front / +1.55 hind.
inline Eigen::Vector3d HomeAngles(Leg leg) {
  return {LeftSign(leg) * kHomeRoll, FrontSign(leg) * kHomePitch, -FrontSign(leg) * kHomeKnee};
}

/// The 12 home joint angles in JointIndex order.
inline Vector12d HomeJointAngles() {
  Vector12d q;
  for (Leg leg : kAllLegs) q.segment<3>(JointIndex(leg, kHipRoll)) = HomeAngles(leg);
  return q;
}

}  // namespace trajlib::dog
