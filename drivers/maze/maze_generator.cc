// Random marble mazes: walls and holes placed around a corridor kept free from start to goal.
#include "drivers/maze/maze_generator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "drivers/maze/cspace_grid.h"

namespace trajlib::maze {
namespace {

constexpr double kGoalRadius = 0.008;  // as on the BRIO boards
// The grid ValidateLayout checks reachability on; the free band along the corridor must be a
// few of its cells wide however small the marble.
constexpr double kGridResolution = 0.002;
constexpr int kMaxCount = 1000;
constexpr int kAttemptsPerItem = 200;
constexpr int kLayoutAttempts = 20;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// std::uniform_real_distribution and friends are implementation-defined; this mapping of the
// (standard-specified) mt19937_64 stream is not, so a seed names the same maze everywhere.
class Rng {
 public:
  explicit Rng(uint64_t seed) : gen_(seed) {}
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(gen_() >> 11) * 0x1.0p-53;
  }
  int Int(int lo, int hi) {  // inclusive; the modulo bias is irrelevant for tiny ranges
    return lo + static_cast<int>(gen_() % static_cast<uint64_t>(hi - lo + 1));
  }
  bool Coin() { return (gen_() >> 63) != 0; }

 private:
  std::mt19937_64 gen_;
};

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

double SegmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& d) {
  // Touching and collinear overlaps show up as a zero endpoint distance; only a proper
  // crossing needs its own test.
  if (Cross(a, b, c) * Cross(a, b, d) < 0 && Cross(c, d, a) * Cross(c, d, b) < 0) return 0;
  return std::min({DistanceToSegment(a, c, d), DistanceToSegment(b, c, d),
                   DistanceToSegment(c, a, b), DistanceToSegment(d, a, b)});
}

double DistanceToPolyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& line) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    d = std::min(d, DistanceToSegment(p, line[i], line[i + 1]));
  }
  return d;
}

double SegmentToPolyline(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         const std::vector<Eigen::Vector2d>& line) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    d = std::min(d, SegmentDistance(a, b, line[i], line[i + 1]));
  }
  return d;
}

Status CheckOptions(const GeneratorOptions& o, double corridor_half_width) {
  const std::pair<const char*, double> positive[] = {{"width", o.width},
                                                     {"height", o.height},
                                                     {"ball_radius", o.ball_radius},
                                                     {"hole_radius", o.hole_radius},
                                                     {"min_wall_length", o.min_wall_length},
                                                     {"max_wall_length", o.max_wall_length}};
  for (const auto& [name, v] : positive) {
    if (!std::isfinite(v) || !(v > 0)) {
      return Status::InvalidArgument(std::string(name) + " must be positive and finite, not " +
                                     Num(v));
    }
  }
  if (o.width > kMaxBoardSide || o.height > kMaxBoardSide) {
    return Status::InvalidArgument(std::string(o.width > kMaxBoardSide ? "width" : "height") +
                                   " must be at most " + Num(kMaxBoardSide) + " m");
  }
  if (!std::isfinite(o.wall_radius) || o.wall_radius < 0) {
    return Status::InvalidArgument("wall_radius must not be negative, not " + Num(o.wall_radius));
  }
  if (o.walls < 0 || o.walls > kMaxCount) {
    return Status::InvalidArgument("walls must be in [0, " + std::to_string(kMaxCount) + "], not " +
                                   std::to_string(o.walls));
  }
  if (o.holes < 0 || o.holes > kMaxCount) {
    return Status::InvalidArgument("holes must be in [0, " + std::to_string(kMaxCount) + "], not " +
                                   std::to_string(o.holes));
  }
  if (o.max_wall_length < o.min_wall_length) {
    return Status::InvalidArgument("max_wall_length " + Num(o.max_wall_length) +
                                   " is less than min_wall_length " + Num(o.min_wall_length));
  }
  // The corridor's centreline keeps corridor_half_width from the edges; the short side must
  // hold it, the long side start and goal apart.
  const bool wide = o.width >= o.height;
  const double short_side = wide ? o.height : o.width;
  const double long_side = wide ? o.width : o.height;
  if (short_side <= 2 * corridor_half_width) {
    return Status::InvalidArgument(std::string(wide ? "height " : "width ") + Num(short_side) +
                                   " m is too small for the marble: it needs more than " +
                                   Num(2 * corridor_half_width) + " m");
  }
  if (long_side <= 4 * corridor_half_width) {
    return Status::InvalidArgument(std::string(wide ? "width " : "height ") + Num(long_side) +
                                   " m is too small for the marble: it needs more than " +
                                   Num(4 * corridor_half_width) + " m");
  }
  if (o.walls > 0 && o.min_wall_length > long_side) {
    return Status::InvalidArgument("min_wall_length " + Num(o.min_wall_length) +
                                   " m is longer than the board");
  }
  return Status::Ok();
}

}  // namespace

StatusOr<Layout> GenerateMaze(uint64_t seed, const GeneratorOptions& options) {
  const GeneratorOptions& o = options;
  const double cd = o.ball_radius + o.wall_radius;
  // Within `margin` of the corridor's centreline the marble touches nothing: walls keep
  // cd + margin from it, holes hole_radius + ball_radius + margin (the marble never even
  // overhangs a hole there).
  const double margin = std::max(0.5 * cd, 2 * kGridResolution);
  const double wall_clearance = cd + margin;
  const double hole_clearance = o.hole_radius + o.ball_radius + margin;
  TRAJLIB_RETURN_IF_ERROR(CheckOptions(o, wall_clearance));

  // Work in a frame whose u axis runs along the board's long side; `map` turns (u, v) into x, y.
  const bool wide = o.width >= o.height;
  const double long_side = wide ? o.width : o.height;
  const double short_side = wide ? o.height : o.width;
  auto map = [wide](double u, double v) {
    return wide ? Eigen::Vector2d(u, v) : Eigen::Vector2d(v, u);
  };

  const std::string name = "random-" + std::to_string(seed);
  Rng rng(seed);
  std::string failure;
  for (int attempt = 0; attempt < kLayoutAttempts; ++attempt) {
    Layout l;
    l.name = name;
    l.width = o.width;
    l.height = o.height;
    l.ball_radius = o.ball_radius;
    l.wall_radius = o.wall_radius;
    l.goal_radius = kGoalRadius;

    // The corridor: start near one short end, goal near the other, 1 to 4 bends in between.
    const double m = wall_clearance, span = long_side - 2 * m;
    const double us = m + rng.Uniform(0, 0.1) * span;
    const double ug = long_side - m - rng.Uniform(0, 0.1) * span;
    std::vector<double> bends(static_cast<size_t>(rng.Int(1, 4)));
    for (double& u : bends) u = rng.Uniform(us, ug);
    std::sort(bends.begin(), bends.end());
    std::vector<Eigen::Vector2d> corridor;
    corridor.push_back(map(us, rng.Uniform(m, short_side - m)));
    for (double u : bends) corridor.push_back(map(u, rng.Uniform(m, short_side - m)));
    corridor.push_back(map(ug, rng.Uniform(m, short_side - m)));
    l.start = corridor.front();
    l.goal_center = corridor.back();
    l.waypoints = corridor;

    bool placed_all = true;
    for (int i = 0; i < o.walls && placed_all; ++i) {
      placed_all = false;
      for (int k = 0; k < kAttemptsPerItem && !placed_all; ++k) {
        const bool along = rng.Coin();  // along the long side
        const double extent = along ? long_side : short_side;
        const double len = std::min(rng.Uniform(o.min_wall_length, o.max_wall_length), extent);
        const double u0 = rng.Uniform(0, extent - len);
        const double v = rng.Uniform(0, along ? short_side : long_side);
        const Wall w =
            along ? Wall{map(u0, v), map(u0 + len, v)} : Wall{map(v, u0), map(v, u0 + len)};
        if (SegmentToPolyline(w.a, w.b, corridor) < wall_clearance) continue;
        l.walls.push_back(w);
        placed_all = true;
      }
      if (!placed_all) failure = "walls";
    }
    for (int i = 0; i < o.holes && placed_all; ++i) {
      placed_all = false;
      const double r = o.hole_radius;
      for (int k = 0; k < kAttemptsPerItem && !placed_all; ++k) {
        // The whole hole on the board, unless the board is narrower than a hole.
        const Eigen::Vector2d c(
            rng.Uniform(std::min(r, o.width / 2), std::max(o.width - r, o.width / 2)),
            rng.Uniform(std::min(r, o.height / 2), std::max(o.height - r, o.height / 2)));
        if (DistanceToPolyline(c, corridor) < hole_clearance) continue;
        if ((c - l.goal_center).norm() < r + kGoalRadius) continue;
        // Holes neither under walls nor overlapping each other, as on a real board.
        bool clear = true;
        for (const Wall& w : l.walls) {
          clear = clear && DistanceToSegment(c, w.a, w.b) >= r + o.wall_radius;
        }
        for (const Hole& h : l.holes) clear = clear && (c - h.center).norm() >= r + h.radius;
        if (!clear) continue;
        l.holes.push_back({c, r});
        placed_all = true;
      }
      if (!placed_all) failure = "holes";
    }
    if (!placed_all) continue;

    l.description = "random maze, seed " + std::to_string(seed) + ": " +
                    std::to_string(l.walls.size()) + " walls, " + std::to_string(l.holes.size()) +
                    " holes around a corridor from start to goal";
    if (Status s = ValidateLayout(l, name); !s.ok()) {
      return Status::Internal("generated maze fails validation: " + s.message());
    }
    return l;
  }
  return Status::InvalidArgument(failure + ": cannot place " + std::to_string(o.walls) +
                                 " walls and " + std::to_string(o.holes) + " holes on a " +
                                 Num(o.width) + " x " + Num(o.height) +
                                 " m board clear of the corridor (too many for the board)");
}

}  // namespace trajlib::maze
