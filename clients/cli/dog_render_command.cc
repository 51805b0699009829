// `trajlib render --terrain-file` (see dog_render_command.h).
#include "clients/cli/dog_render_command.h"

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "clients/cli/dog_render.h"
#include "clients/cli/library_file.h"
#include "clients/cli/picture.h"
#include "clients/common/json_output.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/io/run_trace.h"
#include "idl/plural.h"

namespace trajlib::cli {
namespace {

constexpr double kDefaultGoalRadius = 0.05;  // tests/experiments/dog/rocks_crossing.h's

StatusOr<Eigen::Vector2d> ParseGoal(const std::string& text) {
  Eigen::Vector2d goal;
  const char* p = text.c_str();
  for (int i = 0; i < 2; ++i) {
    char* end = nullptr;
    goal[i] = std::strtod(p, &end);
    const char expected = i == 0 ? ',' : '\0';
    if (end == p || *end != expected || !std::isfinite(goal[i])) {
      return Status::InvalidArgument("--goal: '" + text + "' is not x,y (two numbers, m)");
    }
    p = end + 1;
  }
  return goal;
}

}  // namespace

CLI::Option* AddDogRenderOptions(CLI::App* render, DogRenderArgs* args) {
  CLI::Option* terrain = render->add_option(
      "--terrain-file", args->terrain_file,
      "dog picture (fig 1.6 / 3.9) of this terrain (.pcd or .ply), no server needed");
  render
      ->add_option("--library-file", args->library_file,
                   "with --terrain-file: a step library file (as `trajlib export` writes it)")
      ->needs(terrain);
  render->add_option("--run", args->run_file, "with --terrain-file: a `trajlib-dog run` trace")
      ->needs(terrain);
  render->add_option("--goal", args->goal, "with --terrain-file: goal x,y in m (default the run's)")
      ->needs(terrain);
  render
      ->add_option("--goal-radius", args->goal_radius,
                   "with --terrain-file: goal radius in m (default the run's, else 0.05)")
      ->needs(terrain);
  return terrain;
}

StatusOr<DogRenderResult> RunDogRender(const DogRenderArgs& args, const std::string& output) {
  // Refuse a bad goal or picture name before the (slow) terrain import.
  std::optional<Eigen::Vector2d> goal;
  if (!args.goal.empty()) {
    TRAJLIB_ASSIGN_OR_RETURN(goal, ParseGoal(args.goal));
  }
  TRAJLIB_RETURN_IF_ERROR(CheckPictureExtension(output));
  TRAJLIB_ASSIGN_OR_RETURN(const dog::PointCloudImport terrain,
                           dog::ImportPointCloud(args.terrain_file));
  std::optional<records::LibraryFile> library;
  if (!args.library_file.empty()) {
    TRAJLIB_ASSIGN_OR_RETURN(library, ReadLibraryFile(args.library_file));
    if (library->library().robot() == records::ROBOT_MAZE) {
      // A maze library's picture is drawn over its board, by name, from the server.
      return Status::InvalidArgument(
          "--library-file: " + args.library_file +
          " holds a maze library, not a dog step library: draw it with `trajlib render NAME "
          "-o PICTURE` (its stored layout, or --maze FILE)");
    }
  }
  std::optional<dog::DogRunTrace> run;
  if (!args.run_file.empty()) {
    TRAJLIB_ASSIGN_OR_RETURN(run, dog::ReadDogRunTrace(args.run_file));
  }
  if (!goal.has_value() && run.has_value()) goal = run->goal;
  const double radius = args.goal_radius.has_value() ? *args.goal_radius
                        : run.has_value()            ? run->goal_radius
                                                     : kDefaultGoalRadius;
  const std::string title = std::filesystem::path(args.terrain_file).stem().string();
  const Status drawn =
      RenderDogPicture(terrain.map, library.has_value() ? &*library : nullptr,
                       run.has_value() ? &*run : nullptr, goal, radius, title, output);
  if (!drawn.ok()) {
    // A library error is about the library file: say which.
    return library.has_value() && drawn.message().rfind("library", 0) == 0
               ? drawn.WithContext(args.library_file)
               : drawn;
  }
  DogRenderResult r;
  r.nx = terrain.map.nx();
  r.ny = terrain.map.ny();
  if (library.has_value()) {
    for (const records::Trajectory& t : library->trajectories()) {
      if (t.behaviours_size() > 0) {
        ++r.demonstrations;
        r.demonstrated_steps += static_cast<size_t>(t.behaviours_size());
      } else {
        ++r.plans;
      }
    }
  }
  r.run_steps = run.has_value() ? run->steps.size() : 0;
  r.summary.append("drew ").append(args.terrain_file);
  if (library.has_value()) {
    r.summary.append(" with ").append(args.library_file);
    r.summary.append(" (");
    if (r.demonstrations > 0) {
      r.summary.append(Plural(r.demonstrations, "demonstration")).append(" of ");
      r.summary.append(Plural(r.demonstrated_steps, "step")).append(", ");
    }
    r.summary.append(Plural(r.plans, "plan")).append(")");
  }
  if (run.has_value()) {
    r.summary.append(library.has_value() ? " and " : " with ").append(args.run_file);
    r.summary.append(" (").append(Plural(r.run_steps, "step")).append(")");
  }
  r.summary.append(" to ").append(output);
  return r;
}

Status RunDogRenderCommand(const DogRenderArgs& args, const std::string& output, bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const DogRenderResult r, RunDogRender(args, output));
  if (as_json) {
    client::PrintJson(nlohmann::json{{"file", output},
                                     {"terrain", args.terrain_file},
                                     {"nodes", {r.nx, r.ny}},
                                     {"plans", r.plans},
                                     {"demonstrations", r.demonstrations},
                                     {"demonstrated_steps", r.demonstrated_steps},
                                     {"run_steps", r.run_steps}});
  } else {
    std::cout << r.summary << "\n";
  }
  return Status::Ok();
}

}  // namespace trajlib::cli
