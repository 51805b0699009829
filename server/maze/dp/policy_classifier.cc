// The nearest-neighbour intermediate policy over local features (thesis 2.3.2).
#include "server/maze/dp/policy_classifier.h"

#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace trajlib::maze::dp {
namespace {

constexpr double kUnits = 64.0;

int8_t Quantize(double v) {
  const double q = std::round(v * kUnits);
  return static_cast<int8_t>(std::clamp(q, -127.0, 127.0));
}

struct Cloud {
  const std::vector<float>* features;
  size_t dim;
  size_t kdtree_get_point_count() const { return features->size() / dim; }
  float kdtree_get_pt(size_t i, size_t d) const { return (*features)[i * dim + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

/// A nanoflann result set keeping the single nearest point (KNNResultSet(1) trips GCC 12's
/// -Warray-bounds).
class NearestOne {
 public:
  using DistanceType = float;
  using IndexType = uint32_t;
  using CountType = size_t;
  size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return found_; }
  bool addPoint(float dist, uint32_t index) {
    if (dist < best_) {
      best_ = dist;
      index_ = index;
      found_ = true;
    }
    return true;
  }
  float worstDist() const { return best_; }
  uint32_t index() const { return index_; }

 private:
  float best_ = std::numeric_limits<float>::infinity();
  uint32_t index_ = 0;
  bool found_ = false;
};

}  // namespace

LocalAction ToLocalAction(const LocalFrame& frame, const Eigen::Vector2d& force, double max_force) {
  const Eigen::Vector2d l = frame.ToLocal(force) / max_force;
  return {Quantize(l.x()), Quantize(l.y())};
}

Eigen::Vector2d FromLocalAction(const LocalFrame& frame, LocalAction a, double max_force) {
  return frame.ToGlobal(Eigen::Vector2d(a.forward, a.right) * (max_force / kUnits));
}

int NearestAction(const std::vector<Eigen::Vector2d>& actions, const Eigen::Vector2d& force) {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < actions.size(); ++i) {
    const double d = (actions[i] - force).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

class PolicyClassifier::Tree {
 public:
  virtual ~Tree() = default;
  virtual uint32_t Nearest(const float* q) const = 0;
  virtual size_t Bytes() const = 0;
};

namespace {

template <int DIM>
class KdTree final : public PolicyClassifier::Tree {
 public:
  using Index = nanoflann::KDTreeSingleIndexAdaptor<
      nanoflann::L2_Simple_Adaptor<float, Cloud, float, uint32_t>, Cloud, DIM, uint32_t>;
  explicit KdTree(const std::vector<float>* features)
      : cloud_{features, DIM}, index_(DIM, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    index_.buildIndex();
  }
  uint32_t Nearest(const float* q) const override {
    NearestOne result;
    index_.findNeighbors(result, q, nanoflann::SearchParams());
    return result.index();
  }
  size_t Bytes() const override {
    auto& index = const_cast<Index&>(index_);
    return index.usedMemory(index);
  }

 private:
  Cloud cloud_;
  Index index_;
};

}  // namespace

StatusOr<PolicyClassifier> PolicyClassifier::Create(int dim) {
  if (dim != LocalFeatures::kMotionDim && dim != LocalFeatures::kGoalAlignedDim) {
    return Status::InvalidArgument("PolicyClassifier: dim must be 7 or 10");
  }
  return PolicyClassifier(dim);
}

PolicyClassifier::PolicyClassifier(int dim) : dim_(dim) {}
PolicyClassifier::PolicyClassifier(PolicyClassifier&&) noexcept = default;
PolicyClassifier& PolicyClassifier::operator=(PolicyClassifier&&) noexcept = default;
PolicyClassifier::~PolicyClassifier() = default;

void PolicyClassifier::Reserve(size_t points) {
  features_.reserve(points * static_cast<size_t>(dim_));
  actions_.reserve(points);
}

Status PolicyClassifier::Add(const float* features, LocalAction action) {
  if (actions_.size() >= std::numeric_limits<uint32_t>::max()) {
    return Status::ResourceExhausted("PolicyClassifier: too many points");
  }
  tree_.reset();
  features_.insert(features_.end(), features, features + dim_);
  actions_.push_back(action);
  return Status::Ok();
}

void PolicyClassifier::Build() {
  tree_.reset();
  if (actions_.empty()) return;
  if (dim_ == LocalFeatures::kMotionDim) {
    tree_ = std::make_unique<KdTree<LocalFeatures::kMotionDim>>(&features_);
  } else {
    tree_ = std::make_unique<KdTree<LocalFeatures::kGoalAlignedDim>>(&features_);
  }
}

StatusOr<LocalAction> PolicyClassifier::Query(const float* features) const {
  if (tree_ == nullptr) return Status::FailedPrecondition("PolicyClassifier: Query before Build");
  return actions_[tree_->Nearest(features)];
}

size_t PolicyClassifier::DataBytes() const {
  return size() * (static_cast<size_t>(dim_) * sizeof(float) + sizeof(LocalAction));
}

size_t PolicyClassifier::MemoryBytes() const {
  return features_.capacity() * sizeof(float) + actions_.capacity() * sizeof(LocalAction) +
         (tree_ != nullptr ? tree_->Bytes() : 0);
}

}  // namespace trajlib::maze::dp
