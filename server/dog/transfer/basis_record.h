// A PCA basis as the store keeps it (records.proto TransferBasis).
#pragma once

#include <string>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"
#include "server/dog/transfer/pca_basis.h"

namespace trajlib::dog::transfer {

/// The record of `basis`, named `name`, fitted on `terrains` to reach `energy_target`; no
/// version (the store sets it). Every number copied exactly. Pure.
records::TransferBasis BasisToRecord(const PcaBasis& basis, std::string name,
                                     const std::vector<std::string>& terrains,
                                     double energy_target);

/// The basis of a record. kInvalidArgument when its feature_size is not kFeatureSize, its
/// numbers disagree with feature_size and components, or PcaBasis::FromParts refuses them.
StatusOr<PcaBasis> BasisFromRecord(const records::TransferBasis& record);

}  // namespace trajlib::dog::transfer
