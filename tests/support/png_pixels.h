// PNG pictures read back for tests: the colour of a pixel, and searches over a rectangle of
// them. Needs Cairo (link PkgConfig::CAIRO).
#pragma once

#include <cairo.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace trajlib::testing {

/// A PNG's pixels, row by row, as read back by Cairo.
struct PngPixels {
  using Rgb = std::array<int, 3>;  ///< 0..255 each

  int width = 0, height = 0;
  std::vector<uint32_t> argb;

  /// The colour of the pixel holding picture point `px` (pixels from the top-left corner);
  /// -1s outside the picture.
  Rgb At(const Eigen::Vector2d& px) const {
    if (!(px.x() >= 0 && px.y() >= 0 && px.x() < width && px.y() < height)) return {-1, -1, -1};
    const auto x = static_cast<size_t>(std::floor(px.x())),
               y = static_cast<size_t>(std::floor(px.y()));
    const uint32_t v = argb[y * static_cast<size_t>(width) + x];
    return {static_cast<int>((v >> 16) & 0xff), static_cast<int>((v >> 8) & 0xff),
            static_cast<int>(v & 0xff)};
  }

  /// The pixels with x0 <= x < x1 and y0 <= y < y1 (clamped to the picture) for which `pred`
  /// holds.
  int Count(int x0, int y0, int x1, int y1, const std::function<bool(const Rgb&)>& pred) const {
    int n = 0;
    for (int y = std::max(0, y0); y < std::min(height, y1); ++y) {
      for (int x = std::max(0, x0); x < std::min(width, x1); ++x) {
        if (pred(At({x + 0.5, y + 0.5}))) ++n;
      }
    }
    return n;
  }
};

/// Reads `path` (a PNG); a failed expectation and an empty picture when it cannot.
inline PngPixels ReadPng(const std::string& path) {
  PngPixels p;
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  EXPECT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS) << path;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    cairo_surface_flush(s);
    p.width = cairo_image_surface_get_width(s);
    p.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    for (int y = 0; y < p.height; ++y) {
      const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
      p.argb.insert(p.argb.end(), row, row + p.width);
    }
  }
  cairo_surface_destroy(s);
  return p;
}

/// Not white (nor near it): something is drawn there.
inline bool Inked(const PngPixels::Rgb& c) { return c[0] < 200 || c[1] < 200 || c[2] < 200; }

}  // namespace trajlib::testing
