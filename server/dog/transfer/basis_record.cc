// A PCA basis as the store keeps it (see basis_record.h).
#include "server/dog/transfer/basis_record.h"

#include <utility>

namespace trajlib::dog::transfer {

records::TransferBasis BasisToRecord(const PcaBasis& basis, std::string name,
                                     const std::vector<std::string>& terrains,
                                     double energy_target) {
  records::TransferBasis r;
  r.set_name(std::move(name));
  r.set_feature_size(kFeatureSize);
  r.mutable_mean()->Add(basis.mean().data(), basis.mean().data() + basis.mean().size());
  r.set_components(static_cast<uint32_t>(basis.components()));
  // Eigen's default storage is column-major: component after component.
  r.mutable_basis()->Add(basis.basis().data(), basis.basis().data() + basis.basis().size());
  r.mutable_energy()->Add(basis.energy_curve().data(),
                          basis.energy_curve().data() + basis.energy_curve().size());
  r.set_training_features(static_cast<uint32_t>(basis.training_features()));
  for (const std::string& t : terrains) r.add_terrains(t);
  r.set_energy_target(energy_target);
  return r;
}

StatusOr<PcaBasis> BasisFromRecord(const records::TransferBasis& record) {
  const std::string who = "transfer basis '" + record.name() + "'";
  if (record.feature_size() != static_cast<uint32_t>(kFeatureSize)) {
    return Status::InvalidArgument(who + ": features of " + std::to_string(record.feature_size()) +
                                   " samples, this server's have " + std::to_string(kFeatureSize));
  }
  const int k = static_cast<int>(record.components());
  if (k < 1 || record.mean_size() != kFeatureSize || record.basis_size() != kFeatureSize * k) {
    return Status::InvalidArgument(who + ": its numbers do not match its components");
  }
  Eigen::VectorXd mean = Eigen::Map<const Eigen::VectorXd>(record.mean().data(), kFeatureSize);
  Eigen::MatrixXd components =
      Eigen::Map<const Eigen::MatrixXd>(record.basis().data(), kFeatureSize, k);
  Eigen::VectorXd energy =
      Eigen::Map<const Eigen::VectorXd>(record.energy().data(), record.energy_size());
  StatusOr<PcaBasis> b =
      PcaBasis::FromParts(std::move(mean), std::move(components), std::move(energy),
                          static_cast<int>(record.training_features()));
  if (!b.ok()) return b.status().WithContext(who);
  return b;
}

}  // namespace trajlib::dog::transfer
