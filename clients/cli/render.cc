// Pictures of maze libraries with Cairo (see render.h).
#include "clients/cli/render.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "clients/cli/legend.h"
#include "clients/cli/picture.h"
#include "idl/segment_id.h"

namespace trajlib::cli {
namespace {

// Layout of a board picture, in pixels.
constexpr double kSide = 20;       // left and right of the board
constexpr double kBoardTop = 40;   // below the title line
constexpr double kLegendGap = 12;  // board to legend
constexpr double kBottom = 10;     // below the legend
constexpr double kTitleFont = 14;

struct Rgb {
  double r, g, b;
};

void SetColour(cairo_t* cr, const Rgb& c, double alpha = 1) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}

// Distinct, readable colours for successive trajectories and curves.
constexpr Rgb kColours[] = {{0.85, 0.10, 0.10}, {0.10, 0.35, 0.85}, {0.05, 0.55, 0.20},
                            {0.60, 0.20, 0.70}, {0.90, 0.50, 0.00}, {0.00, 0.60, 0.60},
                            {0.55, 0.35, 0.15}, {0.85, 0.20, 0.55}};
const Rgb& TrajectoryColour(size_t i) { return kColours[i % 8]; }

constexpr Rgb kWood = {0.93, 0.85, 0.68};
constexpr Rgb kWall = {0.35, 0.22, 0.10};
constexpr Rgb kHole = {0.05, 0.05, 0.05};
constexpr Rgb kGoal = {0.10, 0.70, 0.20};
constexpr Rgb kPath = {0.10, 0.25, 0.85};     // the marble's path
constexpr Rgb kAction = {0.80, 0.05, 0.05};   // a trial's action arrows
constexpr Rgb kAnswer = {0.95, 0.55, 0.00};   // marble -> the library state that answered
constexpr Rgb kEnd = {0.85, 0.00, 0.75};      // where a failed trial ended
constexpr Rgb kReached = {0.00, 0.45, 0.10};  // the goal a trial reached
constexpr Rgb kStall = {1.00, 0.82, 0.00};
constexpr Rgb kFaint = {0.30, 0.30, 0.30};  // the library under a trial
constexpr double kFaintAlpha = 0.22;

std::string Format(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v + 0.0);  // + 0.0: no "-0"
  return buf;
}

Status CheckOptions(const RenderOptions& o) {
  if (!(o.pixels_per_metre > 0) || !std::isfinite(o.pixels_per_metre) || !(o.longest_arrow_m > 0) ||
      !std::isfinite(o.longest_arrow_m) || !(o.arrow_spacing_m >= 0) ||
      !std::isfinite(o.arrow_spacing_m)) {
    return Status::InvalidArgument(
        "pixels_per_metre and longest_arrow_m must be positive, arrow_spacing_m >= 0");
  }
  return Status::Ok();
}

// ---- The board, in board coordinates: metres, y up. ----

void BoardTransform(cairo_t* cr, const maze::Layout& layout, const RenderOptions& o) {
  cairo_translate(cr, kSide, kBoardTop + layout.height * o.pixels_per_metre);
  cairo_scale(cr, o.pixels_per_metre, -o.pixels_per_metre);
}

void Disc(cairo_t* cr, const Eigen::Vector2d& c, double r) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, c.x(), c.y(), r, 0, 2 * M_PI);
}

// The start: a white disc of the marble's size with a black rim (`px`: metres per pixel),
// translucent so that a path under it shows.
void StartMark(cairo_t* cr, const Eigen::Vector2d& c, double r, double px) {
  Disc(cr, c, r);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.6);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 2 * px);
  cairo_stroke(cr);
}

// Walls, holes and the goal zone; the layout's start too with `start`.
void DrawBoard(cairo_t* cr, const maze::Layout& layout, const RenderOptions& o, bool start) {
  SetColour(cr, kWood);
  cairo_rectangle(cr, 0, 0, layout.width, layout.height);
  cairo_fill(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  SetColour(cr, kWall);
  cairo_set_line_width(cr, 2 * layout.wall_radius);
  for (const maze::Wall& w : layout.walls) {
    cairo_move_to(cr, w.a.x(), w.a.y());
    cairo_line_to(cr, w.b.x(), w.b.y());
    cairo_stroke(cr);
  }
  cairo_rectangle(cr, 0, 0, layout.width, layout.height);
  cairo_stroke(cr);
  SetColour(cr, kHole);
  for (const maze::Hole& h : layout.holes) {
    Disc(cr, h.center, h.radius);
    cairo_fill(cr);
  }
  SetColour(cr, kGoal, 0.7);
  Disc(cr, layout.goal_center, layout.goal_radius);
  cairo_fill(cr);
  if (start) StartMark(cr, layout.start, layout.ball_radius, 1 / o.pixels_per_metre);
}

// An action arrow from `from`: `force` (N) times `m_per_n`; stroked in the current source and
// line width, the head `head` m long.
void Arrow(cairo_t* cr, const Eigen::Vector2d& from, const Eigen::Vector2d& force, double m_per_n,
           double head) {
  const Eigen::Vector2d a = force * m_per_n;
  const double len = a.norm();
  if (!(len > 0) || !std::isfinite(len)) return;
  const Eigen::Vector2d tip = from + a, back = -a / len * std::min(head, len);
  const Eigen::Vector2d side(-back.y(), back.x());
  cairo_move_to(cr, from.x(), from.y());
  cairo_line_to(cr, tip.x(), tip.y());
  cairo_move_to(cr, tip.x() + 0.9 * back.x() + 0.5 * side.x(),
                tip.y() + 0.9 * back.y() + 0.5 * side.y());
  cairo_line_to(cr, tip.x(), tip.y());
  cairo_line_to(cr, tip.x() + 0.9 * back.x() - 0.5 * side.x(),
                tip.y() + 0.9 * back.y() - 0.5 * side.y());
  cairo_stroke(cr);
}

// A state and its action, where an arrow may be drawn.
struct ArrowAt {
  Eigen::Vector2d at;
  Eigen::Vector2d force;
  size_t owner = 0;  // the trajectory (library) or the step (trace)
};

// Thins `arrows` (in order) to those whose base lies at least `spacing` m from every base kept
// before; all of them for spacing 0. A grid of `spacing` cells finds the neighbours.
std::vector<ArrowAt> Thin(const std::vector<ArrowAt>& arrows, const maze::Layout& layout,
                          double spacing) {
  if (spacing <= 0) return arrows;
  const int nx = static_cast<int>(std::ceil(layout.width / spacing)) + 1;
  const int ny = static_cast<int>(std::ceil(layout.height / spacing)) + 1;
  std::vector<std::vector<Eigen::Vector2d>> cells(static_cast<size_t>(nx) * ny);
  auto cell = [&](double v, int n) {
    // Clamped as a double first: a state far off the board is not cast beyond int.
    return static_cast<int>(std::clamp(std::floor(v / spacing), 0.0, n - 1.0));
  };
  std::vector<ArrowAt> kept;
  for (const ArrowAt& a : arrows) {
    const int cx = cell(a.at.x(), nx), cy = cell(a.at.y(), ny);
    bool near = false;
    for (int y = std::max(0, cy - 1); y <= std::min(ny - 1, cy + 1) && !near; ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(nx - 1, cx + 1) && !near; ++x) {
        for (const Eigen::Vector2d& b : cells[static_cast<size_t>(y) * nx + x]) {
          if ((b - a.at).norm() < spacing) {
            near = true;
            break;
          }
        }
      }
    }
    if (near) continue;
    cells[static_cast<size_t>(cy) * nx + cx].push_back(a.at);
    kept.push_back(a);
  }
  return kept;
}

// The largest finite force among `arrows` (N); 0 when none is.
double LargestForce(const std::vector<ArrowAt>& arrows) {
  double m = 0;
  for (const ArrowAt& a : arrows) {
    const double n = a.force.norm();
    if (std::isfinite(n)) m = std::max(m, n);
  }
  return m;
}

// The arrows' scale: m per N, so that `largest` N is drawn longest_arrow_m long.
double ArrowScale(double largest, const RenderOptions& o) {
  return largest > 0 ? o.longest_arrow_m / largest : 0;
}

// "arrow: 0.007 N = 12 mm"; "no action to draw" for none.
std::string ScaleText(double largest, const RenderOptions& o) {
  if (!(largest > 0)) return "all actions are zero";
  return "arrow: " + Format("%.3g", largest) + " N = " + Format("%.0f", o.longest_arrow_m * 1000) +
         " mm";
}

// "one arrow per 6 mm: 412 of 7804 states" or "an arrow at every state".
std::string ThinningText(size_t drawn, size_t states, const RenderOptions& o, const char* what) {
  if (drawn == states) return std::string("an arrow at every ") + what;
  return "arrows thinned to one per " + Format("%.0f", o.arrow_spacing_m * 1000) +
         " mm: " + std::to_string(drawn) + " of " + std::to_string(states) + " " + what + "s";
}

// The position of segment `id` (trajectory id << 32 | step) in `library`, if it has it.
bool SegmentPosition(const records::LibraryFile& library, uint64_t id, Eigen::Vector2d* xy) {
  const uint64_t traj = SegmentTrajectory(id), step = SegmentIndex(id);
  for (const records::Trajectory& t : library.trajectories()) {
    if (t.id() != traj || t.state_dim() != 4) continue;
    if (4 * step + 1 >= static_cast<uint64_t>(t.states_size())) return false;
    *xy = {t.states(static_cast<int>(4 * step)), t.states(static_cast<int>(4 * step + 1))};
    return true;
  }
  return false;
}

// ---- Legend symbols, in pixels. ----

void LineSymbol(cairo_t* cr, double x, double y, const Rgb& c, double alpha, double width) {
  SetColour(cr, c, alpha);
  cairo_set_line_width(cr, width);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_move_to(cr, x - 10, y + 3);
  cairo_line_to(cr, x, y - 3);
  cairo_line_to(cr, x + 10, y + 1);
  cairo_stroke(cr);
}

void ArrowSymbol(cairo_t* cr, double x, double y, const Rgb& c) {
  SetColour(cr, c);
  cairo_set_line_width(cr, 1.5);
  cairo_move_to(cr, x - 10, y + 4);
  cairo_line_to(cr, x + 10, y - 4);
  cairo_move_to(cr, x + 3.3, y - 5.0);
  cairo_line_to(cr, x + 10, y - 4);
  cairo_line_to(cr, x + 5.7, y + 1.2);
  cairo_stroke(cr);
}

LegendItem WallItem() {
  return {[](cairo_t* cr, double x, double y) {
            SetColour(cr, kWall);
            cairo_set_line_width(cr, 6);
            cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
            cairo_move_to(cr, x - 9, y);
            cairo_line_to(cr, x + 9, y);
            cairo_stroke(cr);
          },
          "wall"};
}

std::vector<LegendItem> BoardItems(size_t holes) {
  return {WallItem(),
          {[](cairo_t* cr, double x, double y) {
             SetColour(cr, kHole);
             Disc(cr, {x, y}, 6);
             cairo_fill(cr);
           },
           "hole (" + std::to_string(holes) + ")"},
          {[](cairo_t* cr, double x, double y) {
             SetColour(cr, kGoal, 0.7);
             Disc(cr, {x, y}, 7);
             cairo_fill(cr);
           },
           "goal zone"},
          {[](cairo_t* cr, double x, double y) {
             StartMark(cr, {x, y}, 5, 0.75);
           },
           "start"}};
}

// The picture of the board for `path`: the title line, the board drawn by `draw` in board
// coordinates clipped to the board, and `legend` below it.
template <typename DrawFn>
Status WriteBoardPicture(const maze::Layout& layout, const std::string& path,
                         const std::string& title, const std::vector<LegendItem>& legend,
                         const RenderOptions& o, DrawFn draw) {
  const double board_w = layout.width * o.pixels_per_metre;
  const double board_h = layout.height * o.pixels_per_metre;
  const double w = board_w + 2 * kSide;
  const int rows = LegendRows(legend, kSide, w - kSide);
  const double legend_top = kBoardTop + board_h + kLegendGap;
  const double h = legend_top + LegendHeight(rows) + kBottom;
  return WritePicture(path, w, h, [&](cairo_t* cr) {
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, kTitleFont);
    cairo_text_extents_t e;
    cairo_text_extents(cr, PictureText(title).c_str(), &e);
    if (e.x_advance > w - 2 * kSide) {  // shrunk to fit the width
      cairo_set_font_size(cr,
                          std::max(8.0, kTitleFont * (w - 2 * kSide) / std::max(1.0, e.x_advance)));
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, kSide, 26);
    cairo_show_text(cr, PictureText(title).c_str());
    cairo_save(cr);
    BoardTransform(cr, layout, o);
    cairo_rectangle(cr, 0, 0, layout.width, layout.height);
    cairo_clip(cr);
    draw(cr);
    cairo_restore(cr);
    DrawLegend(cr, legend, kSide, legend_top, w - kSide);
  });
}

Status CheckMazeLibrary(const records::LibraryFile& library) {
  if (library.library().robot() != records::ROBOT_MAZE) {
    return Status::InvalidArgument("only maze libraries can be drawn so far");
  }
  return Status::Ok();
}

// "fell in hole 3 after 4.2 s" and the like: how `trace` ended, `hole` the hole's index (-1:
// none found).
std::string EndText(const maze::TrialTrace& trace, int hole) {
  const size_t n = trace.steps.size();
  const std::string when = trace.period_s > 0
                               ? Format("%.1f s", static_cast<double>(n) * trace.period_s)
                               : std::to_string(n) + " steps";
  if (trace.end == "goal") return "goal after " + when;
  if (trace.end == "hole") {
    return (hole >= 0 ? "fell in hole " + std::to_string(hole) : std::string("fell in a hole")) +
           " after " + when;
  }
  if (trace.end == "timeout") return "time-out after " + when;
  return trace.end + " after " + when;
}

// The hole `trace` fell in: the recorded one, else the hole nearest its last state (within
// 3 hole radii); -1 for none.
int EndHole(const maze::Layout& layout, const maze::TrialTrace& trace) {
  if (trace.end != "hole") return -1;
  if (trace.hole >= 0) return trace.hole < static_cast<int>(layout.holes.size()) ? trace.hole : -1;
  const Eigen::Vector2d last(trace.steps.back().state[0], trace.steps.back().state[1]);
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < layout.holes.size(); ++i) {
    const double d = (layout.holes[i].center - last).norm();
    if (d < best_d && d < 3 * layout.holes[i].radius) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

void Ring(cairo_t* cr, const Eigen::Vector2d& c, double r, const Rgb& colour, double width) {
  Disc(cr, c, r);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
  cairo_set_line_width(cr, width * 1.8);
  cairo_stroke_preserve(cr);
  SetColour(cr, colour);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
}

void EndCross(cairo_t* cr, const Eigen::Vector2d& c, double half, double width) {
  for (const double w : {width * 2.2, width}) {
    if (w > width) {
      cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
    } else {
      SetColour(cr, kEnd);
    }
    cairo_set_line_width(cr, w);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_move_to(cr, c.x() - half, c.y() - half);
    cairo_line_to(cr, c.x() + half, c.y() + half);
    cairo_move_to(cr, c.x() - half, c.y() + half);
    cairo_line_to(cr, c.x() + half, c.y() - half);
    cairo_stroke(cr);
  }
}

void StallSquare(cairo_t* cr, const Eigen::Vector2d& c, double half, double width) {
  cairo_rectangle(cr, c.x() - half, c.y() - half, 2 * half, 2 * half);
  SetColour(cr, kStall);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
}

}  // namespace

Eigen::Vector2d MazePicturePixel(const maze::Layout& layout, const Eigen::Vector2d& xy,
                                 const RenderOptions& o) {
  return {kSide + xy.x() * o.pixels_per_metre,
          kBoardTop + (layout.height - xy.y()) * o.pixels_per_metre};
}

Status RenderMazeLibrary(const maze::Layout& layout, const records::LibraryFile& library,
                         const std::string& path, const RenderOptions& o) {
  TRAJLIB_RETURN_IF_ERROR(CheckMazeLibrary(library));
  TRAJLIB_RETURN_IF_ERROR(CheckOptions(o));
  size_t pairs = 0;
  std::vector<ArrowAt> all;
  for (int k = 0; k < library.trajectories_size(); ++k) {
    const records::Trajectory& t = library.trajectories(k);
    if (t.state_dim() != 4 || t.action_dim() != 2) continue;
    const int n = std::min(t.states_size() / 4, t.actions_size() / 2);
    pairs += static_cast<size_t>(n);
    for (int i = 0; i < n; ++i) {
      all.push_back({{t.states(4 * i), t.states(4 * i + 1)},
                     {t.actions(2 * i), t.actions(2 * i + 1)},
                     static_cast<size_t>(k)});
    }
  }
  const std::vector<ArrowAt> arrows = Thin(all, layout, o.arrow_spacing_m);
  const double largest = LargestForce(arrows);
  const double m_per_n = ArrowScale(largest, o);

  std::string title = library.library().name();
  title.append(" on ").append(layout.name).append(": ");
  title.append(std::to_string(library.trajectories_size())).append(" trajectories, ");
  title.append(std::to_string(pairs)).append(" state/action pairs");
  std::vector<LegendItem> legend = BoardItems(layout.holes.size());
  legend.push_back({[](cairo_t* cr, double x, double y) {
                      for (int i = 0; i < 3; ++i) {
                        SetColour(cr, TrajectoryColour(static_cast<size_t>(i)));
                        cairo_set_line_width(cr, 2.5);
                        cairo_move_to(cr, x - 10, y - 4 + 4 * i);
                        cairo_line_to(cr, x + 10, y - 4 + 4 * i);
                        cairo_stroke(cr);
                      }
                    },
                    "trajectory (a colour each)"});
  legend.push_back(
      {[](cairo_t* cr, double x, double y) { ArrowSymbol(cr, x, y, TrajectoryColour(0)); },
       "action (force) in its trajectory's colour"});
  legend.push_back(
      {{}, ScaleText(largest, o) + "; " + ThinningText(arrows.size(), pairs, o, "state"), true});
  return WriteBoardPicture(layout, path, title, legend, o, [&](cairo_t* cr) {
    const double px = 1.0 / o.pixels_per_metre;
    DrawBoard(cr, layout, o, /*start=*/true);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (int k = 0; k < library.trajectories_size(); ++k) {
      const records::Trajectory& t = library.trajectories(k);
      if (t.state_dim() != 4 || t.action_dim() != 2) continue;
      SetColour(cr, TrajectoryColour(static_cast<size_t>(k)), 0.85);
      cairo_set_line_width(cr, 2.0 * px);
      for (int i = 0; i < t.states_size() / 4; ++i) {
        if (i == 0) {
          cairo_move_to(cr, t.states(4 * i), t.states(4 * i + 1));
        } else {
          cairo_line_to(cr, t.states(4 * i), t.states(4 * i + 1));
        }
      }
      cairo_stroke(cr);
    }
    cairo_set_line_width(cr, 1.3 * px);
    for (const ArrowAt& a : arrows) {
      SetColour(cr, TrajectoryColour(a.owner));
      Arrow(cr, a.at, a.force, m_per_n, 7 * px);
    }
  });
}

Status RenderMazeTrace(const maze::Layout& layout, const records::LibraryFile& library,
                       const maze::TrialTrace& trace, const std::string& path,
                       const RenderOptions& o) {
  TRAJLIB_RETURN_IF_ERROR(CheckMazeLibrary(library));
  TRAJLIB_RETURN_IF_ERROR(CheckOptions(o));
  if (trace.steps.empty()) return Status::InvalidArgument("the trace has no steps");
  std::vector<ArrowAt> all;
  for (size_t i = 0; i < trace.steps.size(); ++i) {
    const maze::TraceStep& s = trace.steps[i];
    all.push_back({{s.state[0], s.state[1]}, {s.action[0], s.action[1]}, i});
  }
  const std::vector<ArrowAt> arrows = Thin(all, layout, o.arrow_spacing_m);
  const double largest = LargestForce(arrows);
  const double m_per_n = ArrowScale(largest, o);
  const int hole = EndHole(layout, trace);
  const std::string end = EndText(trace, hole);
  const bool reached = trace.end == "goal";
  const Eigen::Vector2d first(trace.steps.front().state[0], trace.steps.front().state[1]);
  const Eigen::Vector2d last(trace.steps.back().state[0], trace.steps.back().state[1]);

  std::string title = "start " + std::to_string(trace.index) + " on " + layout.name + " with ";
  title.append(library.library().name()).append(" (");
  title.append(std::to_string(library.trajectories_size())).append(" trajectories): ");
  title.append(end);
  if (trace.period_s > 0) title.append(" (" + std::to_string(trace.steps.size()) + " steps)");

  std::vector<LegendItem> legend = BoardItems(layout.holes.size());
  legend.push_back({[](cairo_t* cr, double x, double y) { LineSymbol(cr, x, y, kPath, 1, 2); },
                    "marble's path"});
  legend.push_back({[](cairo_t* cr, double x, double y) { ArrowSymbol(cr, x, y, kAction); },
                    "action used (force)"});
  legend.push_back({[](cairo_t* cr, double x, double y) { LineSymbol(cr, x, y, kAnswer, 1, 1.2); },
                    "to the library state whose action it was"});
  legend.push_back({[](cairo_t* cr, double x, double y) { LineSymbol(cr, x, y, kFaint, 0.5, 1.2); },
                    "library (" + std::to_string(library.trajectories_size()) + " trajectories)"});
  if (!trace.stalls.empty()) {
    legend.push_back(
        {[](cairo_t* cr, double x, double y) {
           StallSquare(cr, {x, y}, 5, 1);
         },
         "stall, growth asked from here (" + std::to_string(trace.stalls.size()) + ")"});
  }
  legend.push_back({[reached, hole](cairo_t* cr, double x, double y) {
                      if (reached) {
                        Ring(cr, {x, y}, 7, kReached, 2.5);
                      } else if (hole >= 0) {
                        SetColour(cr, kHole);
                        Disc(cr, {x, y}, 4.5);
                        cairo_fill(cr);
                        Ring(cr, {x, y}, 7, kEnd, 2.5);
                      } else {
                        EndCross(cr, {x, y}, 5, 2.5);
                      }
                    },
                    end, true});
  legend.push_back(
      {{},
       ScaleText(largest, o) + "; " + ThinningText(arrows.size(), trace.steps.size(), o, "period"),
       true});

  return WriteBoardPicture(layout, path, title, legend, o, [&](cairo_t* cr) {
    const double px = 1.0 / o.pixels_per_metre;
    DrawBoard(cr, layout, o, /*start=*/false);
    // The library, pale: the background of the trial.
    SetColour(cr, kFaint, kFaintAlpha);
    cairo_set_line_width(cr, 1.0 * px);
    for (const records::Trajectory& t : library.trajectories()) {
      if (t.state_dim() != 4) continue;
      for (int i = 0; i < t.states_size() / 4; ++i) {
        if (i == 0) {
          cairo_move_to(cr, t.states(4 * i), t.states(4 * i + 1));
        } else {
          cairo_line_to(cr, t.states(4 * i), t.states(4 * i + 1));
        }
      }
      cairo_stroke(cr);
    }
    // With each drawn arrow, which library state answered: a thin orange line to it.
    SetColour(cr, kAnswer, 0.9);
    cairo_set_line_width(cr, 1.0 * px);
    for (const ArrowAt& a : arrows) {
      Eigen::Vector2d to;
      if (!SegmentPosition(library, trace.steps[a.owner].segment, &to)) continue;
      cairo_move_to(cr, a.at.x(), a.at.y());
      cairo_line_to(cr, to.x(), to.y());
      cairo_stroke(cr);
    }
    // The start under the path and the arrows, which begin there.
    StartMark(cr, first, layout.ball_radius, px);
    // The marble's path, every period.
    SetColour(cr, kPath);
    cairo_set_line_width(cr, 2.0 * px);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (size_t i = 0; i < trace.steps.size(); ++i) {
      const auto& st = trace.steps[i].state;
      if (i == 0) {
        cairo_move_to(cr, st[0], st[1]);
      } else {
        cairo_line_to(cr, st[0], st[1]);
      }
    }
    cairo_stroke(cr);
    SetColour(cr, kAction);
    cairo_set_line_width(cr, 1.3 * px);
    for (const ArrowAt& a : arrows) Arrow(cr, a.at, a.force, m_per_n, 7 * px);
    for (int k : trace.stalls) {
      const auto& st = trace.steps[static_cast<size_t>(k)].state;
      StallSquare(cr, {st[0], st[1]}, 5 * px, 1 * px);
    }
    if (reached) {
      Ring(cr, layout.goal_center, layout.goal_radius + 10 * px, kReached, 3 * px);
    } else if (hole >= 0) {
      const maze::Hole& h = layout.holes[static_cast<size_t>(hole)];
      Ring(cr, h.center, h.radius + 10 * px, kEnd, 3 * px);
    } else {
      EndCross(cr, last, 9 * px, 3 * px);
    }
  });
}

Status RenderLearningCurves(const std::vector<std::vector<bool>>& sequences,
                            const std::string& title, const std::string& path) {
  TRAJLIB_RETURN_IF_ERROR(CheckPictureExtension(path));
  size_t n = 0;
  for (const auto& s : sequences) n = std::max(n, s.size());
  if (n == 0) return Status::InvalidArgument("no starts to draw");
  std::vector<LegendItem> legend;
  for (size_t k = 0; k < sequences.size(); ++k) {
    legend.push_back({[k](cairo_t* cr, double x, double y) {
                        SetColour(cr, TrajectoryColour(k));
                        cairo_set_line_width(cr, 2);
                        cairo_move_to(cr, x - 10, y);
                        cairo_line_to(cr, x + 10, y);
                        cairo_stroke(cr);
                      },
                      "sequence " + std::to_string(k + 1) + " (" +
                          std::to_string(sequences[k].size()) + " starts)"});
  }
  const double w = 720, left = 60, right = 20, top = 52, plot_bottom = 342;
  const int rows = LegendRows(legend, left, w - right);
  const double legend_top = plot_bottom + 50;
  const double h = legend_top + LegendHeight(rows) + kBottom;
  const double pw = w - left - right, ph = plot_bottom - top;
  auto X = [&](double i) { return left + pw * i / std::max<double>(1, n); };
  auto Y = [&](double v) { return top + ph * (1 - v / 10.0); };
  return WritePicture(path, w, h, [&](cairo_t* cr) {
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_set_line_width(cr, 1);
    for (int v = 0; v <= 10; v += 2) {
      cairo_move_to(cr, left, Y(v));
      cairo_line_to(cr, left + pw, Y(v));
    }
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 12);
    for (int v = 0; v <= 10; v += 2) {
      cairo_move_to(cr, left - 22, Y(v) + 4);
      cairo_show_text(cr, std::to_string(v).c_str());
    }
    for (size_t i = 0; i <= n; i += std::max<size_t>(10, n / 10)) {
      cairo_move_to(cr, X(static_cast<double>(i)) - 8, plot_bottom + 18);
      cairo_show_text(cr, std::to_string(i).c_str());
    }
    cairo_move_to(cr, left + pw / 2 - 40, plot_bottom + 38);
    cairo_show_text(cr, "number of starts");
    cairo_move_to(cr, 8, top - 12);
    cairo_show_text(cr, "successes in the last 10 starts");
    cairo_set_font_size(cr, kTitleFont);
    cairo_move_to(cr, 8, 20);
    cairo_show_text(cr, PictureText(title).c_str());
    cairo_set_line_width(cr, 2);
    for (size_t k = 0; k < sequences.size(); ++k) {
      SetColour(cr, TrajectoryColour(k));
      const auto& s = sequences[k];
      int window = 0;
      for (size_t i = 0; i < s.size(); ++i) {
        window += s[i] ? 1 : 0;
        if (i >= 10) window -= s[i - 10] ? 1 : 0;
        if (i + 1 < 10) continue;  // the first full window ends at start 10
        const double x = X(static_cast<double>(i + 1)), y = Y(window);
        if (i + 1 == 10) {
          cairo_move_to(cr, x, y);
        } else {
          cairo_line_to(cr, x, y);
        }
      }
      cairo_stroke(cr);
    }
    DrawLegend(cr, legend, left, legend_top, w - right);
  });
}

}  // namespace trajlib::cli
