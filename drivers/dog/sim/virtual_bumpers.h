// Appendix E collision avoidance: virtual bumper spheres on the trunk and legs, bounded
// distance queries against the terrain mesh (FCL), and the resulting force and torque.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

/// One virtual bumper: a sphere in the world frame.
struct Bumper {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0;
};

/// The spheres for a trunk pose and 12 joint angles: six under the trunk (x −0.1, 0, 0.1; y
/// ±0.03; 1 cm below the trunk frame; radius 2.5 cm), one on each knee (1.5 cm) and one half-way
/// down each lower leg (1.2 cm). The feet carry none: they are meant to touch the ground.
std::vector<Bumper> BumperSpheres(const Eigen::Isometry3d& trunk, const Vector12d& q);

/// The summed bumper reaction: every sphere penetrated by the terrain pushes with
/// `stiffness` × depth along the direction from the terrain's closest point to its centre.
struct BumperForce {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   ///< N-like units (stiffness × m), world
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  ///< about the trunk origin, world
  int touching = 0;                                  ///< spheres in contact
  double max_depth = 0;                              ///< m
};

/// The terrain as an FCL triangle mesh (two triangles per heightmap cell), queried with bounded
/// distance queries. Immutable after Create and thread-compatible (const queries may run in
/// parallel). No FCL type appears here.
class VirtualBumpers {
 public:
  VirtualBumpers(const VirtualBumpers&) = delete;
  VirtualBumpers& operator=(const VirtualBumpers&) = delete;
  VirtualBumpers(VirtualBumpers&&) noexcept;
  VirtualBumpers& operator=(VirtualBumpers&&) noexcept;
  ~VirtualBumpers();

  /// kInvalidArgument when terrain.Validate() fails or it has fewer than 2 × 2 nodes.
  static StatusOr<VirtualBumpers> Create(const Heightmap& terrain);

  /// Depth (m, > 0 when penetrating, else 0) of `b` into the terrain and the unit direction that
  /// pushes it out (from the closest terrain point to its centre; upward when the centre is
  /// under the surface).
  double Penetration(const Bumper& b, Eigen::Vector3d* direction) const;

  /// The summed reaction of `spheres` with stiffness `stiffness`, torques about `origin`.
  BumperForce Evaluate(const std::vector<Bumper>& spheres, const Eigen::Vector3d& origin,
                       double stiffness = 1.0) const;

 private:
  struct Impl;
  explicit VirtualBumpers(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::dog::sim
