// PNG and SVG picture files with Cairo.
#include "clients/cli/picture.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <cstddef>
#include <filesystem>
#include <memory>
#include <system_error>

namespace trajlib::cli {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Status CheckPictureExtension(const std::string& path) {
  if (EndsWith(path, ".png") || EndsWith(path, ".svg")) return Status::Ok();
  return Status::InvalidArgument("'" + path + "': write .png or .svg");
}

std::string PictureText(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  const auto* b = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = b[i];
    // The sequence's length and the range of its second byte (RFC 3629: no overlong forms, no
    // surrogates, nothing past U+10FFFF).
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c < 0x80) {
      len = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    }
    bool ok = len > 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      const unsigned char f = b[i + k];
      ok = k == 1 ? f >= lo && f <= hi : f >= 0x80 && f <= 0xBF;
    }
    if (!ok) {
      out.push_back('?');
      ++i;
      continue;
    }
    out.append(text.substr(i, len));
    i += len;
  }
  return out;
}

Status WritePicture(const std::string& path, double width, double height,
                    const std::function<void(cairo_t*)>& draw) {
  TRAJLIB_RETURN_IF_ERROR(CheckPictureExtension(path));
  const bool png = EndsWith(path, ".png");
  cairo_surface_t* surface =
      png ? cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(width),
                                       static_cast<int>(height))
          : cairo_svg_surface_create(path.c_str(), width, height);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> guard(surface,
                                                                           &cairo_surface_destroy);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    return Status::Io("cannot create '" + path +
                      "': " + cairo_status_to_string(cairo_surface_status(surface)));
  }
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  draw(cr);
  const cairo_status_t drawn = cairo_status(cr);
  cairo_destroy(cr);
  if (drawn != CAIRO_STATUS_SUCCESS) {
    guard.reset();  // an SVG surface has begun its file
    std::error_code ec;
    if (!png) std::filesystem::remove(path, ec);
    return Status::Internal("cannot draw '" + path + "': " + cairo_status_to_string(drawn));
  }
  cairo_surface_flush(surface);
  if (png && cairo_surface_write_to_png(surface, path.c_str()) != CAIRO_STATUS_SUCCESS) {
    return Status::Io("cannot write '" + path + "'");
  }
  cairo_surface_finish(surface);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    return Status::Io("cannot write '" + path + "'");
  }
  return Status::Ok();
}

}  // namespace trajlib::cli
