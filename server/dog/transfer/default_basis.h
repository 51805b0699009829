// The PCA basis a server builds when none is stored: features of one generated course of every
// terrain kind, in one orientation (thesis 4.4.1: the basis comes from "all terrain kinds").
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "server/dog/transfer/pca_basis.h"

namespace trajlib::dog::transfer {

/// The energy the kept components reach (the thesis kept 32 components, 95 %).
inline constexpr double kBasisEnergy = 0.95;
/// Spacing (m) of the frame origins the training features are sampled at.
inline constexpr double kBasisSampleSpacing = 0.02;

/// Most frame origins (OriginGrid, feature windows or not) the training terrains may hold: a fit
/// holds a 464-number feature for each, 186 MB at the most. The default terrains hold 16,926 at
/// kBasisSampleSpacing.
inline constexpr std::size_t kMaxBasisFeatures = 50'000;

/// A named training terrain.
struct BasisTerrain {
  std::string name;
  Heightmap terrain;
};

/// One course of every terrain kind (TerrainKindName order), 2 boards, seed 1, with the 0.3 m
/// flat run-out the shipped courses have, named "KIND-2b-s1".
std::vector<BasisTerrain> DefaultBasisTerrains();

/// The features of `terrains` at yaw 0 on a grid of origins `spacing` m apart (FeaturesOnGrid),
/// all in one matrix, fitted to `energy`. kInvalidArgument for a spacing that is not > 0, for
/// terrains holding more than kMaxBasisFeatures origins, when no terrain holds a whole feature
/// window, and PcaBasis::Fit's refusals.
StatusOr<PcaBasis> FitBasis(const std::vector<BasisTerrain>& terrains, double energy = kBasisEnergy,
                            double spacing = kBasisSampleSpacing);

}  // namespace trajlib::dog::transfer
