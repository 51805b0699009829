// A principal-component basis of local features (see pca_basis.h).
#include "server/dog/transfer/pca_basis.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <string>
#include <utility>

namespace trajlib::dog::transfer {

StatusOr<PcaBasis> PcaBasis::Fit(const Eigen::MatrixXd& features, double energy) {
  if (features.rows() != kFeatureSize) {
    return Status::InvalidArgument("PCA basis: features have " + std::to_string(features.rows()) +
                                   " rows, not " + std::to_string(kFeatureSize));
  }
  if (features.cols() < 2) {
    return Status::InvalidArgument("PCA basis: needs at least 2 features, got " +
                                   std::to_string(features.cols()));
  }
  if (!features.allFinite()) return Status::InvalidArgument("PCA basis: a feature is not finite");
  if (!(energy > 0 && energy <= 1)) {
    return Status::InvalidArgument("PCA basis: energy must lie in (0, 1]");
  }
  PcaBasis b;
  b.training_features_ = static_cast<int>(features.cols());
  b.mean_ = features.rowwise().mean();
  const Eigen::MatrixXd centred = features.colwise() - b.mean_;
  const Eigen::MatrixXd covariance =
      centred * centred.transpose() / static_cast<double>(features.cols() - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
  if (eigen.info() != Eigen::Success) {
    return Status::Internal("PCA basis: the eigendecomposition did not converge");
  }
  // Ascending from Eigen; tiny negative round-off counts as zero energy.
  const Eigen::VectorXd values = eigen.eigenvalues().reverse().cwiseMax(0.0);
  const double total = values.sum();
  if (!(total > 0)) return Status::InvalidArgument("PCA basis: the features do not vary");
  b.energy_.resize(values.size());
  double sum = 0;
  int keep = static_cast<int>(values.size());
  for (Eigen::Index k = 0; k < values.size(); ++k) {
    sum += values[k];
    b.energy_[k] = std::min(1.0, sum / total);
    if (b.energy_[k] >= energy - 1e-12 && keep == values.size()) keep = static_cast<int>(k) + 1;
  }
  b.energy_[values.size() - 1] = 1.0;
  b.components_ = eigen.eigenvectors().rowwise().reverse().leftCols(keep);
  return b;
}

StatusOr<PcaBasis> PcaBasis::FromParts(Eigen::VectorXd mean, Eigen::MatrixXd components,
                                       Eigen::VectorXd energy, int training_features) {
  if (mean.size() != kFeatureSize || components.rows() != kFeatureSize) {
    return Status::InvalidArgument("PCA basis: the mean and components must have " +
                                   std::to_string(kFeatureSize) + " rows");
  }
  if (components.cols() < 1) return Status::InvalidArgument("PCA basis: no components");
  if (energy.size() < components.cols()) {
    return Status::InvalidArgument("PCA basis: the energy curve is shorter than the components");
  }
  if (!mean.allFinite() || !components.allFinite() || !energy.allFinite()) {
    return Status::InvalidArgument("PCA basis: a number is not finite");
  }
  for (Eigen::Index k = 0; k < energy.size(); ++k) {
    if (!(energy[k] > 0 && energy[k] <= 1 + 1e-12) || (k > 0 && energy[k] < energy[k - 1])) {
      return Status::InvalidArgument("PCA basis: the energy curve must rise within (0, 1]");
    }
  }
  const Eigen::MatrixXd gram = components.transpose() * components;
  if (!gram.isIdentity(1e-6)) {
    return Status::InvalidArgument("PCA basis: the components are not orthonormal");
  }
  PcaBasis b;
  b.mean_ = std::move(mean);
  b.components_ = std::move(components);
  b.energy_ = std::move(energy);
  b.training_features_ = training_features;
  return b;
}

void PcaBasis::Project(const Feature& feature, Eigen::VectorXd* out, int k) const {
  const int n = k <= 0 || k > components() ? components() : k;
  if (out->size() != n) out->resize(n);
  out->noalias() = components_.leftCols(n).transpose() * (feature - mean_);
}

Feature PcaBasis::Reconstruct(const Eigen::VectorXd& coefficients) const {
  const Eigen::Index n = std::min<Eigen::Index>(coefficients.size(), components_.cols());
  Feature f = mean_;
  f.noalias() += components_.leftCols(n) * coefficients.head(n);
  return f;
}

PcaBasis PcaBasis::Truncated(int k) const {
  PcaBasis b = *this;
  const int n = std::clamp(k, 1, components());
  b.components_ = components_.leftCols(n);
  return b;
}

}  // namespace trajlib::dog::transfer
