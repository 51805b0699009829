// The intermediate policy of thesis 2.3.2: a nearest-neighbour classifier from local features
// to local actions over a kd-tree.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "idl/status.h"
#include "server/maze/dp/local_features.h"

namespace trajlib::maze::dp {

/// An action in a local frame: its (forward, right) components in units of max_force / 64, so
/// that every action of a square force grid up to max_force per axis fits (|c| ≤ 91).
struct LocalAction {
  int8_t forward = 0;
  int8_t right = 0;
  friend bool operator==(const LocalAction&, const LocalAction&) = default;
};

/// `force` (N) relativised into `frame` and quantised.
LocalAction ToLocalAction(const LocalFrame& frame, const Eigen::Vector2d& force, double max_force);
/// The global force (N) of a local action in `frame`.
Eigen::Vector2d FromLocalAction(const LocalFrame& frame, LocalAction action, double max_force);
/// Index of the action of `actions` closest to `force` (Euclidean; ties: the lowest index).
int NearestAction(const std::vector<Eigen::Vector2d>& actions, const Eigen::Vector2d& force);

/// Feature vectors (float) with their local actions, and a kd-tree (nanoflann, 32-bit indices)
/// for the nearest one under Euclidean distance. Add() invalidates the tree; Build() makes it.
/// Not thread-safe while adding or building; Query() may be called from several threads.
class PolicyClassifier {
 public:
  /// An empty classifier; kInvalidArgument unless dim is LocalFeatures::kMotionDim or
  /// kGoalAlignedDim.
  static StatusOr<PolicyClassifier> Create(int dim);
  PolicyClassifier(const PolicyClassifier&) = delete;
  PolicyClassifier& operator=(const PolicyClassifier&) = delete;
  PolicyClassifier(PolicyClassifier&&) noexcept;
  PolicyClassifier& operator=(PolicyClassifier&&) noexcept;
  ~PolicyClassifier();

  int dim() const { return dim_; }
  size_t size() const { return actions_.size(); }
  void Reserve(size_t points);
  /// Adds one pair; `features` holds dim() numbers. kResourceExhausted past 2^32 − 1 pairs
  /// (nothing added).
  Status Add(const float* features, LocalAction action);
  /// Builds the kd-tree over all pairs added so far.
  void Build();
  bool built() const { return tree_ != nullptr; }
  /// The action of the nearest stored feature vector. kFailedPrecondition when the tree is not
  /// built (after construction or Add) or there are no pairs.
  StatusOr<LocalAction> Query(const float* features) const;

  /// The raw size of the data: size() × (dim() floats + one LocalAction).
  size_t DataBytes() const;
  /// Bytes held: the stored pairs (capacity) plus the tree's index and nodes.
  size_t MemoryBytes() const;

  /// The kd-tree, opaque (nanoflann stays inside the .cc).
  class Tree;

 private:
  explicit PolicyClassifier(int dim);  // checks nothing: Create does

  int dim_;
  std::vector<float> features_;
  std::vector<LocalAction> actions_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace trajlib::maze::dp
