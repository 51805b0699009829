// The marble's configuration-space grid and its Dijkstra distance field to the goal.
#include "drivers/maze/cspace_grid.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <string>
#include <utility>

namespace trajlib::maze {
namespace {

constexpr double kMaxCells = 1e8;

// floor(v) as an index in [lo, hi]; NaN gives lo so that garbage input stays memory-safe.
int ClampIndex(double v, int lo, int hi) {
  if (!(v >= lo)) return lo;
  if (v >= hi) return hi;
  return static_cast<int>(std::floor(v));
}

// Cells per side: a board of 0.276 m at 2 mm is 138 cells even when the quotient comes out as
// 138.00000000000003. At least 1; may exceed kMaxCells (the caller refuses that).
double CellCount(double extent, double resolution) {
  const double n = std::ceil(extent / resolution - 1e-9);
  if (!(n >= 1)) return 1;
  return n;
}

}  // namespace

double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 == 0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

StatusOr<CSpaceGrid> CSpaceGrid::Create(const Layout& layout, double resolution,
                                        double hole_margin) {
  if (!std::isfinite(resolution) || resolution <= 0) {
    return Status::InvalidArgument("CSpaceGrid: resolution must be positive");
  }
  if (!std::isfinite(hole_margin) || hole_margin < 0) {
    return Status::InvalidArgument("CSpaceGrid: hole_margin must not be negative");
  }
  const double cols = CellCount(layout.width, resolution);
  const double rows = CellCount(layout.height, resolution);
  if (cols > kMaxCells || rows > kMaxCells || cols * rows > kMaxCells) {
    return Status::InvalidArgument("CSpaceGrid: board too large for the grid");
  }
  return CSpaceGrid(layout, resolution, hole_margin, static_cast<int>(cols),
                    static_cast<int>(rows));
}

CSpaceGrid::CSpaceGrid(const Layout& layout, double resolution, double hole_margin, int cols,
                       int rows)
    : resolution_(resolution), cols_(cols), rows_(rows) {
  const size_t n = static_cast<size_t>(cols_) * static_cast<size_t>(rows_);
  free_.assign(n, 0);
  distance_.assign(n, kUnreachable);
  auto index = [this](int col, int row) { return static_cast<size_t>(row) * cols_ + col; };

  // Cells whose centre lies past the board's far edges (the last, partial column or row) are
  // blocked; the rest start free and obstacles carve into them.
  for (int row = 0; row < rows_; ++row) {
    for (int col = 0; col < cols_; ++col) {
      const Eigen::Vector2d c = CenterOf(col, row);
      free_[index(col, row)] = c.x() <= layout.width && c.y() <= layout.height;
    }
  }

  // Only the cells in an obstacle's inflated bounding box can be affected, which keeps the
  // construction linear in the obstacles' area instead of cells x obstacles. The box is
  // widened by a cell so that rounding never leaves out a cell that should be tested.
  auto carve = [&](double xlo, double ylo, double xhi, double yhi, const auto& blocked) {
    const int c0 = ClampIndex(xlo / resolution_ - 1, 0, cols_ - 1);
    const int c1 = ClampIndex(xhi / resolution_ + 1, 0, cols_ - 1);
    const int r0 = ClampIndex(ylo / resolution_ - 1, 0, rows_ - 1);
    const int r1 = ClampIndex(yhi / resolution_ + 1, 0, rows_ - 1);
    for (int row = r0; row <= r1; ++row) {
      for (int col = c0; col <= c1; ++col) {
        uint8_t& f = free_[index(col, row)];
        if (f != 0 && blocked(CenterOf(col, row))) f = 0;
      }
    }
  };
  for (const Wall& w : layout.AllWalls()) {
    const double cd = layout.ContactDistance(w);
    carve(std::min(w.a.x(), w.b.x()) - cd, std::min(w.a.y(), w.b.y()) - cd,
          std::max(w.a.x(), w.b.x()) + cd, std::max(w.a.y(), w.b.y()) + cd,
          [&](const Eigen::Vector2d& c) { return !(DistanceToSegment(c, w.a, w.b) > cd); });
  }
  for (const Hole& h : layout.holes) {
    const double r = h.radius + hole_margin;
    carve(h.center.x() - r, h.center.y() - r, h.center.x() + r, h.center.y() + r,
          [&](const Eigen::Vector2d& c) { return !((c - h.center).norm() >= r); });
  }

  // Goal cells: free cells whose centre is in the goal zone. A zone too small to hold a cell
  // centre falls back to the free cell nearest its centre, but only among cells touching the
  // zone: a goal buried in a wall must stay unreachable rather than move somewhere else.
  const double gr = layout.goal_radius;
  const Eigen::Vector2d& gc = layout.goal_center;
  size_t nearest = n;
  double nearest_d = kUnreachable;
  const int gc0 = ClampIndex((gc.x() - gr) / resolution_ - 1, 0, cols_ - 1);
  const int gc1 = ClampIndex((gc.x() + gr) / resolution_ + 1, 0, cols_ - 1);
  const int gr0 = ClampIndex((gc.y() - gr) / resolution_ - 1, 0, rows_ - 1);
  const int gr1 = ClampIndex((gc.y() + gr) / resolution_ + 1, 0, rows_ - 1);
  for (int row = gr0; row <= gr1; ++row) {
    for (int col = gc0; col <= gc1; ++col) {
      const size_t i = index(col, row);
      if (free_[i] == 0) continue;
      const double d = (CenterOf(col, row) - gc).norm();
      if (d <= gr) {
        goal_cells_.push_back(i);
      } else if (d <= gr + resolution_ && d < nearest_d) {
        nearest = i;
        nearest_d = d;
      }
    }
  }
  if (goal_cells_.empty() && nearest < n) goal_cells_.push_back(nearest);
  distance_ = Dijkstra({});
}

std::vector<double> CSpaceGrid::Dijkstra(const std::vector<double>& weight) const {
  std::vector<double> field(free_.size(), kUnreachable);
  using Entry = std::pair<double, size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (size_t i : goal_cells_) {
    field[i] = 0;
    queue.push({0.0, i});
  }
  // Dijkstra over 8-connected free cells. A diagonal step needs both orthogonal neighbours
  // free, or paths would squeeze between a wall's corner cells where the marble cannot pass.
  const double diag = resolution_ * std::sqrt(2.0);
  while (!queue.empty()) {
    const auto [d, i] = queue.top();
    queue.pop();
    if (d > field[i]) continue;
    const int col = static_cast<int>(i % cols_), row = static_cast<int>(i / cols_);
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const int nc = col + dc, nr = row + dr;
        if (!Free(nc, nr)) continue;
        if (dr != 0 && dc != 0 && (!Free(col + dc, row) || !Free(col, row + dr))) continue;
        const size_t j = static_cast<size_t>(nr) * cols_ + nc;
        const double length = dr != 0 && dc != 0 ? diag : resolution_;
        const double nd = d + (weight.empty() ? length : length * 0.5 * (weight[i] + weight[j]));
        if (nd < field[j]) {
          field[j] = nd;
          queue.push({nd, j});
        }
      }
    }
  }
  return field;
}

StatusOr<std::vector<double>> CSpaceGrid::CostToGoalField(
    const std::function<double(const Eigen::Vector2d&)>& cost_per_metre) const {
  std::vector<double> weight(free_.size(), 0.0);
  for (int row = 0; row < rows_; ++row) {
    for (int col = 0; col < cols_; ++col) {
      const size_t i = static_cast<size_t>(row) * cols_ + col;
      if (free_[i] == 0) continue;
      const double w = cost_per_metre(CenterOf(col, row));
      if (!(std::isfinite(w) && w > 0)) {
        return Status::InvalidArgument("CSpaceGrid: a cost per metre must be positive and finite");
      }
      weight[i] = w;
    }
  }
  return Dijkstra(weight);
}

Eigen::Vector2i CSpaceGrid::CellOf(const Eigen::Vector2d& p) const {
  return {ClampIndex(p.x() / resolution_, 0, cols_ - 1),
          ClampIndex(p.y() / resolution_, 0, rows_ - 1)};
}

Eigen::Vector2d CSpaceGrid::CenterOf(int col, int row) const {
  return {(col + 0.5) * resolution_, (row + 0.5) * resolution_};
}

bool CSpaceGrid::Free(int col, int row) const {
  if (col < 0 || row < 0 || col >= cols_ || row >= rows_) return false;
  return free_[static_cast<size_t>(row) * cols_ + col] != 0;
}

bool CSpaceGrid::FreeAt(const Eigen::Vector2d& p) const {
  if (!p.allFinite()) return false;
  const Eigen::Vector2i c = CellOf(p);
  return Free(c.x(), c.y());
}

double CSpaceGrid::DistanceToGoal(const Eigen::Vector2d& p) const {
  if (!p.allFinite()) return kUnreachable;
  const Eigen::Vector2i c = CellOf(p);
  return distance_[static_cast<size_t>(c.y()) * cols_ + c.x()];
}

double CSpaceGrid::InterpolatedDistanceToGoal(const Eigen::Vector2d& p) const {
  return Interpolate(distance_, p);
}

double CSpaceGrid::Interpolate(const std::vector<double>& field, const Eigen::Vector2d& p) const {
  if (!p.allFinite() || field.size() != free_.size()) return kUnreachable;
  // Cell centres sit at (i + 0.5) * resolution; gx, gy are positions in centre coordinates.
  const double gx = std::clamp(p.x() / resolution_ - 0.5, -1.0, static_cast<double>(cols_));
  const double gy = std::clamp(p.y() / resolution_ - 0.5, -1.0, static_cast<double>(rows_));
  const int c0 = static_cast<int>(std::floor(gx)), r0 = static_cast<int>(std::floor(gy));
  const double tx = gx - c0, ty = gy - r0;
  // A floor under the weights: at a cell centre whose own distance is infinite the finite
  // neighbours then still decide, which is the value the field approaches from nearby.
  constexpr double kMinWeight = 1e-9;
  double sum = 0, weight = 0;
  for (int dr = 0; dr <= 1; ++dr) {
    for (int dc = 0; dc <= 1; ++dc) {
      const int col = c0 + dc, row = r0 + dr;
      if (col < 0 || row < 0 || col >= cols_ || row >= rows_) continue;
      const double d = field[static_cast<size_t>(row) * cols_ + col];
      if (d == kUnreachable) continue;
      const double w =
          std::max(dc != 0 ? tx : 1 - tx, kMinWeight) * std::max(dr != 0 ? ty : 1 - ty, kMinWeight);
      sum += w * d;
      weight += w;
    }
  }
  return weight > 0 ? sum / weight : kUnreachable;
}

}  // namespace trajlib::maze
