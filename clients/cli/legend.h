// Picture legends: each mark a picture draws, beside its name, laid out in rows in a margin of
// the picture (below the plot or board), where it hides nothing.
#pragma once

#include <functional>
#include <string>
#include <vector>

// Cairo's own declaration, so that this header does not need Cairo's include path.
typedef struct _cairo cairo_t;  // NOLINT(modernize-use-using)

namespace trajlib::cli {

/// One entry: a symbol and its name.
struct LegendItem {
  /// Draws the symbol centred on (x, y) (pixels, y down) in at most kLegendSymbolWidth × 16 px;
  /// it sets its own source and line width. Empty: a text-only entry (no symbol).
  std::function<void(cairo_t* cr, double x, double y)> mark;
  std::string label;
  bool own_row = false;  ///< starts a new row (a long sentence, e.g. the scale of the arrows)
};

constexpr double kLegendRow = 22;          ///< px per row
constexpr double kLegendSymbolWidth = 28;  ///< px left of each label that has a symbol
constexpr double kLegendFont = 12;         ///< px

/// The number of rows `items` take between `left` and `right` (px): items wrap to the next row
/// before they would pass `right`; own_row items start one. 0 for no items.
int LegendRows(const std::vector<LegendItem>& items, double left, double right);

/// The height (px) of `rows` legend rows.
inline double LegendHeight(int rows) { return rows * kLegendRow; }

/// Draws `items` in rows from (left, top) (px; top: the first row's upper edge), wrapping as
/// LegendRows does; labels in black at kLegendFont, a label wider than a row cut to end in
/// "...". Leaves the context's state as it found it.
void DrawLegend(cairo_t* cr, const std::vector<LegendItem>& items, double left, double top,
                double right);

}  // namespace trajlib::cli
