// Pictures of LittleDog terrains with a step library and a run over them (thesis fig 1.6, 3.9).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/io/run_trace.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::cli {

struct DogPictureOptions {
  double pixels_per_metre = 800;  ///< a 0.6 m board -> 480 px; > 0
  double cross_size_m = 0.012;    ///< span of a foot cross, end to end (m); > 0
};

/// Thesis fig 1.6 / 3.9, written to `path`: PNG when it ends in ".png", SVG when it ends in
/// ".svg". Seen from above, world frame, x to the right and y up:
///  - `terrain` as a shaded heightmap (a height colour ramp with hill shading from the
///    normals, light from the upper left) with a colour bar giving the height range in mm and
///    axis ticks in m;
///  - with `library` (robot dog, state_dim 12 = the four foot centres FL FR HL HR at the start
///    of the step, action_dim 4; a step library, a behaviour library or one that mixes both):
///    - its planner steps (trajectories without behaviours, each one footstep plan; action =
///      leg index 0..3 and the target x, y, z of the moving foot centre): every step's target
///      as a "+" cross coloured by its leg (red FL, green FR, yellow HL, blue HR), and faint
///      lines joining each plan's consecutive body centroids (the mean of the 4 feet of each
///      step's state);
///    - its demonstrated steps (trajectories with behaviours, drivers/dog/behaviour_record.h):
///      each demonstration's trunk path through every recorded trunk position (x, y) as a cyan
///      line, and each step's four start footholds (its start_feet) as rings and four end
///      footholds (end_feet) as dots, in the legs' colours (a foot that stayed put shows a dot
///      in a ring);
///  - with a transferred library (one whose trajectories carry TransferOrigin records: what
///    `trajlib transfer` stores, thesis figs 4.9-4.11) or a searched path library (its steps
///    with their transfers and the search's planner filler steps without, fig 4.12), the above
///    is replaced by: each step in the colour of its source library (TransferOrigin.library,
///    eight hues in order of first appearance, a legend swatch naming each), a demonstrated step
///    as its trunk path (thin), the path of each moving foot through its rows (thicker) and a
///    "+" on each of its four start footholds, a transferred planner step as a "+" on its target;
///    a filler step (no transfer) as a magenta "×" on its target, the fillers' body centroids
///    joined by a faint magenta line;
///  - with `run`: the trunk's path as a black line, each executed step's landed foot centre as
///    a "×" cross in its leg's colour, slowed steps circled in black, steps the planner was
///    invoked from boxed in magenta, the start (a white disc with its heading) and, for a run
///    that did not reach its goal, a large black "×" where its trunk ended (the trace's
///    end_position, else its last body sample) with a legend line saying why and where
///    ("fell at x = 0.88 m (y = 0.02 m) after 26.8 s"; after "no plan at ...:" the planner's
///    reason on a row of its own);
///  - with `goal`: a green circle of `goal_radius` (m) around it (the run's goal is not drawn
///    unless passed here);
///  - a legend of what is drawn, below the map, and a title line: `title` (e.g. the terrain's
///    name) followed by the library's name and its numbers of demonstrations and demonstrated
///    steps (when it has any) and of plans and planner steps (when it has any, or no
///    demonstrations), and the run's outcome (reached or fell, time, steps, planner
///    invocations).
/// `library` and `run` may be null. kInvalidArgument for an empty or invalid terrain
/// (Heightmap::Validate), a library that is not robot dog with state_dim 12 and action_dim 4,
/// a planner trajectory in it of other dimensions or sizes, a leg index that is not an integer
/// in 0..3 or a non-finite number in it, a trajectory with behaviours that
/// dog::TrajectoryBehaviours refuses (its message after the trajectory's); a run with a leg outside
/// 0..3 or a non-finite position; a non-finite goal, a negative or non-finite goal_radius, bad
/// options, a terrain that would be drawn wider or taller than 16000 px, or an extension other than
/// .png / .svg. kIo when the file cannot be written; nothing is written on any error but kIo.
Status RenderDogPicture(const dog::Heightmap& terrain, const records::LibraryFile* library,
                        const dog::DogRunTrace* run, const std::optional<Eigen::Vector2d>& goal,
                        double goal_radius, const std::string& title, const std::string& path,
                        const DogPictureOptions& options = {});

/// Where the world point `xy` (m) of `terrain` lands in RenderDogPicture's picture, in pixels
/// from its top-left corner (x right, y down). The terrain covers its cells: from half a cell
/// before node (0, 0) to half a cell beyond the last node, in x and y.
Eigen::Vector2d DogPicturePixel(const dog::Heightmap& terrain, const Eigen::Vector2d& xy,
                                const DogPictureOptions& options = {});

}  // namespace trajlib::cli
