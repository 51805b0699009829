// Model update (thesis 3.3.2): nearest observed triplet within the cutoff, else the simulator.
#include "server/maze/updated_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <string>

namespace trajlib::maze {
namespace {

constexpr int kDim = 6;  // weighted x, y, dx, dy, fx, fy

// A chord that stays this far inside a wall's contact distance still counts as clear of it: a
// marble resting against a wall sits at the contact distance, up to rounding.
constexpr double kContactTolerance = 1e-5;

struct Cloud {
  const std::vector<double>* points;
  size_t kdtree_get_point_count() const { return points->size() / kDim; }
  double kdtree_get_pt(size_t i, size_t d) const { return (*points)[i * kDim + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

// Distance between segments [p, p + d] and [a, b].
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& d, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d e = b - a;
  const auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    return u.x() * v.y() - u.y() * v.x();
  };
  // Proper intersection: distance 0.
  const double denom = cross(d, e);
  if (denom != 0) {
    const double s = cross(a - p, e) / denom, t = cross(a - p, d) / denom;
    if (s >= 0 && s <= 1 && t >= 0 && t <= 1) return 0;
  }
  const auto point_to = [](const Eigen::Vector2d& q, const Eigen::Vector2d& o,
                           const Eigen::Vector2d& v) {
    const double len2 = v.squaredNorm();
    const double t = len2 > 0 ? std::clamp((q - o).dot(v) / len2, 0.0, 1.0) : 0.0;
    return (o + t * v - q).norm();
  };
  return std::min({point_to(p, a, e), point_to(p + d, a, e), point_to(a, p, d), point_to(b, p, d)});
}

// Earliest fraction in [0, 1] at which the chord from p over d enters the circle (c, r), or -1.
// 0 when p is already inside.
double EnterCircle(const Eigen::Vector2d& p, const Eigen::Vector2d& d, const Eigen::Vector2d& c,
                   double r) {
  const Eigen::Vector2d f = p - c;
  const double cc = f.squaredNorm() - r * r;
  if (cc < 0) return 0;
  const double a = d.squaredNorm();
  if (a == 0) return -1;
  const double b = 2 * f.dot(d);
  if (b >= 0) return -1;
  const double disc = b * b - 4 * a * cc;
  if (disc < 0) return -1;
  const double s = (-b - std::sqrt(disc)) / (2 * a);
  return s >= 0 && s <= 1 ? s : -1;
}

}  // namespace

struct UpdatedModel::Index {
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>,
                                                   Cloud, kDim, uint32_t>;
  explicit Index(const std::vector<double>* points)
      : cloud{points}, tree(kDim, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree.buildIndex();
  }
  Cloud cloud;
  Tree tree;
};

UpdatedModel::UpdatedModel(const MazeSimulator* simulator, const ModelUpdateParams& params)
    : simulator_(simulator), params_(params), walls_(simulator->layout().AllWalls()) {}

UpdatedModel::~UpdatedModel() = default;

StatusOr<std::unique_ptr<UpdatedModel>> UpdatedModel::Create(const MazeSimulator* simulator,
                                                             std::span<const double> observations,
                                                             const ModelUpdateParams& params) {
  if (simulator == nullptr) return Status::InvalidArgument("the simulator is null");
  for (const double w :
       {params.position_weight, params.velocity_weight, params.action_weight, params.cutoff}) {
    if (!std::isfinite(w) || w <= 0) {
      return Status::InvalidArgument("model update weights and cutoff must be positive and finite");
    }
  }
  if (observations.size() % kObservationWidth != 0) {
    return Status::InvalidArgument("observations hold " + std::to_string(observations.size()) +
                                   " numbers; triplets have " + std::to_string(kObservationWidth) +
                                   " each");
  }
  for (size_t i = 0; i < observations.size(); ++i) {
    if (!std::isfinite(observations[i])) {
      return Status::InvalidArgument("observation " + std::to_string(i / kObservationWidth) +
                                     " number " + std::to_string(i % kObservationWidth) +
                                     " is not finite");
    }
  }
  std::unique_ptr<UpdatedModel> m(new UpdatedModel(simulator, params));
  const size_t n = observations.size() / kObservationWidth;
  m->points_.reserve(n * kDim);
  m->changes_.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double* o = observations.data() + i * kObservationWidth;
    const double w[kDim] = {params.position_weight, params.position_weight, params.velocity_weight,
                            params.velocity_weight, params.action_weight,   params.action_weight};
    for (int d = 0; d < kDim; ++d) m->points_.push_back(o[d] * w[d]);
    m->changes_.push_back(
        {Eigen::Vector2d(o[6] - o[0], o[7] - o[1]), Eigen::Vector2d(o[8] - o[2], o[9] - o[3])});
  }
  if (n > 0) m->index_ = std::make_unique<Index>(&m->points_);
  return m;
}

int64_t UpdatedModel::Nearest(const MazeState& state, const Eigen::Vector2d& force,
                              double* distance) const {
  if (distance != nullptr) *distance = std::numeric_limits<double>::infinity();
  if (index_ == nullptr) return -1;
  const double q[kDim] = {state.position.x() * params_.position_weight,
                          state.position.y() * params_.position_weight,
                          state.velocity.x() * params_.velocity_weight,
                          state.velocity.y() * params_.velocity_weight,
                          force.x() * params_.action_weight,
                          force.y() * params_.action_weight};
  uint32_t index = 0;
  double d2 = 0;
  nanoflann::KNNResultSet<double, uint32_t> result(1);
  result.init(&index, &d2);
  index_->tree.findNeighbors(result, q, nanoflann::SearchParams());
  const double d = std::sqrt(d2);
  if (distance != nullptr) *distance = d;
  return d <= params_.cutoff ? static_cast<int64_t>(index) : -1;
}

bool UpdatedModel::TouchesWall(const Eigen::Vector2d& p, const Eigen::Vector2d& d) const {
  const Layout& l = simulator_->layout();
  const Eigen::Vector2d lo = p.cwiseMin(p + d), hi = p.cwiseMax(p + d);
  for (const Wall& w : walls_) {
    const double contact = l.ContactDistance(w);
    // The chord's box misses the wall's box inflated by the contact distance.
    if ((lo.array() > w.a.cwiseMax(w.b).array() + contact).any() ||
        (hi.array() < w.a.cwiseMin(w.b).array() - contact).any()) {
      continue;
    }
    if (SegmentDistance(p, d, w.a, w.b) < contact - kContactTolerance) return true;
  }
  return false;
}

StepResult UpdatedModel::Step(const MazeState& state, const Eigen::Vector2d& force) const {
  const int64_t i = Nearest(state, force);
  if (i >= 0) {
    const Change& c = changes_[static_cast<size_t>(i)];
    if (!TouchesWall(state.position, c.position)) {
      observed_steps_.fetch_add(1, std::memory_order_relaxed);
      const Layout& l = simulator_->layout();
      StepResult r;
      r.state.position = state.position + c.position;
      r.state.velocity = state.velocity + c.velocity;
      // The earliest event along the chord wins, as in the simulator.
      double first = 2;
      for (size_t h = 0; h < l.holes.size(); ++h) {
        const double s =
            EnterCircle(state.position, c.position, l.holes[h].center, l.holes[h].radius);
        if (s >= 0 && s < first) {
          first = s;
          r.event = MazeEvent::kHole;
          r.hole = static_cast<int>(h);
        }
      }
      const double g = EnterCircle(state.position, c.position, l.goal_center, l.goal_radius);
      if (g >= 0 && g < first) {
        first = g;
        r.event = MazeEvent::kGoal;
        r.hole = -1;
      }
      if (r.event != MazeEvent::kNone) r.state.position = state.position + first * c.position;
      return r;
    }
  }
  simulated_steps_.fetch_add(1, std::memory_order_relaxed);
  return simulator_->Step(state, force);
}

}  // namespace trajlib::maze
