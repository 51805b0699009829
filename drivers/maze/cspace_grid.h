// The marble's configuration space on a grid: which positions are free, and the distance to the
// goal through free space (the A* heuristic's basis, thesis 3.3.1; layout reachability checks).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "drivers/maze/layout.h"
#include "idl/status.h"

namespace trajlib::maze {

/// A uniform grid over the board (cell size `resolution`, default 2 mm as in the thesis). A cell
/// is free when its centre is on the board, farther than Layout::ContactDistance from every wall
/// (board edges included) and outside every hole (holes inflated by `hole_margin`, default 0:
/// the marble falls when its centre enters the hole).
///
/// The distance field holds, for every free cell, the length of the shortest 8-connected path
/// through free cells to a cell whose centre lies in the goal zone (Dijkstra; diagonal steps
/// cost sqrt(2) cells), in metres; kUnreachable where there is none.
/// Immutable after construction; thread-safe to read.
class CSpaceGrid {
 public:
  static constexpr double kUnreachable = std::numeric_limits<double>::infinity();

  /// The grid of `layout`. kInvalidArgument when `resolution` is not positive, `hole_margin` is
  /// negative or either is not finite, or the grid would exceed 10^8 cells (validate layouts
  /// with ValidateLayout first: a valid board is small enough for the default resolution).
  static StatusOr<CSpaceGrid> Create(const Layout& layout, double resolution = 0.002,
                                     double hole_margin = 0.0);

  double resolution() const { return resolution_; }
  int cols() const { return cols_; }
  int rows() const { return rows_; }

  /// Cell of a position (clamped to the grid).
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const;
  /// Centre of a cell.
  Eigen::Vector2d CenterOf(int col, int row) const;

  bool Free(int col, int row) const;
  bool FreeAt(const Eigen::Vector2d& p) const;

  /// Distance to the goal through free space from the cell of `p` (m), kUnreachable when the
  /// cell is blocked or cut off from the goal.
  double DistanceToGoal(const Eigen::Vector2d& p) const;
  /// Distance to the goal with bilinear interpolation between the free cells around `p`
  /// (blocked or unreachable neighbours are left out), for a smooth progress measure.
  double InterpolatedDistanceToGoal(const Eigen::Vector2d& p) const;

  /// A cost-to-goal field over the same free cells and goal cells as the distance field: a
  /// step between two neighbouring cells costs its length (m) times the mean of
  /// `cost_per_metre` at their centres, and each cell holds the least sum to a goal cell
  /// (Dijkstra); kUnreachable where the distance field has it. `cost_per_metre` is called once
  /// per free cell and must return a positive finite number there (kInvalidArgument
  /// otherwise). With cost_per_metre = 1 the field equals the distance field.
  StatusOr<std::vector<double>> CostToGoalField(
      const std::function<double(const Eigen::Vector2d&)>& cost_per_metre) const;
  /// A field made by this grid (CostToGoalField) at `p`, interpolated as
  /// InterpolatedDistanceToGoal interpolates the distance field.
  double Interpolate(const std::vector<double>& field, const Eigen::Vector2d& p) const;

 private:
  // Builds the grid of cols x rows cells; checks nothing (Create does).
  CSpaceGrid(const Layout& layout, double resolution, double hole_margin, int cols, int rows);
  // Dijkstra from the goal cells; a step from cell i to its neighbour j at length l costs
  // l * (weight[i] + weight[j]) / 2, or l when `weight` is empty.
  std::vector<double> Dijkstra(const std::vector<double>& weight) const;

  double resolution_;
  int cols_ = 0;
  int rows_ = 0;
  std::vector<uint8_t> free_;
  std::vector<size_t> goal_cells_;
  std::vector<double> distance_;
};

/// The distance from `p` to the segment a-b.
double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b);

}  // namespace trajlib::maze
