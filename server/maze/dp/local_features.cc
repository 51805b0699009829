// Local state descriptions of thesis 2.3.1 (motion-aligned) and 2.5 (goal-aligned quadrants).
#include "server/maze/dp/local_features.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace trajlib::maze::dp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Whether segments p-q and a-b properly intersect (touching counts).
bool SegmentsIntersect(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const double d1 = Cross(q - p, a - p), d2 = Cross(q - p, b - p);
  const double d3 = Cross(b - a, p - a), d4 = Cross(b - a, q - a);
  return ((d1 > 0) != (d2 > 0) || d1 == 0 || d2 == 0) &&
         ((d3 > 0) != (d4 > 0) || d3 == 0 || d4 == 0) && !(d1 == 0 && d2 == 0 && d3 == 0);
}

// Distance from p to the part of segment a-b inside the cone {q : cross(u1, q-p) >= 0 and
// cross(q-p, u2) >= 0} (u1 to u2 counter-clockwise, at most 180° apart); kInf when none is.
double DistanceInCone(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      const Eigen::Vector2d& u1, const Eigen::Vector2d& u2) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector2d ab = b - a, ap = a - p;
  // Half-plane f(t) = f0 + t * df >= 0, clip [t0, t1].
  auto clip = [&](double f0, double df) {
    if (df == 0) return f0 >= 0;
    const double t = -f0 / df;
    if (df > 0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    return t0 <= t1;
  };
  if (!clip(Cross(u1, ap), Cross(u1, ab))) return kInf;
  if (!clip(-Cross(u2, ap), -Cross(u2, ab))) return kInf;
  const Eigen::Vector2d c0 = a + t0 * ab, c1 = a + t1 * ab;
  return DistanceToSegment(p, c0, c1);
}

}  // namespace

LocalFrame LocalFrame::Along(const Eigen::Vector2d& direction) {
  LocalFrame f;
  const double n = direction.norm();
  if (n > 0 && std::isfinite(n)) f.forward = direction / n;
  f.right = Eigen::Vector2d(f.forward.y(), -f.forward.x());
  return f;
}

int FeatureDimension(Description description) {
  return description == Description::kMotion ? LocalFeatures::kMotionDim
                                             : LocalFeatures::kGoalAlignedDim;
}

double Squash(double d, double scale) {
  if (!(d > 0)) return 0.0;
  return 2.0 / (1.0 + std::exp(-d / scale)) - 1.0;
}

LocalFeatures::LocalFeatures(const Layout& layout, const FeatureParams& params)
    : layout_(layout),
      walls_(layout.AllWalls()),
      params_(params),
      // A valid layout's board (at most kMaxBoardSide, 1 m, a side) always fits a 2 mm grid.
      cspace_(std::make_unique<CSpaceGrid>(CSpaceGrid::Create(layout, 0.002).value())) {}

int LocalFeatures::dim() const { return FeatureDimension(params_.description); }

LocalFrame LocalFeatures::Compute(const MazeState& s, float* out) const {
  LocalFrame frame;
  if (params_.description == Description::kMotion) {
    MotionFeatures(s, out, &frame);
  } else {
    GoalAlignedFeatures(s, out, &frame);
  }
  return frame;
}

Eigen::Vector2d LocalFeatures::PathDirection(const Eigen::Vector2d& p, double* remaining) const {
  const CSpaceGrid& g = *cspace_;
  Eigen::Vector2i c = g.CellOf(p);
  auto dist = [&](int col, int row) {
    if (col < 0 || row < 0 || col >= g.cols() || row >= g.rows()) return CSpaceGrid::kUnreachable;
    return g.DistanceToGoal(g.CenterOf(col, row));
  };
  double d = dist(c.x(), c.y());
  if (d == CSpaceGrid::kUnreachable) {
    // The nearest reachable cell within 2 cm (rings of growing radius).
    const int max_ring = static_cast<int>(std::ceil(0.02 / g.resolution()));
    double best = kInf;
    Eigen::Vector2i found = c;
    for (int ring = 1; ring <= max_ring && best == kInf; ++ring) {
      for (int dr = -ring; dr <= ring; ++dr) {
        for (int dc = -ring; dc <= ring; ++dc) {
          if (std::max(std::abs(dr), std::abs(dc)) != ring) continue;
          const double e = dist(c.x() + dc, c.y() + dr);
          if (e == CSpaceGrid::kUnreachable) continue;
          const double off = std::hypot(dc, dr);
          if (off < best) {
            best = off;
            found = {c.x() + dc, c.y() + dr};
          }
        }
      }
    }
    if (best == kInf) {
      *remaining = 0;
      const Eigen::Vector2d to_goal = layout_.goal_center - p;
      return to_goal.norm() > 0 ? Eigen::Vector2d(to_goal.normalized()) : Eigen::Vector2d::UnitX();
    }
    c = found;
    d = dist(c.x(), c.y());
  }
  // Steepest descent (largest drop per length stepped) for `lookahead` of path length.
  double walked = 0;
  while (walked < params_.lookahead && d > 0) {
    Eigen::Vector2i next = c;
    double next_d = d, best_slope = 0;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        const double e = dist(c.x() + dc, c.y() + dr);
        if (!(e < d)) continue;
        const double slope = (d - e) / ((dr != 0 && dc != 0) ? std::sqrt(2.0) : 1.0);
        if (slope > best_slope) {
          best_slope = slope;
          next_d = e;
          next = {c.x() + dc, c.y() + dr};
        }
      }
    }
    if (next == c) break;
    walked += d - next_d;
    c = next;
    d = next_d;
  }
  Eigen::Vector2d target = g.CenterOf(c.x(), c.y());
  if (d == 0) target = layout_.goal_center;
  const Eigen::Vector2d v = target - p;
  const double n = v.norm();
  *remaining = n + d;
  if (n > 1e-12) return v / n;
  const Eigen::Vector2d to_goal = layout_.goal_center - p;
  return to_goal.norm() > 1e-12 ? Eigen::Vector2d(to_goal.normalized()) : Eigen::Vector2d::UnitX();
}

Eigen::Vector2d LocalFeatures::ClosestWall(const Eigen::Vector2d& p) const {
  Eigen::Vector2d best = Eigen::Vector2d::Zero();
  double best_d = kInf;
  for (const Wall& w : walls_) {
    const Eigen::Vector2d ab = w.b - w.a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - w.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d v = w.a + t * ab - p;
    const double clearance = v.norm() - layout_.ContactDistance(w);
    if (clearance < best_d) {
      best_d = clearance;
      const double n = v.norm();
      best = n > 0 ? Eigen::Vector2d(v / n * std::max(0.0, clearance)) : Eigen::Vector2d::Zero();
    }
  }
  return best;
}

Eigen::Vector2d LocalFeatures::ClosestHole(const Eigen::Vector2d& p, bool* found) const {
  *found = false;
  Eigen::Vector2d best = Eigen::Vector2d::Zero();
  double best_d = kInf;
  for (const Hole& h : layout_.holes) {
    const Eigen::Vector2d v = h.center - p;
    const double n = v.norm();
    const double clearance = n - h.radius;
    if (clearance < best_d) {
      best_d = clearance;
      *found = true;
      best = n > 0 ? Eigen::Vector2d(v / n * std::max(0.0, clearance)) : Eigen::Vector2d::Zero();
    }
  }
  return best;
}

void LocalFeatures::MotionFeatures(const MazeState& s, float* out, LocalFrame* frame) const {
  const double scale = params_.distance_scale;
  double remaining = 0;
  const Eigen::Vector2d path = PathDirection(s.position, &remaining);
  const double speed = s.velocity.norm();
  *frame = LocalFrame::Along(speed > params_.rest_speed ? s.velocity : path);
  // A squashed vector: direction of v, length Squash(|v|).
  auto squashed = [&](const Eigen::Vector2d& v, double length) -> Eigen::Vector2d {
    const double n = v.norm();
    if (n == 0) return Eigen::Vector2d::Zero();
    return frame->ToLocal(v / n * Squash(length, scale));
  };
  const Eigen::Vector2d goal = squashed(path, remaining);
  const Eigen::Vector2d wall_v = ClosestWall(s.position);
  const Eigen::Vector2d wall = squashed(wall_v, wall_v.norm());
  bool has_hole = false;
  const Eigen::Vector2d hole_v = ClosestHole(s.position, &has_hole);
  // No hole at all reads as a hole infinitely far ahead.
  const Eigen::Vector2d hole =
      has_hole ? squashed(hole_v, hole_v.norm()) : Eigen::Vector2d(1.0, 0.0);
  out[0] = static_cast<float>(speed * params_.speed_weight);
  out[1] = static_cast<float>(goal.x());
  out[2] = static_cast<float>(goal.y());
  out[3] = static_cast<float>(wall.x());
  out[4] = static_cast<float>(wall.y());
  out[5] = static_cast<float>(hole.x());
  out[6] = static_cast<float>(hole.y());
}

void LocalFeatures::GoalAlignedFeatures(const MazeState& s, float* out, LocalFrame* frame) const {
  const double scale = params_.distance_scale;
  double remaining = 0;
  const Eigen::Vector2d& p = s.position;
  *frame = LocalFrame::Along(PathDirection(p, &remaining));
  const Eigen::Vector2d v = frame->ToLocal(s.velocity) * params_.speed_weight;
  out[0] = static_cast<float>(v.x());
  out[1] = static_cast<float>(v.y());
  // Quadrant q covers angles within 45° of the frame's direction q (ahead, right, behind,
  // left), bounded by u1 (clockwise edge) and u2 (counter-clockwise edge).
  const Eigen::Vector2d f = frame->forward, r = frame->right;
  const std::array<Eigen::Vector2d, 4> centre = {f, r, -f, -r};
  std::array<double, 4> wall_d, hole_d;
  wall_d.fill(kInf);
  hole_d.fill(kInf);
  for (size_t q = 0; q < 4; ++q) {
    const Eigen::Vector2d c = centre[q];
    const Eigen::Vector2d left_of_c(-c.y(), c.x());
    const Eigen::Vector2d u1 = (c - left_of_c).normalized(), u2 = (c + left_of_c).normalized();
    for (const Wall& w : walls_) {
      const double d = DistanceInCone(p, w.a, w.b, u1, u2);
      wall_d[q] = std::min(wall_d[q], d - layout_.ContactDistance(w));
    }
  }
  for (const Hole& h : layout_.holes) {
    const Eigen::Vector2d to = h.center - p;
    const double n = to.norm();
    bool hidden = false;
    for (const Wall& w : walls_) {
      if (!w.edge && SegmentsIntersect(p, h.center, w.a, w.b)) {
        hidden = true;
        break;
      }
    }
    if (hidden) continue;
    const double along = to.dot(f), across = to.dot(r);
    size_t q;
    if (std::abs(along) >= std::abs(across)) {
      q = along >= 0 ? 0 : 2;
    } else {
      q = across >= 0 ? 1 : 3;
    }
    hole_d[q] = std::min(hole_d[q], n - h.radius);
  }
  for (size_t q = 0; q < 4; ++q) {
    out[2 + 2 * q] = static_cast<float>(wall_d[q] == kInf ? 1.0 : Squash(wall_d[q], scale));
    out[3 + 2 * q] = static_cast<float>(hole_d[q] == kInf ? 1.0 : Squash(hole_d[q], scale));
  }
}

}  // namespace trajlib::maze::dp
