// An immutable block of stored state/action pairs with a kd-tree over their scaled states.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "server/core/metric.h"

namespace trajlib::core {

/// The columns of a block while it is being assembled.
struct SegmentColumns {
  std::vector<double> points;   ///< scaled states, dim per segment
  std::vector<double> actions;  ///< action_dim per segment
  std::vector<uint64_t> ids;    ///< segment ids (segment_id.h), ascending
  std::vector<double> discounts;
  std::vector<double> penalties;
  size_t size() const { return ids.size(); }
  /// Appends every column of `other`.
  void Append(const SegmentColumns& other) {
    points.insert(points.end(), other.points.begin(), other.points.end());
    actions.insert(actions.end(), other.actions.begin(), other.actions.end());
    ids.insert(ids.end(), other.ids.begin(), other.ids.end());
    discounts.insert(discounts.end(), other.discounts.begin(), other.discounts.end());
    penalties.insert(penalties.end(), other.penalties.begin(), other.penalties.end());
  }
};

/// The best segment found so far by a search.
struct Nearest {
  double distance = std::numeric_limits<double>::infinity();
  const class SegmentBlock* block = nullptr;
  uint32_t index = 0;
};

/// A fixed set of segments and its kd-tree (nanoflann). Points, actions and ids never change;
/// each segment's discount and penalty may be changed in place (relaxed atomics) by the one
/// writer while any number of threads search. Search allocates nothing.
class SegmentBlock {
 public:
  SegmentBlock(const SegmentBlock&) = delete;
  SegmentBlock& operator=(const SegmentBlock&) = delete;
  SegmentBlock(SegmentBlock&&) = delete;
  SegmentBlock& operator=(SegmentBlock&&) = delete;
  ~SegmentBlock();

  /// Builds the block and its tree. `columns` must be consistent (sizes a multiple of dim,
  /// ids ascending); the metric must outlive the block.
  static std::unique_ptr<SegmentBlock> Build(const Metric* metric, uint32_t action_dim,
                                             SegmentColumns columns);

  size_t size() const { return ids_.size(); }
  uint32_t action_dim() const { return action_dim_; }
  uint64_t id(size_t i) const { return ids_[i]; }
  const double* point(size_t i) const { return &points_[i * metric_->dim()]; }
  const double* action(size_t i) const { return &actions_[i * action_dim_]; }
  double discount(size_t i) const { return discounts_[i].load(std::memory_order_relaxed); }
  double penalty(size_t i) const { return penalties_[i].load(std::memory_order_relaxed); }
  void SetFactors(size_t i, double discount, double penalty);

  /// The metric distance of segment i to `scaled_query`, its discount and penalty applied.
  double EffectiveDistance(size_t i, const double* scaled_query) const {
    return metric_->Distance(scaled_query, point(i)) * (1.0 + discount(i)) + penalty(i);
  }

  /// Replaces *best with the closest segment of this block when that is closer than best.
  void Search(const double* scaled_query, Nearest* best) const;
  /// The same by looking at every segment (reference for tests and benchmarks).
  void SearchLinear(const double* scaled_query, Nearest* best) const;

  /// Index of the segment with this id, or -1.
  int64_t Find(uint64_t segment) const;

  /// Appends this block's segments (with their current factors) to `out`.
  void AppendTo(SegmentColumns* out) const;

  class Tree;  // the kd-tree, defined in the .cc so nanoflann stays out of this header

 private:
  SegmentBlock() = default;

  const Metric* metric_ = nullptr;
  uint32_t action_dim_ = 0;
  std::vector<double> points_;
  std::vector<double> actions_;
  std::vector<uint64_t> ids_;
  std::unique_ptr<std::atomic<double>[]> discounts_;
  std::unique_ptr<std::atomic<double>[]> penalties_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace trajlib::core
