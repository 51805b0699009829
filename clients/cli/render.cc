// Pictures of maze libraries with Cairo.
#include "clients/cli/render.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "clients/cli/picture.h"
#include "idl/segment_id.h"

namespace trajlib::cli {
namespace {

// Distinct, readable colours for successive trajectories.
void TrajectoryColour(cairo_t* cr, int i) {
  static const double kColours[][3] = {{0.85, 0.10, 0.10}, {0.10, 0.35, 0.85}, {0.05, 0.55, 0.20},
                                       {0.60, 0.20, 0.70}, {0.90, 0.50, 0.00}, {0.00, 0.60, 0.60},
                                       {0.55, 0.35, 0.15}, {0.85, 0.20, 0.55}};
  const double* c = kColours[i % 8];
  cairo_set_source_rgb(cr, c[0], c[1], c[2]);
}

// Board coordinates from here on: metres, y up, the board's lower-left corner at `margin` px.
void BoardTransform(cairo_t* cr, const maze::Layout& layout, const RenderOptions& o,
                    double margin) {
  cairo_translate(cr, margin, margin + layout.height * o.pixels_per_metre);
  cairo_scale(cr, o.pixels_per_metre, -o.pixels_per_metre);
}

void DrawBoard(cairo_t* cr, const maze::Layout& layout) {
  cairo_set_source_rgb(cr, 0.93, 0.85, 0.68);  // wood
  cairo_rectangle(cr, 0, 0, layout.width, layout.height);
  cairo_fill(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_source_rgb(cr, 0.35, 0.22, 0.10);
  cairo_set_line_width(cr, 2 * layout.wall_radius);
  for (const maze::Wall& w : layout.walls) {
    cairo_move_to(cr, w.a.x(), w.a.y());
    cairo_line_to(cr, w.b.x(), w.b.y());
    cairo_stroke(cr);
  }
  cairo_rectangle(cr, 0, 0, layout.width, layout.height);
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0.05, 0.05, 0.05);
  for (const maze::Hole& h : layout.holes) {
    cairo_arc(cr, h.center.x(), h.center.y(), h.radius, 0, 2 * M_PI);
    cairo_fill(cr);
  }
  cairo_set_source_rgba(cr, 0.1, 0.7, 0.2, 0.7);
  cairo_arc(cr, layout.goal_center.x(), layout.goal_center.y(), layout.goal_radius, 0, 2 * M_PI);
  cairo_fill(cr);
  cairo_set_source_rgba(cr, 0.1, 0.2, 0.9, 0.8);
  cairo_arc(cr, layout.start.x(), layout.start.y(), layout.ball_radius, 0, 2 * M_PI);
  cairo_fill(cr);
}

// An action arrow from (x, y): the force (fx, fy) scaled to metres; stroked in the current
// source and line width.
void Arrow(cairo_t* cr, double x, double y, double fx, double fy, const RenderOptions& o) {
  const double ax = fx * o.metres_per_newton, ay = fy * o.metres_per_newton;
  const double len = std::hypot(ax, ay);
  if (len == 0) return;
  cairo_move_to(cr, x, y);
  cairo_line_to(cr, x + ax, y + ay);
  const double hx = -ax / len * 0.0025, hy = -ay / len * 0.0025;
  cairo_move_to(cr, x + ax, y + ay);
  cairo_line_to(cr, x + ax + hx * 0.9 - hy * 0.5, y + ay + hy * 0.9 + hx * 0.5);
  cairo_move_to(cr, x + ax, y + ay);
  cairo_line_to(cr, x + ax + hx * 0.9 + hy * 0.5, y + ay + hy * 0.9 - hx * 0.5);
  cairo_stroke(cr);
}

// The library's trajectories: coloured with their action arrows, or (faded) thin grey paths
// only, as the backdrop of a trace.
void DrawTrajectories(cairo_t* cr, const records::LibraryFile& library, const RenderOptions& o,
                      bool faded) {
  const double thin = 1.0 / o.pixels_per_metre;
  for (int k = 0; k < library.trajectories_size(); ++k) {
    const records::Trajectory& t = library.trajectories(k);
    if (t.state_dim() != 4 || t.action_dim() != 2) continue;
    const int n = t.states_size() / 4;
    if (faded) {
      cairo_set_source_rgba(cr, 0.3, 0.3, 0.3, 0.35);
      cairo_set_line_width(cr, 1.0 * thin);
    } else {
      TrajectoryColour(cr, k);
      cairo_set_line_width(cr, 2.5 * thin);
    }
    for (int i = 0; i < n; ++i) {
      const double x = t.states(4 * i), y = t.states(4 * i + 1);
      if (i == 0) {
        cairo_move_to(cr, x, y);
      } else {
        cairo_line_to(cr, x, y);
      }
    }
    cairo_stroke(cr);
    if (faded) continue;
    cairo_set_line_width(cr, 1.2 * thin);
    for (int i = 0; i < n; i += std::max(1, o.arrow_every)) {
      Arrow(cr, t.states(4 * i), t.states(4 * i + 1), t.actions(2 * i), t.actions(2 * i + 1), o);
    }
  }
}

// The position of segment `id` (trajectory id << 32 | step) in `library`, if it has it.
bool SegmentPosition(const records::LibraryFile& library, uint64_t id, double* x, double* y) {
  const uint64_t traj = SegmentTrajectory(id), step = SegmentIndex(id);
  for (const records::Trajectory& t : library.trajectories()) {
    if (t.id() != traj || t.state_dim() != 4) continue;
    if (4 * step + 1 >= static_cast<uint64_t>(t.states_size())) return false;
    *x = t.states(static_cast<int>(4 * step));
    *y = t.states(static_cast<int>(4 * step + 1));
    return true;
  }
  return false;
}

// The board picture for `path`: `caption` at the bottom, `draw` called in board coordinates.
template <typename DrawFn>
Status WriteBoardPicture(const maze::Layout& layout, const std::string& path,
                         const std::string& caption, const RenderOptions& o, DrawFn draw) {
  const double margin = 20;
  const double w = layout.width * o.pixels_per_metre + 2 * margin;
  const double h = layout.height * o.pixels_per_metre + 2 * margin + 24;
  return WritePicture(path, w, h, [&](cairo_t* cr) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 14);
    cairo_move_to(cr, margin, h - 10);
    cairo_show_text(cr, caption.c_str());
    cairo_save(cr);
    BoardTransform(cr, layout, o, margin);
    draw(cr);
    cairo_restore(cr);
  });
}

}  // namespace

Status RenderMazeLibrary(const maze::Layout& layout, const records::LibraryFile& library,
                         const std::string& path, const RenderOptions& o) {
  if (library.library().robot() != records::ROBOT_MAZE) {
    return Status::InvalidArgument("only maze libraries can be drawn so far");
  }
  size_t pairs = 0;
  for (const auto& t : library.trajectories()) pairs += t.states_size() / 4;
  std::string caption = library.library().name();
  caption.append(" on ").append(layout.name).append(": ");
  caption.append(std::to_string(library.trajectories_size())).append(" trajectories, ");
  caption.append(std::to_string(pairs)).append(" state/action pairs");
  return WriteBoardPicture(layout, path, caption, o, [&](cairo_t* cr) {
    DrawBoard(cr, layout);
    DrawTrajectories(cr, library, o, /*faded=*/false);
  });
}

Status RenderMazeTrace(const maze::Layout& layout, const records::LibraryFile& library,
                       const maze::TrialTrace& trace, const std::string& path,
                       const RenderOptions& o) {
  if (library.library().robot() != records::ROBOT_MAZE) {
    return Status::InvalidArgument("only maze libraries can be drawn so far");
  }
  if (trace.steps.empty()) return Status::InvalidArgument("the trace has no steps");
  std::string caption = "start " + std::to_string(trace.index);
  caption.append(" (").append(trace.end).append(", ");
  caption.append(std::to_string(trace.steps.size())).append(" steps) with ");
  caption.append(library.library().name()).append(": ");
  caption.append(std::to_string(library.trajectories_size())).append(" trajectories");
  return WriteBoardPicture(layout, path, caption, o, [&](cairo_t* cr) {
    const double thin = 1.0 / o.pixels_per_metre;
    DrawBoard(cr, layout);
    DrawTrajectories(cr, library, o, /*faded=*/true);
    // Which library state answered: a thin orange line from the marble to it.
    cairo_set_source_rgba(cr, 0.95, 0.55, 0.0, 0.8);
    cairo_set_line_width(cr, 1.0 * thin);
    for (const maze::TraceStep& s : trace.steps) {
      double x = 0, y = 0;
      if (!SegmentPosition(library, s.segment, &x, &y)) continue;
      cairo_move_to(cr, s.state[0], s.state[1]);
      cairo_line_to(cr, x, y);
      cairo_stroke(cr);
    }
    // The marble's path, and the action used in every period.
    cairo_set_source_rgb(cr, 0.1, 0.25, 0.85);
    cairo_set_line_width(cr, 2.0 * thin);
    for (size_t i = 0; i < trace.steps.size(); ++i) {
      const auto& st = trace.steps[i].state;
      if (i == 0) {
        cairo_move_to(cr, st[0], st[1]);
      } else {
        cairo_line_to(cr, st[0], st[1]);
      }
    }
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.8, 0.05, 0.05);
    cairo_set_line_width(cr, 1.0 * thin);
    for (const maze::TraceStep& s : trace.steps) {
      Arrow(cr, s.state[0], s.state[1], s.action[0], s.action[1], o);
    }
  });
}

Status RenderLearningCurves(const std::vector<std::vector<bool>>& sequences,
                            const std::string& title, const std::string& path) {
  const bool png = EndsWith(path, ".png"), svg = EndsWith(path, ".svg");
  if (!png && !svg) return Status::InvalidArgument("'" + path + "': write .png or .svg");
  size_t n = 0;
  for (const auto& s : sequences) n = std::max(n, s.size());
  if (n == 0) return Status::InvalidArgument("no starts to draw");
  const double w = 720, h = 380, left = 60, right = 20, top = 40, bottom = 50;
  cairo_surface_t* surface =
      png ? cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(w),
                                       static_cast<int>(h))
          : cairo_svg_surface_create(path.c_str(), w, h);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> guard(surface,
                                                                           &cairo_surface_destroy);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    return Status::Io("cannot create '" + path + "'");
  }
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const double pw = w - left - right, ph = h - top - bottom;
  auto X = [&](double i) { return left + pw * i / std::max<double>(1, n); };
  auto Y = [&](double v) { return top + ph * (1 - v / 10.0); };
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
    cairo_move_to(cr, X(static_cast<double>(i)) - 8, h - bottom + 18);
    cairo_show_text(cr, std::to_string(i).c_str());
  }
  cairo_move_to(cr, left + pw / 2 - 40, h - 12);
  cairo_show_text(cr, "number of starts");
  cairo_move_to(cr, 8, top - 12);
  cairo_show_text(cr, "successes in the last 10 starts");
  cairo_set_font_size(cr, 14);
  cairo_move_to(cr, left + 150, 20);
  cairo_show_text(cr, title.c_str());
  cairo_set_line_width(cr, 2);
  for (size_t k = 0; k < sequences.size(); ++k) {
    TrajectoryColour(cr, static_cast<int>(k));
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
  cairo_destroy(cr);
  cairo_surface_flush(surface);
  if (png && cairo_surface_write_to_png(surface, path.c_str()) != CAIRO_STATUS_SUCCESS) {
    return Status::Io("cannot write '" + path + "'");
  }
  cairo_surface_finish(surface);
  return Status::Ok();
}

}  // namespace trajlib::cli
