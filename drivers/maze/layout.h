// Marble maze layouts: boards with walls, holes, a start and a goal, and their JSON format.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "idl/status.h"

namespace trajlib::maze {

/// A wall: the segment from a to b (m). The marble collides when its centre comes within
/// ball_radius + wall_radius of an inner wall's segment, and within ball_radius of a board edge:
/// the board is the inner playing area, so its edges are the faces of the frame, not the
/// centrelines of walls (with wall_radius at the edges too, the BRIO boards' corridors along
/// the frame, as measured, would be narrower than the marble).
struct Wall {
  Eigen::Vector2d a;
  Eigen::Vector2d b;
  bool edge = false;  ///< one of the board's four edges
};

/// A hole: the marble is lost when its centre enters the circle.
struct Hole {
  Eigen::Vector2d center;
  double radius = 0;
};

/// A marble maze board (its JSON format: drivers/maze/data/README.md). Units m, origin at the
/// lower-left inner corner of the board, x right, y up. The board's edges are walls too; `walls`
/// holds only the inner walls as the file lists them, AllWalls() adds the four edges (marked
/// `edge`).
struct Layout {
  std::string name;
  std::string description;
  double width = 0;
  double height = 0;
  double ball_radius = 0;
  double wall_radius = 0;
  std::vector<Wall> walls;
  std::vector<Hole> holes;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal_center = Eigen::Vector2d::Zero();
  double goal_radius = 0;
  /// A human player's path from start to goal; informative only (may be empty).
  std::vector<Eigen::Vector2d> waypoints;

  /// How close the marble's centre may come to an inner wall's segment: ball_radius +
  /// wall_radius.
  double contact_distance() const { return ball_radius + wall_radius; }
  /// How close the marble's centre may come to `w`: contact_distance() for an inner wall,
  /// ball_radius for a board edge.
  double ContactDistance(const Wall& w) const { return w.edge ? ball_radius : contact_distance(); }
  /// The inner walls followed by the four board edges.
  std::vector<Wall> AllWalls() const;
};

/// Parses a layout from JSON text (`source` names it in errors). Checks that every field is
/// present, of the right type and finite; that walls lie on the board; that start and goal are
/// on the board, the start neither inside a hole nor within contact distance of a wall; and that
/// the goal can be reached from the start in configuration space (walls and holes inflated by
/// the marble). Errors are kInvalidArgument and name the field, e.g.
/// "brio.json: walls[3][2] is not a number", "start (0.01, 0.5) is off the board".
StatusOr<Layout> ParseLayout(std::string_view json_text, std::string_view source);

/// The longest board side ValidateLayout accepts (m): four times the BRIO board's. Its
/// reachability check builds a 2 mm grid over the board, so this bounds what a board from
/// anyone costs to check: at most 500 x 500 cells, about 0.1 s (a 5 m side took 2 s, 37 s
/// under the sanitizers). No tilt maze is that large.
inline constexpr double kMaxBoardSide = 1.0;

/// The most inner walls and holes ValidateLayout accepts: ten times the BRIO 40-hole board's (53
/// walls, 40 holes). Every simulated step and every A* expansion looks at each of them, and the
/// planner checks its time limit between blocks of expansions, so their number bounds how far a
/// plan can overrun its limit.
inline constexpr std::size_t kMaxLayoutWalls = 500;
inline constexpr std::size_t kMaxLayoutHoles = 400;

/// The checks of ParseLayout after the JSON has been read (finite numbers, sizes, positions,
/// reachability), for layouts built in code. kInvalidArgument naming the field, after `source: `.
Status ValidateLayout(const Layout& layout, std::string_view source);

/// Reads and parses a layout file. kNotFound when it cannot be read.
StatusOr<Layout> LoadLayout(const std::string& path);

/// The layout as JSON in the same format (round trip: ParseLayout(LayoutToJson(l)) == l).
std::string LayoutToJson(const Layout& layout);

/// Whether `a` and `b` are the same board for planning: size, marble and wall radii, walls,
/// holes, start and goal exactly equal (names, descriptions and waypoints aside).
bool SameBoard(const Layout& a, const Layout& b);

}  // namespace trajlib::maze
