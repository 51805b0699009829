// Appendix A.2 flight-foot path shape (see flight_path.h).
#include "drivers/dog/flight_path.h"

#include <algorithm>
#include <cmath>

#include "drivers/dog/model.h"

namespace trajlib::dog {

std::vector<Eigen::Vector2d> UpperHull(const std::vector<Eigen::Vector2d>& points) {
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  std::vector<Eigen::Vector2d> hull;
  for (const Eigen::Vector2d& p : points) {
    while (hull.size() >= 2 &&
           cross(hull[hull.size() - 1] - hull[hull.size() - 2], p - hull[hull.size() - 2]) >= 0) {
      hull.pop_back();
    }
    hull.push_back(p);
  }
  return hull;
}

std::vector<Eigen::Vector3d> FlightPathPoints(const Heightmap& terrain,
                                              const Eigen::Vector3d& start,
                                              const Eigen::Vector3d& target, double clearance,
                                              double sample_step) {
  const Eigen::Vector2d a = start.head<2>(), b = target.head<2>();
  const double len = (b - a).norm();
  std::vector<Eigen::Vector2d> profile;  // (s, foot-centre height resting on the terrain)
  const int n = std::max(1, static_cast<int>(std::ceil(len / sample_step)));
  profile.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double s = len * i / n;
    const Eigen::Vector2d xy = len > 0 ? Eigen::Vector2d(a + (b - a) * (s / len)) : a;
    double z = terrain.Height(xy) + kFootRadius;
    if (i == 0) z = std::max(z, start.z());
    if (i == n) z = std::max(z, target.z());
    profile.emplace_back(s, z);
  }
  std::vector<Eigen::Vector3d> points;
  auto add = [&points](const Eigen::Vector3d& p) {
    if (points.empty() || (p - points.back()).norm() > 1e-6) points.push_back(p);
  };
  add(start);
  for (const Eigen::Vector2d& v : UpperHull(profile)) {
    const Eigen::Vector2d xy = len > 0 ? Eigen::Vector2d(a + (b - a) * (v.x() / len)) : a;
    add(Eigen::Vector3d(xy.x(), xy.y(), v.y() + clearance));
  }
  add(target);
  return points;
}

}  // namespace trajlib::dog
