// Pictures of maze libraries (thesis fig 3.5), of one trial over a library (fig 3.7) and of
// learning curves (fig 3.4). Each picture has a title line at the top and, below the board or
// the plot, a legend naming every colour and mark it draws.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "drivers/maze/layout.h"
#include "drivers/maze/trace.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::cli {

struct RenderOptions {
  double pixels_per_metre = 3000;  ///< 0.276 m board -> 828 px; > 0
  /// The largest action drawn gets an arrow this long (m on the board); the others in
  /// proportion. The legend gives the scale ("arrow: 0.007 N = 12 mm"). > 0.
  double longest_arrow_m = 0.012;
  /// Arrows are thinned to at most one whose base lies within this distance (m) of another's
  /// (the first in trajectory or time order is kept); the legend says how many were drawn.
  /// 0: an arrow at every state. >= 0.
  double arrow_spacing_m = 0.006;
};

/// Draws `layout` (walls, holes, start, goal) with the trajectories of `library` as coloured
/// paths and their actions as arrows (thinned and scaled as `options` say, clipped to the
/// board), a legend below the board, to `path`: PNG when it ends in ".png", SVG when it ends in
/// ".svg". kInvalidArgument for another extension, a library that is not a maze one or bad
/// options; kIo when the file cannot be written.
Status RenderMazeLibrary(const maze::Layout& layout, const records::LibraryFile& library,
                         const std::string& path, const RenderOptions& options = {});

/// One trial drawn as thesis fig 3.7, the trial in front of a pale library: the board, the
/// library's trajectories as faint grey lines, the marble's path (blue), the action used
/// (red arrows, thinned as `options` say) with a line from the marble to the library state
/// whose action it was (orange), the start (a white disc), each stall the client grew from (a
/// yellow square) and the end: the hole it fell in ringed in magenta, the goal ringed in green,
/// or a magenta cross where a time-out left it. The legend names each and says how the trial
/// ended and when ("fell in hole 3 after 4.2 s"; steps instead of seconds for a trace without
/// its period; for a trace without the hole's index, the hole nearest its last state).
/// kInvalidArgument for a trace without steps, a library that is not a maze one, bad options or
/// another extension; kIo when the file cannot be written.
Status RenderMazeTrace(const maze::Layout& layout, const records::LibraryFile& library,
                       const maze::TrialTrace& trace, const std::string& path,
                       const RenderOptions& options = {});

/// Where the board point `xy` (m, y up) lands in RenderMazeLibrary's and RenderMazeTrace's
/// pictures of `layout`, in pixels from the top-left corner (x right, y down). The board
/// covers (0, 0) to (layout.width, layout.height).
Eigen::Vector2d MazePicturePixel(const maze::Layout& layout, const Eigen::Vector2d& xy,
                                 const RenderOptions& options = {});

/// Learning curves (thesis fig 3.4): for each sequence of starts, the number of successes among
/// the 10 starts up to each start, against the start's number, with a legend naming each
/// sequence. PNG or SVG by extension; kInvalidArgument for no starts or another extension, kIo
/// when the file cannot be written.
Status RenderLearningCurves(const std::vector<std::vector<bool>>& sequences,
                            const std::string& title, const std::string& path);

}  // namespace trajlib::cli
