// A principal-component basis of local features (thesis 4.4.1, fig 4.5): transfer compares
// features by their first coefficients in it, and the store keeps it as a versioned record.
#pragma once

#include <Eigen/Core>

#include "idl/status.h"
#include "server/dog/transfer/local_feature.h"

namespace trajlib::dog::transfer {

/// The mean of a set of training features and the leading eigenvectors of their covariance,
/// in descending order of eigenvalue. Immutable after creation; thread-safe to share.
class PcaBasis {
 public:
  /// Fits the basis to `features` (kFeatureSize rows, one feature per column, at least 2
  /// columns) and keeps the fewest leading components whose energy (the cumulative fraction of
  /// the covariance's trace) reaches `energy` (0 < energy <= 1). kInvalidArgument for the wrong
  /// number of rows, fewer than 2 columns, a non-finite number, an energy out of range, or
  /// features that do not vary at all.
  static StatusOr<PcaBasis> Fit(const Eigen::MatrixXd& features, double energy = 0.95);

  /// A basis from its parts (as a stored record holds them): `mean` of kFeatureSize numbers,
  /// `components` kFeatureSize × k (k >= 1) with orthonormal columns (to 1e-6), `energy` the
  /// cumulative energy curve (non-decreasing, in (0, 1], at least k entries). kInvalidArgument
  /// naming what is wrong otherwise.
  static StatusOr<PcaBasis> FromParts(Eigen::VectorXd mean, Eigen::MatrixXd components,
                                      Eigen::VectorXd energy, int training_features);

  /// Components kept.
  int components() const { return static_cast<int>(components_.cols()); }
  const Eigen::VectorXd& mean() const { return mean_; }
  /// kFeatureSize × components(), orthonormal columns.
  const Eigen::MatrixXd& basis() const { return components_; }
  /// Entry k: the energy of the first k + 1 components of the fit (all of them, not only the
  /// kept ones); the last entry is 1 for a fitted basis.
  const Eigen::VectorXd& energy_curve() const { return energy_; }
  /// Features the basis was fitted to.
  int training_features() const { return training_features_; }

  /// The coefficients of `feature`: basis()ᵀ (feature − mean()), the first `k` of them (k <= 0 or
  /// beyond components(): all) into `*out`, resized when its size differs (no allocation when it
  /// has the size already).
  void Project(const Feature& feature, Eigen::VectorXd* out, int k = 0) const;
  /// mean() + basis() · coefficients (only as many components as coefficients given).
  Feature Reconstruct(const Eigen::VectorXd& coefficients) const;

  /// This basis with only its first k components (1 <= k <= components(); clamped).
  PcaBasis Truncated(int k) const;

 private:
  PcaBasis() = default;
  Eigen::VectorXd mean_;
  Eigen::MatrixXd components_;
  Eigen::VectorXd energy_;
  int training_features_ = 0;
};

}  // namespace trajlib::dog::transfer
