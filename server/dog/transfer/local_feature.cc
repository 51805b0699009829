// The local heightmap feature (see local_feature.h).
#include "server/dog/transfer/local_feature.h"

#include <cmath>
#include <cstddef>

namespace trajlib::dog::transfer {

Eigen::Vector2d FeaturePoint(int index) {
  const int ix = index % kFeatureNx, iy = index / kFeatureNx;
  return {(ix - 0.5 * (kFeatureNx - 1)) * kFeatureSpacing,
          (iy - 0.5 * (kFeatureNy - 1)) * kFeatureSpacing};
}

double SampleFeature(const Heightmap& terrain, double x, double y, double yaw, Feature* feature) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  double sum = 0;
  for (int i = 0; i < kFeatureSize; ++i) {
    const Eigen::Vector2d p = FeaturePoint(i);
    const double h = terrain.Height(x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y());
    (*feature)[i] = h;
    sum += h;
  }
  const double mean = sum / kFeatureSize;
  feature->array() -= mean;
  return mean;
}

double SampleFeature(const Heightmap& terrain, const LocalFrame& frame, Feature* feature) {
  return SampleFeature(terrain, frame.origin.x(), frame.origin.y(), frame.yaw, feature);
}

bool FeatureInside(const Heightmap& terrain, double x, double y, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  // The grid is a rectangle: its four corners inside the (convex) terrain rectangle suffice.
  for (int i : {0, kFeatureNx - 1, kFeatureSize - kFeatureNx, kFeatureSize - 1}) {
    const Eigen::Vector2d p = FeaturePoint(i);
    if (!terrain.Contains(x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y())) return false;
  }
  return true;
}

GridSize OriginGrid(const Heightmap& terrain, double spacing) {
  // Counted, not stepped: x += spacing would not move x far from the origin.
  // At most 2^31 a side (beyond any bound a caller checks), so that the count's product cannot
  // wrap and no double beyond size_t is cast.
  auto count = [spacing](double from, double to) -> std::size_t {
    const double n = std::floor((to - from) / spacing + 1e-9) + 1;
    return !(n >= 1)           ? 1
           : n >= 2147483648.0 ? std::size_t{2147483648}
                               : static_cast<std::size_t>(n);
  };
  return {count(terrain.x0(), terrain.x_max()), count(terrain.y0(), terrain.y_max())};
}

Eigen::MatrixXd FeaturesOnGrid(const Heightmap& terrain, double spacing, double yaw) {
  std::vector<Eigen::Vector2d> origins;
  ForEachOrigin(terrain, spacing, [&](double x, double y) {
    if (FeatureInside(terrain, x, y, yaw)) origins.emplace_back(x, y);
  });
  Eigen::MatrixXd features(kFeatureSize, static_cast<Eigen::Index>(origins.size()));
  Feature f;
  for (size_t k = 0; k < origins.size(); ++k) {
    SampleFeature(terrain, origins[k].x(), origins[k].y(), yaw, &f);
    features.col(static_cast<Eigen::Index>(k)) = f;
  }
  return features;
}

}  // namespace trajlib::dog::transfer
