// An immutable block of stored state/action pairs with a kd-tree over their scaled states.
#include "server/core/segment_block.h"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

namespace trajlib::core {
namespace {

/// nanoflann's view of a block's points.
struct PointCloud {
  const std::vector<double>* points;
  size_t dim;
  size_t kdtree_get_point_count() const { return points->size() / dim; }
  double kdtree_get_pt(size_t i, size_t d) const { return (*points)[i * dim + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

/// Whether segment `i` of `block` at effective distance `eff` answers before `best`: closer, or
/// as close with a larger id (see PolicyLibrary).
bool Better(const SegmentBlock& block, size_t i, double eff, const Nearest& best) {
  if (eff != best.distance) return eff < best.distance;
  return best.block == nullptr || block.id(i) > best.block->id(best.index);
}

/// The squared bound below which nanoflann offers points: just above the best distance, so that
/// ties reach addPoint (nanoflann offers only points strictly closer than worstDist()). A
/// distance is sqrt(dist_sq), whose square may round below dist_sq (sqrt(3)^2 is 3 - 4.4e-16):
/// the bound is a few ulps wider than the square, so that a point at the same dist_sq is offered.
/// A point offered beyond the best is then refused by Better: the bound only prunes.
double BoundSq(double distance) {
  return std::isinf(distance) ? distance
                              : std::nextafter(distance * distance *
                                                   (1 + 8 * std::numeric_limits<double>::epsilon()),
                                               std::numeric_limits<double>::infinity());
}

/// A nanoflann result set that keeps the one segment with the smallest effective distance.
/// nanoflann hands it squared Euclidean distances of scaled states, a lower bound of the
/// effective distance (metric >= Euclidean, discount and penalty only add); reporting the best
/// effective distance (squared) as worstDist() lets the tree prune exactly.
class EffectiveNearest {
 public:
  using DistanceType = double;
  using IndexType = uint32_t;
  using CountType = size_t;

  EffectiveNearest(const SegmentBlock& block, const Metric& metric, const double* query,
                   Nearest* best)
      : block_(block),
        metric_(metric),
        query_(query),
        best_(best),
        bound_sq_(BoundSq(best->distance)) {}

  size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return true; }
  bool addPoint(double dist_sq, uint32_t index) {
    const double d =
        metric_.single_group() ? std::sqrt(dist_sq) : metric_.Distance(query_, block_.point(index));
    const double eff = d * (1.0 + block_.discount(index)) + block_.penalty(index);
    if (Better(block_, index, eff, *best_)) {
      best_->distance = eff;
      best_->block = &block_;
      best_->index = index;
      bound_sq_ = BoundSq(eff);
      found_ = true;
    }
    return true;
  }
  double worstDist() const { return bound_sq_; }

 private:
  const SegmentBlock& block_;
  const Metric& metric_;
  const double* query_;
  Nearest* best_;
  double bound_sq_;
  bool found_ = false;
};

class TreeBase {
 public:
  virtual ~TreeBase() = default;
  virtual void Search(EffectiveNearest* result, const double* query) const = 0;
};

/// DIM fixed at compile time for the robots' dimensions keeps nanoflann's search free of heap
/// allocation; -1 (any dimension) allocates a small vector per search.
template <int DIM>
class KdTree final : public TreeBase {
 public:
  using Index = nanoflann::KDTreeSingleIndexAdaptor<
      nanoflann::L2_Simple_Adaptor<double, PointCloud, double, uint32_t>, PointCloud, DIM,
      uint32_t>;
  KdTree(const std::vector<double>* points, size_t dim)
      : cloud_{points, dim},
        index_(static_cast<int>(dim), cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    index_.buildIndex();
  }
  void Search(EffectiveNearest* result, const double* query) const override {
    index_.findNeighbors(*result, query, nanoflann::SearchParams());
  }

 private:
  PointCloud cloud_;
  Index index_;
};

}  // namespace

class SegmentBlock::Tree {
 public:
  std::unique_ptr<TreeBase> impl;
};

SegmentBlock::~SegmentBlock() = default;

std::unique_ptr<SegmentBlock> SegmentBlock::Build(const Metric* metric, uint32_t action_dim,
                                                  SegmentColumns columns) {
  std::unique_ptr<SegmentBlock> b(new SegmentBlock());
  b->metric_ = metric;
  b->action_dim_ = action_dim;
  const size_t n = columns.ids.size();
  b->points_ = std::move(columns.points);
  b->actions_ = std::move(columns.actions);
  b->ids_ = std::move(columns.ids);
  b->discounts_ = std::make_unique<std::atomic<double>[]>(n);
  b->penalties_ = std::make_unique<std::atomic<double>[]>(n);
  for (size_t i = 0; i < n; ++i) {
    b->discounts_[i].store(i < columns.discounts.size() ? columns.discounts[i] : 0.0,
                           std::memory_order_relaxed);
    b->penalties_[i].store(i < columns.penalties.size() ? columns.penalties[i] : 0.0,
                           std::memory_order_relaxed);
  }
  b->tree_ = std::make_unique<Tree>();
  if (n > 0) {
    const size_t dim = metric->dim();
    switch (dim) {
      case 4:
        b->tree_->impl = std::make_unique<KdTree<4>>(&b->points_, dim);
        break;
      case 12:
        b->tree_->impl = std::make_unique<KdTree<12>>(&b->points_, dim);
        break;
      default:
        b->tree_->impl = std::make_unique<KdTree<-1>>(&b->points_, dim);
        break;
    }
  }
  return b;
}

void SegmentBlock::SetFactors(size_t i, double discount, double penalty) {
  discounts_[i].store(discount, std::memory_order_relaxed);
  penalties_[i].store(penalty, std::memory_order_relaxed);
}

void SegmentBlock::Search(const double* scaled_query, Nearest* best) const {
  if (tree_->impl == nullptr) return;
  EffectiveNearest result(*this, *metric_, scaled_query, best);
  tree_->impl->Search(&result, scaled_query);
}

void SegmentBlock::SearchLinear(const double* scaled_query, Nearest* best) const {
  for (size_t i = 0; i < size(); ++i) {
    const double eff = EffectiveDistance(i, scaled_query);
    if (Better(*this, i, eff, *best)) {
      best->distance = eff;
      best->block = this;
      best->index = static_cast<uint32_t>(i);
    }
  }
}

int64_t SegmentBlock::Find(uint64_t segment) const {
  auto it = std::lower_bound(ids_.begin(), ids_.end(), segment);
  if (it == ids_.end() || *it != segment) return -1;
  return it - ids_.begin();
}

void SegmentBlock::AppendTo(SegmentColumns* out) const {
  out->points.insert(out->points.end(), points_.begin(), points_.end());
  out->actions.insert(out->actions.end(), actions_.begin(), actions_.end());
  out->ids.insert(out->ids.end(), ids_.begin(), ids_.end());
  for (size_t i = 0; i < size(); ++i) {
    out->discounts.push_back(discount(i));
    out->penalties.push_back(penalty(i));
  }
}

}  // namespace trajlib::core
