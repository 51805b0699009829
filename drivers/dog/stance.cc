// Stance geometry (see stance.h).
#include "drivers/dog/stance.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace trajlib::dog {

namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace

Stance Apply(const Stance& stance, const Step& step) {
  Stance out = stance;
  out.set_foot(step.leg, step.to);
  return out;
}

Leg NextInCrawl(Leg leg) {
  for (int i = 0; i < kNumLegs; ++i) {
    if (kCrawlOrder[i] == leg) return kCrawlOrder[(i + 1) % kNumLegs];
  }
  return kFL;  // unreachable for a valid Leg
}

Leg Diagonal(Leg leg) {
  switch (leg) {
    case kFL:
      return kHR;
    case kFR:
      return kHL;
    case kHL:
      return kFR;
    case kHR:
    default:
      return kFL;
  }
}

Triangle2d SupportTriangle(const Stance& stance, Leg flight) {
  Triangle2d t;
  int n = 0;
  for (Leg leg : kAllLegs) {
    if (leg != flight) t[n++] = stance.foot_xy(leg);
  }
  return t;
}

double InRadius(const Triangle2d& t) {
  const double area2 = std::abs(Cross(t[1] - t[0], t[2] - t[0]));
  const double perimeter = (t[1] - t[0]).norm() + (t[2] - t[1]).norm() + (t[0] - t[2]).norm();
  if (!(perimeter > 0) || !std::isfinite(area2)) return 0.0;
  return area2 / perimeter;
}

Eigen::Vector2d InCentre(const Triangle2d& t) {
  // Vertices weighted by the lengths of the opposite sides.
  const double a = (t[2] - t[1]).norm();
  const double b = (t[0] - t[2]).norm();
  const double c = (t[1] - t[0]).norm();
  const double sum = a + b + c;
  if (!(sum > 0)) return (t[0] + t[1] + t[2]) / 3.0;
  return (a * t[0] + b * t[1] + c * t[2]) / sum;
}

double TriangleMargin(const Eigen::Vector2d& p, const Triangle2d& t) {
  const double orientation = Cross(t[1] - t[0], t[2] - t[0]);
  if (orientation == 0 || !std::isfinite(orientation)) {
    return -std::numeric_limits<double>::infinity();
  }
  const double sign = orientation > 0 ? 1.0 : -1.0;
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d& a = t[i];
    const Eigen::Vector2d& b = t[(i + 1) % 3];
    const double len = (b - a).norm();
    margin = std::min(margin, sign * Cross(b - a, p - a) / len);
  }
  return margin;
}

Eigen::Vector3d Centroid(const Stance& stance) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (Leg leg : kAllLegs) sum += stance.foot(leg);
  return sum / kNumLegs;
}

double FootDistance(const Stance& a, const Stance& b) {
  double d = 0;
  for (Leg leg : kAllLegs) d += (a.foot(leg) - b.foot(leg)).norm();
  return d;
}

double DiagonalDistance(const Stance& stance, Leg leg) {
  return (stance.foot(leg) - stance.foot(Diagonal(leg))).norm();
}

std::string ToString(const Stance& stance) {
  std::string out;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d p = stance.foot(leg);
    char buf[96];
    std::snprintf(buf, sizeof(buf), " (%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
    if (leg != kFL) out.append(" ");
    out.append(LegName(leg));
    out.append(buf);
  }
  return out;
}

SupportLegs SupportOf(Leg flight) {
  switch (flight) {
    case kFL:
      return {kHL, kFR, kHR};
    case kFR:
      return {kHR, kFL, kHL};
    case kHL:
      return {kFL, kHR, kFR};
    case kHR:
    default:
      return {kFR, kHL, kFL};
  }
}

Eigen::Vector2d WeightedSupportPoint(const Stance& stance, Leg flight, double single, double action,
                                     double non_action) {
  const SupportLegs s = SupportOf(flight);
  return (single * stance.foot_xy(s.single) + action * stance.foot_xy(s.action) +
          non_action * stance.foot_xy(s.non_action)) /
         (single + action + non_action);
}

Eigen::Vector2d StayInTriangle(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                               const Triangle2d& t, double margin) {
  if (TriangleMargin(from, t) < margin) return from;
  if (TriangleMargin(to, t) >= margin) return to;
  // The set of s with margin >= m is an interval containing 0 and not 1: bisect its end.
  double lo = 0, hi = 1;
  for (int i = 0; i < 60 && hi - lo > 1e-9; ++i) {
    const double mid = 0.5 * (lo + hi);
    (TriangleMargin(from + mid * (to - from), t) >= margin ? lo : hi) = mid;
  }
  return from + lo * (to - from);
}

}  // namespace trajlib::dog
