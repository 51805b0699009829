// The default PCA basis (see default_basis.h).
#include "server/dog/transfer/default_basis.h"

#include <Eigen/Core>

#include "drivers/dog/terrain_generators.h"
#include "server/dog/transfer/local_feature.h"

namespace trajlib::dog::transfer {

std::vector<BasisTerrain> DefaultBasisTerrains() {
  std::vector<BasisTerrain> out;
  TerrainOptions options;
  options.boards = 2;
  for (TerrainKind kind :
       {TerrainKind::kFlat, TerrainKind::kModularRocks, TerrainKind::kTruncatedRocks,
        TerrainKind::kSlopes, TerrainKind::kGap, TerrainKind::kBarrier}) {
    // The generator's defaults and a 0.3 m run-out: it cannot refuse them.
    const Heightmap course = GenerateTerrain(kind, 1, options).value();
    out.push_back(
        {std::string(TerrainKindName(kind)) + "-2b-s1", AppendRunout(course, 0.3).value()});
  }
  return out;
}

StatusOr<PcaBasis> FitBasis(const std::vector<BasisTerrain>& terrains, double energy,
                            double spacing) {
  if (!(spacing > 0)) return Status::InvalidArgument("the feature spacing must be > 0");
  std::size_t windows = 0;
  for (const BasisTerrain& t : terrains) windows += OriginGrid(t.terrain, spacing).count();
  if (windows > kMaxBasisFeatures) {
    return Status::InvalidArgument("the training terrains hold up to " + std::to_string(windows) +
                                   " feature windows at " + std::to_string(spacing) +
                                   " m; at most " + std::to_string(kMaxBasisFeatures) +
                                   " (name fewer or smaller terrains)");
  }
  std::vector<Eigen::MatrixXd> parts;
  Eigen::Index columns = 0;
  for (const BasisTerrain& t : terrains) {
    parts.push_back(FeaturesOnGrid(t.terrain, spacing, 0.0));
    columns += parts.back().cols();
  }
  if (columns == 0) {
    return Status::InvalidArgument("no feature window fits on the training terrains");
  }
  Eigen::MatrixXd all(kFeatureSize, columns);
  Eigen::Index at = 0;
  for (const Eigen::MatrixXd& p : parts) {
    all.middleCols(at, p.cols()) = p;
    at += p.cols();
  }
  return PcaBasis::Fit(all, energy);
}

}  // namespace trajlib::dog::transfer
