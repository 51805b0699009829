// PNG and SVG picture files with Cairo.
#include "clients/cli/picture.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <filesystem>
#include <memory>
#include <system_error>

#include "idl/utf8.h"

namespace trajlib::cli {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Status CheckPictureExtension(const std::string& path) {
  if (EndsWith(path, ".png") || EndsWith(path, ".svg")) return Status::Ok();
  return Status::InvalidArgument("'" + path + "': write .png or .svg");
}

std::string PictureText(std::string_view text) { return ReplaceNonUtf8(text, '?'); }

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
