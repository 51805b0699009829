// Appendix A step-execution geometry (see step_geometry.h).
#include "drivers/dog/sim/step_geometry.h"

#include <algorithm>
#include <cmath>

#include "drivers/dog/body_pose.h"
#include "drivers/dog/flight_path.h"
#include "drivers/dog/kinematics.h"
#include "drivers/dog/stance.h"

namespace trajlib::dog::sim {
namespace {

Eigen::Vector2d Xy(const Vector12d& feet, Leg leg) { return feet.segment<2>(3 * leg); }

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double Margin(const Eigen::Vector2d& p, const std::array<Eigen::Vector2d, 3>& t) {
  return TriangleMargin(p, t[0], t[1], t[2]);
}

// First s in [lo, hi] with f(s) >= m, given f(lo) < m <= f(hi) (bisection, 0.01 mm).
template <typename F>
double FirstAbove(F f, double lo, double hi, double m) {
  for (int i = 0; i < 60 && hi - lo > 1e-9; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) >= m ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace

double TriangleMargin(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      const Eigen::Vector2d& c) {
  const double area2 = Cross(b - a, c - a);
  if (std::abs(area2) < 1e-12) return -(p - (a + b + c) / 3).norm();
  const std::array<Eigen::Vector2d, 3> v =
      area2 > 0 ? std::array<Eigen::Vector2d, 3>{a, b, c} : std::array<Eigen::Vector2d, 3>{a, c, b};
  double m = 1e300;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d& u = v[i];
    const Eigen::Vector2d& w = v[(i + 1) % 3];
    m = std::min(m, Cross(w - u, p - u) / (w - u).norm());
  }
  return m;
}

std::array<Eigen::Vector2d, 3> SupportTriangle(const Vector12d& feet, Leg flight) {
  const SupportLegs s = SupportOf(flight);
  return {Xy(feet, s.single), Xy(feet, s.action), Xy(feet, s.non_action)};
}

double SupportMargin(const Eigen::Vector2d& p, const Vector12d& feet, Leg flight) {
  return Margin(p, SupportTriangle(feet, flight));
}

Eigen::Vector2d WeightedSupportPoint(const Vector12d& feet, Leg flight,
                                     const BodyTargetWeights& w) {
  return dog::WeightedSupportPoint(Stance(feet), flight, w.single, w.action, w.non_action);
}

Eigen::Vector2d Incentre(const std::array<Eigen::Vector2d, 3>& t) {
  const double a = (t[1] - t[2]).norm(), b = (t[2] - t[0]).norm(), c = (t[0] - t[1]).norm();
  const double p = a + b + c;
  if (p < 1e-12) return t[0];
  return (a * t[0] + b * t[1] + c * t[2]) / p;
}

Eigen::Vector2d EnterTriangle(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                              const std::array<Eigen::Vector2d, 3>& triangle, double margin) {
  if (Margin(from, triangle) >= margin) return from;
  auto along = [&](const Eigen::Vector2d& end) {
    return [&, end](double s) { return Margin(from + s * (end - from), triangle); };
  };
  // The margin along a segment is concave (a minimum of linear functions): find its maximum by
  // ternary search, then the first crossing before it by bisection.
  auto f = along(to);
  double lo = 0, hi = 1;
  for (int i = 0; i < 100; ++i) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (f(m1) < f(m2)) {
      lo = m1;
    } else {
      hi = m2;
    }
  }
  const double best = 0.5 * (lo + hi);
  if (f(best) >= margin) {
    const double s = FirstAbove(f, 0.0, best, margin);
    return from + s * (to - from);
  }
  const Eigen::Vector2d centre = Incentre(triangle);
  auto g = along(centre);
  if (g(1.0) < margin) return centre;
  const double s = FirstAbove(g, 0.0, 1.0, margin);
  return from + s * (centre - from);
}

Eigen::Quaterniond BodyOrientation(const Vector12d& feet) {
  return StanceOrientation(Stance(feet));
}

double BodyHeight(const Heightmap& terrain, const Eigen::Vector2d& xy,
                  const Eigen::Quaterniond& orientation, double nominal_height) {
  const Eigen::Matrix3d r = orientation.toRotationMatrix();
  double sum = 0;
  int n = 0;
  for (const auto& [dx, dy] : {std::pair{0.0, 0.0}, std::pair{0.1, 0.05}, std::pair{0.1, -0.05},
                               std::pair{-0.1, 0.05}, std::pair{-0.1, -0.05}}) {
    const Eigen::Vector3d p = r * Eigen::Vector3d(dx, dy, 0);
    sum += terrain.Height(xy.x() + p.x(), xy.y() + p.y());
    ++n;
  }
  return sum / n + nominal_height;
}

FlightTrajectory::FlightTrajectory(const Heightmap& terrain, const Eigen::Vector3d& start,
                                   const Eigen::Vector3d& target, double clearance,
                                   double sample_step) {
  points_ = FlightPathPoints(terrain, start, target, clearance, sample_step);
  knots_.assign(points_.size(), 0.0);
  for (std::size_t i = 1; i < points_.size(); ++i) {
    knots_[i] = knots_[i - 1] + (points_[i] - points_[i - 1]).norm();
  }
  length_ = knots_.back();
  if (length_ > 0) {
    for (double& k : knots_) k /= length_;
  }
  descent_u_ = points_.size() >= 2 ? knots_[points_.size() - 2] : 0.0;
}

Eigen::Vector3d FlightTrajectory::Position(double u) const {
  if (points_.empty()) return Eigen::Vector3d::Zero();
  if (points_.size() == 1 || length_ <= 0) return points_.front();
  u = std::clamp(u, 0.0, 1.0);
  const std::size_t last = points_.size() - 1;
  std::size_t i = 0;
  while (i + 1 < last && knots_[i + 1] < u) ++i;
  auto tangent = [&](std::size_t k) -> Eigen::Vector3d {
    const std::size_t lo = k == 0 ? 0 : k - 1, hi = k == last ? last : k + 1;
    return (points_[hi] - points_[lo]) / (knots_[hi] - knots_[lo]);
  };
  const double dt = knots_[i + 1] - knots_[i];
  const double t = dt > 0 ? (u - knots_[i]) / dt : 0.0;
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * points_[i] + (t3 - 2 * t2 + t) * dt * tangent(i) +
         (-2 * t3 + 3 * t2) * points_[i + 1] + (t3 - t2) * dt * tangent(i + 1);
}

Eigen::Vector3d BodyPath(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                         const Eigen::Vector3d& p2, double t1, double t2, double t) {
  auto hermite = [](const Eigen::Vector3d& a, const Eigen::Vector3d& va, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& vb, double d, double s) -> Eigen::Vector3d {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * d * va + (-2 * s3 + 3 * s2) * b +
           (s3 - s2) * d * vb;
  };
  if (t2 <= 0) return p2;
  t = std::clamp(t, 0.0, t2);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const Eigen::Vector3d v1 = (p2 - p0) / t2;
  if (t1 <= 0) return hermite(p0, zero, p2, zero, t2, t / t2);
  if (t <= t1) return hermite(p0, zero, p1, v1, t1, t / t1);
  const double d = t2 - t1;
  if (d <= 0) return p2;
  return hermite(p1, v1, p2, zero, d, (t - t1) / d);
}

}  // namespace trajlib::dog::sim
