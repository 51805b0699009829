// How good a place on the terrain is for a foot: slope, roughness and nearness to edges from the
// heightmap, weighted into a cost (infinite where forbidden) for the footstep planner.
#pragma once

#include <limits>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"

namespace trajlib::dog {

/// Weights and limits of the foothold cost. The thesis's planner [10] is external and gives no
/// numbers; these are sized for LittleDog's 1.03 cm ball feet and the generated terrains (rocks
/// 1.5–6 cm tall, ramps up to 25°, gaps 0.2 m deep).
struct FootholdCostParams {
  /// Radius (m) of the disc in which the local plane is fitted (slope and roughness): the foot
  /// touches within a foot radius of its centre, plus ~0.5 cm of placement error.
  double plane_radius = 0.015;
  /// Radius (m) of the disc searched for edges: foot radius plus the ~2 cm by which a foot may
  /// land away from its target in the step execution. The heightmap's own boundary counts as an
  /// edge too: a foothold closer to it than edge_radius is forbidden, since what lies beyond is
  /// unknown (drivers/dog/sim puts a floor plane below the map's lowest point there, so a ramp
  /// or rock running over a side of the course is a cliff; exp-dog-rocks on kSlopes showed feet
  /// sliding off it, see tests/experiments/RESULTS.md).
  double edge_radius = 0.03;
  /// Above these the foothold is forbidden (infinite cost). Slope: angle of the fitted plane to
  /// the horizontal (30°, above the 25° ramps of kSlopes); roughness: RMS residual of the fit;
  /// edge: the largest |height − fitted plane| within edge_radius, so a uniform slope is no
  /// edge but a rock flank or a trench rim is.
  double max_slope = 0.5236;      ///< rad
  double max_roughness = 0.006;   ///< m
  double max_edge_height = 0.03;  ///< m
  /// The cost is Σ weight · (feature / its maximum)², in units of steps (a step costs 1 in the
  /// planner): a foothold at every limit at once costs three extra steps, so the planner prefers
  /// a longer way over a bad foothold only when the foothold is near its limits.
  double slope_weight = 1.0;
  double roughness_weight = 1.0;
  double edge_weight = 1.0;

  /// kInvalidArgument when a radius or maximum is not positive.
  Status Validate() const;
};

/// The terrain features under one foothold (see FootholdCostParams).
struct FootholdFeatures {
  bool on_terrain = false;  ///< (x, y) within the heightmap; the rest is 0 when false
  double height = 0;        ///< m, interpolated terrain height at (x, y)
  double slope = 0;         ///< rad
  double roughness = 0;     ///< m
  double edge_height = 0;   ///< m
  double border = 0;        ///< m, distance from (x, y) to the nearest side of the heightmap
};

/// Foothold features and costs on one heightmap. Holds a pointer to the heightmap, which must
/// outlive it; immutable after construction, so thread-safe. Each query visits the heightmap
/// nodes within edge_radius (about 113 at 5 mm): cache the results when querying a lattice
/// repeatedly (the footstep planner does).
class FootholdCost {
 public:
  static constexpr double kForbidden = std::numeric_limits<double>::infinity();

  FootholdCost(const FootholdCost&) = default;
  FootholdCost& operator=(const FootholdCost&) = default;
  FootholdCost(FootholdCost&&) noexcept = default;
  FootholdCost& operator=(FootholdCost&&) noexcept = default;

  /// `terrain` must be non-null, non-empty and outlive the result. kInvalidArgument if terrain
  /// is null or empty, or params do not Validate().
  static StatusOr<FootholdCost> Create(const Heightmap* terrain,
                                       const FootholdCostParams& params = {});

  /// The features at (x, y) (world frame, m).
  FootholdFeatures Features(double x, double y) const;
  /// The weighted cost of Features(x, y); kForbidden off the terrain, within edge_radius of its
  /// boundary, or when a feature exceeds its maximum.
  double Cost(double x, double y) const;
  /// The cost of given features (the same rule as Cost).
  double CostOf(const FootholdFeatures& f) const;

  const Heightmap& terrain() const { return *terrain_; }
  const FootholdCostParams& params() const { return params_; }

 private:
  // Checks nothing: Create does.
  FootholdCost(const Heightmap* terrain, const FootholdCostParams& params);

  const Heightmap* terrain_;
  FootholdCostParams params_;
};

}  // namespace trajlib::dog
