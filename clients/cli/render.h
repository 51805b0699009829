// Pictures of maze libraries (thesis fig 3.5): the board with every trajectory and its actions.
#pragma once

#include <string>
#include <vector>

#include "drivers/maze/layout.h"
#include "drivers/maze/trace.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::cli {

struct RenderOptions {
  double pixels_per_metre = 3000;  ///< 0.276 m board -> 828 px
  int arrow_every = 5;             ///< draw the action of every n-th state
  double metres_per_newton = 2.0;  ///< arrow length: 0.007 N -> 14 mm
};

/// Draws `layout` (walls, holes, start, goal) with the trajectories of `library` as coloured
/// paths and their actions as arrows, to `path`: PNG when it ends in ".png", SVG when it ends
/// in ".svg". kInvalidArgument for another extension or a library that is not a maze one, kIo
/// when the file cannot be written.
Status RenderMazeLibrary(const maze::Layout& layout, const records::LibraryFile& library,
                         const std::string& path, const RenderOptions& options = {});

/// One trial drawn as thesis fig 3.7: the board, the library's trajectories as a faded
/// backdrop, the marble's path, the action used in every period (red arrows) and a line from
/// the marble to the library state whose action it was (orange). kInvalidArgument for a trace
/// without steps, a library that is not a maze one or another extension; kIo when the file
/// cannot be written.
Status RenderMazeTrace(const maze::Layout& layout, const records::LibraryFile& library,
                       const maze::TrialTrace& trace, const std::string& path,
                       const RenderOptions& options = {});

/// Learning curves (thesis fig 3.4): for each sequence of starts, the number of successes among
/// the 10 starts up to each start, against the start's number. PNG or SVG by extension.
Status RenderLearningCurves(const std::vector<std::vector<bool>>& sequences,
                            const std::string& title, const std::string& path);

}  // namespace trajlib::cli
