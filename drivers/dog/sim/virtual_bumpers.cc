// Appendix E virtual bumpers against an FCL terrain mesh (see virtual_bumpers.h).
#include "drivers/dog/sim/virtual_bumpers.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "drivers/dog/kinematics.h"

namespace trajlib::dog::sim {

std::vector<Bumper> BumperSpheres(const Eigen::Isometry3d& trunk, const Vector12d& q) {
  std::vector<Bumper> s;
  for (double x : {-0.1, 0.0, 0.1}) {
    for (double y : {-0.03, 0.03}) s.push_back({trunk * Eigen::Vector3d(x, y, -0.01), 0.025});
  }
  for (Leg leg : kAllLegs) {
    const LegPoints p = LegPointsInTrunk(leg, q.segment<3>(3 * leg));
    s.push_back({trunk * p.knee, 0.015});
    s.push_back({trunk * Eigen::Vector3d(0.5 * (p.knee + p.foot)), 0.012});
  }
  return s;
}

struct VirtualBumpers::Impl {
  Heightmap terrain;
  double max_height = 0;  // terrain.MaxHeight(), which scans every node
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> mesh;
  std::unique_ptr<fcl::CollisionObjectd> object;
};

VirtualBumpers::VirtualBumpers(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VirtualBumpers::VirtualBumpers(VirtualBumpers&&) noexcept = default;
VirtualBumpers& VirtualBumpers::operator=(VirtualBumpers&&) noexcept = default;
VirtualBumpers::~VirtualBumpers() = default;

StatusOr<VirtualBumpers> VirtualBumpers::Create(const Heightmap& terrain) {
  if (Status s = terrain.Validate("terrain"); !s.ok()) return s;
  if (terrain.nx() < 2 || terrain.ny() < 2) {
    return Status::InvalidArgument("terrain: bumpers need at least 2 x 2 nodes");
  }
  std::vector<fcl::Vector3d> vertices;
  vertices.reserve(terrain.heights().size());
  for (int iy = 0; iy < terrain.ny(); ++iy) {
    for (int ix = 0; ix < terrain.nx(); ++ix) {
      const Eigen::Vector2d p = terrain.NodePosition(ix, iy);
      vertices.emplace_back(p.x(), p.y(), terrain.at(ix, iy));
    }
  }
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(2 * static_cast<std::size_t>(terrain.nx() - 1) * (terrain.ny() - 1));
  for (int iy = 0; iy + 1 < terrain.ny(); ++iy) {
    for (int ix = 0; ix + 1 < terrain.nx(); ++ix) {
      const auto a = terrain.Index(ix, iy), b = terrain.Index(ix + 1, iy),
                 c = terrain.Index(ix, iy + 1), d = terrain.Index(ix + 1, iy + 1);
      triangles.emplace_back(a, b, d);
      triangles.emplace_back(a, d, c);
    }
  }
  auto impl = std::make_unique<Impl>();
  impl->terrain = terrain;
  impl->max_height = terrain.MaxHeight();
  impl->mesh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  impl->mesh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  impl->mesh->addSubModel(vertices, triangles);
  impl->mesh->endModel();
  impl->object = std::make_unique<fcl::CollisionObjectd>(impl->mesh, fcl::Transform3d::Identity());
  return VirtualBumpers(std::move(impl));
}

namespace {

// The highest terrain node of the cells under the disk of radius r around (x, y): the mesh's
// triangles there lie below it, so a sphere whose bottom is above it cannot touch the terrain
// (points outside the grid are clamped into it, as Heightmap::Height does).
double LocalMaxHeight(const Heightmap& t, double x, double y, double r) {
  const double res = t.resolution();
  const int ix0 = std::clamp(static_cast<int>(std::floor((x - r - t.x0()) / res)), 0, t.nx() - 1);
  const int ix1 = std::clamp(static_cast<int>(std::ceil((x + r - t.x0()) / res)), 0, t.nx() - 1);
  const int iy0 = std::clamp(static_cast<int>(std::floor((y - r - t.y0()) / res)), 0, t.ny() - 1);
  const int iy1 = std::clamp(static_cast<int>(std::ceil((y + r - t.y0()) / res)), 0, t.ny() - 1);
  double top = -std::numeric_limits<double>::infinity();
  for (int iy = iy0; iy <= iy1; ++iy) {
    for (int ix = ix0; ix <= ix1; ++ix) top = std::max(top, t.at(ix, iy));
  }
  return top;
}

}  // namespace

double VirtualBumpers::Penetration(const Bumper& b, Eigen::Vector3d* direction) const {
  // Bounded query: nothing to do when the sphere is above the terrain's highest point, or the
  // highest point under it; otherwise the distance from its centre (a tiny sphere) to the mesh,
  // with the closest point. (The terrain's maximum is precomputed: rescanning the heightmap per
  // sphere is too slow; see tests/experiments/RESULTS.md.)
  const Heightmap& t = impl_->terrain;
  if (b.centre.z() - b.radius > impl_->max_height + 1e-6) return 0;
  if (b.centre.z() - b.radius > LocalMaxHeight(t, b.centre.x(), b.centre.y(), b.radius) + 1e-6) {
    return 0;
  }
  const double under = t.Height(b.centre.x(), b.centre.y());
  constexpr double kProbe = 1e-5;
  auto point = std::make_shared<fcl::Sphered>(kProbe);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = b.centre;
  fcl::CollisionObjectd probe(point, tf);
  fcl::DistanceRequestd request(true);
  fcl::DistanceResultd result;
  // Mesh first: FCL 0.7 reports nearest points in the order of its BVH-shape traversal.
  fcl::distance(impl_->object.get(), &probe, request, result);
  const bool below = b.centre.z() < under;
  double d = std::max(0.0, result.min_distance + kProbe);
  Eigen::Vector3d dir = b.centre - result.nearest_points[0];
  if (dir.norm() < 1e-9 || d < 1e-9) {
    dir = Eigen::Vector3d::UnitZ();
    d = std::abs(b.centre.z() - under);
  } else {
    dir.normalize();
  }
  if (below) {
    if (dir.z() < 0) dir = -dir;
    if (direction != nullptr) *direction = dir;
    return b.radius + d;
  }
  if (d >= b.radius) return 0;
  if (direction != nullptr) *direction = dir;
  return b.radius - d;
}

BumperForce VirtualBumpers::Evaluate(const std::vector<Bumper>& spheres,
                                     const Eigen::Vector3d& origin, double stiffness) const {
  BumperForce f;
  for (const Bumper& b : spheres) {
    Eigen::Vector3d dir;
    const double depth = Penetration(b, &dir);
    if (depth <= 0) continue;
    const Eigen::Vector3d force = stiffness * depth * dir;
    f.force += force;
    f.torque += (b.centre - origin).cross(force);
    ++f.touching;
    f.max_depth = std::max(f.max_depth, depth);
  }
  return f;
}

}  // namespace trajlib::dog::sim
