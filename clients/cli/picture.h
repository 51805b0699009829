// Picture files for the CLI's drawings: a Cairo surface, PNG or SVG chosen by the file name.
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "idl/status.h"

// Cairo's own declaration, so that this header does not need Cairo's include path.
typedef struct _cairo cairo_t;  // NOLINT(modernize-use-using)

namespace trajlib::cli {

/// True when `s` ends with `suffix`.
bool EndsWith(const std::string& s, const std::string& suffix);

/// Ok when `path` ends in ".png" or ".svg"; kInvalidArgument "'path': write .png or .svg"
/// otherwise. Lets a caller refuse a file name before it draws anything.
Status CheckPictureExtension(const std::string& path);

/// `text` with every byte that is not part of a well-formed UTF-8 sequence replaced by '?': what
/// Cairo can show (it stops drawing altogether at the first invalid string). For titles and
/// labels that come from users (file names, --title, --label).
std::string PictureText(std::string_view text);

/// Creates a `width` × `height` picture (pixels; PNG when `path` ends in ".png", SVG when it
/// ends in ".svg"), paints it white, calls `draw` with the context in pixel coordinates (origin
/// top left, y down) and writes the file. CheckPictureExtension's error for another
/// extension; kIo, naming the file, when the surface cannot be created or the file cannot be
/// written; kInternal, naming Cairo's error, when drawing failed (no file is left then). `draw`
/// must leave the context's save/restore stack balanced.
Status WritePicture(const std::string& path, double width, double height,
                    const std::function<void(cairo_t*)>& draw);

}  // namespace trajlib::cli
