// `trajlib render`: pictures (PNG or SVG by the -o name's extension). A maze library from the
// server (fig 3.5; with --trace one trial over it, fig 3.7); without a server a dog picture
// from files (--terrain-file, dog_render_command.h) or transfer curves from `exp-dp-transfer
// --json` documents (--transfer-results, figs 2.4-2.7).
#pragma once

#include "clients/cli/command.h"

namespace trajlib::cli {

/// Adds `render` to `app`. Prints one line naming what was drawn to which file (one JSON
/// document with --json). Errors: kInvalidArgument without a NAME for a maze picture, or with
/// --label counts that differ from the --transfer-results files; kFailedPrecondition for a
/// library with no layout stored and no --maze; kNotFound for a --start the trace lacks; those
/// of the files read and the picture written otherwise.
Command RenderCommand(CLI::App& app);

}  // namespace trajlib::cli
