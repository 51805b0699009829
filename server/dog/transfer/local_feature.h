// The local heightmap feature of a step (thesis 4.4.1, fig 4.4): what the terrain looks like
// around a step's local frame, the thing transfer compares between terrains.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "server/dog/transfer/local_frame.h"

namespace trajlib::dog::transfer {

/// The sampling grid, in the frame: kFeatureNx points along x by kFeatureNy along y,
/// kFeatureSpacing apart and centred on the origin, so that it spans 0.336 m × 0.18 m (the thesis's
/// 0.35 m × 0.20 m window at 0.012 m: 464 samples).
inline constexpr int kFeatureNx = 29;
inline constexpr int kFeatureNy = 16;
inline constexpr int kFeatureSize = kFeatureNx * kFeatureNy;  // 464
inline constexpr double kFeatureSpacing = 0.012;              ///< m

/// A feature: the terrain heights (m) at the grid points, x fastest (index iy * kFeatureNx + ix
/// for frame point ((ix − (kFeatureNx − 1) / 2) · s, (iy − (kFeatureNy − 1) / 2) · s)), minus
/// their mean.
using Feature = Eigen::Matrix<double, kFeatureSize, 1>;

/// The frame coordinates (m) of sample `index` (0 <= index < kFeatureSize).
Eigen::Vector2d FeaturePoint(int index);

/// The feature of `terrain` around the horizontal frame at (x, y) heading `yaw` (rad): the
/// bilinear heights (Heightmap::Height) at the grid points, mean-subtracted, into `*feature`;
/// returns the mean (m), which the subtraction removed. A point beyond the terrain takes its edge
/// height (Heightmap's clamping); FeatureInside says whether any does. Allocates nothing.
/// Thread-safe for distinct outputs.
double SampleFeature(const Heightmap& terrain, double x, double y, double yaw, Feature* feature);
double SampleFeature(const Heightmap& terrain, const LocalFrame& frame, Feature* feature);

/// True when every grid point of the frame at (x, y, yaw) lies on the terrain
/// (Heightmap::Contains).
bool FeatureInside(const Heightmap& terrain, double x, double y, double yaw);

/// Frame origins along x and y of a square grid `spacing` m apart from the terrain's corner to its
/// far edges (those within 1e-9 m of an edge included). `spacing` must be > 0.
struct GridSize {
  std::size_t nx = 0, ny = 0;
  std::size_t count() const { return nx * ny; }
};
GridSize OriginGrid(const Heightmap& terrain, double spacing);

/// Calls fn(x, y) for each origin of OriginGrid(terrain, spacing), rows of y outermost, the
/// coordinates summed step by step from the corner (the matches are sensitive to an origin's
/// last bit: ties between equal errors).
template <typename Fn>
void ForEachOrigin(const Heightmap& terrain, double spacing, Fn&& fn) {
  const GridSize grid = OriginGrid(terrain, spacing);
  double y = terrain.y0();
  for (std::size_t iy = 0; iy < grid.ny; ++iy, y += spacing) {
    double x = terrain.x0();
    for (std::size_t ix = 0; ix < grid.nx; ++ix, x += spacing) fn(x, y);
  }
}

/// The features of `terrain` at yaw `yaw` for frame origins on a square grid `spacing` m apart
/// (from the terrain's corner), those whose grid lies wholly on the terrain, one per column
/// (kFeatureSize rows); an empty matrix when none fits. What a PCA basis is trained on
/// (pca_basis.h). `spacing` must be > 0.
Eigen::MatrixXd FeaturesOnGrid(const Heightmap& terrain, double spacing, double yaw = 0);

}  // namespace trajlib::dog::transfer
