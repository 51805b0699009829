// Marble maze layouts: the JSON reader and writer and the checks every layout must pass.
#include "drivers/maze/layout.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <utility>

#include "drivers/maze/cspace_grid.h"

namespace trajlib::maze {
namespace {

using nlohmann::json;

// Walls measured off physical boards end exactly on the edge; rounding may put them a hair
// outside.
constexpr double kOnBoardTolerance = 1e-9;
// "%g" is enough to recognise a value in a message; the files hold the exact ones.
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string Point(const Eigen::Vector2d& p) {
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "(" + std::string + ...
  std::string s = "(";
  s += Num(p.x());
  s += ", ";
  s += Num(p.y());
  s += ")";
  return s;
}

std::string Index(std::string_view path, size_t i) {
  return std::string(path) + "[" + std::to_string(i) + "]";
}

bool OnBoard(const Layout& l, const Eigen::Vector2d& p) {
  return p.x() >= -kOnBoardTolerance && p.x() <= l.width + kOnBoardTolerance &&
         p.y() >= -kOnBoardTolerance && p.y() <= l.height + kOnBoardTolerance;
}

// The name of AllWalls()[i] in messages: inner walls by their index in the file.
std::string WallName(const Layout& l, size_t i) {
  static const char* const kEdges[4] = {"the bottom board edge", "the right board edge",
                                        "the top board edge", "the left board edge"};
  return i < l.walls.size() ? Index("walls", i) : kEdges[i - l.walls.size()];
}

// --- JSON access; every error names the field path. ---

Status Missing(std::string_view path) {
  return Status::InvalidArgument(std::string(path) + " is missing");
}

std::string Join(std::string_view parent, std::string_view key) {
  return parent.empty() ? std::string(key) : std::string(parent) + "." + std::string(key);
}

// The member `key` of the object `obj`, or nullptr.
const json* Member(const json& obj, std::string_view key) {
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

Status RequireObject(const json& v, std::string_view path) {
  if (!v.is_object()) return Status::InvalidArgument(std::string(path) + " is not an object");
  return Status::Ok();
}

Status RequireArray(const json& v, std::string_view path) {
  if (!v.is_array()) return Status::InvalidArgument(std::string(path) + " is not an array");
  return Status::Ok();
}

Status GetNumber(const json& v, std::string_view path, double* out) {
  if (!v.is_number()) return Status::InvalidArgument(std::string(path) + " is not a number");
  *out = v.get<double>();
  // The JSON parser rejects overflowing literals; this is the last line of defence.
  if (!std::isfinite(*out)) return Status::InvalidArgument(std::string(path) + " is not finite");
  return Status::Ok();
}

Status GetNumberField(const json& obj, std::string_view parent, std::string_view key, double* out) {
  const std::string path = Join(parent, key);
  const json* v = Member(obj, key);
  if (v == nullptr) return Missing(path);
  return GetNumber(*v, path, out);
}

// An array of exactly n numbers, e.g. a wall [x0, y0, x1, y1].
Status GetNumbers(const json& v, std::string_view path, size_t n, double* out) {
  if (!v.is_array() || v.size() != n) {
    return Status::InvalidArgument(std::string(path) + " needs " + std::to_string(n) + " numbers");
  }
  for (size_t i = 0; i < n; ++i) TRAJLIB_RETURN_IF_ERROR(GetNumber(v[i], Index(path, i), &out[i]));
  return Status::Ok();
}

Status GetPoint(const json& v, std::string_view path, Eigen::Vector2d* out) {
  double xy[2];
  TRAJLIB_RETURN_IF_ERROR(GetNumbers(v, path, 2, xy));
  *out = {xy[0], xy[1]};
  return Status::Ok();
}

Status GetString(const json& obj, std::string_view key, bool required, std::string* out) {
  const json* v = Member(obj, key);
  if (v == nullptr) return required ? Missing(key) : Status::Ok();
  if (!v->is_string()) return Status::InvalidArgument(std::string(key) + " is not a string");
  *out = v->get<std::string>();
  return Status::Ok();
}

Status ReadLayout(const json& root, Layout* l) {
  TRAJLIB_RETURN_IF_ERROR(RequireObject(root, "the top level"));
  TRAJLIB_RETURN_IF_ERROR(GetString(root, "name", true, &l->name));
  TRAJLIB_RETURN_IF_ERROR(GetString(root, "description", false, &l->description));
  std::string units = "m";
  TRAJLIB_RETURN_IF_ERROR(GetString(root, "units", false, &units));
  if (units != "m") return Status::InvalidArgument("units must be \"m\", not \"" + units + "\"");

  const json* board = Member(root, "board");
  if (board == nullptr) return Missing("board");
  TRAJLIB_RETURN_IF_ERROR(RequireObject(*board, "board"));
  TRAJLIB_RETURN_IF_ERROR(GetNumberField(*board, "board", "width", &l->width));
  TRAJLIB_RETURN_IF_ERROR(GetNumberField(*board, "board", "height", &l->height));
  TRAJLIB_RETURN_IF_ERROR(GetNumberField(root, "", "ball_radius", &l->ball_radius));
  TRAJLIB_RETURN_IF_ERROR(GetNumberField(root, "", "wall_radius", &l->wall_radius));

  const json* walls = Member(root, "walls");
  if (walls == nullptr) return Missing("walls");
  TRAJLIB_RETURN_IF_ERROR(RequireArray(*walls, "walls"));
  l->walls.clear();
  for (size_t i = 0; i < walls->size(); ++i) {
    double w[4];
    TRAJLIB_RETURN_IF_ERROR(GetNumbers((*walls)[i], Index("walls", i), 4, w));
    l->walls.push_back({{w[0], w[1]}, {w[2], w[3]}});
  }

  const json* holes = Member(root, "holes");
  if (holes == nullptr) return Missing("holes");
  TRAJLIB_RETURN_IF_ERROR(RequireArray(*holes, "holes"));
  l->holes.clear();
  for (size_t i = 0; i < holes->size(); ++i) {
    double h[3];
    TRAJLIB_RETURN_IF_ERROR(GetNumbers((*holes)[i], Index("holes", i), 3, h));
    l->holes.push_back({{h[0], h[1]}, h[2]});
  }

  const json* start = Member(root, "start");
  if (start == nullptr) return Missing("start");
  TRAJLIB_RETURN_IF_ERROR(GetPoint(*start, "start", &l->start));

  const json* goal = Member(root, "goal");
  if (goal == nullptr) return Missing("goal");
  TRAJLIB_RETURN_IF_ERROR(RequireObject(*goal, "goal"));
  const json* center = Member(*goal, "center");
  if (center == nullptr) return Missing("goal.center");
  TRAJLIB_RETURN_IF_ERROR(GetPoint(*center, "goal.center", &l->goal_center));
  TRAJLIB_RETURN_IF_ERROR(GetNumberField(*goal, "goal", "radius", &l->goal_radius));

  l->waypoints.clear();
  if (const json* wps = Member(root, "waypoints"); wps != nullptr) {
    TRAJLIB_RETURN_IF_ERROR(RequireArray(*wps, "waypoints"));
    for (size_t i = 0; i < wps->size(); ++i) {
      Eigen::Vector2d p;
      TRAJLIB_RETURN_IF_ERROR(GetPoint((*wps)[i], Index("waypoints", i), &p));
      l->waypoints.push_back(p);
    }
  }
  return Status::Ok();
}

// --- Checks on the decoded layout. ---

Status RequireFinite(double v, std::string_view path) {
  if (!std::isfinite(v)) return Status::InvalidArgument(std::string(path) + " is not finite");
  return Status::Ok();
}

Status RequireFinite(const Eigen::Vector2d& p, std::string_view path) {
  if (!p.allFinite()) return Status::InvalidArgument(std::string(path) + " is not finite");
  return Status::Ok();
}

Status RequirePositive(double v, std::string_view path) {
  TRAJLIB_RETURN_IF_ERROR(RequireFinite(v, path));
  if (!(v > 0)) {
    return Status::InvalidArgument(std::string(path) + " must be positive, not " + Num(v));
  }
  return Status::Ok();
}

Status CheckLayout(const Layout& l) {
  TRAJLIB_RETURN_IF_ERROR(RequirePositive(l.width, "board.width"));
  TRAJLIB_RETURN_IF_ERROR(RequirePositive(l.height, "board.height"));
  if (l.width > kMaxBoardSide || l.height > kMaxBoardSide) {
    return Status::InvalidArgument("board " + Num(l.width) + " x " + Num(l.height) +
                                   " m is larger than " + Num(kMaxBoardSide) + " m a side");
  }
  if (l.walls.size() > kMaxLayoutWalls || l.holes.size() > kMaxLayoutHoles) {
    return Status::InvalidArgument(std::to_string(l.walls.size()) + " walls and " +
                                   std::to_string(l.holes.size()) + " holes: at most " +
                                   std::to_string(kMaxLayoutWalls) + " walls and " +
                                   std::to_string(kMaxLayoutHoles) + " holes");
  }
  TRAJLIB_RETURN_IF_ERROR(RequirePositive(l.ball_radius, "ball_radius"));
  TRAJLIB_RETURN_IF_ERROR(RequireFinite(l.wall_radius, "wall_radius"));
  if (l.wall_radius < 0) {
    return Status::InvalidArgument("wall_radius must not be negative, not " + Num(l.wall_radius));
  }

  for (size_t i = 0; i < l.walls.size(); ++i) {
    const Wall& w = l.walls[i];
    TRAJLIB_RETURN_IF_ERROR(RequireFinite(w.a, Index("walls", i)));
    TRAJLIB_RETURN_IF_ERROR(RequireFinite(w.b, Index("walls", i)));
    if (!OnBoard(l, w.a) || !OnBoard(l, w.b)) {
      return Status::InvalidArgument(Index("walls", i) + " " + Point(w.a) + "-" + Point(w.b) +
                                     " is off the board");
    }
  }
  for (size_t i = 0; i < l.holes.size(); ++i) {
    TRAJLIB_RETURN_IF_ERROR(RequireFinite(l.holes[i].center, Index("holes", i)));
    TRAJLIB_RETURN_IF_ERROR(RequirePositive(l.holes[i].radius, Index("holes", i) + " radius"));
  }
  for (size_t i = 0; i < l.waypoints.size(); ++i) {
    TRAJLIB_RETURN_IF_ERROR(RequireFinite(l.waypoints[i], Index("waypoints", i)));
  }

  TRAJLIB_RETURN_IF_ERROR(RequireFinite(l.start, "start"));
  if (!OnBoard(l, l.start)) {
    return Status::InvalidArgument("start " + Point(l.start) + " is off the board");
  }
  for (size_t i = 0; i < l.holes.size(); ++i) {
    if ((l.start - l.holes[i].center).norm() < l.holes[i].radius) {
      return Status::InvalidArgument("start " + Point(l.start) + " is inside " + Index("holes", i));
    }
  }
  const std::vector<Wall> all = l.AllWalls();
  for (size_t i = 0; i < all.size(); ++i) {
    const double d = DistanceToSegment(l.start, all[i].a, all[i].b);
    if (d <= l.ContactDistance(all[i])) {
      return Status::InvalidArgument("start " + Point(l.start) + " is " + Num(d) + " m from " +
                                     WallName(l, i) + ", within the contact distance " +
                                     Num(l.ContactDistance(all[i])) + " m");
    }
  }

  TRAJLIB_RETURN_IF_ERROR(RequireFinite(l.goal_center, "goal.center"));
  if (!OnBoard(l, l.goal_center)) {
    return Status::InvalidArgument("goal.center " + Point(l.goal_center) + " is off the board");
  }
  TRAJLIB_RETURN_IF_ERROR(RequirePositive(l.goal_radius, "goal.radius"));

  TRAJLIB_ASSIGN_OR_RETURN(const CSpaceGrid grid, CSpaceGrid::Create(l));
  // The start is clear of every wall and hole, but its cell's centre may lie in collision when
  // the start is closer than a cell to the contact boundary (the BRIO 8-hole start is 0.15 mm
  // from it); a reachable neighbouring cell then stands for the start.
  const Eigen::Vector2i c = grid.CellOf(l.start);
  bool reachable = false;
  for (int dr = -1; dr <= 1 && !reachable; ++dr) {
    for (int dc = -1; dc <= 1 && !reachable; ++dc) {
      const int col = c.x() + dc, row = c.y() + dr;
      if (col < 0 || row < 0 || col >= grid.cols() || row >= grid.rows()) continue;
      reachable = grid.DistanceToGoal(grid.CenterOf(col, row)) != CSpaceGrid::kUnreachable;
    }
  }
  if (!reachable) {
    return Status::InvalidArgument("goal is unreachable from the start in configuration space");
  }
  return Status::Ok();
}

nlohmann::ordered_json PointJson(const Eigen::Vector2d& p) {
  return nlohmann::ordered_json::array({p.x(), p.y()});
}

}  // namespace

std::vector<Wall> Layout::AllWalls() const {
  std::vector<Wall> all = walls;
  const Eigen::Vector2d c00(0, 0), c10(width, 0), c11(width, height), c01(0, height);
  all.push_back({c00, c10, true});
  all.push_back({c10, c11, true});
  all.push_back({c11, c01, true});
  all.push_back({c01, c00, true});
  return all;
}

Status ValidateLayout(const Layout& layout, std::string_view source) {
  Status s = CheckLayout(layout);
  return s.ok() ? s : s.WithContext(source);
}

StatusOr<Layout> ParseLayout(std::string_view json_text, std::string_view source) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {
    return Status::InvalidArgument(std::string(source) + ": not JSON: " + e.what());
  }
  Layout layout;
  if (Status s = ReadLayout(root, &layout); !s.ok()) return s.WithContext(source);
  TRAJLIB_RETURN_IF_ERROR(ValidateLayout(layout, source));
  return layout;
}

StatusOr<Layout> LoadLayout(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return Status::InvalidArgument("'" + path + "' is a directory, not a layout file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound("cannot read '" + path + "'");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::NotFound("cannot read '" + path + "'");
  return ParseLayout(text, path);
}

std::string LayoutToJson(const Layout& layout) {
  // ordered_json keeps the files' key order, so a written layout reads like the BRIO ones.
  using ojson = nlohmann::ordered_json;
  ojson j;
  j["name"] = layout.name;
  j["description"] = layout.description;
  j["units"] = "m";
  j["board"] = {{"width", layout.width}, {"height", layout.height}};
  j["ball_radius"] = layout.ball_radius;
  j["wall_radius"] = layout.wall_radius;
  j["walls"] = ojson::array();
  for (const Wall& w : layout.walls) j["walls"].push_back({w.a.x(), w.a.y(), w.b.x(), w.b.y()});
  j["holes"] = ojson::array();
  for (const Hole& h : layout.holes) j["holes"].push_back({h.center.x(), h.center.y(), h.radius});
  j["start"] = PointJson(layout.start);
  j["goal"] = {{"center", PointJson(layout.goal_center)}, {"radius", layout.goal_radius}};
  j["waypoints"] = ojson::array();
  for (const Eigen::Vector2d& p : layout.waypoints) j["waypoints"].push_back(PointJson(p));
  // nlohmann prints the shortest decimal that reads back to the same double, so the round trip
  // is exact; invalid UTF-8 in a name is replaced rather than thrown about.
  return j.dump(2, ' ', false, ojson::error_handler_t::replace) + "\n";
}

bool SameBoard(const Layout& a, const Layout& b) {
  if (a.width != b.width || a.height != b.height || a.ball_radius != b.ball_radius ||
      a.wall_radius != b.wall_radius || a.start != b.start || a.goal_center != b.goal_center ||
      a.goal_radius != b.goal_radius || a.walls.size() != b.walls.size() ||
      a.holes.size() != b.holes.size()) {
    return false;
  }
  for (size_t i = 0; i < a.walls.size(); ++i) {
    if (a.walls[i].a != b.walls[i].a || a.walls[i].b != b.walls[i].b) return false;
  }
  for (size_t i = 0; i < a.holes.size(); ++i) {
    if (a.holes[i].center != b.holes[i].center || a.holes[i].radius != b.holes[i].radius) {
      return false;
    }
  }
  return true;
}

}  // namespace trajlib::maze
