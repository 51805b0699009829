// Figs 2.4-2.7 from exp-dp-transfer's JSON.
#include "clients/cli/transfer_plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "clients/cli/legend.h"
#include "clients/cli/picture.h"

namespace trajlib::cli {
namespace {

using nlohmann::json;

constexpr const char* kMeanLabel = "mean of the sequences";

Status Bad(const std::string& file, const std::string& what) {
  return Status::InvalidArgument("'" + file + "': " + what);
}

StatusOr<std::map<int, double>> ReadCurve(const json& j, const std::string& file,
                                          const std::string& field) {
  if (!j.is_object()) return Bad(file, field + " is not an object");
  std::map<int, double> out;
  for (const auto& [key, value] : j.items()) {
    char* end = nullptr;
    const long n = std::strtol(key.c_str(), &end, 10);
    if (key.empty() || *end != '\0' || n < 1 || n > 1000) {
      return Bad(file, field + ": \"" + key + "\" is not a number of training mazes");
    }
    // Computation relative to learning from scratch: 1 is no saving. The plot's grid is drawn
    // every 0.2 up to the largest value.
    if (!value.is_number() || !(value.get<double>() >= 0) || !(value.get<double>() <= 100)) {
      return Bad(file, field + "[\"" + key + "\"] is not a number in 0..100");
    }
    out[static_cast<int>(n)] = value.get<double>();
  }
  if (out.empty()) return Bad(file, field + " is empty");
  return out;
}

// The label of a run's settings ("motion, 9 actions, 0.5 % full updates"), each setting its
// default when absent; kInvalidArgument naming the field when one is of the wrong kind.
StatusOr<std::string> SettingsLabel(const json& j, const std::string& file) {
  std::string description = "motion";
  if (j.contains("description")) {
    if (!j["description"].is_string()) return Bad(file, "description is not a string");
    description = j["description"].get<std::string>();
  }
  int64_t actions = 9;
  if (j.contains("actions")) {
    const json& a = j["actions"];
    if (!a.is_number_integer() || a.get<int64_t>() < 1 || a.get<int64_t>() > 1000000) {
      return Bad(file, "actions is not a number of actions");
    }
    actions = a.get<int64_t>();
  }
  double fraction = 0.005;
  if (j.contains("full_update_fraction")) {
    const json& f = j["full_update_fraction"];
    if (!f.is_number() || !(f.get<double>() >= 0 && f.get<double>() <= 1)) {
      return Bad(file, "full_update_fraction is not a fraction in [0, 1]");
    }
    fraction = f.get<double>();
  }
  char frac[32];
  std::snprintf(frac, sizeof(frac), "%g %%", 100 * fraction);
  return std::string(description == "goal" ? "goal-aligned" : "motion") + ", " +
         std::to_string(actions) + " actions, " + frac + " full updates";
}

constexpr double kDash[] = {6, 4}, kDot[] = {2, 3};

void Colour(cairo_t* cr, size_t i) {
  static const double kColours[][3] = {{0.85, 0.10, 0.10}, {0.10, 0.35, 0.85}, {0.05, 0.55, 0.20},
                                       {0.60, 0.20, 0.70}, {0.90, 0.50, 0.00}, {0.00, 0.60, 0.60},
                                       {0.55, 0.35, 0.15}, {0.85, 0.20, 0.55}};
  const double* c = kColours[i % 8];
  cairo_set_source_rgb(cr, c[0], c[1], c[2]);
}

}  // namespace

StatusOr<std::vector<TransferCurve>> TransferCurvesFromJson(const std::string& text,
                                                            const std::string& file,
                                                            bool per_sequence,
                                                            const std::string& label) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Bad(file, "not JSON");
  if (!j.is_object() || !j.contains("relative_computation")) {
    return Bad(file, "no relative_computation (write it with exp-dp-transfer --json)");
  }
  std::vector<TransferCurve> curves;
  if (per_sequence && j.contains("relative_computation_by_sequence")) {
    const json& seqs = j["relative_computation_by_sequence"];
    if (!seqs.is_object()) return Bad(file, "relative_computation_by_sequence is not an object");
    if (seqs.size() > 1) {
      for (const auto& [k, v] : seqs.items()) {
        TRAJLIB_ASSIGN_OR_RETURN(
            auto points, ReadCurve(v, file, "relative_computation_by_sequence[\"" + k + "\"]"));
        curves.push_back({"training sequence " + k, std::move(points)});
      }
    }
  }
  TRAJLIB_ASSIGN_OR_RETURN(auto mean,
                           ReadCurve(j["relative_computation"], file, "relative_computation"));
  std::string name = label;
  if (name.empty() && !curves.empty()) name = kMeanLabel;
  if (name.empty()) {
    TRAJLIB_ASSIGN_OR_RETURN(name, SettingsLabel(j, file));
  }
  curves.push_back({std::move(name), std::move(mean)});
  return curves;
}

Status RenderTransferCurves(const std::vector<TransferCurve>& curves, const std::string& title,
                            const std::string& path) {
  TRAJLIB_RETURN_IF_ERROR(CheckPictureExtension(path));
  int max_n = 0;
  double max_y = 1.0;
  for (const TransferCurve& c : curves) {
    for (const auto& [n, v] : c.relative) {
      max_n = std::max(max_n, n);
      max_y = std::max(max_y, v);
    }
  }
  if (max_n == 0) return Status::InvalidArgument("no curve points to draw");
  max_y = std::ceil(max_y * 5) / 5;  // to the next 0.2
  // The legend below the axis label: each curve, then the two reference lines.
  std::vector<LegendItem> legend;
  for (size_t k = 0; k < curves.size(); ++k) {
    const double width = curves[k].label == kMeanLabel ? 2.6 : 1.8;
    legend.push_back({[k, width](cairo_t* cr, double x, double y) {
                        Colour(cr, k);
                        cairo_set_line_width(cr, width);
                        cairo_move_to(cr, x - 11, y);
                        cairo_line_to(cr, x + 11, y);
                        cairo_stroke(cr);
                        cairo_arc(cr, x, y, 3, 0, 2 * M_PI);
                        cairo_fill(cr);
                      },
                      curves[k].label});
  }
  auto reference = [](const double* pattern) {
    return [pattern](cairo_t* cr, double x, double y) {
      cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
      cairo_set_line_width(cr, 1);
      cairo_set_dash(cr, pattern, 2, 0);
      cairo_move_to(cr, x - 11, y);
      cairo_line_to(cr, x + 11, y);
      cairo_stroke(cr);
    };
  };
  legend.push_back({reference(kDash), "value iteration from scratch (1.0)", true});
  legend.push_back({reference(kDot), "target 0.3 (5+ mazes)"});
  const double w = 720, left = 64, right = 24, top = 64, plot_bottom = 404;
  const int rows = LegendRows(legend, left, w - right);
  const double legend_top = plot_bottom + 46;
  const double h = legend_top + LegendHeight(rows) + 10;
  const double pw = w - left - right, ph = plot_bottom - top;
  const int x_max = std::max(2, max_n);
  auto X = [&](double n) { return left + pw * (n - 1) / (x_max - 1); };
  auto Y = [&](double v) { return top + ph * (1 - v / max_y); };
  return WritePicture(path, w, h, [&](cairo_t* cr) {
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 12);
    // Grid and axes.
    cairo_set_line_width(cr, 1);
    for (double v = 0; v <= max_y + 1e-9; v += 0.2) {
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      cairo_move_to(cr, left, Y(v));
      cairo_line_to(cr, left + pw, Y(v));
      cairo_stroke(cr);
      char text[16];
      std::snprintf(text, sizeof(text), "%.1f", v);
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_move_to(cr, left - 30, Y(v) + 4);
      cairo_show_text(cr, text);
    }
    const int step = x_max > 20 ? 5 : (x_max > 10 ? 2 : 1);
    for (int n = 1; n <= x_max; n += (n == 1 && step > 1 ? step - 1 : step)) {
      cairo_move_to(cr, X(n) - 4, plot_bottom + 18);
      cairo_show_text(cr, std::to_string(n).c_str());
    }
    cairo_move_to(cr, left + pw / 2 - 60, plot_bottom + 38);
    cairo_show_text(cr, "number of training mazes");
    cairo_move_to(cr, 10, top - 16);
    cairo_show_text(cr, "relative computation (transfer / value iteration)");
    cairo_set_font_size(cr, 14);
    cairo_move_to(cr, 10, 24);
    cairo_show_text(cr, PictureText(title).c_str());
    // Value iteration (1.0) and the target (0.3), named in the legend.
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_dash(cr, kDash, 2, 0);
    cairo_move_to(cr, left, Y(1.0));
    cairo_line_to(cr, left + pw, Y(1.0));
    cairo_stroke(cr);
    cairo_set_dash(cr, kDot, 2, 0);
    cairo_move_to(cr, left, Y(0.3));
    cairo_line_to(cr, left + pw, Y(0.3));
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    // Curves, the mean of the sequences thicker.
    for (size_t k = 0; k < curves.size(); ++k) {
      Colour(cr, k);
      cairo_set_line_width(cr, curves[k].label == kMeanLabel ? 2.6 : 1.8);
      bool first = true;
      for (const auto& [n, v] : curves[k].relative) {
        if (first) {
          cairo_move_to(cr, X(n), Y(v));
        } else {
          cairo_line_to(cr, X(n), Y(v));
        }
        first = false;
      }
      cairo_stroke(cr);
      for (const auto& [n, v] : curves[k].relative) {
        cairo_new_sub_path(cr);
        cairo_arc(cr, X(n), Y(v), 3, 0, 2 * M_PI);
        cairo_fill(cr);
      }
    }
    DrawLegend(cr, legend, left, legend_top, w - right);
  });
}

}  // namespace trajlib::cli
