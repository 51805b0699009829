// The dog's stance state (the four world-frame foot centres), a footstep, the crawl order and the
// plane geometry of support triangles (thesis 3.4.1).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

#include "drivers/dog/model.h"

namespace trajlib::dog {

/// The four foot centres in the world frame (m, z up), in leg order FL, FR, HL, HR: the dog's
/// stance state, 12 numbers x y z per leg (a dog library's PolicyRequest.state, idl/README.md).
/// Foot centres, as everywhere in trajlib_dog: a foot resting on the terrain at (x, y) has its
/// centre one foot radius (kFootRadius) above the terrain height there.
///
/// A value type; trivially copyable and thread-compatible.
struct Stance {
  Vector12d feet = Vector12d::Zero();

  Stance() = default;
  explicit Stance(const Vector12d& feet_) : feet(feet_) {}

  Eigen::Vector3d foot(Leg leg) const { return feet.segment<3>(3 * leg); }
  Eigen::Vector2d foot_xy(Leg leg) const { return feet.segment<2>(3 * leg); }
  void set_foot(Leg leg, const Eigen::Vector3d& p) { feet.segment<3>(3 * leg) = p; }
  /// True when all 12 numbers are finite.
  bool IsFinite() const { return feet.allFinite(); }

  friend bool operator==(const Stance& a, const Stance& b) { return a.feet == b.feet; }
};

/// One footstep: `leg` lifts from `from` and lands on `to` (foot centres, world frame); the
/// other three feet stay where they are.
struct Step {
  Leg leg = kFL;
  Eigen::Vector3d from = Eigen::Vector3d::Zero();
  Eigen::Vector3d to = Eigen::Vector3d::Zero();
};

/// `stance` after `step`: the foot of step.leg moved to step.to (step.from is not consulted).
Stance Apply(const Stance& stance, const Step& step);

/// The crawl order of the footstep planner and the safety monitor's "standard sequence of
/// flight feet" (3.4.1): FL, HR, FR, HL — each front step is followed by the diagonally
/// opposite hind step, which keeps the three stance feet spread (the same order as
/// drivers/dog/sim's CrawlParams).
inline constexpr std::array<Leg, kNumLegs> kCrawlOrder = {kFL, kHR, kFR, kHL};
/// The leg after `leg` in kCrawlOrder (cyclic): FL → HR → FR → HL → FL.
Leg NextInCrawl(Leg leg);
/// The leg diagonally across: FL ↔ HR, FR ↔ HL.
Leg Diagonal(Leg leg);

/// A triangle in the horizontal plane (x, y), where static stability is decided.
using Triangle2d = std::array<Eigen::Vector2d, 3>;

/// The three feet that stay on the ground while `flight` swings, projected on the plane, in leg
/// order of the remaining legs.
Triangle2d SupportTriangle(const Stance& stance, Leg flight);
/// Radius (m) of the circle inscribed in `t`: 2 · area / perimeter; 0 for a degenerate triangle.
double InRadius(const Triangle2d& t);
/// Centre of the inscribed circle (the point furthest inside); the vertex mean for a degenerate
/// triangle.
Eigen::Vector2d InCentre(const Triangle2d& t);
/// Signed distance (m) of `p` from the boundary of `t`: positive inside, negative outside.
double TriangleMargin(const Eigen::Vector2d& p, const Triangle2d& t);

/// The three legs that support the dog while `flight` swings (thesis A.2): the "single" leg is
/// the other leg on the flight leg's side, the "action" leg the flight leg's partner on the
/// other side (front with front, hind with hind), the "non-action" leg the diagonal one.
struct SupportLegs {
  Leg single;
  Leg action;
  Leg non_action;
};
SupportLegs SupportOf(Leg flight);
/// B1 of A.2: the mean (x, y) of the support feet of `flight`, weighted single / action /
/// non-action (normalised; not all zero). Shared by the step executor and the footstep planner.
Eigen::Vector2d WeightedSupportPoint(const Stance& stance, Leg flight, double single, double action,
                                     double non_action);
/// B2' of A.2: the last point of the segment from `from` to `to` that is still `margin` inside
/// `t` — `to` itself when it is, `from` when already `from` is not.
Eigen::Vector2d StayInTriangle(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                               const Triangle2d& t, double margin);
/// Mean of the four foot centres (world frame).
Eigen::Vector3d Centroid(const Stance& stance);
/// The sum of the four foot distances between two stances (m): the policy query's metric for a
/// dog library (server/core metric: weights 1, groups of 3).
double FootDistance(const Stance& a, const Stance& b);
/// Distance (m, 3-D) between the foot of `leg` and the diagonally opposite foot.
double DiagonalDistance(const Stance& stance, Leg leg);

/// "FL (x, y, z) FR (...) HL (...) HR (...)" with millimetre precision, for logs and errors.
std::string ToString(const Stance& stance);

}  // namespace trajlib::dog
