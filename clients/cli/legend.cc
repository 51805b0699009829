// Picture legends with Cairo (see legend.h).
#include "clients/cli/legend.h"

#include <cairo.h>

#include <memory>

#include "clients/cli/picture.h"

namespace trajlib::cli {
namespace {

constexpr double kItemGap = 16;  // px between one label and the next symbol

void LegendFontOn(cairo_t* cr) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, kLegendFont);
}

struct Placed {
  double x = 0;  // the symbol's centre, or the text's start for a text-only item
  int row = 0;
  std::string label;  // cut to fit one row
};

double Advance(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, PictureText(s).c_str(), &e);
  return e.x_advance;
}

// `label`, cut at a character boundary and ended with "..." when it is wider than `room` px.
std::string Fit(cairo_t* cr, const std::string& label, double room) {
  if (Advance(cr, label) <= room) return label;
  std::string cut = label;
  while (!cut.empty()) {
    while (!cut.empty() && (static_cast<unsigned char>(cut.back()) & 0xC0) == 0x80) cut.pop_back();
    if (!cut.empty()) cut.pop_back();  // the lead byte of a UTF-8 sequence, or a character
    if (Advance(cr, cut + "...") <= room) break;
  }
  return cut + "...";
}

// Where each item goes, with the font set on `cr`.
std::vector<Placed> Place(cairo_t* cr, const std::vector<LegendItem>& items, double left,
                          double right, int* rows) {
  std::vector<Placed> at;
  double x = left;
  int row = 0;
  for (const LegendItem& item : items) {
    const double symbol = item.mark ? kLegendSymbolWidth : 0;
    std::string label = Fit(cr, item.label, right - left - symbol);
    const double w = symbol + Advance(cr, label) + kItemGap;
    if (x > left && (item.own_row || x + w - kItemGap > right)) {
      x = left;
      ++row;
    }
    at.push_back({x + symbol / 2, row, std::move(label)});
    x += w;
  }
  *rows = items.empty() ? 0 : row + 1;
  return at;
}

}  // namespace

int LegendRows(const std::vector<LegendItem>& items, double left, double right) {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> scratch(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1), &cairo_surface_destroy);
  cairo_t* cr = cairo_create(scratch.get());
  LegendFontOn(cr);
  int rows = 0;
  Place(cr, items, left, right, &rows);
  cairo_destroy(cr);
  return rows;
}

void DrawLegend(cairo_t* cr, const std::vector<LegendItem>& items, double left, double top,
                double right) {
  cairo_save(cr);
  LegendFontOn(cr);
  int rows = 0;
  const std::vector<Placed> at = Place(cr, items, left, right, &rows);
  for (size_t i = 0; i < items.size(); ++i) {
    const double y = top + kLegendRow * (at[i].row + 0.5);
    double text_x = at[i].x;
    if (items[i].mark) {
      cairo_save(cr);
      items[i].mark(cr, at[i].x, y);
      cairo_restore(cr);
      text_x += kLegendSymbolWidth / 2;
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, text_x, y + 4);
    cairo_show_text(cr, PictureText(at[i].label).c_str());
  }
  cairo_restore(cr);
}

}  // namespace trajlib::cli
