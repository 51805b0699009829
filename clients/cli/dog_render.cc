// Pictures of LittleDog terrains, step libraries and runs with Cairo (see dog_render.h).
#include "clients/cli/dog_render.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "clients/cli/legend.h"
#include "clients/cli/picture.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "idl/plural.h"

namespace trajlib::cli {
namespace {

// Layout, in pixels.
constexpr double kMapLeft = 52;       // room for the y tick labels
constexpr double kMapTop = 40;        // below the title line
constexpr double kMargin = 16;        // right and bottom
constexpr double kBarGap = 18;        // map to colour bar
constexpr double kBarWidth = 14;      // colour bar
constexpr double kBarLabels = 64;     // "-12.5 mm" to the right of the bar
constexpr double kMinBarHeight = 80;  // the colour bar of a narrow terrain is taller than it
constexpr double kTickRow = 26;       // x tick labels below the map
constexpr double kMinWidth = 440;
constexpr double kMaxPixels = 16000;  // a generous bound well inside Cairo's 32767
constexpr double kTitleFont = 14, kSmallFont = 11;

struct Rgb {
  double r, g, b;
};

// Red FL, green FR, yellow HL, blue HR: saturated, so that they stand out on the muted ramp.
constexpr std::array<Rgb, dog::kNumLegs> kLegColours = {
    {{0.90, 0.08, 0.08}, {0.00, 0.70, 0.12}, {1.00, 0.84, 0.00}, {0.08, 0.30, 0.98}}};
constexpr Rgb kGoalColour = {0.05, 0.55, 0.20};
constexpr Rgb kPlannedColour = {0.80, 0.00, 0.80};
// The trunk path of demonstrated steps: cyan, apart from the leg colours and the run's black.
constexpr Rgb kTrunkColour = {0.00, 0.80, 0.90};
// A transferred library's source libraries, in order of first appearance (then repeating): eight
// hues apart from each other and from the terrain ramp; planner filler steps in kPlannedColour.
constexpr std::array<Rgb, 8> kSourceColours = {{{0.12, 0.47, 0.71},
                                                {1.00, 0.50, 0.05},
                                                {0.17, 0.63, 0.17},
                                                {0.84, 0.15, 0.16},
                                                {0.58, 0.40, 0.74},
                                                {0.00, 0.75, 0.80},
                                                {0.89, 0.47, 0.76},
                                                {0.74, 0.74, 0.13}}};

void SetColour(cairo_t* cr, const Rgb& c, double alpha = 1) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}

// The height ramp, low to high: light grey ground, tan, brown. Muted and without red, green,
// yellow or blue hues, so the leg colours read on it; hill shading darkens it further.
Rgb Ramp(double t) {
  static constexpr Rgb kStops[] = {
      {0.93, 0.93, 0.90}, {0.82, 0.76, 0.62}, {0.64, 0.50, 0.35}, {0.42, 0.29, 0.19}};
  const double s = std::clamp(t, 0.0, 1.0) * 3;
  const int i = std::min(2, static_cast<int>(s));
  const double f = s - i;
  const Rgb& a = kStops[i];
  const Rgb& b = kStops[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

uint32_t Byte(double v) {
  return static_cast<uint32_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255));
}

// World (m) to picture (px): the map's top-left corner is (x_min, y_max).
struct Frame {
  double x_min = 0, y_max = 0, ppm = 0;
  double width = 0, height = 0;  // of the map, px
  Eigen::Vector2d Px(double x, double y) const {
    return {kMapLeft + (x - x_min) * ppm, kMapTop + (y_max - y) * ppm};
  }
};

Frame MakeFrame(const dog::Heightmap& t, const DogPictureOptions& o) {
  Frame f;
  f.x_min = t.x0() - t.resolution() / 2;
  f.y_max = t.y_max() + t.resolution() / 2;
  f.ppm = o.pixels_per_metre;
  f.width = t.nx() * t.resolution() * o.pixels_per_metre;
  f.height = t.ny() * t.resolution() * o.pixels_per_metre;
  return f;
}

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;

// One pixel per node, row 0 the largest y: the ramp colour of the node's height, times a
// Lambert shade of its normal lit from the upper left (azimuth 135° from +x, 45° up) and
// scaled so that level ground keeps its ramp colour.
Surface ShadedRelief(const dog::Heightmap& t) {
  Surface img(cairo_image_surface_create(CAIRO_FORMAT_RGB24, t.nx(), t.ny()),
              &cairo_surface_destroy);
  if (cairo_surface_status(img.get()) != CAIRO_STATUS_SUCCESS) return img;
  cairo_surface_flush(img.get());
  unsigned char* data = cairo_image_surface_get_data(img.get());
  const int stride = cairo_image_surface_get_stride(img.get());
  const double lo = t.MinHeight(), range = t.MaxHeight() - lo;
  const Eigen::Vector3d light = Eigen::Vector3d(-1, 1, std::sqrt(2.0)).normalized();
  for (int iy = 0; iy < t.ny(); ++iy) {
    auto* row = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(t.ny() - 1 - iy) * stride);
    for (int ix = 0; ix < t.nx(); ++ix) {
      const Eigen::Vector2d p = t.NodePosition(ix, iy);
      const Rgb c = Ramp(range > 1e-9 ? (t.at(ix, iy) - lo) / range : 0.0);
      const double lambert = std::max(0.0, t.Normal(p.x(), p.y()).dot(light));
      const double shade = 0.35 + 0.65 * lambert / light.z();
      row[ix] = Byte(c.r * shade) << 16 | Byte(c.g * shade) << 8 | Byte(c.b * shade);
    }
  }
  cairo_surface_mark_dirty(img.get());
  return img;
}

// ---- Marks, in pixels; the legend draws them with the same functions. ----

// A foot cross on `c`: "+" or, `turned`, "×"; each arm `half` px from the centre, in the
// leg's colour over a dark outline so that it reads on light and dark ground alike.
void Cross(cairo_t* cr, const Eigen::Vector2d& c, double half, bool turned, const Rgb& colour) {
  const double a = turned ? half * M_SQRT1_2 : half;
  auto path = [&] {
    if (turned) {
      cairo_move_to(cr, c.x() - a, c.y() - a);
      cairo_line_to(cr, c.x() + a, c.y() + a);
      cairo_move_to(cr, c.x() - a, c.y() + a);
      cairo_line_to(cr, c.x() + a, c.y() - a);
    } else {
      cairo_move_to(cr, c.x() - a, c.y());
      cairo_line_to(cr, c.x() + a, c.y());
      cairo_move_to(cr, c.x(), c.y() - a);
      cairo_line_to(cr, c.x(), c.y() + a);
    }
  };
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_source_rgba(cr, 0.08, 0.08, 0.08, 0.85);
  cairo_set_line_width(cr, 4.2);
  path();
  cairo_stroke(cr);
  SetColour(cr, colour);
  cairo_set_line_width(cr, 2.2);
  path();
  cairo_stroke(cr);
}

void SlowedRing(cairo_t* cr, const Eigen::Vector2d& c, double half) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.4);
  cairo_new_sub_path(cr);
  cairo_arc(cr, c.x(), c.y(), half + 3.5, 0, 2 * M_PI);
  cairo_stroke(cr);
}

void PlannedBox(cairo_t* cr, const Eigen::Vector2d& c, double half) {
  const double s = half + 6;
  SetColour(cr, kPlannedColour);
  cairo_set_line_width(cr, 1.6);
  cairo_rectangle(cr, c.x() - s, c.y() - s, 2 * s, 2 * s);
  cairo_stroke(cr);
}

// The start: a white disc with a black rim and a line along the heading (yaw from +x).
void StartMark(cairo_t* cr, const Eigen::Vector2d& c, double yaw) {
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 2);
  cairo_move_to(cr, c.x(), c.y());
  cairo_line_to(cr, c.x() + 14 * std::cos(yaw), c.y() - 14 * std::sin(yaw));
  cairo_stroke(cr);
  cairo_new_sub_path(cr);
  cairo_arc(cr, c.x(), c.y(), 5, 0, 2 * M_PI);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.5);
  cairo_stroke(cr);
}

void GoalMark(cairo_t* cr, const Eigen::Vector2d& c, double radius_px) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, c.x(), c.y(), std::max(3.0, radius_px), 0, 2 * M_PI);
  SetColour(cr, kGoalColour, 0.18);
  cairo_fill_preserve(cr);
  SetColour(cr, kGoalColour);
  cairo_set_line_width(cr, 2);
  cairo_stroke(cr);
}

// Where a run that did not reach its goal ended: a large black "×" over a white halo, twice a
// foot cross's size, so that it reads on any ground and beside the leg crosses.
void EndCross(cairo_t* cr, const Eigen::Vector2d& c, double half) {
  const double a = 2 * half * M_SQRT1_2 + 2;
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (const bool halo : {true, false}) {
    if (halo) {
      cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
    } else {
      cairo_set_source_rgb(cr, 0, 0, 0);
    }
    cairo_set_line_width(cr, halo ? 6.5 : 3);
    cairo_move_to(cr, c.x() - a, c.y() - a);
    cairo_line_to(cr, c.x() + a, c.y() + a);
    cairo_move_to(cr, c.x() - a, c.y() + a);
    cairo_line_to(cr, c.x() + a, c.y() - a);
    cairo_stroke(cr);
  }
}

void CentroidStyle(cairo_t* cr) {
  cairo_set_source_rgba(cr, 0.10, 0.10, 0.10, 0.45);
  cairo_set_line_width(cr, 1.3);
}

// The path of the centroid of the four feet of a step trajectory (12 foot coordinates per
// state), as one open line in the current source and width.
void CentroidTrace(cairo_t* cr, const records::Trajectory& t, const Frame& f) {
  for (int i = 0; i < t.states_size() / 12; ++i) {
    double cx = 0, cy = 0;
    for (int leg = 0; leg < dog::kNumLegs; ++leg) {
      cx += t.states(12 * i + 3 * leg) / dog::kNumLegs;
      cy += t.states(12 * i + 3 * leg + 1) / dog::kNumLegs;
    }
    const Eigen::Vector2d p = f.Px(cx, cy);
    if (i == 0) {
      cairo_move_to(cr, p.x(), p.y());
    } else {
      cairo_line_to(cr, p.x(), p.y());
    }
  }
  cairo_stroke(cr);
}

void BodyPathStyle(cairo_t* cr) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.8);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
}

// A demonstrated step's start foothold: a ring in the leg's colour over a dark outline, wider
// than the end dot so that a foot that did not move shows both.
void StartRing(cairo_t* cr, const Eigen::Vector2d& c, double half, const Rgb& colour) {
  const double r = std::max(3.0, 0.8 * half);
  for (const bool outline : {true, false}) {
    cairo_new_sub_path(cr);
    cairo_arc(cr, c.x(), c.y(), r, 0, 2 * M_PI);
    if (outline) {
      cairo_set_source_rgba(cr, 0.08, 0.08, 0.08, 0.85);
    } else {
      SetColour(cr, colour);
    }
    cairo_set_line_width(cr, outline ? 3.4 : 1.6);
    cairo_stroke(cr);
  }
}

// A demonstrated step's end foothold: a disc in the leg's colour with a dark rim.
void EndDot(cairo_t* cr, const Eigen::Vector2d& c, double half, const Rgb& colour) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, c.x(), c.y(), std::max(1.8, 0.4 * half), 0, 2 * M_PI);
  SetColour(cr, colour);
  cairo_fill_preserve(cr);
  cairo_set_source_rgba(cr, 0.08, 0.08, 0.08, 0.85);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
}

// The trunk path of demonstrated steps (the path itself is set by the caller): cyan over a dark
// outline. Strokes the current path twice and clears it.
void StrokeTrunkPath(cairo_t* cr) {
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_source_rgba(cr, 0.08, 0.08, 0.08, 0.7);
  cairo_set_line_width(cr, 4.5);
  cairo_stroke_preserve(cr);
  SetColour(cr, kTrunkColour);
  cairo_set_line_width(cr, 2.5);
  cairo_stroke(cr);
}

// A foot or trunk trace of a transferred step (the path itself is set by the caller): `colour`
// over a thin dark outline. Strokes the current path twice and clears it.
void StrokeTrace(cairo_t* cr, const Rgb& colour, double width) {
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_source_rgba(cr, 0.08, 0.08, 0.08, 0.55);
  cairo_set_line_width(cr, width + 1.6);
  cairo_stroke_preserve(cr);
  SetColour(cr, colour);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
}

// ---- Validation. ----

// The demonstrated steps of each library trajectory, in trajectory order: empty for a
// trajectory of planner steps (one without behaviours).
using DemonstratedSteps = std::vector<std::vector<dog::BehaviourStep>>;

Status ValidateLibrary(const records::LibraryFile& lib, DemonstratedSteps* demonstrated) {
  const records::Library& l = lib.library();
  demonstrated->assign(static_cast<size_t>(lib.trajectories_size()), {});
  if (l.robot() != records::ROBOT_DOG || l.state_dim() != 12 || l.action_dim() != 4) {
    std::string m("library '");
    m.append(l.name()).append(
        "' is not a dog step or behaviour library (robot dog, state_dim 12, action_dim 4;");
    m.append(" it has state_dim ").append(std::to_string(l.state_dim()));
    m.append(", action_dim ").append(std::to_string(l.action_dim())).append(")");
    return Status::InvalidArgument(std::move(m));
  }
  for (int k = 0; k < lib.trajectories_size(); ++k) {
    const records::Trajectory& t = lib.trajectories(k);
    std::string at("library '");
    at.append(l.name()).append("' trajectory ").append(std::to_string(k));
    at.append(" (id ").append(std::to_string(t.id())).append(")");
    if (t.behaviours_size() > 0) {
      // Demonstrated steps: checked, rows and all, as the store keeps them.
      StatusOr<std::vector<dog::BehaviourStep>> steps = dog::TrajectoryBehaviours(t);
      if (!steps.ok()) return steps.status().WithContext(at);
      (*demonstrated)[static_cast<size_t>(k)] = std::move(steps).value();
      continue;
    }
    const int n = t.states_size() / 12;
    if (t.state_dim() != 12 || t.action_dim() != 4 || t.states_size() != 12 * n ||
        t.actions_size() != 4 * n) {
      return Status::InvalidArgument(at + ": not 12 state and 4 action numbers per step");
    }
    for (double v : t.states()) {
      if (!std::isfinite(v)) return Status::InvalidArgument(at + ": a state is not finite");
    }
    for (int i = 0; i < n; ++i) {
      const double leg = t.actions(4 * i);
      if (!(leg >= 0 && leg <= 3 && leg == std::floor(leg))) {
        return Status::InvalidArgument(at + " step " + std::to_string(i) +
                                       ": the leg index is not 0..3 (FL FR HL HR)");
      }
      for (int j = 1; j < 4; ++j) {
        if (!std::isfinite(t.actions(4 * i + j))) {
          return Status::InvalidArgument(at + " step " + std::to_string(i) +
                                         ": the target is not finite");
        }
      }
    }
  }
  return Status::Ok();
}

Status ValidateRun(const dog::DogRunTrace& run) {
  if (!run.start.allFinite()) return Status::InvalidArgument("run: the start is not finite");
  for (size_t i = 0; i < run.body.size(); ++i) {
    if (!run.body[i].position.allFinite()) {
      return Status::InvalidArgument("run: body[" + std::to_string(i) + "] is not finite");
    }
  }
  for (size_t i = 0; i < run.steps.size(); ++i) {
    const dog::DogRunTrace::TakenStep& s = run.steps[i];
    if (static_cast<int>(s.leg) < 0 || static_cast<int>(s.leg) >= dog::kNumLegs) {
      return Status::InvalidArgument("run: steps[" + std::to_string(i) +
                                     "].leg is not 0..3 (FL FR HL HR)");
    }
    if (!s.landed.allFinite()) {
      return Status::InvalidArgument("run: steps[" + std::to_string(i) + "].landed is not finite");
    }
  }
  return Status::Ok();
}

// ---- Text. ----

void Font(cairo_t* cr, double size) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double TextWidth(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, PictureText(s).c_str(), &e);
  return e.x_advance;
}

void Text(cairo_t* cr, double x, double y, const std::string& s) {
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, PictureText(s).c_str());
}

std::string Format(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v + 0.0);  // + 0.0: no "-0"
  return buf;
}

// Where `run` ended: its recorded end position, else (an older trace) its last body sample,
// else its start.
Eigen::Vector3d EndPosition(const dog::DogRunTrace& run) {
  if (run.end_position.has_value()) return *run.end_position;
  if (!run.body.empty()) return run.body.back().position;
  return {run.start.x(), run.start.y(), 0};
}

// How `run` ended, in a few words: "reached the goal", "fell", "no plan", "time limit
// reached", ...
std::string ShortEnd(const dog::DogRunTrace& run) {
  const std::string& end = run.end;
  if (run.reached) return "reached the goal";
  if (end == "fell" || (end.empty() && run.fell)) return "fell";
  if (end.rfind("no-plan", 0) == 0) return "no plan";
  if (end == "step-timeout") return "a step did not finish";
  if (end == "step-limit") return "step limit reached";
  if (end == "time-limit") return "time limit reached";
  if (end.empty()) return "stopped short of the goal";
  return end.substr(0, end.find(':'));
}

// Where and why `run` stopped short of its goal: "fell at x = 0.82 m (y = 0.03 m) after
// 12.3 s"; `*reason` gets the planner's words after "no-plan: ", if any.
std::string EndLabel(const dog::DogRunTrace& run, std::string* reason) {
  const Eigen::Vector3d p = EndPosition(run);
  std::string label = ShortEnd(run) + " at x = " + Format("%.2f", p.x()) +
                      " m (y = " + Format("%.2f", p.y()) + " m) after " +
                      Format("%.1f", run.execution_time_s) + " s";
  reason->clear();
  const size_t colon = run.end.find(':');
  if (colon != std::string::npos) {
    *reason = run.end.substr(colon + 1);
    while (!reason->empty() && reason->front() == ' ') reason->erase(0, 1);
  }
  if (!reason->empty()) label.append(":");
  return label;
}

// The title line: `title`, then what the library holds, then how the run went.
std::string TitleLine(const std::string& title, const records::LibraryFile* library,
                      const DemonstratedSteps& demonstrated, const dog::DogRunTrace* run) {
  std::vector<std::string> parts;
  if (!title.empty()) parts.push_back(title);
  if (library != nullptr) {
    size_t plans = 0, steps = 0, demos = 0, demo_steps = 0;
    for (int k = 0; k < library->trajectories_size(); ++k) {
      const size_t n = demonstrated[static_cast<size_t>(k)].size();
      if (n > 0) {
        ++demos;
        demo_steps += n;
      } else {
        ++plans;
        steps += static_cast<size_t>(library->trajectories(k).states_size() / 12);
      }
    }
    std::string p("library ");
    p.append(library->library().name().empty() ? "(unnamed)" : library->library().name());
    p.append(":");
    if (demos > 0) {
      p.append(" ").append(Plural(demos, "demonstration")).append(", ");
      p.append(Plural(demo_steps, "demonstrated step"));
    }
    if (plans > 0 || demos == 0) {
      if (demos > 0) p.append(",");
      p.append(" ").append(Plural(plans, "plan")).append(", ");
      p.append(Plural(steps, demos > 0 ? "planner step" : "step"));
    }
    parts.push_back(std::move(p));
  }
  if (run != nullptr) {
    std::string p("run (");
    p.append(run->mode.empty() ? "?" : run->mode).append(", seed ");
    p.append(std::to_string(run->seed)).append("): ");
    p.append(ShortEnd(*run));
    p.append(" after ").append(Format("%.1f", run->execution_time_s)).append(" s, ");
    p.append(std::to_string(run->steps.size())).append(" steps, ");
    p.append(std::to_string(run->plan_seconds.size())).append(" plans");
    parts.push_back(std::move(p));
  }
  std::string line;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) line.append(" | ");
    line.append(parts[i]);
  }
  return line;
}

// ---- Legend. ----

enum class Mark {
  kLegSwatch,
  kPlus,
  kTimes,
  kCentroids,
  kBodyPath,
  kSlowed,
  kPlanned,
  kFootStart,
  kFootEnd,
  kTrunkPath,
  kStart,
  kGoal,
  kEnd,
  kSourceCross,
  kFootTrace,
  kFillerStep,
  kNone
};

struct DogLegendItem {
  Mark mark;
  std::string label;
  Rgb colour{0.45, 0.45, 0.45};
  bool own_row = false;
};

// `planner`, `demonstrated`: the library holds planner steps, demonstrated steps.
std::vector<DogLegendItem> LegendItems(bool planner, bool demonstrated, const dog::DogRunTrace* run,
                                       bool goal) {
  std::vector<DogLegendItem> items;
  if (planner || demonstrated || run) {
    for (dog::Leg leg : dog::kAllLegs) {
      items.push_back({Mark::kLegSwatch, std::string(dog::LegName(leg)), kLegColours[leg]});
    }
  }
  if (planner) {
    items.push_back({Mark::kPlus, std::string(demonstrated ? "step target (planner step)"
                                                           : "step target (library)")});
    items.push_back({Mark::kCentroids, std::string("plan body centroids")});
  }
  if (demonstrated) {
    items.push_back({Mark::kFootStart, std::string("start foothold (demonstrated step)")});
    items.push_back({Mark::kFootEnd, std::string("end foothold (demonstrated step)")});
    items.push_back({Mark::kTrunkPath, std::string("trunk path (demonstrated)")});
  }
  if (run) {
    items.push_back({Mark::kTimes, std::string("landed foot (run)")});
    items.push_back({Mark::kBodyPath, std::string("body path")});
    items.push_back({Mark::kSlowed, std::string("slowed")});
    items.push_back({Mark::kPlanned, std::string("planned from")});
    items.push_back({Mark::kStart, std::string("start")});
  }
  if (goal) items.push_back({Mark::kGoal, std::string("goal")});
  items.push_back({Mark::kNone, std::string("axes: x right, y up (m)")});
  if (run != nullptr && !run->reached) {
    std::string reason;
    items.push_back({Mark::kEnd, EndLabel(*run, &reason), {0, 0, 0}, true});
    if (!reason.empty()) items.push_back({Mark::kNone, reason, {0, 0, 0}, true});
  }
  return items;
}

void LegendMark(cairo_t* cr, const DogLegendItem& item, const Eigen::Vector2d& c, double half) {
  switch (item.mark) {
    case Mark::kLegSwatch:
      cairo_rectangle(cr, c.x() - 6, c.y() - 6, 12, 12);
      SetColour(cr, item.colour);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      cairo_set_line_width(cr, 1);
      cairo_stroke(cr);
      break;
    case Mark::kPlus:
    case Mark::kTimes:
      Cross(cr, c, half, item.mark == Mark::kTimes, item.colour);
      break;
    case Mark::kCentroids:
    case Mark::kBodyPath:
      if (item.mark == Mark::kCentroids) {
        CentroidStyle(cr);
      } else {
        BodyPathStyle(cr);
      }
      cairo_move_to(cr, c.x() - 10, c.y() + 3);
      cairo_line_to(cr, c.x(), c.y() - 3);
      cairo_line_to(cr, c.x() + 10, c.y() + 1);
      cairo_stroke(cr);
      break;
    case Mark::kSlowed:
      Cross(cr, c, half, true, item.colour);
      SlowedRing(cr, c, half);
      break;
    case Mark::kPlanned:
      Cross(cr, c, half, true, item.colour);
      PlannedBox(cr, c, half);
      break;
    case Mark::kFootStart:
      StartRing(cr, c, half, item.colour);
      break;
    case Mark::kFootEnd:
      EndDot(cr, c, half, item.colour);
      break;
    case Mark::kTrunkPath:
      cairo_move_to(cr, c.x() - 10, c.y() + 3);
      cairo_line_to(cr, c.x(), c.y() - 3);
      cairo_line_to(cr, c.x() + 10, c.y() + 1);
      StrokeTrunkPath(cr);
      break;
    case Mark::kStart:
      StartMark(cr, {c.x() - 4, c.y()}, 0);
      break;
    case Mark::kGoal:
      GoalMark(cr, c, 7);
      break;
    case Mark::kEnd:
      EndCross(cr, c, std::min(half, 4.0));
      break;
    case Mark::kSourceCross:
      Cross(cr, c, half, false, item.colour);
      break;
    case Mark::kFootTrace:
      cairo_move_to(cr, c.x() - 10, c.y() + 4);
      cairo_curve_to(cr, c.x() - 4, c.y() - 8, c.x() + 4, c.y() - 8, c.x() + 10, c.y() + 4);
      StrokeTrace(cr, item.colour, 1.6);
      break;
    case Mark::kFillerStep:
      Cross(cr, c, half, true, kPlannedColour);
      break;
    case Mark::kNone:
      break;
  }
}

// ---- The map. ----

void DrawTerrain(cairo_t* cr, const dog::Heightmap& t, const Frame& f, cairo_surface_t* relief) {
  cairo_save(cr);
  cairo_rectangle(cr, kMapLeft, kMapTop, f.width, f.height);
  cairo_clip(cr);
  cairo_translate(cr, kMapLeft, kMapTop);
  cairo_scale(cr, f.width / t.nx(), f.height / t.ny());
  cairo_set_source_surface(cr, relief, 0, 0);
  cairo_pattern_set_extend(cairo_get_source(cr), CAIRO_EXTEND_PAD);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_BILINEAR);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, kMapLeft - 0.5, kMapTop - 0.5, f.width + 1, f.height + 1);
  cairo_stroke(cr);
}

// Ticks every 0.05, 0.1, 0.2, 0.5, 1, 2 or 5 m: the finest at least 60 px apart.
void DrawAxes(cairo_t* cr, const dog::Heightmap& t, const Frame& f) {
  double step = 5;
  for (double s : {0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0}) {
    if (s * f.ppm >= 60) {
      step = s;
      break;
    }
  }
  const char* format = step >= 1 ? "%.0f" : step >= 0.1 ? "%.1f" : "%.2f";
  const double x_max = f.x_min + t.nx() * t.resolution();
  const double y_min = f.y_max - t.ny() * t.resolution();
  Font(cr, kSmallFont);
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1);
  for (double k = std::ceil(f.x_min / step - 1e-9); k * step <= x_max + 1e-9; ++k) {
    const Eigen::Vector2d p = f.Px(k * step, f.y_max);
    cairo_move_to(cr, std::round(p.x()) + 0.5, kMapTop + f.height);
    cairo_line_to(cr, std::round(p.x()) + 0.5, kMapTop + f.height + 4);
    cairo_stroke(cr);
    const std::string label = Format(format, k * step);
    Text(cr, p.x() - TextWidth(cr, label) / 2, kMapTop + f.height + 16, label);
  }
  for (double k = std::ceil(y_min / step - 1e-9); k * step <= f.y_max + 1e-9; ++k) {
    const Eigen::Vector2d p = f.Px(f.x_min, k * step);
    cairo_move_to(cr, kMapLeft - 4, std::round(p.y()) + 0.5);
    cairo_line_to(cr, kMapLeft, std::round(p.y()) + 0.5);
    cairo_stroke(cr);
    const std::string label = Format(format, k * step);
    Text(cr, kMapLeft - 7 - TextWidth(cr, label), p.y() + 4, label);
  }
}

// The ramp from the lowest (bottom) to the highest node (top), labelled in mm; level terrain
// gets one swatch and one label.
void DrawColourBar(cairo_t* cr, const dog::Heightmap& t, const Frame& f, double bar_height) {
  const double x = kMapLeft + f.width + kBarGap, top = kMapTop, bottom = kMapTop + bar_height;
  const double lo = t.MinHeight() * 1000, hi = t.MaxHeight() * 1000;
  const bool level = hi - lo <= 1e-6;
  cairo_pattern_t* ramp = cairo_pattern_create_linear(0, bottom, 0, top);
  for (int i = 0; i <= 10; ++i) {
    const Rgb c = Ramp(level ? 0.0 : i / 10.0);
    cairo_pattern_add_color_stop_rgb(ramp, i / 10.0, c.r, c.g, c.b);
  }
  cairo_rectangle(cr, x, top, kBarWidth, bar_height);
  cairo_set_source(cr, ramp);
  cairo_fill_preserve(cr);
  cairo_pattern_destroy(ramp);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
  const char* format = hi - lo >= 10 ? "%.0f mm" : "%.1f mm";
  Font(cr, kSmallFont);
  for (int i = level ? 1 : 0; i <= (level ? 1 : 2); ++i) {
    const double y = bottom - i * bar_height / 2;
    cairo_move_to(cr, x + kBarWidth, std::round(y) + 0.5);
    cairo_line_to(cr, x + kBarWidth + 4, std::round(y) + 0.5);
    cairo_stroke(cr);
    Text(cr, x + kBarWidth + 7, y + 4, Format(format, lo + i * (hi - lo) / 2));
  }
  Text(cr, x - 2, bottom + 16, "height");
}

// The planner steps of `library` (its trajectories without demonstrated steps).
void DrawLibrary(cairo_t* cr, const records::LibraryFile& library,
                 const DemonstratedSteps& demonstrated, const Frame& f, double half) {
  auto planned = [&](int k) { return demonstrated[static_cast<size_t>(k)].empty(); };
  // The plans' body centroids first, under the crosses.
  for (int k = 0; k < library.trajectories_size(); ++k) {
    if (!planned(k)) continue;
    CentroidStyle(cr);
    CentroidTrace(cr, library.trajectories(k), f);
  }
  for (int k = 0; k < library.trajectories_size(); ++k) {
    if (!planned(k)) continue;
    const records::Trajectory& t = library.trajectories(k);
    for (int i = 0; i < t.actions_size() / 4; ++i) {
      const int leg = static_cast<int>(t.actions(4 * i));
      Cross(cr, f.Px(t.actions(4 * i + 1), t.actions(4 * i + 2)), half, false, kLegColours[leg]);
    }
  }
}

// The demonstrated steps: every recorded trunk position joined into a path per demonstration,
// then each step's four start footholds (rings) and four end footholds (dots) over it.
void DrawDemonstrated(cairo_t* cr, const DemonstratedSteps& demonstrated, const Frame& f,
                      double half) {
  for (const std::vector<dog::BehaviourStep>& steps : demonstrated) {
    bool first = true;
    for (const dog::BehaviourStep& step : steps) {
      for (const dog::RecordingRow& row : step.rows) {
        const Eigen::Vector2d p = f.Px(row.trunk_position.x(), row.trunk_position.y());
        if (first) {
          cairo_move_to(cr, p.x(), p.y());
          first = false;
        } else {
          cairo_line_to(cr, p.x(), p.y());
        }
      }
    }
    if (!first) StrokeTrunkPath(cr);
  }
  for (const std::vector<dog::BehaviourStep>& steps : demonstrated) {
    for (const dog::BehaviourStep& step : steps) {
      for (dog::Leg leg : dog::kAllLegs) {
        const Eigen::Vector3d start = step.start.foot(leg);
        StartRing(cr, f.Px(start.x(), start.y()), half, kLegColours[leg]);
      }
    }
  }
  for (const std::vector<dog::BehaviourStep>& steps : demonstrated) {
    for (const dog::BehaviourStep& step : steps) {
      for (dog::Leg leg : dog::kAllLegs) {
        const Eigen::Vector3d end = step.end.foot(leg);
        EndDot(cr, f.Px(end.x(), end.y()), half, kLegColours[leg]);
      }
    }
  }
}

void DrawRun(cairo_t* cr, const dog::DogRunTrace& run, const Frame& f, double half) {
  BodyPathStyle(cr);
  for (size_t i = 0; i < run.body.size(); ++i) {
    const Eigen::Vector2d p = f.Px(run.body[i].position.x(), run.body[i].position.y());
    if (i == 0) {
      cairo_move_to(cr, p.x(), p.y());
    } else {
      cairo_line_to(cr, p.x(), p.y());
    }
  }
  cairo_stroke(cr);
  for (const dog::DogRunTrace::TakenStep& s : run.steps) {
    const Eigen::Vector2d p = f.Px(s.landed.x(), s.landed.y());
    Cross(cr, p, half, true, kLegColours[s.leg]);
    if (s.slowed) SlowedRing(cr, p, half);
    if (s.planned) PlannedBox(cr, p, half);
  }
  StartMark(cr, f.Px(run.start.x(), run.start.y()), run.start.z());
  if (!run.reached) {
    const Eigen::Vector3d end = EndPosition(run);
    EndCross(cr, f.Px(end.x(), end.y()), half);
  }
}

// The source libraries of a transferred library (TransferOrigin.library of each trajectory's
// first transfer), in order of first appearance; empty when no trajectory carries a transfer.
std::vector<std::string> SourceLibraries(const records::LibraryFile& library) {
  std::vector<std::string> names;
  for (const records::Trajectory& t : library.trajectories()) {
    if (t.transfers_size() == 0) continue;
    const std::string& n = t.transfers(0).library();
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  }
  return names;
}

Rgb SourceColour(const std::vector<std::string>& sources, const records::Trajectory& t) {
  if (t.transfers_size() == 0) return kPlannedColour;
  const auto at = std::find(sources.begin(), sources.end(), t.transfers(0).library());
  return kSourceColours[static_cast<size_t>(at - sources.begin()) % kSourceColours.size()];
}

// Figs 4.9-4.11: a transferred (or searched) library's steps coloured by source library. A
// demonstrated step: its trunk path (thin) and the path of each moving foot through its rows
// (forward kinematics), then a "+" on each of its four start footholds. A transferred planner
// step: a "+" on its target. A step without a transfer (a search's planner filler): a "×" on its
// target in kPlannedColour, the fillers' body centroids joined by a faint line.
void DrawTransferred(cairo_t* cr, const records::LibraryFile& library,
                     const DemonstratedSteps& demonstrated, const std::vector<std::string>& sources,
                     const Frame& f, double half) {
  for (int k = 0; k < library.trajectories_size(); ++k) {
    const records::Trajectory& t = library.trajectories(k);
    const Rgb colour = SourceColour(sources, t);
    for (const dog::BehaviourStep& step : demonstrated[static_cast<size_t>(k)]) {
      for (size_t i = 0; i < step.rows.size(); ++i) {
        const Eigen::Vector2d p =
            f.Px(step.rows[i].trunk_position.x(), step.rows[i].trunk_position.y());
        if (i == 0) {
          cairo_move_to(cr, p.x(), p.y());
        } else {
          cairo_line_to(cr, p.x(), p.y());
        }
      }
      if (!step.rows.empty()) StrokeTrace(cr, colour, 1.0);
      for (dog::Leg leg : dog::kAllLegs) {
        if (!step.moving[leg]) continue;
        for (size_t i = 0; i < step.rows.size(); ++i) {
          const dog::Vector12d feet = dog::FootCentres(step.rows[i]);
          const Eigen::Vector2d p = f.Px(feet(3 * leg), feet(3 * leg + 1));
          if (i == 0) {
            cairo_move_to(cr, p.x(), p.y());
          } else {
            cairo_line_to(cr, p.x(), p.y());
          }
        }
        if (!step.rows.empty()) StrokeTrace(cr, colour, 1.6);
      }
    }
  }
  for (int k = 0; k < library.trajectories_size(); ++k) {
    const records::Trajectory& t = library.trajectories(k);
    const Rgb colour = SourceColour(sources, t);
    const std::vector<dog::BehaviourStep>& steps = demonstrated[static_cast<size_t>(k)];
    for (const dog::BehaviourStep& step : steps) {
      for (dog::Leg leg : dog::kAllLegs) {
        const Eigen::Vector3d start = step.start.foot(leg);
        Cross(cr, f.Px(start.x(), start.y()), half, false, colour);
      }
    }
    if (!steps.empty()) continue;
    const bool filler = t.transfers_size() == 0;
    if (filler) {
      CentroidStyle(cr);
      SetColour(cr, kPlannedColour, 0.6);
      CentroidTrace(cr, t, f);
    }
    for (int i = 0; i < t.actions_size() / 4; ++i) {
      Cross(cr, f.Px(t.actions(4 * i + 1), t.actions(4 * i + 2)), half, filler, colour);
    }
  }
}

// The legend of a transferred library: a swatch per source library, then the marks.
std::vector<DogLegendItem> TransferredLegendItems(const std::vector<std::string>& sources,
                                                  bool demonstrated, bool fillers) {
  std::vector<DogLegendItem> items;
  for (size_t i = 0; i < sources.size(); ++i) {
    items.push_back({Mark::kLegSwatch, sources[i], kSourceColours[i % kSourceColours.size()]});
  }
  items.push_back({Mark::kSourceCross, std::string("start foothold, in its source's colour")});
  if (demonstrated) {
    items.push_back({Mark::kFootTrace, std::string("moving foot path; thin: trunk path")});
  }
  if (fillers) items.push_back({Mark::kFillerStep, std::string("planner filler step target")});
  return items;
}

}  // namespace

Eigen::Vector2d DogPicturePixel(const dog::Heightmap& terrain, const Eigen::Vector2d& xy,
                                const DogPictureOptions& options) {
  return MakeFrame(terrain, options).Px(xy.x(), xy.y());
}

Status RenderDogPicture(const dog::Heightmap& terrain, const records::LibraryFile* library,
                        const dog::DogRunTrace* run, const std::optional<Eigen::Vector2d>& goal,
                        double goal_radius, const std::string& title, const std::string& path,
                        const DogPictureOptions& o) {
  TRAJLIB_RETURN_IF_ERROR(CheckPictureExtension(path));
  if (terrain.empty()) return Status::InvalidArgument("the terrain is empty");
  TRAJLIB_RETURN_IF_ERROR(terrain.Validate("terrain"));
  if (!(o.pixels_per_metre > 0) || !std::isfinite(o.pixels_per_metre) || !(o.cross_size_m > 0) ||
      !std::isfinite(o.cross_size_m)) {
    return Status::InvalidArgument("pixels_per_metre and cross_size_m must be positive");
  }
  DemonstratedSteps demonstrated;
  if (library != nullptr) TRAJLIB_RETURN_IF_ERROR(ValidateLibrary(*library, &demonstrated));
  // What the legend names: planner steps unless the library holds demonstrated steps only.
  const bool demonstrations = std::any_of(demonstrated.begin(), demonstrated.end(),
                                          [](const auto& steps) { return !steps.empty(); });
  const bool planner =
      library != nullptr &&
      (!demonstrations || std::any_of(demonstrated.begin(), demonstrated.end(),
                                      [](const auto& steps) { return steps.empty(); }));
  if (run != nullptr) TRAJLIB_RETURN_IF_ERROR(ValidateRun(*run));
  if (goal.has_value() && !goal->allFinite()) {
    return Status::InvalidArgument("the goal is not finite");
  }
  if (!(goal_radius >= 0) || !std::isfinite(goal_radius)) {
    return Status::InvalidArgument("the goal radius must be finite and >= 0");
  }
  const Frame f = MakeFrame(terrain, o);
  const double bar_height = std::max(f.height, kMinBarHeight);
  const double width = std::max(kMinWidth, kMapLeft + f.width + kBarGap + kBarWidth + kBarLabels);
  if (f.width > kMaxPixels || f.height > kMaxPixels) {
    return Status::InvalidArgument("the picture would be " + std::to_string(std::lround(f.width)) +
                                   " x " + std::to_string(std::lround(f.height)) +
                                   " px; lower pixels_per_metre");
  }

  // The legend's rows decide the picture's height.
  const double half = std::max(3.0, o.cross_size_m * o.pixels_per_metre / 2);
  const std::vector<std::string> sources =
      library != nullptr ? SourceLibraries(*library) : std::vector<std::string>{};
  std::vector<DogLegendItem> dog_items;
  if (!sources.empty()) {
    const bool fillers =
        std::any_of(library->trajectories().begin(), library->trajectories().end(),
                    [](const records::Trajectory& t) { return t.transfers_size() == 0; });
    dog_items = TransferredLegendItems(sources, demonstrations, fillers);
    for (DogLegendItem& item : LegendItems(false, false, run, goal.has_value())) {
      dog_items.push_back(std::move(item));
    }
  } else {
    dog_items = LegendItems(planner, demonstrations, run, goal.has_value());
  }
  std::vector<LegendItem> items;
  for (const DogLegendItem& item : dog_items) {
    LegendItem generic{{}, item.label, item.own_row};
    if (item.mark != Mark::kNone) {
      generic.mark = [item, half](cairo_t* cr, double x, double y) {
        LegendMark(cr, item, {x, y}, half);
      };
    }
    items.push_back(std::move(generic));
  }
  const int rows = LegendRows(items, kMapLeft, width - kMargin);
  Surface scratch(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1), &cairo_surface_destroy);
  cairo_t* measure = cairo_create(scratch.get());
  const std::string line = TitleLine(title, library, demonstrated, run);
  Font(measure, kTitleFont);
  const double title_width = TextWidth(measure, line);
  cairo_destroy(measure);
  const double legend_top = kMapTop + std::max(f.height + kTickRow, bar_height + 22) + 12;
  const double height = legend_top + LegendHeight(rows) + kMargin;

  Surface relief = ShadedRelief(terrain);
  if (cairo_surface_status(relief.get()) != CAIRO_STATUS_SUCCESS) {
    return Status::InvalidArgument("the terrain is too large to draw (" +
                                   std::to_string(terrain.nx()) + " x " +
                                   std::to_string(terrain.ny()) + " nodes)");
  }
  return WritePicture(path, width, height, [&](cairo_t* cr) {
    // The title, shrunk to fit the width.
    const double room = width - 2 * kMargin;
    Font(cr, std::max(8.0, std::min(kTitleFont, kTitleFont * room / std::max(1.0, title_width))));
    cairo_set_source_rgb(cr, 0, 0, 0);
    Text(cr, kMargin, 24, line);

    DrawTerrain(cr, terrain, f, relief.get());
    DrawAxes(cr, terrain, f);
    DrawColourBar(cr, terrain, f, bar_height);
    cairo_save(cr);
    cairo_rectangle(cr, kMapLeft, kMapTop, f.width, f.height);
    cairo_clip(cr);
    if (!sources.empty()) {
      DrawTransferred(cr, *library, demonstrated, sources, f, half);
    } else {
      if (library != nullptr) DrawLibrary(cr, *library, demonstrated, f, half);
      if (demonstrations) DrawDemonstrated(cr, demonstrated, f, half);
    }
    if (goal.has_value()) GoalMark(cr, f.Px(goal->x(), goal->y()), goal_radius * f.ppm);
    if (run != nullptr) DrawRun(cr, *run, f, half);
    cairo_restore(cr);

    DrawLegend(cr, items, kMapLeft, legend_top, width - kMargin);
  });
}

}  // namespace trajlib::cli
